//! The shipped joint flow network against LPF on a small fixed out-of-distribution set (the rows
//! of `fhf eval --ood` it must not lose: the held-out AR(1) noise family and noise level, a far and
//! a very near depth range and the narrow distribution), 8 sequences each from the held-out test
//! seeds. It guards against a network that learned a prior the data do not support: the one
//! trained on the a₀-penalised fit pulled every hand towards ~0.45 m and was 1.11× LPF
//! root-relative and 1.72× absolute on the first row.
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

#[test]
fn shipped_joint_flow_is_not_worse_than_lpf_out_of_distribution() {
    let noise: NoiseModel = serde_json::from_str(&std::fs::read_to_string(root().join("models/joint_flow/noise_model.json")).unwrap()).unwrap();
    let net = JointFlowNet::from_bytes(&std::fs::read(root().join("models/joint_flow/joint_flow.onnx")).unwrap(), 17, 6).unwrap();
    let base = Scenario { scene: Scene::training(30.0), variant: NoiseVariant::FITTED, extra_dropout: 0.0 };
    let rows = [
        ("narrow", base),
        ("AR(1) ρ = 0.9 (held out)", Scenario { variant: NoiseVariant { ar1: 0.9, ..NoiseVariant::FITTED }, ..base }),
        ("far 0.8–1.5 m", Scenario { scene: Scene { depth: (0.8, 1.5), ..base.scene }, ..base }),
        // below the trained depths, where Ψ's errors are small (the previous network lost here, 1.07×)
        ("very near 0.1–0.18 m", Scenario { scene: Scene { depth: (0.1, 0.18), ..base.scene }, ..base }),
        ("noise ×3 (held out)", Scenario { variant: NoiseVariant { level: 3.0, ..NoiseVariant::FITTED }, ..base }),
    ];
    for (name, sc) in rows {
        let seeds = TEST_SEED_BASE + 500..TEST_SEED_BASE + 508;
        let [_, lpf, lrn] = evaluate_in(seeds, 150, &noise, &sc, &FitOptions::default(), Some(&net)).unwrap();
        let (rel, abs) = (lrn.mpjpe_rel_mm() / lpf.mpjpe_rel_mm(), lrn.mpjpe_abs_mm() / lpf.mpjpe_abs_mm());
        eprintln!("{name}: learned / LPF root-relative {rel:.3}×, absolute {abs:.3}× (LPF {:.2} / {:.2} mm)", lpf.mpjpe_rel_mm(), lpf.mpjpe_abs_mm());
        assert!(rel <= 1.0, "{name}: the shipped joint flow is {rel:.3}× LPF root-relative");
        // the global translation is the WLS fit's (joint_flow::Translation::Fit): never worse than LPF
        assert!(abs <= 1.0, "{name}: the shipped joint flow is {abs:.3}× LPF absolute");
    }
}

#[test]
fn shipped_shape_flow_beats_the_lpf_pose_flow_on_meshes() {
    let noise: NoiseModel = serde_json::from_str(&std::fs::read_to_string(root().join("models/joint_flow/noise_model.json")).unwrap()).unwrap();
    let net = JointFlowNet::from_bytes(&std::fs::read(root().join("models/joint_flow/joint_flow.onnx")).unwrap(), 17, 6).unwrap();
    let shaper = ShapeFlowNet::from_bytes(&std::fs::read(root().join("models/shape_flow/shape_flow.onnx")).unwrap(), 17, 6).unwrap();
    let base = Scenario { scene: Scene::training(30.0), variant: NoiseVariant::FITTED, extra_dropout: 0.0 };
    let rows = [
        ("narrow", base),
        ("small hands 0.6–0.72", Scenario { scene: Scene { scale: (0.6, 0.72), ..base.scene }, ..base }),
        ("large hands 1.28–1.45", Scenario { scene: Scene { scale: (1.28, 1.45), ..base.scene }, ..base }),
    ];
    for (name, sc) in rows {
        let seeds = TEST_SEED_BASE + 500..TEST_SEED_BASE + 504;
        let errs = evaluate_meshes_in(seeds, 120, 15, &noise, &sc, &net, &shaper, None).unwrap();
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
