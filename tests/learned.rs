//! The shipped joint flow network against LPF on a small fixed out-of-distribution set (rows of
//! `fhf eval --ood` it must not lose: the held-out AR(1) noise family and noise level ×3, a far
//! and a very near depth range, 10 fps and the narrow distribution; nearly clean joints, where it
//! must stay level), 8 sequences each from the held-out test seeds. It guards against a network
//! that learned a prior the data do not support: the one trained on the a₀-penalised fit pulled
//! every hand towards ~0.45 m and was 1.11× LPF root-relative and 1.72× absolute on the first row.
//!
//! The shipped shape flow network likewise: the full method's meshes against the LPF pose flow's
//! (L1-Corr and Chamfer-L1) on the narrow distribution and identities outside the trained hand
//! scales, as `fhf eval --ood`'s mesh rows.

use fourier_hand_flow::dataset::noise::{NoiseModel, NoiseVariant};
use fourier_hand_flow::dataset::shape::evaluate_meshes_in;
use fourier_hand_flow::dataset::{evaluate_in, Scenario, Scene, TEST_SEED_BASE};
use fourier_hand_flow::joint_flow::JointFlowNet;
use fourier_hand_flow::shape_flow::ShapeFlowNet;
use fourier_hand_flow::FitOptions;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The shipped noise model and joint flow network (T = 17, N = 6), as `fhf eval` loads them.
fn shipped_noise_and_joint_flow() -> (NoiseModel, JointFlowNet) {
    let noise = serde_json::from_str(&std::fs::read_to_string(root().join("models/joint_flow/noise_model.json")).unwrap()).unwrap();
    let net = JointFlowNet::from_bytes(&std::fs::read(root().join("models/joint_flow/joint_flow.onnx")).unwrap(), 17, 6).unwrap();
    (noise, net)
}

/// The shipped joint flow against LPF fitted with `opts` on `rows` (name, scenario, the most the
/// network may be of LPF root-relative), 8 held-out sequences each (150 frames at 30 fps and
/// below, the same seconds above): root-relative within each row's bound, absolute at most
/// `abs_most` of LPF's.
/// Each row: (name, scenario, most root-relative ratio, most absolute ratio) to `baseline`.
fn learned_against_lpf(baseline: &str, opts: &FitOptions, rows: &[(&str, Scenario, f64, f64)]) {
    let (noise, net) = shipped_noise_and_joint_flow();
    for &(name, sc, most, abs_most) in rows {
        let seeds = TEST_SEED_BASE + 500..TEST_SEED_BASE + 508;
        let frames = if sc.scene.fps > 30.0 { (150.0 * sc.scene.fps / 30.0).round() as usize } else { 150 };
        let [_, lpf, lrn] = evaluate_in(seeds, frames, &noise, &sc, opts, Some(&net)).unwrap();
        let (rel, abs) = (lrn.mpjpe_rel_mm() / lpf.mpjpe_rel_mm(), lrn.mpjpe_abs_mm() / lpf.mpjpe_abs_mm());
        eprintln!("{name}: learned / {baseline} root-relative {rel:.3}×, absolute {abs:.4}× (LPF {:.2} / {:.2} mm)", lpf.mpjpe_rel_mm(), lpf.mpjpe_abs_mm());
        assert!(rel <= most, "{name}: the shipped joint flow is {rel:.3}× {baseline} root-relative (at most {most}×)");
        assert!(abs <= abs_most, "{name}: the shipped joint flow is {abs:.3}× {baseline} absolute (at most {abs_most}×)");
    }
}

fn base() -> Scenario {
    Scenario { scene: Scene::training(30.0), variant: NoiseVariant::FITTED, extra_dropout: 0.0 }
}

#[test]
fn shipped_joint_flow_is_not_worse_than_lpf_out_of_distribution() {
    let base = base();
    let rows = [
        ("narrow", base, 1.0, 1.0),
        ("AR(1) ρ = 0.9 (held out)", Scenario { variant: NoiseVariant { ar1: 0.9, ..NoiseVariant::FITTED }, ..base }, 1.0, 1.0),
        ("far 0.8–1.5 m", Scenario { scene: Scene { depth: (0.8, 1.5), ..base.scene }, ..base }, 1.0, 1.0),
        // below the trained depths, where Ψ's errors are small (the second network lost here, 1.07×)
        ("very near 0.1–0.18 m", Scenario { scene: Scene { depth: (0.1, 0.18), ..base.scene }, ..base }, 1.0, 1.0),
        ("noise ×3 (held out)", Scenario { variant: NoiseVariant { level: 3.0, ..NoiseVariant::FITTED }, ..base }, 1.0, 1.0),
        // 10 fps, below the trained rates: the third network lost it (1.05×)
        ("10 fps", Scenario { scene: Scene { fps: 10.0, ..base.scene }, ..base }, 1.0, 1.0),
        // nearly clean joints, where LPF is nearly exact: the shipped network (fine-tuned down to
        // noise ×0.02, 2026-12-25) is 0.984× LPF on the 60 sequences of `fhf eval --ood` and 1.000×
        // on these 8 (the 64-wide network it was tuned from 1.016× and 1.018×, the 128-wide one
        // 0.99× and 1.004×); the bound catches an error floor coming back (the third network 1.20×,
        // one trained without window weights 1.73×)
        ("nearly clean ×0.05", Scenario { variant: NoiseVariant { level: 0.05, ..NoiseVariant::FITTED }, ..base }, 1.01, 1.001),
    ];
    // the global translation is the automatic-stride LPF fit's (HandFlow::fit_full), which is at
    // or below stride 3's: not worse than LPF at stride 3 in absolute error (the last bound of each
    // row), but for a tie of 0.1 % on nearly clean joints, where the articulation is level with
    // LPF's: the shipped network 74.63 against 74.61 mm on the 60 sequences of `fhf eval --ood`,
    // 1.0008× on these 8 (the 64-wide one it was tuned from 1.0005×, the 128-wide one 74.62 mm)
    learned_against_lpf("LPF (stride 3)", &FitOptions::default(), &rows);
}

/// Both with the stride chosen per input (`--stride auto`, the default of `fhf fit` and the
/// package's `fit()`): LPF from its residuals, the learned fit the stride nearest its trained
/// 0.1 s sample spacing up to LPF's choice (`window_choice::learned_stride`; README, "Window
/// length per input"). On 60 sequences the shipped learned fit is 0.58–0.83× root-relative on 19
/// rows and 0.927× on nearly clean joints (the 64-wide network it was fine-tuned from 0.955× there,
/// the 128-wide one 0.93×); its absolute error is that LPF fit's (its translation is
/// taken from it), ≤ 1.00× on every row. The root-relative bounds are those results with a
/// margin for 8 sequences: a regression guard (the learned fit at stride 3 against this LPF was
/// 1.04× on nearly clean joints and 0.91× at 60 fps).
#[test]
fn shipped_joint_flow_against_lpf_with_the_automatic_stride() {
    let base = base();
    let rows = [
        ("narrow", base, 0.95, 1.005),
        ("AR(1) ρ = 0.9 (held out)", Scenario { variant: NoiseVariant { ar1: 0.9, ..NoiseVariant::FITTED }, ..base }, 0.95, 1.005),
        ("noise ×3 (held out)", Scenario { variant: NoiseVariant { level: 3.0, ..NoiseVariant::FITTED }, ..base }, 0.95, 1.005),
        ("60 fps", Scenario { scene: Scene { fps: 60.0, ..base.scene }, ..base }, 0.85, 1.005),
        ("10 fps", Scenario { scene: Scene { fps: 10.0, ..base.scene }, ..base }, 0.95, 1.005),
        // LPF's shortest window is nearly exact here: the learned fit is 0.927× it on 60 sequences,
        // 0.935× on these 8 (deterministic seeds; before the fine-tune 0.955× and 0.952×, the
        // 128-wide network 0.93× and 0.986×): the bound is "not above LPF"
        ("nearly clean ×0.05", Scenario { variant: NoiseVariant { level: 0.05, ..NoiseVariant::FITTED }, ..base }, 1.0, 1.005),
    ];
    learned_against_lpf("LPF (auto stride)", &FitOptions { auto_stride: true, ..FitOptions::default() }, &rows);
}

#[test]
fn shipped_shape_flow_beats_the_lpf_pose_flow_on_meshes() {
    let (noise, net) = shipped_noise_and_joint_flow();
    let shaper = ShapeFlowNet::from_bytes(&std::fs::read(root().join("models/shape_flow/shape_flow.onnx")).unwrap(), 17, 6).unwrap();
    let base = base();
    let rows = [
        ("narrow", base),
        ("small hands 0.6–0.72", Scenario { scene: Scene { scale: (0.6, 0.72), ..base.scene }, ..base }),
        ("large hands 1.28–1.45", Scenario { scene: Scene { scale: (1.28, 1.45), ..base.scene }, ..base }),
    ];
    for (name, sc) in rows {
        let seeds = TEST_SEED_BASE + 500..TEST_SEED_BASE + 504;
        let errs = evaluate_meshes_in(seeds, 120, 15, &noise, &sc, &net, &shaper, None, &FitOptions::default()).unwrap();
        let (lpf, full) = (&errs[1], &errs[3]);
        assert!(full.frames() > 0, "{name}: no frame compared");
        let (corr, cd) = (full.corr_mm() / lpf.corr_mm(), full.chamfer_mm() / lpf.chamfer_mm());
        eprintln!(
            "{name}: full / LPF pose flow L1-Corr {corr:.3}×, CD {cd:.3}× (LPF {:.2} / {:.2} mm, {} frames)",
            lpf.corr_mm(),
            lpf.chamfer_mm(),
            full.frames()
        );
        assert!(corr < 1.0, "{name}: the full method's L1-Corr is {corr:.3}× the LPF pose flow's");
        assert!(cd < 1.0, "{name}: the full method's Chamfer-L1 is {cd:.3}× the LPF pose flow's");
    }
}
