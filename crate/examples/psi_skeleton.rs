//! Issue #11's skeleton probe: how Ψ's joints (MediaPipe's landmark convention) differ from the
//! template's skeleton, which the pose flow skins with (template bone lengths × one hand scale,
//! `skeleton::bone_transforms`), and what that costs the mesh in the image.
//!
//! `cargo run --release --example psi_skeleton -- [--renders N] [PHOTO.jpg …]`
//! - `--renders N` (default 8): N synthetic sequences (the seeds of `fhf psi-noise`), every 2nd of
//!   60 frames rendered and run through Ψ (full models, tracking): per bone the median ratio of Ψ's
//!   bone length to the truth's; the median ratio of the hand scale the fit estimates from Ψ's
//!   joints to the one from the truth's; and, per frame, the template skinned on Ψ's joints (as the
//!   pose flow does, no temporal fit) against the true vertices in the image, mean px, beside the
//!   template skinned on the *true* joints (the identity floor: bone lengths and thickness the
//!   template does not have) and on Ψ's joints at the truth's hand scale.
//!   Then the same on N further sequences (seeds 2 000 100 on, not used above): as they are; with
//!   Ψ's joints corrected by those ratios (each bone, from the wrist out, divided by its median
//!   ratio: the template's proportions with Ψ's bone directions, the scale estimated again); and
//!   with each joint moved by its mean root-relative residual on the first N sequences in the
//!   frame of its bone. Each prints Ψ's root-relative error (joint 9) beside the mesh's.
//! - each photo: Ψ (static mode), then the template's joints placed by `bone_transforms` from Ψ's
//!   joints (the mesh's skeleton) against Ψ's, mean and fingertip gap in mm and in px (60° camera).
//!
//! Ψ's noise model (`fhf psi-noise`) has no per-joint mean offset in the hand's frame; the two
//! corrections say how little of Ψ's error such an offset is (README, "Ψ's skeleton is not the
//! template's").
use fourier_hand_flow::camera::Intrinsics;
use fourier_hand_flow::dataset::{make_sequence, nearest_hand, FRAME_SIZE};
use fourier_hand_flow::psi::{HandTracker, TrackerOptions};
use fourier_hand_flow::skeleton::{
    bone_child, bone_frames, bone_parent, bone_transforms, estimate_scale, joints_from_transforms, Joints, NUM_BONES, NUM_JOINTS,
};
use fourier_hand_flow::skinning::skin;
use fourier_hand_flow::template::HandTemplate;
use glam::Vec3;

const TIPS: [usize; 5] = [4, 8, 12, 16, 20];
/// The root of root-relative errors (the middle finger's MCP, as the evaluation's).
const ROOT: usize = 9;

fn median(v: &mut [f32]) -> f32 {
    v.sort_by(f32::total_cmp);
    v[v.len() / 2]
}

fn bone_length(j: &Joints, b: usize) -> f32 {
    (j[bone_child(b)] - j[bone_parent(b)]).length()
}

/// Mean image distance (px) between the template skinned on `joints` at `scale` and `truth` (3 × V).
fn mesh_px(t: &HandTemplate, k: &Intrinsics, joints: &Joints, scale: f32, truth: &[f32]) -> Option<f32> {
    let bones = bone_transforms(t.joints(), joints, scale).ok()?;
    let mut pos = vec![0.0f32; 3 * t.vertex_count()];
    skin(t, &bones, &mut pos, None);
    let d = |a: &[f32]| glam::Vec2::from(k.project(Vec3::from_slice(a)));
    let sum: f32 = pos.chunks_exact(3).zip(truth.chunks_exact(3)).map(|(p, q)| (d(p) - d(q)).length()).sum();
    Some(sum / t.vertex_count() as f32)
}

/// What is done to Ψ's joints before skinning.
enum Correction<'a> {
    None,
    /// Each bone, from the wrist out, divided by its ratio.
    Lengths(&'a [f32; NUM_BONES]),
    /// Each joint but the root moved by its mean root-relative residual in the frame of the bone
    /// that ends at it (Ψ's own frames), times the hand scale.
    Offsets(&'a [Vec3; NUM_JOINTS]),
}

/// The bone that ends at joint `c` (the middle metacarpal's for the wrist, which ends none).
fn bone_to(c: usize) -> usize {
    (0..NUM_BONES).find(|&b| bone_child(b) == c).unwrap_or_else(|| (0..NUM_BONES).find(|&b| bone_child(b) == ROOT).expect("a bone ends at the root"))
}

/// Ψ's joints but the root, each moved by `u` (per unit hand scale) in the frame of its bone.
fn offset(j: &Joints, u: &[Vec3; NUM_JOINTS], scale: f32) -> Option<Joints> {
    let f = bone_frames(j).ok()?;
    let mut out = *j;
    for c in (0..NUM_JOINTS).filter(|&c| c != ROOT) {
        out[c] += f[bone_to(c)] * u[c] * scale;
    }
    Some(out)
}

/// Ψ's joints with each bone, from the wrist out, divided by `ratio[b]`.
fn corrected(j: &Joints, ratio: &[f32; NUM_BONES]) -> Joints {
    let mut out = *j;
    for b in 0..NUM_BONES {
        out[bone_child(b)] = out[bone_parent(b)] + (j[bone_child(b)] - j[bone_parent(b)]) / ratio[b];
    }
    out
}

/// Ψ on rendered sequences `first..first + n` (`correct`: its joints corrected first): prints the
/// median Ψ / truth length ratio per bone, the scale ratio, the mesh's image error and Ψ's
/// root-relative error; returns the ratios and each joint's mean root-relative residual in its
/// bone's frame per unit hand scale (what `Correction::Offsets` applies).
fn renders(tracker: &mut HandTracker, first: u64, n: u64, correct: &Correction) -> Option<([f32; NUM_BONES], [Vec3; NUM_JOINTS])> {
    let (mut resid, mut resid_frames) = ([Vec3::ZERO; NUM_JOINTS], 0u32);
    let mut rel_mm = Vec::new();
    let mut ratios: Vec<Vec<f32>> = vec![Vec::new(); NUM_BONES];
    let (mut scale_ratio, mut px_psi, mut px_truth, mut px_true_scale) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for s in 0..n {
        let seq = make_sequence(first + s, 60, 30.0, 0.0);
        let k = seq.camera();
        tracker.reset();
        let (side, posed) = &seq.hands[0];
        let t = HandTemplate::builtin_ref(*side);
        for f in (0..posed.len()).step_by(2) {
            let hands = tracker.process(&seq.render(f)).expect("Ψ runs on a render");
            let truth = &posed[f];
            let Some(found) = nearest_hand(&hands, &truth.joints).map(|h| &h.joints) else { continue };
            let fixed = match correct {
                Correction::None => None,
                Correction::Lengths(r) => Some(corrected(found, r)),
                Correction::Offsets(u) => offset(found, u, estimate_scale(t.joints(), found)),
            };
            let psi = fixed.as_ref().unwrap_or(found);
            // root-relative residuals in Ψ's bone frames, per unit hand scale (the offsets' estimate)
            if let Ok(f) = bone_frames(psi) {
                let s = estimate_scale(t.joints(), psi);
                for (c, r) in resid.iter_mut().enumerate() {
                    *r += f[bone_to(c)].transpose() * ((truth.joints[c] - truth.joints[ROOT]) - (psi[c] - psi[ROOT])) / s;
                }
                resid_frames += 1;
            }
            let rel: f32 = (0..NUM_JOINTS).map(|c| ((truth.joints[c] - truth.joints[ROOT]) - (psi[c] - psi[ROOT])).length()).sum::<f32>() / NUM_JOINTS as f32;
            rel_mm.push(rel * 1000.0);
            for (b, r) in ratios.iter_mut().enumerate() {
                r.push(bone_length(psi, b) / bone_length(&truth.joints, b));
            }
            let (s_psi, s_truth) = (estimate_scale(t.joints(), psi), estimate_scale(t.joints(), &truth.joints));
            scale_ratio.push(s_psi / s_truth);
            px_psi.extend(mesh_px(t, &k, psi, s_psi, &truth.vertices));
            px_truth.extend(mesh_px(t, &k, &truth.joints, s_truth, &truth.vertices));
            px_true_scale.extend(mesh_px(t, &k, psi, s_truth, &truth.vertices));
        }
        eprint!("\rsequence {}/{n}", s + 1);
    }
    eprintln!();
    if scale_ratio.is_empty() {
        println!("renders: Ψ found no hand");
        return None;
    }
    let medians: [f32; NUM_BONES] = std::array::from_fn(|b| median(&mut ratios[b]));
    let r: Vec<String> = medians.iter().map(|m| format!("{m:.2}")).collect();
    let what = match correct {
        Correction::None => "Ψ's joints",
        Correction::Lengths(_) => "Ψ's joints, bone lengths corrected by the first run's ratios",
        Correction::Offsets(_) => "Ψ's joints, moved by the first run's mean offsets in their bones' frames",
    };
    println!("renders, seeds {first}–{}, {what}: {} frames with the hand found ({FRAME_SIZE:?} px)", first + n - 1, scale_ratio.len());
    println!("  Ψ / truth bone length, median per bone (thumb CMC→tip, index MCP→tip, …; wrist→MCP bones first in each finger): {}", r.join(" "));
    println!("  Ψ / truth hand scale (estimate_scale), median: {:.3}", median(&mut scale_ratio));
    println!(
        "  template skinned per frame vs the true vertices, mean px (median over frames): on Ψ's joints {:.2}; on Ψ's joints at the truth's scale {:.2}; on the true joints {:.2}",
        median(&mut px_psi),
        median(&mut px_true_scale),
        median(&mut px_truth)
    );
    let frames = scale_ratio.len() as f32;
    println!("  root-relative MPJPE of those joints (joint 9), mean: {:.2} mm", rel_mm.iter().sum::<f32>() / frames);
    Some((medians, resid.map(|r| r / resid_frames.max(1) as f32)))
}

fn photo(tracker: &mut HandTracker, path: &str) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{path}: {e}")).to_rgb8();
    let (w, h) = img.dimensions();
    let k = Intrinsics::from_fov(w, h, 60.0);
    tracker.reset();
    for hand in tracker.process(&img).expect("Ψ runs on a photo") {
        let t = HandTemplate::builtin_ref(hand.handedness);
        let j = &hand.joints;
        let s = estimate_scale(t.joints(), j);
        let fk = joints_from_transforms(t.joints(), &bone_transforms(t.joints(), j, s).expect("Ψ's joints give bone frames"));
        let mm: Vec<f32> = (0..NUM_JOINTS).map(|i| (fk[i] - j[i]).length() * 1000.0).collect();
        let px: Vec<f32> = (0..NUM_JOINTS).map(|i| (glam::Vec2::from(k.project(fk[i])) - glam::Vec2::from(k.project(j[i]))).length()).collect();
        let ratio: Vec<String> = (0..NUM_BONES).map(|b| format!("{:.2}", bone_length(j, b) / (bone_length(t.joints(), b) * s))).collect();
        println!(
            "{path} ({w}×{h}, {} hand, wrist at {:.2} m, scale {s:.3}): the mesh's joints vs Ψ's mean {:.1} mm / {:.1} px, fingertips {:?} px; Ψ / template × scale bone lengths {}",
            hand.handedness.as_str(),
            j[0].z,
            mm.iter().sum::<f32>() / NUM_JOINTS as f32,
            px.iter().sum::<f32>() / NUM_JOINTS as f32,
            TIPS.map(|i| px[i].round() as i32),
            ratio.join(" ")
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut n = 8u64;
    let mut photos = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--renders" {
            n = it.next().and_then(|v| v.parse().ok()).expect("--renders N");
        } else {
            photos.push(a.clone());
        }
    }
    let palm = std::fs::read("models/psi/palm_detection_full.onnx").expect("run from the repository root");
    let lm = std::fs::read("models/psi/hand_landmark_full.onnx").expect("run from the repository root");
    if n > 0 {
        let mut tracker = HandTracker::from_bytes(&palm, &lm, TrackerOptions::default()).expect("Ψ loads");
        if let Some((ratio, offsets)) = renders(&mut tracker, 2_000_000, n, &Correction::None) {
            renders(&mut tracker, 2_000_100, n, &Correction::None);
            renders(&mut tracker, 2_000_100, n, &Correction::Lengths(&ratio));
            renders(&mut tracker, 2_000_100, n, &Correction::Offsets(&offsets));
        }
    }
    let mut still = HandTracker::from_bytes(&palm, &lm, TrackerOptions { static_mode: true, ..TrackerOptions::default() }).expect("Ψ loads");
    for p in &photos {
        photo(&mut still, p);
    }
}
