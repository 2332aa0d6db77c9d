//! `fhf psi-rendered`: the real estimator, not its noise model, on sequences with exact 3D truth.
//!
//! Issue #11 asks for the learned flows to be tested against data they were not trained on. The
//! out-of-distribution suite of `fhf eval --ood` draws Ψ's errors from the fitted noise model, and
//! the real-pixel clips (`fhf real-pixels`) have a 2D truth only. Here held-out synthetic sequences
//! (seeds from 3,000,000: none used in training, validation, the suite, `psi-noise` or
//! `hint-probe`) are rendered by the repository's rasteriser and Ψ itself tracks them, one hand at
//! a time, so its errors are its own (persistent misreadings of the rendered hand, correlated in
//! time, its own dropouts); raw Ψ, LPF and the learned flow are scored against the 3D truth.
//!
//! Ψ's handedness label is not under test (on renders of the one template it is often wrong):
//! each detection is taken as the sequence's hand, with Ψ's presence score as its weight. The fits
//! bridge Ψ's gaps, so each method is scored on the frames Ψ found (the same frames for all) and
//! on every frame it covers. Ψ's observations can be kept (`--cache DIR`, one joints JSON per
//! sequence, in a folder per model pair) so that a later run
//! scores other networks or fits on the same observations without running Ψ again. `--rows TEXT`
//! picks the scenes of `fhf eval --ood` that move the sequences (frame rate, depth, hand size,
//! speed, camera) rather than the noise model's draw.
use crate::files::AnyResult;
use fourier_hand_flow::dataset::noise::NoiseVariant;
use fourier_hand_flow::dataset::{flow_predictions, make_sequence_in, raw_predictions, Errors, Scene, Sequence};
use fourier_hand_flow::joint_flow::WindowRefiner;
use fourier_hand_flow::joints_json::{HandObservation, JointSequence};
use fourier_hand_flow::psi::HandTracker;
use fourier_hand_flow::skeleton::Joints;
use fourier_hand_flow::{FitOptions, HandFlow};
use std::fmt::Write as _;
use std::path::Path;

/// First seed of the sequences (apart from every other use of the generator's seeds).
pub const SEED_BASE: u64 = 3_000_000;

/// Ψ's observations of sequence `seed` of `scene` (from `cache` when it holds them, else tracked and kept there).
fn observe(tracker: &mut HandTracker, seed: u64, frames: usize, scene: &Scene, cache: Option<&Path>) -> AnyResult<(Sequence, JointSequence)> {
    let seq = make_sequence_in(seed, frames, scene, 0.0);
    let file = cache.map(|d| d.join(format!("seq{seed}.json")));
    if let Some(text) = file.as_ref().and_then(|f| std::fs::read_to_string(f).ok()) {
        let obs = JointSequence::from_json(&text)?;
        if obs.frames.len() == frames {
            return Ok((seq, obs));
        }
    }
    let side = seq.truth()[0].0;
    tracker.reset();
    let mut out = Vec::with_capacity(frames);
    for f in 0..frames {
        let hands = tracker.process(&seq.render(f))?;
        out.push(hands.iter().map(|h| HandObservation { handedness: side, score: h.score.clamp(0.0, 1.0), joints: h.joints }).take(1).collect());
    }
    let obs = JointSequence { fps: seq.fps, frames: out };
    if let Some(f) = file {
        std::fs::write(f, obs.to_json())?;
    }
    Ok((seq, obs))
}

/// The scenes of `fhf eval --ood` whose rows move the sequences, not the noise model's draw (with Ψ
/// itself the noise is Ψ's): those whose name contains `rows`.
pub fn scene_rows(rows: &str) -> Vec<(&'static str, Scene)> {
    crate::learn::ood_scenarios()
        .into_iter()
        .filter(|(name, sc)| sc.variant == NoiseVariant::FITTED && sc.extra_dropout == 0.0 && name.contains(rows))
        .map(|(n, sc)| (n, sc.scene))
        .collect()
}

/// The cache folder of a scene's observations: named for everything that makes them (the scene's
/// parameters, the sequence count and length), so a row moved in the suite or a scene changed
/// never reads another scene's Ψ runs back (the folders were named for the row's index until
/// 2026-12-25, and a row added in the middle of the suite read its neighbours' observations).
fn cache_folder(scene: &Scene, sequences: u64, frames: usize) -> String {
    let Scene { fps, depth, scale, speed, hfov_deg } = scene;
    format!("fps{fps}_z{}-{}_s{}-{}_v{speed}_fov{hfov_deg}_{sequences}x{frames}", depth.0, depth.1, scale.0, scale.1)
}

/// The table: per scene of [`scene_rows`], raw Ψ, LPF and the learned flow fitted with `opts` on
/// `sequences` rendered sequences (`frames` at 30 fps, as many seconds at other rates).
pub fn psi_rendered(
    tracker: &mut HandTracker,
    net: &dyn WindowRefiner,
    sequences: u64,
    frames: usize,
    opts: &FitOptions,
    rows: &str,
    cache: Option<&Path>,
) -> AnyResult<String> {
    let scenes = scene_rows(rows);
    if scenes.is_empty() {
        return Err(format!("no scene row's name contains {rows:?}").into());
    }
    let mut out = String::new();
    writeln!(
        out,
        "Ψ itself on {sequences} rendered sequences per row of {frames} frames at 30 fps (as many seconds at other rates; seeds from {SEED_BASE}), fits {}:\n",
        if opts.auto_stride { "with the window chosen per input (the defaults)".to_string() } else { format!("at stride {}", opts.stride) }
    )?;
    writeln!(
        out,
        "| scene | method | MPJPE rel. on Ψ's frames (mm) | MPJPE abs. on Ψ's frames (mm) | rel. / LPF | abs. / LPF | MPJPE rel. / abs. on every frame covered (mm) | coverage | accel. error (mm/frame²) |"
    )?;
    writeln!(out, "|---|---|---:|---:|---:|---:|---:|---:|---:|")?;
    for (name, scene) in &scenes {
        let n = crate::learn::at_fps(frames, scene.fps);
        // each scene's observations in a folder of their own
        let dir = cache.map(|d| d.join(cache_folder(scene, sequences, n)));
        if let Some(d) = &dir {
            std::fs::create_dir_all(d)?;
        }
        // per method: on every frame it covers (the fits bridge Ψ's gaps), and on the frames Ψ
        // found only (the same frames for all three)
        let mut errs: [(Errors, Errors); 3] = Default::default();
        for s in 0..sequences {
            let (seq, obs) = observe(tracker, SEED_BASE + s, n, scene, dir.as_deref())?;
            let (side, gt) = &seq.truth()[0];
            let raw = raw_predictions(&obs, *side);
            let on_raw = |p: &[Option<Joints>]| -> Vec<Option<Joints>> { p.iter().zip(&raw).map(|(p, r)| r.and(*p)).collect() };
            errs[0].0.add(&raw, gt);
            errs[0].1.add(&raw, gt);
            // a sequence Ψ never found has no flow: the fits then cover nothing of it, as raw Ψ
            let fits = [HandFlow::fit_lpf(&obs, opts).ok(), HandFlow::fit(&obs, opts, Some(net)).ok()];
            for (f, e) in fits.iter().zip(&mut errs[1..]) {
                if let Some(f) = f {
                    let p = flow_predictions(f, *side, n);
                    e.0.add(&p, gt);
                    e.1.add(&on_raw(&p), gt);
                }
            }
            eprint!("\r[psi-rendered] {name}: sequence {}/{sequences}", s + 1);
        }
        eprintln!();
        for (method, (all, same)) in ["raw Ψ (real estimator, rendered frames)", "LPF (N = 6)", "learned (N = 6)"].iter().zip(&errs) {
            writeln!(
                out,
                "| {name} | {method} | {:.2} | {:.2} | {:.2}× | {:.2}× | {:.2} / {:.2} | {:.1} % | {:.3} |",
                same.mpjpe_rel_mm(),
                same.mpjpe_abs_mm(),
                same.mpjpe_rel_mm() / errs[1].1.mpjpe_rel_mm(),
                same.mpjpe_abs_mm() / errs[1].1.mpjpe_abs_mm(),
                all.mpjpe_rel_mm(),
                all.mpjpe_abs_mm(),
                100.0 * all.coverage(),
                all.accel_mm()
            )?;
        }
    }
    Ok(out)
}
