//! Shape flow training windows and the mesh evaluation (L1-Corr, CD, IoU) of raw / LPF / learned
//! pose flow and the full model (pose + shape flow).
//!
//! Mesh metrics are root-aligned ([`ROOT_JOINT`]); the unaligned L1-Corr is reported as well.
//!
//! Training windows come from the *fitted* flow, exactly as inference sees them: every full-length
//! window the frozen joint flow network refined gives the shape flow network's inputs
//! ([`ShapeInputs::of_window`]) and the ground-truth vertices at the window's sample frames, all
//! in the right-hand frame. The network is independent per vertex (apart from the per-frame pose
//! code), so each window stores a random subset of [`QUERIES_PER_WINDOW`] vertices: over the
//! data set every vertex is seen, at a seventh of the bytes.

use super::mesh_metrics::{chamfer_l1, correspondence_error, surface_samples, volume_iou, Sealer, SURFACE_SAMPLES, VOXEL};
use super::noise::{NoiseModel, NoiseVariant};
use super::{make_sequence_in, observe_variant, raw_predictions, F32Files, Scenario, Scene, Sequence};
use crate::flow::{FitOptions, HandFlow};
use crate::joint_flow::WindowRefiner;
use crate::joints_json::JointSequence;
use crate::shape_flow::{ShapeInputs, WindowShaper, QUERY_FEATURES};
use crate::skeleton::{bone_transforms, estimate_scale};
use crate::skinning::skin;
use crate::template::{HandTemplate, Handedness};
use glam::Vec3;

/// Meshes are compared after aligning the predicted root joint (middle MCP, as the root-relative
/// MPJPE) with the ground truth's: the camera-depth error of a monocular estimate is the joint
/// flow's business and is reported there (absolute MPJPE) and as the "abs." L1-Corr column.
pub const ROOT_JOINT: usize = 9;
use std::path::Path;

/// Vertices stored per training window.
pub const QUERIES_PER_WINDOW: usize = 192;

/// Writes `query.f32` [N, S, 23], `posed.f32`/`normals.f32`/`truth.f32` [N, T, S, 3],
/// `joints.f32` (the joint flow) and `truth_joints.f32` [N, T, 21, 3] and `side.f32` `[N]` (see
/// models/shape_flow/README.md).
///
/// Interrupted runs as [`super::WindowWriter`]: `create` removes the directory's `meta.json`, the
/// data goes to `<name>.partial` until `finish` renames it into place, and a writer dropped
/// without `finish` removes its partial files; the previous data files stay whole until then.
pub struct ShapeWindowWriter {
    files: F32Files,
    query: Vec<f32>,
    rng: fastrand::Rng,
}

const FILES: [&str; 7] = ["query.f32", "posed.f32", "normals.f32", "truth.f32", "joints.f32", "side.f32", "truth_joints.f32"];

impl ShapeWindowWriter {
    /// Creates the partial files in `dir` (made if missing), after removing its `meta.json`.
    pub fn create(dir: &Path, seed: u64) -> std::io::Result<Self> {
        let query = ShapeInputs::query_descriptors(HandTemplate::builtin_ref(Handedness::Right));
        Ok(ShapeWindowWriter { files: F32Files::create(dir, &FILES)?, query, rng: fastrand::Rng::with_seed(seed) })
    }

    /// Adds every refined (full-length) window of every track of `flow` fitted to sequence `seq`.
    pub fn add(&mut self, seq: &Sequence, flow: &HandFlow) -> crate::Result<()> {
        let t = flow.window;
        let full = ((t - 1) * flow.stride) as f64;
        let v = HandTemplate::builtin_ref(Handedness::Right).vertex_count();
        for track in &flow.tracks {
            let Some((_, gt)) = seq.hands.iter().find(|(s, _)| *s == track.handedness) else { continue };
            let template = HandTemplate::builtin_ref(track.handedness);
            for w in track.segments.iter().flat_map(|s| &s.windows) {
                let f0 = (w.t0 * flow.fps).round() as usize;
                if (w.span * flow.fps - full).abs() > 1e-6 || f0 + (t - 1) * flow.stride >= gt.len() {
                    continue;
                }
                let inputs = ShapeInputs::of_window(template, &w.joints, track.scale, t)?;
                let mut pick: Vec<usize> = (0..v).collect();
                self.rng.shuffle(&mut pick);
                pick.truncate(QUERIES_PER_WINDOW);
                let mirror = if inputs.left { -1.0 } else { 1.0 };
                let q: Vec<f32> = pick.iter().flat_map(|&i| self.query[i * QUERY_FEATURES..(i + 1) * QUERY_FEATURES].to_vec()).collect();
                let gather = |xs: &[f32], k: usize| -> Vec<f32> { pick.iter().flat_map(|&i| xs[(k * v + i) * 3..][..3].to_vec()).collect() };
                let mut posed = Vec::new();
                let mut normals = Vec::new();
                let mut truth = Vec::new();
                let mut truth_joints = Vec::new();
                for k in 0..t {
                    truth_joints.extend(gt[f0 + k * flow.stride].joints.iter().flat_map(|p| [mirror * p.x, p.y, p.z]));
                    posed.extend(gather(&inputs.posed, k));
                    normals.extend(gather(&inputs.normals, k));
                    let g = &gt[f0 + k * flow.stride].vertices;
                    truth.extend(pick.iter().flat_map(|&i| [mirror * g[3 * i], g[3 * i + 1], g[3 * i + 2]]));
                }
                let side = [if inputs.left { 1.0 } else { 0.0 }];
                self.files.push(&[&q, &posed, &normals, &truth, &inputs.joints, &side, &truth_joints])?;
            }
        }
        Ok(())
    }

    /// Windows written so far.
    #[must_use]
    pub fn count(&self) -> usize {
        self.files.count()
    }

    /// Flushes the files and renames them into place; returns the window count.
    pub fn finish(self) -> std::io::Result<usize> {
        self.files.finish()
    }
}

/// Accumulated mesh errors of one method.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshErrors {
    corr: f64,
    corr_abs: f64,
    cd: f64,
    iou: f64,
    n: usize,
    missing: usize,
}

impl MeshErrors {
    /// Mean L1-Corr, mm.
    #[must_use]
    pub fn corr_mm(&self) -> f64 {
        1e3 * self.corr / self.n.max(1) as f64
    }
    /// Mean L1-Corr before root alignment, mm.
    #[must_use]
    pub fn corr_abs_mm(&self) -> f64 {
        1e3 * self.corr_abs / self.n.max(1) as f64
    }
    /// Mean Chamfer-L1, mm.
    #[must_use]
    pub fn chamfer_mm(&self) -> f64 {
        1e3 * self.cd / self.n.max(1) as f64
    }
    /// Mean volumetric IoU, %.
    #[must_use]
    pub fn iou_percent(&self) -> f64 {
        100.0 * self.iou / self.n.max(1) as f64
    }
    /// Evaluated frames (hands).
    #[must_use]
    pub fn frames(&self) -> usize {
        self.n
    }
    /// Fraction of evaluated ground-truth frames with a prediction.
    #[must_use]
    pub fn coverage(&self) -> f64 {
        self.n as f64 / (self.n + self.missing).max(1) as f64
    }

    /// Adds one predicted mesh, aligned by `shift` (ground-truth minus predicted root joint).
    fn add(&mut self, sealer: &Sealer, pred: Option<(&[f32], Vec3)>, truth: &[f32], truth_tris: &[[Vec3; 3]], truth_samples: &[[f32; 3]], seed: u64) {
        let Some((pred, shift)) = pred else {
            self.missing += 1;
            return;
        };
        self.corr_abs += correspondence_error(pred, truth);
        let pred: Vec<f32> = pred.chunks_exact(3).flat_map(|p| (Vec3::from_slice(p) + shift).to_array()).collect();
        let pred = &pred[..];
        let tris = sealer.sealed(pred);
        self.corr += correspondence_error(pred, truth);
        self.cd += chamfer_l1(&surface_samples(&tris, SURFACE_SAMPLES, seed), truth_samples);
        self.iou += volume_iou(&tris, truth_tris, VOXEL);
        self.n += 1;
    }
}

/// Method names of [`evaluate_meshes`]' results, in order.
pub const MESH_METHODS: [&str; 5] = [
    "per-frame skinned template (Ψ noise model joints, simulated)",
    "LPF pose flow",
    "learned pose flow (w/o shape flow)",
    "full (learned pose + shape flow)",
    "w/o pose flow (shape flow alone, ablation)",
];

/// The mesh of a flow whose windows' `vertices` are whole trajectories (the w/o-pose-flow
/// ablation): the blended shape flow alone, no skinning.
fn shape_only_mesh(flow: &HandFlow, side: Handedness, f: usize, out: &mut [f32]) -> Option<Vec3> {
    let track = flow.tracks.iter().position(|t| t.handedness == side)?;
    let hand = flow.sample_track(track, f as f64 / flow.fps)?;
    let seg = &flow.tracks[track].segments[hand.segment];
    out.iter_mut().for_each(|x| *x = 0.0);
    let mut tmp = vec![0.0f32; out.len()];
    for k in 0..2 {
        let (w, win) = (hand.blend.weights[k], &seg.windows[hand.blend.windows[k]]);
        if w == 0.0 {
            continue;
        }
        win.vertices.as_ref()?.positions_into(win.tau(hand.time), &mut tmp);
        out.iter_mut().zip(&tmp).for_each(|(o, x)| *o += w * x);
    }
    Some(hand.observation.joints[ROOT_JOINT])
}

/// The flow's mesh of `side` at frame `f` and its root joint.
fn flow_mesh(flow: &HandFlow, side: Handedness, f: usize, out: &mut [f32]) -> Option<Vec3> {
    let track = flow.tracks.iter().position(|t| t.handedness == side)?;
    let hand = flow.sample_track(track, f as f64 / flow.fps)?;
    flow.mesh(HandTemplate::builtin_ref(side), &hand, out, None).ok()?;
    Some(hand.observation.joints[ROOT_JOINT])
}

/// Evaluates the methods of [`MESH_METHODS`] on test sequences, every `every`-th frame (the
/// ablation only with its network, `without_pose`, trained by `train.py --no-pose-flow`), on the
/// frames where every evaluated method has a mesh (raw Ψ detected the hand, the flows cover it),
/// so that the rows compare the same frames.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_meshes(
    seeds: impl Iterator<Item = u64>,
    frames: usize,
    every: usize,
    noise: &NoiseModel,
    extra_dropout: f32,
    refiner: &dyn WindowRefiner,
    shaper: &dyn WindowShaper,
    without_pose: Option<&dyn WindowShaper>,
) -> crate::Result<[MeshErrors; 5]> {
    let scenario = Scenario { scene: Scene::training(30.0), variant: NoiseVariant::FITTED, extra_dropout };
    evaluate_meshes_in(seeds, frames, every, noise, &scenario, refiner, shaper, without_pose, &FitOptions::default())
}

/// [`evaluate_meshes`] under a [`Scenario`] (the out-of-distribution suite's mesh rows): the
/// sequences drawn from its scene, the observations from its noise variant.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_meshes_in(
    seeds: impl Iterator<Item = u64>,
    frames: usize,
    every: usize,
    noise: &NoiseModel,
    scenario: &Scenario,
    refiner: &dyn WindowRefiner,
    shaper: &dyn WindowShaper,
    without_pose: Option<&dyn WindowShaper>,
    opts: &FitOptions,
) -> crate::Result<[MeshErrors; 5]> {
    let mut out: [MeshErrors; 5] = Default::default();
    for seed in seeds {
        let seq = make_sequence_in(seed, frames, &scenario.scene, 0.3);
        let obs: JointSequence = observe_variant(&seq, noise, &scenario.variant, seed, scenario.extra_dropout);
        let lpf = HandFlow::fit_lpf(&obs, opts).ok();
        let full = HandFlow::fit_full(&obs, opts, Some(refiner), Some(shaper)).ok();
        let ablation = without_pose.and_then(|s| HandFlow::fit_full(&obs, opts, Some(refiner), Some(s)).ok());
        let pose_only = full.clone().map(|mut f| {
            f.tracks.iter_mut().flat_map(|t| &mut t.segments).flat_map(|s| &mut s.windows).for_each(|w| w.vertices = None);
            f
        });
        for (side, gt) in &seq.hands {
            let template = HandTemplate::builtin_ref(*side);
            let sealer = Sealer::new(template.triangles());
            let v = template.vertex_count();
            let raw = raw_predictions(&obs, *side);
            let mut scales: Vec<f32> = raw.iter().flatten().map(|j| estimate_scale(template.joints(), j)).collect();
            scales.sort_by(f32::total_cmp);
            let raw_scale = scales.get(scales.len() / 2).copied().unwrap_or(1.0);
            let mut buf = vec![0.0f32; 3 * v];
            for f in (0..frames).step_by(every.max(1)) {
                let truth = &gt[f].vertices;
                let truth_tris = sealer.sealed(truth);
                let sample_seed = seed * 7919 + f as u64;
                let truth_samples = surface_samples(&truth_tris, SURFACE_SAMPLES, sample_seed ^ 0x5EED);
                let root = gt[f].joints[ROOT_JOINT];
                let raw_mesh = raw[f].and_then(|j| {
                    let bones = bone_transforms(template.joints(), &j, raw_scale).ok()?;
                    skin(template, &bones, &mut buf, None);
                    Some((buf.clone(), root - j[ROOT_JOINT]))
                });
                let abl = ablation.as_ref().and_then(|fl| shape_only_mesh(fl, *side, f, &mut buf).map(|r| (buf.clone(), root - r)));
                let mut mesh_of = |flow: &Option<HandFlow>| flow.as_ref().and_then(|fl| flow_mesh(fl, *side, f, &mut buf).map(|r| (buf.clone(), root - r)));
                let preds = [raw_mesh, mesh_of(&lpf), mesh_of(&pose_only), mesh_of(&full), abl];
                // the same frames for every method: those all of them predict
                let active = if without_pose.is_some() { 5 } else { 4 };
                let all = preds[..active].iter().all(Option::is_some);
                for (i, (e, p)) in out.iter_mut().zip(&preds).enumerate() {
                    if i >= active {
                        continue;
                    }
                    if !all {
                        e.missing += 1;
                        continue;
                    }
                    e.add(&sealer, p.as_ref().map(|(m, s)| (&m[..], *s)), truth, &truth_tris, &truth_samples, sample_seed);
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{make_sequence, observe, TEST_SEED_BASE};
    use crate::fourier::{Basis, FourierFlow};

    use crate::testing::KeepLpf as Keep;

    struct Zero;
    impl WindowShaper for Zero {
        fn shape(&self, inputs: &ShapeInputs) -> crate::Result<FourierFlow> {
            Ok(FourierFlow::zeros(Basis::new(6), inputs.vertices))
        }
    }

    #[test]
    fn mesh_evaluation_is_consistent() {
        let noise = NoiseModel::default_model();
        let e = evaluate_meshes(TEST_SEED_BASE..TEST_SEED_BASE + 2, 90, 15, &noise, 0.0, &Keep, &Zero, None).unwrap();
        // zero displacement: the full model is the pose flow. Keep = LPF's articulation; its global
        // translation is the auto-stride LPF fit's (HandFlow::fit_full), so the root-aligned metrics
        // are LPF's and only the absolute correspondence differs
        assert_eq!(e[2], e[3]);
        for (a, b) in [(e[1].corr_mm(), e[2].corr_mm()), (e[1].chamfer_mm(), e[2].chamfer_mm()), (e[1].iou_percent(), e[2].iou_percent())] {
            assert!((a - b).abs() <= 1e-4 * a.abs(), "{:?} against {:?}", e[1], e[2]);
        }
        assert_eq!(e[4].frames(), 0);
        for m in &e[..4] {
            assert!(m.frames() > 0 && m.iou_percent() > 5.0 && m.iou_percent() < 100.0, "{m:?}");
            assert!(m.chamfer_mm() > 0.1 && m.chamfer_mm() < m.corr_mm() + 1e-9, "CD ≤ L1-Corr: {m:?}");
        }
        // the LPF flow beats the noisy per-frame template in correspondence
        assert!(e[1].corr_mm() < e[0].corr_mm(), "{:?} vs {:?}", e[1], e[0]);
    }

    #[test]
    fn writer_stores_the_documented_shapes() {
        let dir = std::env::temp_dir().join(format!("fhf-shape-{}", std::process::id()));
        let mut w = ShapeWindowWriter::create(&dir, 1).unwrap();
        let seq = make_sequence(5, 120, 30.0, 0.0);
        let obs = observe(&seq, &NoiseModel::default_model(), 5, 0.0);
        let flow = HandFlow::fit(&obs, &FitOptions::default(), Some(&Keep)).unwrap();
        w.add(&seq, &flow).unwrap();
        let n = w.finish().unwrap();
        assert!(n >= 2, "{n} windows");
        let len = |f: &str| std::fs::metadata(dir.join(f)).unwrap().len() as usize / 4;
        let s = QUERIES_PER_WINDOW;
        assert_eq!(len("query.f32"), n * s * QUERY_FEATURES);
        for f in ["posed.f32", "normals.f32", "truth.f32"] {
            assert_eq!(len(f), n * 17 * s * 3, "{f}");
        }
        assert_eq!(len("joints.f32"), n * 17 * 21 * 3);
        assert_eq!(len("truth_joints.f32"), n * 17 * 21 * 3);
        assert_eq!(len("side.f32"), n);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    // issue #16: as the joint flow windows, an interrupted shape run over a complete data set
    // kept its meta.json and truncated its data
    #[test]
    fn an_interrupted_shape_run_cannot_pass_for_a_complete_data_set() {
        use crate::dataset::{tests::snapshot, META_FILE};
        let dir = std::env::temp_dir().join(format!("fhf-shape-interrupted-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let write = |seed: u64, finish: bool| {
            let seq = make_sequence(seed, 60, 30.0, 0.0);
            let obs = observe(&seq, &NoiseModel::default_model(), seed, 0.0);
            let flow = HandFlow::fit(&obs, &FitOptions::default(), Some(&Keep)).unwrap();
            let mut w = ShapeWindowWriter::create(&dir, seed).unwrap();
            assert!(!dir.join(META_FILE).exists(), "meta.json is removed at create");
            w.add(&seq, &flow).unwrap();
            assert!(w.count() > 0);
            if finish {
                let n = w.finish().unwrap();
                std::fs::write(dir.join(META_FILE), format!("{{\"count\": {n}}}")).unwrap();
            }
        };
        write(6, true);
        let old = snapshot(&dir);
        assert_eq!(old.len(), FILES.len() + 1, "{:?}", old.keys());
        write(7, false);
        let after = snapshot(&dir);
        assert!(!after.contains_key(META_FILE) && after.len() == FILES.len(), "{:?}", after.keys());
        for (name, bytes) in &after {
            assert!(old[name] == *bytes, "{name} changed");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
