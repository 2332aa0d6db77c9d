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
//! on every frame it covers. Ψ's
//! observations can be kept (`--cache DIR`, one joints JSON per sequence) so that a later run
//! scores other networks on the same observations without running Ψ again.
use crate::files::AnyResult;
use fourier_hand_flow::dataset::{flow_predictions, make_sequence, raw_predictions, Errors};
use fourier_hand_flow::joint_flow::WindowRefiner;
use fourier_hand_flow::joints_json::{HandObservation, JointSequence};
use fourier_hand_flow::psi::HandTracker;
use fourier_hand_flow::skeleton::Joints;
use fourier_hand_flow::{FitOptions, HandFlow};
use std::fmt::Write as _;
use std::path::Path;

/// First seed of the sequences (apart from every other use of the generator's seeds).
pub const SEED_BASE: u64 = 3_000_000;

/// Ψ's observations of sequence `seed` (from `cache` when it holds them, else tracked and kept there).
fn observe(tracker: &mut HandTracker, seed: u64, frames: usize, cache: Option<&Path>) -> AnyResult<(fourier_hand_flow::dataset::Sequence, JointSequence)> {
    let seq = make_sequence(seed, frames, 30.0, 0.0);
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

/// The table: per fit setting, raw Ψ, LPF and the learned flow on `sequences` rendered sequences.
pub fn psi_rendered(tracker: &mut HandTracker, net: &dyn WindowRefiner, sequences: u64, frames: usize, cache: Option<&Path>) -> AnyResult<String> {
    if let Some(d) = cache {
        std::fs::create_dir_all(d)?;
    }
    let settings = [("window chosen per input (the defaults)", FitOptions { auto_stride: true, ..FitOptions::default() }), ("stride 3", FitOptions::default())];
    // per setting and method: on every frame a method covers (the fits bridge Ψ's gaps), and on
    // the frames Ψ found only (the same frames for all three)
    let mut errs: Vec<[(Errors, Errors); 3]> = vec![Default::default(); settings.len()];
    let (mut detected, mut total) = (0usize, 0usize);
    for s in 0..sequences {
        let (seq, obs) = observe(tracker, SEED_BASE + s, frames, cache)?;
        detected += obs.frames.iter().filter(|f| !f.is_empty()).count();
        total += frames;
        let (side, gt) = &seq.truth()[0];
        let raw = raw_predictions(&obs, *side);
        let on_raw = |p: &[Option<Joints>]| -> Vec<Option<Joints>> { p.iter().zip(&raw).map(|(p, r)| r.and(*p)).collect() };
        for ((_, opts), e) in settings.iter().zip(&mut errs) {
            e[0].0.add(&raw, gt);
            e[0].1.add(&raw, gt);
            // a sequence Ψ never found has no flow: the fits then cover nothing of it, as raw Ψ
            let fits = [HandFlow::fit_lpf(&obs, opts).ok(), HandFlow::fit(&obs, opts, Some(net)).ok()];
            for (f, e) in fits.iter().zip(&mut e[1..]) {
                if let Some(f) = f {
                    let p = flow_predictions(f, *side, frames);
                    e.0.add(&p, gt);
                    e.1.add(&on_raw(&p), gt);
                }
            }
        }
        eprint!("\r[psi-rendered] sequence {}/{sequences}", s + 1);
    }
    eprintln!();
    let mut out = String::new();
    writeln!(
        out,
        "Ψ itself on {sequences} rendered sequences of {frames} frames at 30 fps (seeds from {SEED_BASE}; the narrow distribution: 0.35–0.6 m, scale 0.85–1.15), found in {:.1} % of frames:\n",
        100.0 * detected as f64 / total.max(1) as f64
    )?;
    writeln!(
        out,
        "| fits | method | MPJPE rel. on Ψ's frames (mm) | MPJPE abs. on Ψ's frames (mm) | rel. / LPF | abs. / LPF | MPJPE rel. / abs. on every frame covered (mm) | coverage | accel. error (mm/frame²) |"
    )?;
    writeln!(out, "|---|---|---:|---:|---:|---:|---:|---:|---:|")?;
    for ((name, _), e) in settings.iter().zip(&errs) {
        for (method, (all, same)) in ["raw Ψ (real estimator, rendered frames)", "LPF (N = 6)", "learned (N = 6)"].iter().zip(e) {
            writeln!(
                out,
                "| {name} | {method} | {:.2} | {:.2} | {:.2}× | {:.2}× | {:.2} / {:.2} | {:.1} % | {:.3} |",
                same.mpjpe_rel_mm(),
                same.mpjpe_abs_mm(),
                same.mpjpe_rel_mm() / e[1].1.mpjpe_rel_mm(),
                same.mpjpe_abs_mm() / e[1].1.mpjpe_abs_mm(),
                all.mpjpe_rel_mm(),
                all.mpjpe_abs_mm(),
                100.0 * all.coverage(),
                all.accel_mm()
            )?;
        }
    }
    Ok(out)
}
