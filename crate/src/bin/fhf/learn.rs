//! Data set, noise model and evaluation plumbing for the joint flow network.
use crate::files::AnyResult;
use fourier_hand_flow::dataset::noise::NoiseModel;
use fourier_hand_flow::dataset::noise::NoiseVariant;
use fourier_hand_flow::dataset::{
    basis_floor_in, evaluate, evaluate_in, make_sequence, make_sequence_in, nearest_hand, observe, observe_variant, Scenario, Scene, Sequence, WindowWriter,
    TEST_SEED_BASE,
};
use fourier_hand_flow::joint_flow::WindowRefiner;
use fourier_hand_flow::joints_json::JointSequence;
use fourier_hand_flow::psi::HandTracker;
use fourier_hand_flow::skeleton::Joints;
use fourier_hand_flow::FitOptions;
use std::fmt::Write as _;
use std::path::Path;

pub fn psi_noise(t: &mut HandTracker, sequences: u64, frames: usize, save: Option<&Path>) -> AnyResult<NoiseModel> {
    if let Some(dir) = save {
        std::fs::create_dir_all(dir)?;
    }
    let mut pairs: Vec<Vec<(Joints, Option<Joints>)>> = Vec::new();
    for s in 0..sequences {
        // seeds of their own, apart from training and test
        let seq = make_sequence(2_000_000 + s, frames, 30.0, 0.0);
        t.reset();
        let (side, truth) = &seq.truth()[0];
        let mut run = Vec::new();
        for f in 0..frames {
            let img = seq.render(f);
            let hands = t.process(&img)?;
            run.push((truth[f], nearest_hand(&hands, &truth[f]).map(|h| h.joints)));
            if let (Some(dir), true) = (save, f % 15 == 0) {
                let mut img = img.clone();
                for h in &hands {
                    for p in &h.image_landmarks {
                        let (x, y) = (p[0].round() as i64, p[1].round() as i64);
                        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (-1, 0), (0, -1)] {
                            if let Some(px) = img.get_pixel_mut_checked((x + dx).max(0) as u32, (y + dy).max(0) as u32) {
                                *px = image::Rgb([0, 255, 0]);
                            }
                        }
                    }
                }
                img.save(dir.join(format!("seq{s:03}_f{f:03}_{}.png", side.as_str())))?;
            }
        }
        pairs.push(run);
        eprint!("\rsequence {}/{sequences}", s + 1);
    }
    eprintln!();
    let n: usize = pairs.iter().map(Vec::len).sum();
    NoiseModel::fit(&pairs, format!("fitted by `fhf psi-noise` to Ψ (MediaPipe models in tract) on {n} rendered frames of {sequences} synthetic sequences"))
        .ok_or_else(|| "Ψ detected no hand in any rendered frame; no noise model can be fitted".into())
}

/// Training sequence `s` and its Ψ-like observations: the narrow distribution (30 fps, the
/// fitted noise) or, `wide` = Some(lowest noise level), a draw of `Scenario::wide_levels`. Extra
/// dropout 0, ½ or 1 × `dropout`.
fn training_sequence(s: u64, frames: usize, noise: &NoiseModel, dropout: f32, wide: Option<f32>) -> (Sequence, JointSequence) {
    let rate = dropout * (s % 3) as f32 / 2.0;
    if let Some(min_level) = wide {
        let sc = Scenario::wide_levels(&mut fastrand::Rng::with_seed(s ^ 0x00_D157), rate, min_level);
        let seq = make_sequence_in(s, frames, &sc.scene, 0.3);
        let obs = observe_variant(&seq, noise, &sc.variant, s, rate);
        (seq, obs)
    } else {
        let seq = make_sequence(s, frames, 30.0, 0.3);
        let obs = observe(&seq, noise, s, rate);
        (seq, obs)
    }
}

/// The keys of a data set's `meta.json` that say which distribution its sequences come from, added
/// to `meta` (an object): `fps`, `wide`, and `noise_levels` (`[lowest, highest]` of a wide one, 1,
/// the fitted level, for the narrow one). One place for `fhf dataset` and `fhf shape-dataset`.
fn add_distribution_meta(meta: &mut serde_json::Value, wide: Option<f32>) {
    meta["fps"] = if wide.is_some() { serde_json::json!("15-60") } else { serde_json::json!(30) };
    meta["wide"] = serde_json::json!(wide.is_some());
    meta["noise_levels"] = match wide {
        Some(min) => serde_json::json!([min, fourier_hand_flow::dataset::WIDE_NOISE_LEVELS.1]),
        None => serde_json::json!(1.0),
    };
}

#[allow(clippy::too_many_arguments)]
pub fn dataset(out: &Path, seed_base: u64, sequences: u64, frames: usize, noise: &NoiseModel, dropout: f32, wide: Option<f32>) -> AnyResult<usize> {
    if seed_base.checked_add(sequences).is_none_or(|end| end > TEST_SEED_BASE) {
        return Err(format!("training seeds must stay below {TEST_SEED_BASE} (the test set)").into());
    }
    let opts = FitOptions::default();
    let mut w = WindowWriter::create(out)?;
    for s in seed_base..seed_base + sequences {
        let (seq, obs) = training_sequence(s, frames, noise, dropout, wide);
        w.add(&obs, &seq.truth(), &opts, 8)?;
        eprint!("\rsequence {}/{sequences}: {} windows", s - seed_base + 1, w.count());
    }
    eprintln!();
    let n = w.finish()?;
    let mut meta = serde_json::json!({
        "count": n, "T": opts.window, "J": 21, "harmonics": opts.harmonics, "stride": opts.stride,
        "seed_base": seed_base, "sequences": sequences, "frames": frames,
        "dropout": dropout, "noise_model": noise.source, "made_by": "fhf dataset",
    });
    add_distribution_meta(&mut meta, wide);
    crate::files::write(&out.join(fourier_hand_flow::dataset::META_FILE), (serde_json::to_string_pretty(&meta)? + "\n").as_bytes())?;
    Ok(n)
}

pub fn joint_flow_net(path: &Path) -> AnyResult<fourier_hand_flow::joint_flow::JointFlowNet> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    Ok(fourier_hand_flow::joint_flow::JointFlowNet::from_bytes(&bytes, 17, 6)?)
}

pub fn shape_flow_net(path: &Path) -> AnyResult<fourier_hand_flow::shape_flow::ShapeFlowNet> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    Ok(fourier_hand_flow::shape_flow::ShapeFlowNet::from_bytes(&bytes, 17, 6)?)
}

#[allow(clippy::too_many_arguments)]
pub fn shape_dataset(
    out: &Path,
    seed_base: u64,
    sequences: u64,
    frames: usize,
    noise: &NoiseModel,
    net: &dyn WindowRefiner,
    dropout: f32,
    wide: Option<f32>,
) -> AnyResult<usize> {
    use fourier_hand_flow::dataset::shape::{ShapeWindowWriter, QUERIES_PER_WINDOW};
    if seed_base.checked_add(sequences).is_none_or(|end| end > TEST_SEED_BASE) {
        return Err(format!("training seeds must stay below {TEST_SEED_BASE} (the test set)").into());
    }
    let opts = FitOptions::default();
    let mut w = ShapeWindowWriter::create(out, seed_base)?;
    for s in seed_base..seed_base + sequences {
        let (seq, obs) = training_sequence(s, frames, noise, dropout, wide);
        if let Ok(flow) = fourier_hand_flow::HandFlow::fit(&obs, &opts, Some(net)) {
            w.add(&seq, &flow)?;
        }
        eprint!("\rsequence {}/{sequences}: {} windows", s - seed_base + 1, w.count());
    }
    eprintln!();
    let n = w.finish()?;
    let mut meta = serde_json::json!({
        "count": n, "T": opts.window, "S": QUERIES_PER_WINDOW, "J": 21, "Q": fourier_hand_flow::shape_flow::QUERY_FEATURES,
        "harmonics": opts.harmonics, "stride": opts.stride, "seed_base": seed_base, "sequences": sequences,
        "frames": frames, "dropout": dropout,
        "noise_model": noise.source, "made_by": "fhf shape-dataset",
        "vertices": fourier_hand_flow::HandTemplate::builtin_ref(fourier_hand_flow::Handedness::Right).vertex_count(),
    });
    add_distribution_meta(&mut meta, wide);
    crate::files::write(&out.join(fourier_hand_flow::dataset::META_FILE), (serde_json::to_string_pretty(&meta)? + "\n").as_bytes())?;
    Ok(n)
}

#[allow(clippy::too_many_arguments)]
pub fn mesh_table(
    noise: &NoiseModel,
    net: &dyn WindowRefiner,
    shaper: &dyn fourier_hand_flow::shape_flow::WindowShaper,
    ablation: Option<&dyn fourier_hand_flow::shape_flow::WindowShaper>,
    sequences: u64,
    frames: usize,
    every: usize,
    rates: &[f32],
) -> AnyResult<String> {
    use fourier_hand_flow::dataset::shape::{evaluate_meshes, MESH_METHODS};
    let mut s = String::new();
    writeln!(s, "| dropout | method | L1-Corr (mm) | CD (mm) | IoU (%) | L1-Corr abs. (mm) | frames |")?;
    writeln!(s, "|---:|---|---:|---:|---:|---:|---:|")?;
    for &r in rates {
        let errs = evaluate_meshes(TEST_SEED_BASE..TEST_SEED_BASE + sequences, frames, every, noise, r, net, shaper, ablation)?;
        for (name, e) in MESH_METHODS.iter().zip(&errs).filter(|(_, e)| e.frames() > 0) {
            writeln!(
                s,
                "| {:.0} % | {name} | {:.2} | {:.2} | {:.1} | {:.2} | {} |",
                100.0 * r,
                e.corr_mm(),
                e.chamfer_mm(),
                e.iou_percent(),
                e.corr_abs_mm(),
                e.frames()
            )?;
        }
    }
    Ok(s)
}

/// The out-of-distribution scenarios of `fhf eval --ood`: one range moved at a time (against the
/// wide training distribution of `dataset::Scenario::wide`), the same clip duration (`frames` at
/// 30 fps) at every frame rate. Errors are drawn from the Ψ noise model (simulated).
pub fn ood_scenarios() -> Vec<(&'static str, Scenario)> {
    let base = Scenario { scene: Scene::training(30.0), variant: NoiseVariant::FITTED, extra_dropout: 0.0 };
    let scene = |f: &dyn Fn(&mut Scene)| {
        let mut s = base;
        f(&mut s.scene);
        s
    };
    vec![
        // the narrow distribution the first network was trained on; inside the wide one
        ("narrow: 30 fps, 0.35–0.6 m, scale 0.85–1.15, fitted white noise", base),
        // noise families held out of the wide training distribution (AR(1) ρ ≤ 0.8, bias ×0.5–2)
        ("AR(1) noise, ρ = 0.9 per frame (held out)", Scenario { variant: NoiseVariant { ar1: 0.9, ..NoiseVariant::FITTED }, ..base }),
        ("depth bias ×3 (held out)", Scenario { variant: NoiseVariant { bias_scale: 3.0, ..NoiseVariant::FITTED }, ..base }),
        // outlier fingers held for runs of frames, and adjacent fingers traded (neither in training)
        (
            "outlier runs: each outlier finger held ~10 frames (held out)",
            Scenario { variant: NoiseVariant { outlier_run: 10.0, ..NoiseVariant::FITTED }, ..base },
        ),
        (
            "finger swaps: neighbours traded for ~5 frames, from 5 % of frames (held out)",
            Scenario { variant: NoiseVariant { finger_swap: 0.05, ..NoiseVariant::FITTED }, ..base },
        ),
        // noise levels at and outside the ends of the trained ones (every per-frame error scaled):
        // the joint flow since 2026-12-25 ×0.02–2 (`fhf dataset --wide --min-level 0.02`), the
        // shape flow ×0.1–2
        (
            "nearly clean: noise ×0.05 (joint flow trained down to 0.02, shape flow to 0.1)",
            Scenario { variant: NoiseVariant { level: 0.05, ..NoiseVariant::FITTED }, ..base },
        ),
        ("clean: noise ×0.01 (below every trained level)", Scenario { variant: NoiseVariant { level: 0.01, ..NoiseVariant::FITTED }, ..base }),
        ("noisy: noise ×3 (above the trained 2)", Scenario { variant: NoiseVariant { level: 3.0, ..NoiseVariant::FITTED }, ..base }),
        // the edges of the wide ranges
        ("15 fps", scene(&|s| s.fps = 15.0)),
        ("60 fps", scene(&|s| s.fps = 60.0)),
        ("far: 0.8–1.5 m", scene(&|s| s.depth = (0.8, 1.5))),
        // outside every training range
        ("10 fps (below the trained 15–60)", scene(&|s| s.fps = 10.0)),
        ("90 fps (above the trained 15–60)", scene(&|s| s.fps = 90.0)),
        ("very near: 0.1–0.18 m (below the trained 0.2)", scene(&|s| s.depth = (0.1, 0.18))),
        ("very far: 1.6–2.5 m (beyond the trained 1.5)", scene(&|s| s.depth = (1.6, 2.5))),
        ("small hands: scale 0.6–0.72 (below the trained 0.75)", scene(&|s| s.scale = (0.6, 0.72))),
        ("large hands: scale 1.28–1.45 (above the trained 1.25)", scene(&|s| s.scale = (1.28, 1.45))),
        ("fast motion: 3× (above the trained 2×)", scene(&|s| s.speed = 3.0)),
        ("slow motion: 0.3× (below the trained 0.5×)", scene(&|s| s.speed = 0.3)),
        // the camera: the noise model's 60° is the only field of view in training (Scenario::wide)
        ("wide camera: 90° field of view (trained at 60°)", scene(&|s| s.hfov_deg = 90.0)),
        ("narrow camera: 45° field of view (trained at 60°)", scene(&|s| s.hfov_deg = 45.0)),
    ]
}

/// The scenarios of [`ood_scenarios`] whose name contains `rows` (`fhf eval --ood --rows`; all for "").
fn ood_rows(rows: &str) -> impl Iterator<Item = (&'static str, Scenario)> + '_ {
    ood_scenarios().into_iter().filter(move |(name, _)| name.contains(rows))
}

/// `count` frames at 30 fps as a frame count at `fps`: the same seconds at every frame rate.
pub fn at_fps(count: usize, fps: f64) -> usize {
    ((count as f64) * fps / 30.0).round() as usize
}

/// `fhf eval --ood`'s joint rows: raw (the noise model), LPF and `net` on each scenario of
/// [`ood_scenarios`] (those whose name contains `rows`) fitted with `opts`, the ratios to LPF, and the basis floor (LPF on the exact joints of the same
/// sequences, [`basis_floor_in`]): how much of LPF's error no N = 6 output can remove.
pub fn ood_table(noise: &NoiseModel, net: &dyn WindowRefiner, sequences: u64, frames: usize, opts: &FitOptions, rows: &str) -> AnyResult<String> {
    let mut s = String::new();
    writeln!(s, "| scenario | method | MPJPE rel. (mm) | MPJPE abs. (mm) | accel. error (mm/frame²) | rel. / LPF | abs. / LPF |")?;
    writeln!(s, "|---|---|---:|---:|---:|---:|---:|")?;
    for (name, sc) in ood_rows(rows) {
        let n = at_fps(frames, sc.scene.fps);
        let seeds = TEST_SEED_BASE..TEST_SEED_BASE + sequences;
        let [raw, lpf, lrn] = evaluate_in(seeds.clone(), n, noise, &sc, opts, Some(net))?;
        let floor = basis_floor_in(seeds, n, &sc.scene, opts)?;
        let rows = [("Ψ noise model (simulated)", &raw), ("LPF (N = 6)", &lpf), ("learned (N = 6)", &lrn), ("basis floor: LPF on the exact joints", &floor)];
        for (method, e) in rows {
            let (r, a) = (e.mpjpe_rel_mm() / lpf.mpjpe_rel_mm(), e.mpjpe_abs_mm() / lpf.mpjpe_abs_mm());
            writeln!(s, "| {name} | {method} | {:.2} | {:.2} | {:.3} | {r:.2}× | {a:.2}× |", e.mpjpe_rel_mm(), e.mpjpe_abs_mm(), e.accel_mm())?;
        }
        eprintln!(
            "[ood] {name}: LPF {:.2} / {:.2} mm, learned {:.2} / {:.2} mm",
            lpf.mpjpe_rel_mm(),
            lpf.mpjpe_abs_mm(),
            lrn.mpjpe_rel_mm(),
            lrn.mpjpe_abs_mm()
        );
    }
    Ok(s)
}

/// `fhf eval --ood --gain-probe`: per row of [`ood_scenarios`] (those whose name contains `rows`),
/// how large the joint flow network's correction is (the learned fit against the same fit with
/// `refine_gain` 0: the LPF fit at the learned stride, the same translation) on the noisy input
/// and on the exact joints of the same sequences, RMS per joint in mm over the frames both cover.
/// The correction on exact joints is the network's own error where there is no noise to remove;
/// `1 − exact² / noisy²` is the share of the correction a gain that discounts that error would
/// keep (a probe for a noise-following `FitOptions::refine_gain`, README "Learned joint flow").
pub fn gain_probe(noise: &NoiseModel, net: &dyn WindowRefiner, sequences: u64, frames: usize, opts: &FitOptions, rows: &str) -> AnyResult<String> {
    use fourier_hand_flow::dataset::{exact_observations, flow_predictions};
    let lpf_opts = FitOptions { refine_gain: 0.0, ..opts.clone() };
    // Σ‖learned − LPF‖² over the joints of the frames both cover, and those joints' count (none
    // where the input has no fit: a sequence the noise drops whole, as the suite's tables skip it)
    let correction = |obs: &JointSequence, seq: &Sequence, n: usize| -> (f64, usize) {
        let mut acc = (0.0, 0);
        let (Ok(a), Ok(b)) = (fourier_hand_flow::HandFlow::fit(obs, opts, Some(net)), fourier_hand_flow::HandFlow::fit(obs, &lpf_opts, Some(net))) else {
            return acc;
        };
        for &(side, _) in &seq.hands {
            for (p, q) in flow_predictions(&a, side, n).iter().zip(flow_predictions(&b, side, n)) {
                if let (Some(p), Some(q)) = (p, q) {
                    acc.0 += p.iter().zip(&q).map(|(x, y)| f64::from((*x - *y).length_squared())).sum::<f64>();
                    acc.1 += p.len();
                }
            }
        }
        acc
    };
    let mut s = String::new();
    writeln!(s, "| scenario | correction on the input (mm, RMS per joint) | on the exact joints (mm) | 1 − exact² / input² |")?;
    writeln!(s, "|---|---:|---:|---:|")?;
    for (name, sc) in ood_rows(rows) {
        let n = at_fps(frames, sc.scene.fps);
        let (mut noisy, mut exact) = ((0.0, 0), (0.0, 0));
        for seed in TEST_SEED_BASE..TEST_SEED_BASE + sequences {
            let seq = make_sequence_in(seed, n, &sc.scene, 0.3);
            let obs = observe_variant(&seq, noise, &sc.variant, seed, sc.extra_dropout);
            for (acc, o) in [(&mut noisy, &obs), (&mut exact, &exact_observations(&seq))] {
                let (sq, count) = correction(o, &seq, n);
                acc.0 += sq;
                acc.1 += count;
            }
        }
        let rms = |(sq, count): (f64, usize)| 1000.0 * (sq / count.max(1) as f64).sqrt();
        let (d, f) = (rms(noisy), rms(exact));
        writeln!(s, "| {name} | {d:.2} | {f:.2} | {:.2} |", 1.0 - (f * f) / (d * d).max(1e-12))?;
        eprintln!("[gain probe] {name}: correction {d:.2} mm on the input, {f:.2} mm on the exact joints");
    }
    Ok(s)
}

/// The out-of-distribution row left out of the mesh table: at 1.6–2.5 m the joints are ~25 cm off,
/// the skinned meshes span most of a metre, and the 2 mm voxel grid of the IoU over them took over
/// 8 minutes for one row of 20 sequences (the other rows: about a minute each).
pub const OOD_MESH_SKIPPED: &str = "very far: 1.6–2.5 m (beyond the trained 1.5)";

/// The mesh rows of `fhf eval --ood` (with a shape flow network): the scenarios of
/// [`ood_scenarios`] but [`OOD_MESH_SKIPPED`] (those whose name contains `rows`), the methods of `MESH_METHODS` on the same frames
/// (every `every`-th), the ratios to the LPF pose flow. Identities outside the training ranges are
/// the hand-size rows. Each row is also written to stderr as it is done.
#[allow(clippy::too_many_arguments)]
pub fn ood_mesh_table(
    noise: &NoiseModel,
    net: &dyn WindowRefiner,
    shaper: &dyn fourier_hand_flow::shape_flow::WindowShaper,
    sequences: u64,
    frames: usize,
    every: usize,
    opts: &FitOptions,
    rows: &str,
) -> AnyResult<String> {
    use fourier_hand_flow::dataset::shape::{evaluate_meshes_in, MESH_METHODS};
    let mut s = String::new();
    writeln!(s, "| scenario | method | L1-Corr (mm) | CD (mm) | IoU (%) | L1-Corr / LPF | CD / LPF | frames |")?;
    writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|")?;
    for (name, sc) in ood_rows(rows).filter(|(name, _)| *name != OOD_MESH_SKIPPED) {
        let n = at_fps(frames, sc.scene.fps);
        let k = at_fps(every, sc.scene.fps).max(1); // the same seconds between mesh frames at every rate
        let errs = evaluate_meshes_in(TEST_SEED_BASE..TEST_SEED_BASE + sequences, n, k, noise, &sc, net, shaper, None, opts)?;
        let lpf = &errs[1];
        for (method, e) in MESH_METHODS.iter().zip(&errs).take(4) {
            let line = format!(
                "| {name} | {method} | {:.2} | {:.2} | {:.1} | {:.2}× | {:.2}× | {} |",
                e.corr_mm(),
                e.chamfer_mm(),
                e.iou_percent(),
                e.corr_mm() / lpf.corr_mm(),
                e.chamfer_mm() / lpf.chamfer_mm(),
                e.frames()
            );
            eprintln!("[ood mesh] {line}");
            writeln!(s, "{line}")?;
        }
    }
    Ok(s)
}

/// `fhf real-pixels`: Ψ's error spectrum on real-pixel clips and the 2D errors of the methods (fits with `opts`).
#[allow(clippy::too_many_arguments)]
pub fn real_pixels(
    photos: &[std::path::PathBuf],
    reference: &mut HandTracker,
    tracker: &mut HandTracker,
    net: &dyn WindowRefiner,
    clips: u64,
    frames: usize,
    fps: f64,
    opts: &FitOptions,
) -> AnyResult<String> {
    use fourier_hand_flow::dataset::real_pixels::{error_spectrum, intrinsics, make_clip, project, Errors2d, Warp};
    use fourier_hand_flow::dataset::{flow_predictions, raw_predictions};
    use fourier_hand_flow::joints_json::{HandObservation, JointSequence};
    use fourier_hand_flow::HandFlow;
    let mut made = Vec::new();
    let mut errs: [Errors2d; 3] = Default::default();
    let mut depths: Vec<(f32, f32, f32)> = Vec::new(); // per clip: median wrist depth of Ψ, LPF, learned
    let median = |mut v: Vec<f32>| {
        v.sort_by(f32::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f32::NAN)
    };
    for (i, path) in photos.iter().enumerate() {
        let photo = image::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?.to_rgb8();
        for c in 0..clips {
            let mut rng = fastrand::Rng::with_seed(1000 * i as u64 + c);
            let warp = Warp::random(&mut rng);
            let Some(clip) = make_clip(&photo, reference, tracker, &warp, frames, fps)? else {
                eprintln!("[real-pixels] {}: no hand in the photo, skipped", path.display());
                break;
            };
            let seq = JointSequence {
                fps,
                frames: clip.psi.iter().map(|p| p.iter().map(|(_, j)| HandObservation { handedness: clip.side, score: 1.0, joints: *j }).collect()).collect(),
            };
            let detected = clip.psi.iter().filter(|p| p.is_some()).count();
            let k = intrinsics(clip.size);
            let raw = raw_predictions(&seq, clip.side);
            let lpf = flow_predictions(&HandFlow::fit_lpf(&seq, opts)?, clip.side, frames);
            let lrn = flow_predictions(&HandFlow::fit(&seq, opts, Some(net))?, clip.side, frames);
            for (e, pred) in errs.iter_mut().zip([&raw, &lpf, &lrn]) {
                e.add(&project(&k, pred), &clip.truth);
            }
            let wrist = |p: &[Option<Joints>]| median(p.iter().flatten().map(|j| j[0].z).collect());
            depths.push((wrist(&raw), wrist(&lpf), wrist(&lrn)));
            let d = depths.last().unwrap();
            eprintln!(
                "[real-pixels] {} clip {c}: Ψ found the hand in {detected}/{frames} frames, wrist at {:.2} m (LPF {:.2}, learned {:.2})",
                path.file_name().unwrap_or_default().to_string_lossy(),
                d.0,
                d.1,
                d.2
            );
            made.push(clip);
        }
    }
    if made.is_empty() {
        return Err("Ψ found no hand in any photo".into());
    }
    let edges = [0.0, 0.5, 1.0, 2.0, 4.0, 8.0, fps / 2.0 + 1e-9];
    let sp = error_spectrum(&made, &edges);
    let total: f64 = sp.bands.iter().map(|b| b.2).sum();
    let mut s = String::new();
    writeln!(s, "Real-pixel clips: {} clips of {frames} frames at {fps} fps from {} photos (smooth similarity warps; the exact 2D track is the photo's static-mode landmarks moved by the warp).\n", made.len(), photos.len())?;
    writeln!(s, "Ψ's 2D error about its per-clip mean, power per frequency band (px², mean over joints and axes; lag-1 autocorrelation {:.2}; the fixed per-clip offset is {:.1} px² more):\n", sp.lag1, sp.offset_power)?;
    writeln!(s, "| band (Hz) | power (px²) | share |")?;
    writeln!(s, "|---|---:|---:|")?;
    for (a, b, p) in &sp.bands {
        writeln!(s, "| {a:.1}–{b:.1} | {p:.3} | {:.1} % |", 100.0 * p / total.max(1e-12))?;
    }
    writeln!(s, "\n| method | 2D error (px) | 2D accel. error (px/frame²) | error / raw | accel. / raw |")?;
    writeln!(s, "|---|---:|---:|---:|---:|")?;
    for (name, e) in ["raw Ψ (tracking, real pixels)", "LPF (N = 6)", "learned (N = 6; full has the same joints)"].iter().zip(&errs) {
        writeln!(s, "| {name} | {:.2} | {:.3} | {:.2}× | {:.2}× |", e.px(), e.accel(), e.px() / errs[0].px(), e.accel() / errs[0].accel())?;
    }
    let mean = |f: fn(&(f32, f32, f32)) -> f32| depths.iter().map(f).sum::<f32>() / depths.len() as f32;
    writeln!(s, "\nMedian wrist depth per clip, mean over clips: Ψ {:.3} m, LPF {:.3} m, learned {:.3} m.", mean(|d| d.0), mean(|d| d.1), mean(|d| d.2))?;
    Ok(s)
}

pub fn eval_table(noise: &NoiseModel, net: &dyn WindowRefiner, sequences: u64, frames: usize, rates: &[f32], ablations: bool) -> AnyResult<String> {
    let mut s = String::new();
    writeln!(s, "| dropout | method | MPJPE rel. (mm) | MPJPE abs. (mm) | accel. error (mm/frame²) | coverage |")?;
    writeln!(s, "|---:|---|---:|---:|---:|---:|")?;
    let seeds = || TEST_SEED_BASE..TEST_SEED_BASE + sequences;
    for &r in rates {
        let [raw, lpf, lrn] = evaluate(seeds(), frames, noise, r, &FitOptions::default(), Some(net))?;
        for (name, e) in [("Ψ noise model (simulated)", &raw), ("LPF (N = 6)", &lpf), ("learned (N = 6)", &lrn)] {
            writeln!(
                s,
                "| {:.0} % | {name} | {:.2} | {:.2} | {:.3} | {:.1} % |",
                100.0 * r,
                e.mpjpe_rel_mm(),
                e.mpjpe_abs_mm(),
                e.accel_mm(),
                100.0 * e.coverage()
            )?;
        }
        if ablations {
            for n in [4usize, 8] {
                let o = FitOptions { harmonics: n, ..FitOptions::default() };
                let [_, lpf, _] = evaluate(seeds(), frames, noise, r, &o, None)?;
                writeln!(
                    s,
                    "| {:.0} % | LPF (N = {n}) | {:.2} | {:.2} | {:.3} | {:.1} % |",
                    100.0 * r,
                    lpf.mpjpe_rel_mm(),
                    lpf.mpjpe_abs_mm(),
                    lpf.accel_mm(),
                    100.0 * lpf.coverage()
                )?;
            }
        }
    }
    Ok(s)
}
