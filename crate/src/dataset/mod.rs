//! The synthetic 4D hand data set: motion, identity, rendered frames, Ψ-like observations,
//! training windows and the evaluation of raw / LPF / learned joint flow.
//!
//! Everything is deterministic from a seed. Sequences from seeds below [`TEST_SEED_BASE`] are for
//! training and validation; the evaluation uses seeds from it upward, never seen in training.

pub mod hand;
pub mod mesh_metrics;
pub mod motion;
pub mod noise;
pub mod real_pixels;
pub mod render;
pub mod shape;

use crate::camera::{Intrinsics, DEFAULT_HFOV_DEG};
use crate::flow::{FitOptions, HandFlow};
use crate::fourier::Basis;
use crate::joint_flow::{window_data, WindowRefiner};
use crate::joints_json::{HandObservation, JointSequence};
use crate::psi::HandLandmarks;
use crate::skeleton::{Joints, NUM_JOINTS};
use crate::template::{HandTemplate, Handedness};
use glam::Vec3;
use hand::{PosedHand, SyntheticHand};
use motion::{HandMotion, Identity};
use noise::{NoiseModel, NoiseVariant};
use render::{render, Look};
use std::io::Write;
use std::path::Path;

/// Seeds at or above this are the held-out test set.
pub const TEST_SEED_BASE: u64 = 1_000_000;
/// Rendered frame size.
pub const FRAME_SIZE: (u32, u32) = (384, 288);

/// One synthetic sequence: ground truth per hand per frame, and how it looks.
pub struct Sequence {
    /// Frames per second.
    pub fps: f64,
    /// Per hand: side and posed ground truth per frame.
    pub hands: Vec<(Handedness, Vec<PosedHand>)>,
    /// Lighting and colours.
    pub look: Look,
    /// The camera's horizontal field of view, degrees (the scene's).
    pub hfov_deg: f32,
}

/// The ranges a sequence is drawn from. [`Scene::training`] is the distribution the shipped networks
/// were trained on; the out-of-distribution suite (`fhf eval --ood`) moves one range at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scene {
    /// Frames per second.
    pub fps: f64,
    /// Depth of the hand's base position, metres (uniform in the range). The lateral placement
    /// scales with it, so the hand stays in the same part of the image.
    pub depth: (f32, f32),
    /// Global hand scale of the identity (uniform in the range).
    pub scale: (f32, f32),
    /// Motion speed: the gesture program and wrist motion play this many times faster.
    pub speed: f32,
    /// The camera's horizontal field of view, degrees (the fitted noise model's 60 by default).
    /// A wider one sees a hand at depth z with the pixels a 60° camera has at
    /// z · tan(hfov/2) / tan(30°) ([`effective_depth`]): the lateral placement (the same image
    /// region) and Ψ's errors scale with that, as they do with depth.
    pub hfov_deg: f32,
}

/// The depth at which the noise model's 60° camera sees a hand with the pixels per metre that a
/// camera of `hfov_deg` has at `depth`: what Ψ's image-plane errors scale with.
#[must_use]
pub fn effective_depth(depth: f32, hfov_deg: f32) -> f32 {
    depth * fov_factor(hfov_deg)
}

/// tan(hfov/2) / tan(30°): metres a camera of `hfov_deg` spans at a depth per metre the 60° camera spans.
fn fov_factor(hfov_deg: f32) -> f32 {
    (hfov_deg.to_radians() / 2.0).tan() / (DEFAULT_HFOV_DEG.to_radians() / 2.0).tan()
}

/// The training ranges of depth (m) and hand scale.
const TRAINING_DEPTH: (f32, f32) = (0.35, 0.6);
const TRAINING_SCALE: (f32, f32) = (0.85, 1.15);

impl Scene {
    /// The training distribution of the shipped networks: 30 fps, depths 0.35–0.6 m, hand scales
    /// 0.85–1.15, motion at 1×.
    #[must_use]
    pub fn training(fps: f64) -> Self {
        Scene { fps, depth: TRAINING_DEPTH, scale: TRAINING_SCALE, speed: 1.0, hfov_deg: DEFAULT_HFOV_DEG }
    }
}

/// Makes sequence `seed`: one or two hands (two with probability `two_hands`), `frames` frames.
#[must_use]
pub fn make_sequence(seed: u64, frames: usize, fps: f64, two_hands: f32) -> Sequence {
    make_sequence_in(seed, frames, &Scene::training(fps), two_hands)
}

/// [`make_sequence`] drawn from `scene`'s ranges (the same random draws: `Scene::training` gives
/// the same sequences as `make_sequence`).
#[must_use]
pub fn make_sequence_in(seed: u64, frames: usize, scene: &Scene, two_hands: f32) -> Sequence {
    let fps = scene.fps;
    let mut rng = fastrand::Rng::with_seed(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5EED);
    let two = rng.f32() < two_hands;
    let seconds = frames as f32 / fps as f32;
    let mut sides = vec![Handedness::Right];
    if two {
        sides.push(Handedness::Left);
    } else if rng.bool() {
        sides[0] = Handedness::Left;
    }
    let mut hands = Vec::new();
    let lerp = |(a, b): (f32, f32), u: f32| a + (b - a) * u;
    for &side in &sides {
        let mut id = Identity::random(&mut rng);
        // Identity::random draws the scale uniformly in the training range 0.85–1.15
        if scene.scale != TRAINING_SCALE {
            id.scale = lerp(scene.scale, (id.scale - TRAINING_SCALE.0) / (TRAINING_SCALE.1 - TRAINING_SCALE.0));
        }
        let hand = SyntheticHand::new(&id, side);
        let sign = if side == Handedness::Right { 1.0 } else { -1.0 };
        let x = if two { sign * (0.07 + 0.05 * rng.f32()) } else { 0.12 * (rng.f32() - 0.5) };
        let (y, z) = (0.02 + 0.08 * rng.f32(), lerp(scene.depth, rng.f32()));
        // outside the training depths the lateral placement scales with depth, and with the field
        // of view's span (the same image region)
        let lateral = z / z.clamp(TRAINING_DEPTH.0, TRAINING_DEPTH.1) * fov_factor(scene.hfov_deg);
        let base = Vec3::new(x * lateral, y * lateral, z);
        let speed = scene.speed;
        let m = HandMotion::random(&mut rng, seconds * speed, base);
        let posed = (0..frames).map(|f| hand.pose(&m, (f as f64 / fps) as f32 * speed)).collect();
        hands.push((side, posed));
    }
    let look = Look::random(&mut rng, hands.len());
    Sequence { fps, hands, look, hfov_deg: scene.hfov_deg }
}

impl Sequence {
    /// The scene's camera: the rendered frames' intrinsics ([`FRAME_SIZE`], the scene's field of view).
    #[must_use]
    pub fn camera(&self) -> Intrinsics {
        let (w, h) = FRAME_SIZE;
        Intrinsics::from_fov(w, h, self.hfov_deg)
    }

    /// Renders frame `f` with the scene's camera.
    #[must_use]
    pub fn render(&self, f: usize) -> image::RgbImage {
        let (w, h) = FRAME_SIZE;
        let k = self.camera();
        let tris = HandTemplate::builtin_ref(Handedness::Right).triangles();
        let parts: Vec<(&[f32], &[f32])> = self.hands.iter().map(|(_, p)| (&p[f].vertices[..], &p[f].normals[..])).collect();
        render(&k, w, h, &parts, tris, &self.look)
    }

    /// Ground-truth joints per hand per frame.
    #[must_use]
    pub fn truth(&self) -> Vec<(Handedness, Vec<Joints>)> {
        self.hands.iter().map(|(s, p)| (*s, p.iter().map(|h| h.joints).collect())).collect()
    }
}

/// Ψ's detection of a rendered hand whose true joints are `truth`: Ψ's handedness can be wrong on
/// renders, so the detection whose joint 9 is nearest the truth's, if within 25 cm (`fhf psi-noise`,
/// `fhf hint-probe`, `examples/psi_skeleton.rs`).
#[must_use]
pub fn nearest_hand<'a>(hands: &'a [HandLandmarks], truth: &Joints) -> Option<&'a HandLandmarks> {
    let d = |h: &HandLandmarks| (h.joints[9] - truth[9]).length();
    hands.iter().min_by(|a, b| d(a).total_cmp(&d(b))).filter(|h| d(h) < 0.25)
}

/// Observations of a sequence through the noise model as a per-frame joints clip.
#[must_use]
pub fn observe(seq: &Sequence, noise: &NoiseModel, seed: u64, extra_dropout: f32) -> JointSequence {
    observe_variant(seq, noise, &NoiseVariant::FITTED, seed, extra_dropout)
}

/// [`observe`] with the noise drawn as `variant` (time-correlated, a larger bias). Outside the
/// depths the noise model was fitted at (the training scene's, at its 60° field of view), each
/// hand's errors scale with its depth ([`NoiseVariant::at_depth`]), at another field of view with
/// its [`effective_depth`].
#[must_use]
pub fn observe_variant(seq: &Sequence, noise: &NoiseModel, variant: &NoiseVariant, seed: u64, extra_dropout: f32) -> JointSequence {
    let mut rng = fastrand::Rng::with_seed(seed ^ 0x0B_5E4E);
    let frames = seq.hands[0].1.len();
    let mut out: Vec<Vec<HandObservation>> = vec![Vec::new(); frames];
    for (side, truth) in seq.truth() {
        let mut z: Vec<f32> = truth.iter().map(|j| j[0].z).collect();
        z.sort_by(f32::total_cmp);
        let v = variant.at_depth(effective_depth(z[z.len() / 2], seq.hfov_deg), TRAINING_DEPTH);
        for (f, o) in noise.apply_variant(&mut rng, &truth, extra_dropout, &v).into_iter().enumerate() {
            if let Some((joints, score)) = o {
                out[f].push(HandObservation { handedness: side, score, joints });
            }
        }
    }
    JointSequence { fps: seq.fps, frames: out }
}

/// Name of a data set's completeness marker, written by the caller once the writer finished.
pub const META_FILE: &str = "meta.json";
/// Suffix of the temporary name a data file has until [`WindowWriter::finish`] renames it.
pub const PARTIAL_SUFFIX: &str = ".partial";

/// A set of raw little-endian f32 files written side by side, one record per window.
///
/// A data set is complete when its `meta.json` exists (the caller writes it after `finish`). So
/// that an interrupted run cannot pass for a complete one: `create` removes an existing
/// `meta.json` first; the data goes to `<name>.partial` files, which `finish` flushes, syncs and
/// renames into place; dropped without `finish`, the partial files are removed. The previous data
/// files stay as they were until `finish` replaces them, never half-written.
pub(crate) struct F32Files {
    dir: std::path::PathBuf,
    names: Vec<String>,
    files: Vec<std::io::BufWriter<std::fs::File>>,
    count: usize,
}

impl F32Files {
    /// Removes `dir`'s `meta.json` and creates the partial files of `names` in `dir`.
    pub(crate) fn create(dir: &Path, names: &[&str]) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        match std::fs::remove_file(dir.join(META_FILE)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
            _ => {}
        }
        let mut out = F32Files { dir: dir.to_path_buf(), names: names.iter().map(|n| (*n).to_string()).collect(), files: Vec::new(), count: 0 };
        for n in names {
            out.files.push(std::io::BufWriter::new(std::fs::File::create(out.partial(n))?));
        }
        Ok(out)
    }

    fn partial(&self, name: &str) -> std::path::PathBuf {
        self.dir.join(format!("{name}{PARTIAL_SUFFIX}"))
    }

    /// Appends `records[i]` to file i and counts one window.
    pub(crate) fn push(&mut self, records: &[&[f32]]) -> crate::Result<()> {
        for (f, xs) in self.files.iter_mut().zip(records) {
            f.write_all(bytemuck::cast_slice(xs)).map_err(|e| crate::Error::Argument(format!("cannot write the data set: {e}")))?;
        }
        self.count += 1;
        Ok(())
    }

    /// Windows written so far.
    pub(crate) fn count(&self) -> usize {
        self.count
    }

    /// Flushes and syncs the partial files and renames them into place.
    pub(crate) fn finish(mut self) -> std::io::Result<usize> {
        for f in std::mem::take(&mut self.files) {
            f.into_inner().map_err(std::io::IntoInnerError::into_error)?.sync_all()?;
        }
        for n in &self.names {
            std::fs::rename(self.partial(n), self.dir.join(n))?;
        }
        self.names.clear();
        Ok(self.count)
    }
}

impl Drop for F32Files {
    /// Unfinished: the partial files go (best effort; `finish` leaves none).
    fn drop(&mut self) {
        self.files.clear();
        for n in &self.names {
            let _ = std::fs::remove_file(self.partial(n));
        }
    }
}

/// Training windows written as raw little-endian f32 files (see models/joint_flow/README.md):
/// `joints.f32`, `weights.f32`, `init.f32`, `truth.f32`.
///
/// Interrupted runs: [`WindowWriter::create`] removes the directory's `meta.json` (the caller
/// writes it after [`WindowWriter::finish`]) and the data goes to `<name>.partial` until `finish`
/// renames it into place; dropped without `finish`, the partial files are removed. A directory
/// without `meta.json` is not a complete data set, and its data files are the previous run's,
/// whole, or absent.
pub struct WindowWriter {
    files: F32Files,
}

impl WindowWriter {
    /// Creates the partial files in `dir` (made if missing), after removing its `meta.json`.
    pub fn create(dir: &Path) -> std::io::Result<Self> {
        Ok(WindowWriter { files: F32Files::create(dir, &["joints.f32", "weights.f32", "init.f32", "truth.f32"])? })
    }

    /// Adds every window (start every `hop` frames) of every hand of an observed sequence; returns
    /// the hand and first frame of each window written, in order (a window needs a third of its
    /// frames observed; its k-th sample is frame `start + k · opts.stride`).
    pub fn add(&mut self, obs: &JointSequence, truth: &[(Handedness, Vec<Joints>)], opts: &FitOptions, hop: usize) -> crate::Result<Vec<(Handedness, usize)>> {
        let mut written = Vec::new();
        let basis = Basis::new(opts.harmonics);
        let span = (opts.window - 1) * opts.stride;
        for (side, gt) in truth {
            let run: Vec<(usize, &HandObservation)> =
                obs.frames.iter().enumerate().filter_map(|(f, h)| h.iter().find(|o| o.handedness == *side).map(|o| (f, o))).collect();
            let mut start = 0;
            while start + span < gt.len() {
                let inside = run.iter().filter(|(f, _)| *f >= start && *f <= start + span).count();
                if inside >= span / 3 {
                    let d = window_data(&run, start as f64, span as f64, basis, opts)?;
                    let t: Vec<f32> = (0..opts.window).flat_map(|k| gt[start + k * opts.stride].iter().flat_map(|p| p.to_array())).collect();
                    self.files.push(&[&d.samples, &d.weights, d.init.coeffs(), &t])?;
                    written.push((*side, start));
                }
                start += hop;
            }
        }
        Ok(written)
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

/// Errors of one method over a set of sequences.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Errors {
    /// Sum of root-relative joint errors (joint 9), metres.
    rel: f64,
    /// Sum of absolute joint errors, metres.
    abs: f64,
    /// Number of joint samples.
    n: usize,
    /// Sum of acceleration errors, metres per frame².
    acc: f64,
    /// Number of acceleration samples.
    n_acc: usize,
    /// Frames with ground truth but no prediction.
    missing: usize,
}

impl Errors {
    /// Root-relative MPJPE, mm.
    #[must_use]
    pub fn mpjpe_rel_mm(&self) -> f64 {
        1e3 * self.rel / self.n.max(1) as f64
    }
    /// Absolute MPJPE, mm.
    #[must_use]
    pub fn mpjpe_abs_mm(&self) -> f64 {
        1e3 * self.abs / self.n.max(1) as f64
    }
    /// Acceleration error, mm/frame².
    #[must_use]
    pub fn accel_mm(&self) -> f64 {
        1e3 * self.acc / self.n_acc.max(1) as f64
    }
    /// Fraction of ground-truth frames with a prediction.
    #[must_use]
    pub fn coverage(&self) -> f64 {
        let frames = self.n / NUM_JOINTS;
        frames as f64 / (frames + self.missing).max(1) as f64
    }

    /// Adds one hand's predictions (None = no prediction at that frame).
    pub fn add(&mut self, pred: &[Option<Joints>], truth: &[Joints]) {
        for (f, (p, t)) in pred.iter().zip(truth).enumerate() {
            let Some(p) = p else {
                self.missing += 1;
                continue;
            };
            for j in 0..NUM_JOINTS {
                self.abs += f64::from((p[j] - t[j]).length());
                self.rel += f64::from(((p[j] - p[9]) - (t[j] - t[9])).length());
            }
            self.n += NUM_JOINTS;
            if f >= 1 && f + 1 < pred.len() {
                if let (Some(a), Some(c)) = (&pred[f - 1], &pred[f + 1]) {
                    for j in 0..NUM_JOINTS {
                        let ap = a[j] - 2.0 * p[j] + c[j];
                        let at = truth[f - 1][j] - 2.0 * t[j] + truth[f + 1][j];
                        self.acc += f64::from((ap - at).length());
                        self.n_acc += 1;
                    }
                }
            }
        }
    }
}

/// Predictions of a fitted flow at every frame, per hand side.
#[must_use]
pub fn flow_predictions(flow: &HandFlow, side: Handedness, frames: usize) -> Vec<Option<Joints>> {
    let Some(track) = flow.tracks.iter().position(|t| t.handedness == side) else { return vec![None; frames] };
    (0..frames).map(|f| flow.sample_track(track, f as f64 / flow.fps).map(|h| h.observation.joints)).collect()
}

/// Raw per-frame observations, per hand side.
#[must_use]
pub fn raw_predictions(obs: &JointSequence, side: Handedness) -> Vec<Option<Joints>> {
    obs.frames.iter().map(|h| h.iter().find(|o| o.handedness == side).map(|o| o.joints)).collect()
}

/// Evaluates raw, LPF and (if given) learned joint flow on test sequences.
pub fn evaluate(
    seeds: impl Iterator<Item = u64>,
    frames: usize,
    noise: &NoiseModel,
    extra_dropout: f32,
    opts: &FitOptions,
    learned: Option<&dyn WindowRefiner>,
) -> crate::Result<[Errors; 3]> {
    let scenario = Scenario { scene: Scene::training(30.0), variant: NoiseVariant::FITTED, extra_dropout };
    evaluate_in(seeds, frames, noise, &scenario, opts, learned)
}

/// A test condition: where the sequences come from and how Ψ's errors are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scenario {
    /// The sequences' ranges (frame rate, depths, hand sizes, motion speed).
    pub scene: Scene,
    /// How the noise model's errors are drawn over time.
    pub variant: NoiseVariant,
    /// Extra dropout rate.
    pub extra_dropout: f32,
}

/// The noise levels (every per-frame error's scale, [`NoiseVariant::level`]) of [`Scenario::wide`].
pub const WIDE_NOISE_LEVELS: (f32, f32) = (0.1, 2.0);

impl Scenario {
    /// A draw from the wide training distribution (`fhf dataset --wide`). The ranges, and why:
    /// * frame rate 15–60 fps (uniform): webcams and phone cameras run anywhere in it;
    /// * motion speed 0.5–2× (log-uniform): slow demonstrations to quick gestures;
    /// * hand scale 0.75–1.25: children's to large adult hands;
    /// * depth 0.2–1.5 m (log-uniform): a hand close to a laptop camera to one across a desk, with
    ///   Ψ's errors scaled by depth ([`NoiseVariant::at_depth`]);
    /// * noise: white (a third of the sequences) or AR(1) with ρ 0.3–0.8 per frame (Ψ's errors while
    ///   tracking are correlated in time), the sequence bias ×0.5–2 (depth bias and scale error);
    /// * noise level ×0.1–2 on every per-frame error (log-uniform, [`NoiseVariant::level`]; the
    ///   lower end is [`Scenario::wide_levels`]' argument, [`WIDE_NOISE_LEVELS`] here): the fitted
    ///   model is Ψ on small rendered hands (27 mm per joint); Ψ on a large sharp hand jitters a few
    ///   millimetres, and a network trained at one level adds its own error floor (~10 mm) to clean
    ///   input (measured on the stream scenario: learned 9.9 mm against LPF 4.0 on noise-free joints).
    ///   The shipped joint flow was fine-tuned on ×0.02–2 (`fhf dataset --wide --min-level 0.02`,
    ///   0.5 mm of jitter per joint at the bottom): trained down to ×0.1 it treated less noise as
    ///   that much and over-corrected nearly clean joints (README, "Learned joint flow");
    /// * extra dropout as `fhf dataset` (0, ½, 1 × `--dropout` by seed);
    /// * field of view: the noise model's 60°, not drawn. A camera of field of view f sees a hand at
    ///   depth z with the pixels the 60° camera has at [`effective_depth`]`(z, f)`, and that is all
    ///   the field of view changes here (Ψ's errors scale with it; the placement in the image is
    ///   removed by the network's centring): the depths 0.2–1.5 m at 60° are a 90° camera's
    ///   0.12–0.87 m and a 45° camera's 0.28–2.1 m. The out-of-distribution suite measures 45° and 90°.
    ///
    /// Held out of it for the out-of-distribution suite: AR(1) ρ = 0.9, a ×3 bias, noise levels ×0.01
    /// and ×3 (and ×0.05, below this default range but inside the shipped joint flow's ×0.02–2),
    /// outlier fingers held for runs of frames ([`NoiseVariant::outlier_run`]) and adjacent fingers
    /// traded ([`NoiseVariant::finger_swap`]).
    pub fn wide(rng: &mut fastrand::Rng, extra_dropout: f32) -> Self {
        Self::wide_levels(rng, extra_dropout, WIDE_NOISE_LEVELS.0)
    }

    /// [`Scenario::wide`] with the noise level drawn log-uniform from `min_level` to
    /// [`WIDE_NOISE_LEVELS`]' upper end (`fhf dataset --wide --min-level`). Every other draw is
    /// the same for the same `rng`, so two data sets from the same seeds differ only in their noise.
    pub fn wide_levels(rng: &mut fastrand::Rng, extra_dropout: f32, min_level: f32) -> Self {
        let log_uniform = |rng: &mut fastrand::Rng, a: f32, b: f32| a * (b / a).powf(rng.f32());
        let fps = f64::from(15.0 + 45.0 * rng.f32());
        let speed = log_uniform(rng, 0.5, 2.0);
        let scale = 0.75 + 0.5 * rng.f32();
        let depth = log_uniform(rng, 0.2, 1.5);
        let ar1 = if rng.f32() < 1.0 / 3.0 { 0.0 } else { 0.3 + 0.5 * rng.f32() };
        let bias_scale = 0.5 + 1.5 * rng.f32();
        let level = log_uniform(rng, min_level, WIDE_NOISE_LEVELS.1);
        Scenario {
            // one hand scale and depth per sequence (a narrow range around the draw)
            scene: Scene { fps, depth: (0.95 * depth, 1.05 * depth), scale: (scale, scale + 1e-3), speed, hfov_deg: DEFAULT_HFOV_DEG },
            variant: NoiseVariant { ar1, bias_scale, level, ..NoiseVariant::FITTED },
            extra_dropout,
        }
    }
}

/// [`evaluate`] under a [`Scenario`]: raw (the noise model's observations), LPF and learned. With
/// `opts.auto_stride` each chooses its stride per sequence (`window_choice`: LPF from its residuals, the learned fit from that and the frame rate).
pub fn evaluate_in(
    seeds: impl Iterator<Item = u64>,
    frames: usize,
    noise: &NoiseModel,
    scenario: &Scenario,
    opts: &FitOptions,
    learned: Option<&dyn WindowRefiner>,
) -> crate::Result<[Errors; 3]> {
    let mut out: [Errors; 3] = Default::default();
    for seed in seeds {
        let seq = make_sequence_in(seed, frames, &scenario.scene, 0.3);
        let obs = observe_variant(&seq, noise, &scenario.variant, seed, scenario.extra_dropout);
        let truth = seq.truth();
        let lpf = HandFlow::fit_lpf(&obs, opts).ok();
        let lrn = match learned {
            Some(r) => HandFlow::fit(&obs, opts, Some(r)).ok(),
            None => None,
        };
        for (side, gt) in &truth {
            out[0].add(&raw_predictions(&obs, *side), gt);
            if let Some(f) = &lpf {
                out[1].add(&flow_predictions(f, *side, frames), gt);
            }
            if let Some(f) = &lrn {
                out[2].add(&flow_predictions(f, *side, frames), gt);
            }
        }
    }
    Ok(out)
}

/// A sequence's exact, complete joints as a clip (no noise, no dropout, score 1).
#[must_use]
pub fn exact_observations(seq: &Sequence) -> JointSequence {
    let frames = seq.hands.first().map_or(0, |(_, p)| p.len());
    let mut obs: Vec<Vec<HandObservation>> = vec![Vec::new(); frames];
    for (side, gt) in &seq.truth() {
        for (f, joints) in gt.iter().enumerate() {
            obs[f].push(HandObservation { handedness: *side, score: 1.0, joints: *joints });
        }
    }
    JointSequence { fps: seq.fps, frames: obs }
}

/// The fit's own floor under a [`Scene`]: LPF on the exact, complete joints (no noise, no dropout, score
/// 1). What is left is the window basis's truncation and the ridge, which no method that outputs the
/// same N harmonics removes: it bounds how far below LPF a learned refiner can go on nearly clean input.
pub fn basis_floor_in(seeds: impl Iterator<Item = u64>, frames: usize, scene: &Scene, opts: &FitOptions) -> crate::Result<Errors> {
    let mut out = Errors::default();
    for seed in seeds {
        let seq = make_sequence_in(seed, frames, scene, 0.3);
        let truth = seq.truth();
        let flow = HandFlow::fit_lpf(&exact_observations(&seq), opts)?;
        for (side, gt) in &truth {
            out.add(&flow_predictions(&flow, *side, frames), gt);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::{bone_child, bone_parent, NUM_BONES};

    #[test]
    fn basis_floor_is_small_and_grows_with_the_window() {
        let scene = Scene::training(30.0);
        let floor = |stride| basis_floor_in(0..2, 120, &scene, &FitOptions { stride, ..FitOptions::default() }).unwrap();
        let (short, long) = (floor(3), floor(6));
        assert!(short.coverage() > 0.99, "exact joints cover every frame: {}", short.coverage());
        // N = 6 over 48 frames follows the synthetic motion to about a millimetre (measured 0.91 mm on 60 sequences)
        assert!(short.mpjpe_rel_mm() > 0.05 && short.mpjpe_rel_mm() < 2.0, "floor {} mm", short.mpjpe_rel_mm());
        // the same harmonics over twice the time truncate more of the motion
        assert!(long.mpjpe_rel_mm() > 1.5 * short.mpjpe_rel_mm(), "stride 6 {} against stride 3 {} mm", long.mpjpe_rel_mm(), short.mpjpe_rel_mm());
    }

    #[test]
    fn sequences_are_deterministic_and_keep_identity_bone_lengths() {
        let (a, b) = (make_sequence(7, 20, 30.0, 1.0), make_sequence(7, 20, 30.0, 1.0));
        assert_eq!(a.hands.len(), 2);
        assert_eq!(a.hands[0].1[5].joints, b.hands[0].1[5].joints);
        for (_, frames) in &a.hands {
            let len = |j: &Joints, bone: usize| (j[bone_child(bone)] - j[bone_parent(bone)]).length();
            for bone in 0..NUM_BONES {
                let l0 = len(&frames[0].joints, bone);
                assert!(frames.iter().all(|f| (len(&f.joints, bone) - l0).abs() < 1e-5), "rigid bones over time");
            }
            assert!(frames.iter().all(|f| f.joints.iter().all(|p| p.z > 0.2)), "in front of the camera");
        }
    }

    #[test]
    fn a_wider_camera_sees_the_hand_as_a_farther_one() {
        assert!((effective_depth(0.5, 60.0) - 0.5).abs() < 1e-6);
        assert!((effective_depth(0.5, 90.0) - 0.5 * 3f32.sqrt()).abs() < 1e-5);
        let at = |hfov_deg| make_sequence_in(7, 60, &Scene { hfov_deg, ..Scene::training(30.0) }, 0.0);
        let (s60, s90) = (at(60.0), at(90.0));
        // the same image region: the wrist's base projects to about the same pixel in each camera
        let px = |s: &Sequence| s.camera().project(s.hands[0].1[0].joints[0]);
        let (a, b) = (px(&s60), px(&s90));
        assert!((a[0] - b[0]).abs() < 40.0 && (a[1] - b[1]).abs() < 40.0, "{a:?} vs {b:?}");
        // Ψ's errors in x and y scale as at the effective depth (the same draws, scaled)
        let z = s90.hands[0].1[30].joints[0].z;
        let k = effective_depth(z, 90.0) / effective_depth(z, 90.0).clamp(TRAINING_DEPTH.0, TRAINING_DEPTH.1);
        assert!(k > 1.2, "the 90° camera's hand is seen past the fitted depths ({k})");
        let noise = NoiseModel { dropout_start: 0.0, outlier_rate: 0.0, ..NoiseModel::default_model() };
        let err = |s: &Sequence| {
            let obs = observe(s, &noise, 3, 0.0);
            let truth = &s.hands[0].1;
            obs.frames.iter().zip(truth).map(|(o, t)| (0..21).map(|j| (o[0].joints[j].x - t.joints[j].x).abs()).sum::<f32>()).sum::<f32>()
        };
        let wide = err(&s90);
        let mut s90_at_60 = s90;
        s90_at_60.hfov_deg = 60.0;
        let ratio = wide / err(&s90_at_60);
        assert!((ratio / k - 1.0).abs() < 0.1, "x errors ×{ratio}, expected ×{k}");
    }

    #[test]
    fn rendered_frames_show_the_hand() {
        let seq = make_sequence(3, 2, 30.0, 0.0);
        let img = seq.render(0);
        let (w, h) = FRAME_SIZE;
        let k = Intrinsics::from_fov(w, h, DEFAULT_HFOV_DEG);
        let p = k.project(seq.hands[0].1[0].joints[9]);
        let px = img.get_pixel(p[0] as u32, p[1] as u32).0;
        let skin = seq.look.skin[0];
        // the middle MCP projects onto skin (shaded: each channel below the albedo, red ≥ blue)
        assert!(px[0] as f32 <= skin[0] * 255.0 + 40.0 && px[0] >= px[2], "{px:?}");
    }

    #[test]
    fn evaluation_ranks_lpf_above_raw_on_noisy_joints() {
        let noise = NoiseModel::default_model();
        let [raw, lpf, _] = evaluate(TEST_SEED_BASE..TEST_SEED_BASE + 3, 120, &noise, 0.0, &FitOptions::default(), None).unwrap();
        assert!(lpf.accel_mm() < raw.accel_mm() * 0.5, "{} vs {}", lpf.accel_mm(), raw.accel_mm());
        assert!(lpf.coverage() > 0.95);
    }

    /// The files of `dir` and their bytes.
    pub(crate) fn snapshot(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap()).map(|e| (e.file_name().into_string().unwrap(), std::fs::read(e.path()).unwrap())).collect()
    }

    // issue #16: the writer truncated the old files at create and left the old meta.json, so an
    // interrupted run over a complete data set looked complete, with half-new data
    #[test]
    fn an_interrupted_run_cannot_pass_for_a_complete_data_set() {
        let dir = std::env::temp_dir().join(format!("fhf-windows-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let noise = NoiseModel::default_model();
        let opts = FitOptions::default();
        let write = |seed: u64, finish: bool| {
            let seq = make_sequence(seed, 100, 30.0, 0.0);
            let mut w = WindowWriter::create(&dir).unwrap();
            assert!(!dir.join(META_FILE).exists(), "meta.json is removed at create");
            w.add(&observe(&seq, &noise, seed, 0.0), &seq.truth(), &opts, 8).unwrap();
            assert!(w.count() > 0);
            if finish {
                let n = w.finish().unwrap();
                std::fs::write(dir.join(META_FILE), format!("{{\"count\": {n}}}")).unwrap();
            }
        };
        write(3, true);
        let old = snapshot(&dir);
        assert_eq!(old.len(), 5, "{:?}", old.keys());
        assert!(old["joints.f32"].len() > 1000);
        // a new run over it, interrupted after writing windows: no meta.json, the old data whole
        write(4, false);
        let after = snapshot(&dir);
        assert!(!after.contains_key(META_FILE), "{:?}", after.keys());
        assert_eq!(after.len(), 4, "no partial file is left: {:?}", after.keys());
        for (name, bytes) in &after {
            assert!(old[name] == *bytes, "{name} changed");
        }
        // a finished run replaces the data
        write(5, true);
        let new = snapshot(&dir);
        assert_eq!(new.keys().collect::<Vec<_>>(), old.keys().collect::<Vec<_>>());
        assert!(new["truth.f32"] != old["truth.f32"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
