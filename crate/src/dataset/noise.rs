//! A statistical model of the estimator Ψ's errors, fitted to real Ψ outputs on rendered frames
//! and used to make training inputs where Ψ does not detect the hand or more data is wanted.
//!
//! Errors are decomposed into a per-sequence bias (mostly depth: a monocular estimator cannot tell
//! a small near hand from a large far one), a per-frame whole-hand offset, per-joint jitter,
//! outliers (a finger far off in one frame) and dropouts (runs of frames without a detection).

use crate::skeleton::{Joints, NUM_JOINTS};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Ψ's error statistics (metres unless stated).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoiseModel {
    /// Where the numbers come from.
    pub source: String,
    /// Frames with a detection / frames rendered.
    pub detection_rate: f32,
    /// Per-sequence bias, standard deviation in x, y, z.
    pub sequence_bias: [f32; 3],
    /// Per-frame whole-hand offset, standard deviation in x, y, z.
    pub frame_offset: [f32; 3],
    /// Per-joint jitter in the image plane (x, y), standard deviation.
    pub jitter_xy: [f32; NUM_JOINTS],
    /// Per-joint jitter in depth, standard deviation.
    pub jitter_z: [f32; NUM_JOINTS],
    /// Probability that a frame has an outlier finger.
    pub outlier_rate: f32,
    /// RMS size of an outlier.
    pub outlier_size: f32,
    /// Probability that a frame starts a dropout.
    pub dropout_start: f32,
    /// Mean dropout length in frames.
    pub dropout_length: f32,
}

impl NoiseModel {
    /// A generic model used until one is fitted (typical of monocular hand estimators).
    #[must_use]
    pub fn default_model() -> Self {
        NoiseModel {
            source: "generic prior (not fitted)".into(),
            detection_rate: 1.0,
            sequence_bias: [0.005, 0.005, 0.03],
            frame_offset: [0.002, 0.002, 0.01],
            jitter_xy: [0.003; NUM_JOINTS],
            jitter_z: [0.006; NUM_JOINTS],
            outlier_rate: 0.02,
            outlier_size: 0.03,
            dropout_start: 0.01,
            dropout_length: 4.0,
        }
    }

    /// Fits the model to pairs of (ground truth, Ψ) per sequence; `None` marks a frame without a
    /// detection. Needs at least one detection.
    #[must_use]
    pub fn fit(sequences: &[Vec<(Joints, Option<Joints>)>], source: String) -> Option<Self> {
        let mut frames = 0usize;
        let mut detected = 0usize;
        let mut bias = Vec::new();
        let mut offs = Vec::new();
        let mut res: Vec<Vec<Vec3>> = vec![Vec::new(); NUM_JOINTS];
        let (mut starts, mut runs, mut run_len, mut in_run) = (0usize, 0usize, 0usize, false);
        for seq in sequences {
            let mut seq_offsets = Vec::new();
            for (gt, psi) in seq {
                frames += 1;
                match psi {
                    Some(p) => {
                        detected += 1;
                        in_run = false;
                        let o = (0..NUM_JOINTS).map(|j| p[j] - gt[j]).sum::<Vec3>() / NUM_JOINTS as f32;
                        seq_offsets.push(o);
                        for j in 0..NUM_JOINTS {
                            res[j].push(p[j] - gt[j] - o);
                        }
                    }
                    None => {
                        if !in_run {
                            starts += 1;
                            runs += 1;
                            in_run = true;
                        }
                        run_len += 1;
                    }
                }
            }
            in_run = false;
            if !seq_offsets.is_empty() {
                let b = seq_offsets.iter().sum::<Vec3>() / seq_offsets.len() as f32;
                bias.push(b);
                offs.extend(seq_offsets.iter().map(|o| *o - b));
            }
        }
        if detected == 0 {
            return None;
        }
        let rms = |v: &[Vec3], f: fn(Vec3) -> f32| (v.iter().map(|x| f(*x).powi(2)).sum::<f32>() / v.len().max(1) as f32).sqrt();
        let axes = |v: &[Vec3]| [rms(v, |x| x.x), rms(v, |x| x.y), rms(v, |x| x.z)];
        // outliers: residuals beyond 4 cm, counted per frame
        let mut outliers = Vec::new();
        let per_frame = res[0].len();
        let mut outlier_frames = 0;
        for i in 0..per_frame {
            let big: Vec<f32> = (0..NUM_JOINTS).map(|j| res[j][i].length()).filter(|&l| l > 0.04).collect();
            if !big.is_empty() {
                outlier_frames += 1;
                outliers.extend(big);
            }
        }
        let robust = |v: &[Vec3], f: fn(Vec3) -> f32| {
            let kept: Vec<Vec3> = v.iter().copied().filter(|x| x.length() <= 0.04).collect();
            rms(&kept, f)
        };
        Some(NoiseModel {
            source,
            detection_rate: detected as f32 / frames as f32,
            sequence_bias: axes(&bias),
            frame_offset: axes(&offs),
            jitter_xy: std::array::from_fn(|j| robust(&res[j], |x| (0.5 * (x.x * x.x + x.y * x.y)).sqrt())),
            jitter_z: std::array::from_fn(|j| robust(&res[j], |x| x.z)),
            outlier_rate: outlier_frames as f32 / per_frame.max(1) as f32,
            outlier_size: if outliers.is_empty() { 0.03 } else { (outliers.iter().map(|x| x * x).sum::<f32>() / outliers.len() as f32).sqrt() },
            dropout_start: starts as f32 / frames as f32,
            dropout_length: if runs == 0 { 1.0 } else { run_len as f32 / runs as f32 },
        })
    }

    /// Noisy observations of a ground-truth sequence: `None` where Ψ would miss the hand, else
    /// (joints, score). `extra_dropout` adds dropouts (for robustness evaluation).
    pub fn apply(&self, rng: &mut fastrand::Rng, truth: &[Joints], extra_dropout: f32) -> Vec<Option<(Joints, f32)>> {
        self.apply_variant(rng, truth, extra_dropout, &NoiseVariant::FITTED)
    }

    /// [`NoiseModel::apply`] with the errors drawn another way over time (`variant`); the same
    /// random draws, so [`NoiseVariant::FITTED`] gives what `apply` gives.
    pub fn apply_variant(&self, rng: &mut fastrand::Rng, truth: &[Joints], extra_dropout: f32, variant: &NoiseVariant) -> Vec<Option<(Joints, f32)>> {
        let g = |rng: &mut fastrand::Rng| {
            let (u, v) = (rng.f32().max(1e-7), rng.f32());
            (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
        };
        let depth_scale = Vec3::new(variant.xy_scale, variant.xy_scale, variant.z_scale);
        // the per-sequence bias scales with depth (and `bias_scale`); every per-frame error also with `level`
        let bias = Vec3::new(g(rng) * self.sequence_bias[0], g(rng) * self.sequence_bias[1], g(rng) * self.sequence_bias[2]) * depth_scale * variant.bias_scale;
        let scale = depth_scale * variant.level;
        let v3 = |rng: &mut fastrand::Rng, s: [f32; 3]| Vec3::new(g(rng) * s[0], g(rng) * s[1], g(rng) * s[2]) * scale;
        // AR(1) states of the whole-hand offset and the per-joint jitter, unit stationary variance
        let rho = variant.ar1.clamp(0.0, 0.999);
        let fresh = (1.0 - rho * rho).sqrt();
        let mut off_state = Vec3::ZERO;
        let mut jit_state = [Vec3::ZERO; NUM_JOINTS];
        let mut dropout_left = 0usize;
        let start = (self.dropout_start + extra_dropout / self.dropout_length.max(1.0)).min(0.9);
        // runs of one outlier finger, and of a swapped pair (drawn only when the variant has them,
        // so the fitted variant makes the same draws as before)
        let outlier_run = variant.outlier_run.max(1.0);
        let (mut outlier_left, mut outlier) = (0usize, (0usize, Vec3::ZERO));
        let (mut swap_left, mut swap) = (0usize, 0usize);
        let run_length = |rng: &mut fastrand::Rng, mean: f32| (-mean * rng.f32().max(1e-6).ln()).round().max(1.0) as usize;
        truth
            .iter()
            .map(|gt| {
                if dropout_left > 0 {
                    dropout_left -= 1;
                    return None;
                }
                if rng.f32() < start {
                    let len = (-(self.dropout_length.max(1.0)) * rng.f32().max(1e-6).ln()).round().max(1.0) as usize;
                    dropout_left = len - 1;
                    return None;
                }
                off_state = rho * off_state + fresh * v3(rng, self.frame_offset);
                let off = bias + off_state;
                let mut j = *gt;
                for (k, p) in j.iter_mut().enumerate() {
                    let s = self.jitter_xy[k];
                    jit_state[k] = rho * jit_state[k] + fresh * Vec3::new(g(rng) * s, g(rng) * s, g(rng) * self.jitter_z[k]) * scale;
                    *p += off + jit_state[k];
                }
                let mut score = 0.85 + 0.15 * rng.f32();
                if outlier_left > 0 {
                    outlier_left -= 1;
                } else if rng.f32() < self.outlier_rate / outlier_run {
                    outlier = (rng.usize(0..5), v3(rng, [self.outlier_size; 3]));
                    if outlier_run > 1.0 {
                        outlier_left = run_length(rng, outlier_run) - 1;
                    }
                } else {
                    outlier.1 = Vec3::ZERO;
                }
                if outlier.1 != Vec3::ZERO {
                    for k in 0..4 {
                        j[1 + 4 * outlier.0 + k] += outlier.1 * (k as f32 + 1.0) / 4.0;
                    }
                    score *= 0.8;
                }
                if variant.finger_swap > 0.0 {
                    if swap_left > 0 {
                        swap_left -= 1;
                    } else if rng.f32() < variant.finger_swap {
                        swap = 1 + rng.usize(0..3); // index (1) … ring (3) with the next finger
                        swap_left = run_length(rng, 5.0);
                    }
                    if swap_left > 0 {
                        for k in 0..4 {
                            j.swap(1 + 4 * swap + k, 5 + 4 * swap + k);
                        }
                    }
                }
                Some((j, score))
            })
            .collect()
    }
}

/// How a [`NoiseModel`]'s errors are drawn over time: the fitted model is white per frame; Ψ's
/// errors while tracking are correlated in time (AR(1) here), and its depth bias can be larger than
/// in the frames it was fitted on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseVariant {
    /// AR(1) coefficient per frame of the whole-hand offset and the per-joint jitter (0: white, as
    /// fitted); the marginal standard deviations stay the model's.
    pub ar1: f32,
    /// Factor on the per-sequence bias (depth bias and scale error of a monocular estimator).
    pub bias_scale: f32,
    /// Factors on every error in x, y and in z: a hand at depth z is seen at (z / z₀) of the pixels
    /// of one at z₀ (image-plane errors grow with z, depth errors from its apparent size with z²);
    /// [`NoiseVariant::at_depth`] sets them (1 in the fitted model's depth range).
    pub xy_scale: f32,
    pub z_scale: f32,
    /// Factor on every per-frame error (whole-hand offset, jitter, outliers; not the sequence bias):
    /// Ψ's frame-to-frame error varies with how well it sees the hand (pixels, light, blur), from
    /// a few millimetres on a large sharp hand to more than the fitted model's on a hard one.
    pub level: f32,
    /// Mean length in frames of an outlier finger (1: one frame each, as fitted). Longer runs start
    /// `outlier_run` times less often (the same share of frames), the finger held at its wrong
    /// place for the run: Ψ misreading an occluded finger for a while, not frame by frame.
    pub outlier_run: f32,
    /// Probability per frame that two adjacent fingers (index–middle, middle–ring or ring–little,
    /// MCP to tip) trade places for a run of about 5 frames (0 as fitted): Ψ taking one finger for
    /// its neighbour.
    pub finger_swap: f32,
}

impl NoiseVariant {
    /// The model as fitted: white per frame, its own sequence bias, its own depth range.
    pub const FITTED: NoiseVariant = NoiseVariant { ar1: 0.0, bias_scale: 1.0, xy_scale: 1.0, z_scale: 1.0, level: 1.0, outlier_run: 1.0, finger_swap: 0.0 };

    /// This variant for a hand at `depth` m when the model was fitted at depths `fitted` (its errors
    /// as they are inside that range, scaled by z/z₀ in x, y and (z/z₀)² in z outside it).
    #[must_use]
    pub fn at_depth(self, depth: f32, fitted: (f32, f32)) -> Self {
        let k = depth / depth.clamp(fitted.0, fitted.1);
        NoiseVariant { xy_scale: k, z_scale: k * k, ..self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::template::{HandTemplate, Handedness};

    #[test]
    fn fit_recovers_the_statistics_it_is_applied_with() {
        let truth: Vec<Joints> = (0..400).map(|i| HandTemplate::builtin_ref(Handedness::Right).joints().map(|p| p + Vec3::X * (i as f32 * 1e-3))).collect();
        let model = NoiseModel { outlier_rate: 0.0, ..NoiseModel::default_model() };
        let mut rng = fastrand::Rng::with_seed(4);
        let seqs: Vec<Vec<(Joints, Option<Joints>)>> =
            (0..30).map(|_| model.apply(&mut rng, &truth, 0.0).into_iter().zip(&truth).map(|(o, t)| (*t, o.map(|(j, _)| j))).collect()).collect();
        let fit = NoiseModel::fit(&seqs, "test".into()).unwrap();
        // per-joint jitter minus the shared offset's share: within 15 %
        assert!((fit.jitter_xy[5] / model.jitter_xy[5] - 1.0).abs() < 0.15, "{}", fit.jitter_xy[5]);
        assert!((fit.jitter_z[5] / model.jitter_z[5] - 1.0).abs() < 0.15, "{}", fit.jitter_z[5]);
        assert!((fit.sequence_bias[2] / model.sequence_bias[2] - 1.0).abs() < 0.4, "{:?}", fit.sequence_bias);
        assert!((fit.detection_rate - 1.0 + model.dropout_start * model.dropout_length).abs() < 0.03, "{}", fit.detection_rate);
    }

    #[test]
    fn level_scales_every_per_frame_error_and_not_the_bias() {
        let truth: Vec<Joints> = vec![*HandTemplate::builtin_ref(Handedness::Right).joints(); 50];
        let model = NoiseModel { dropout_start: 0.0, ..NoiseModel::default_model() };
        let one = model.apply_variant(&mut fastrand::Rng::with_seed(3), &truth, 0.0, &NoiseVariant::FITTED);
        let half = model.apply_variant(&mut fastrand::Rng::with_seed(3), &truth, 0.0, &NoiseVariant { level: 0.5, ..NoiseVariant::FITTED });
        let bias_only = model.apply_variant(&mut fastrand::Rng::with_seed(3), &truth, 0.0, &NoiseVariant { level: 0.0, ..NoiseVariant::FITTED });
        let bias = bias_only[0].as_ref().unwrap().0[0] - truth[0][0];
        assert!(bias.length() > 1e-4, "the sequence bias stays at level 0");
        for f in 0..truth.len() {
            let (a, b, c) = (one[f].as_ref().unwrap().0, half[f].as_ref().unwrap().0, bias_only[f].as_ref().unwrap().0);
            for j in 0..NUM_JOINTS {
                assert!((c[j] - truth[f][j] - bias).length() < 1e-6, "level 0 leaves the bias only");
                let want = bias + 0.5 * (a[j] - truth[f][j] - bias);
                assert!((b[j] - truth[f][j] - want).length() < 1e-5, "frame {f} joint {j}");
            }
        }
    }

    #[test]
    fn outlier_runs_keep_the_share_of_frames_and_swaps_trade_adjacent_fingers() {
        let truth: Vec<Joints> = vec![*HandTemplate::builtin_ref(Handedness::Right).joints(); 6000];
        let model = NoiseModel { dropout_start: 0.0, outlier_rate: 0.2, outlier_size: 0.05, ..NoiseModel::default_model() };
        let quiet = NoiseModel { frame_offset: [0.0; 3], jitter_xy: [0.0; NUM_JOINTS], jitter_z: [0.0; NUM_JOINTS], sequence_bias: [0.0; 3], ..model.clone() };
        // which frames carry an outlier (score × 0.8, below the 0.85 floor of a clean frame), and in runs of what length
        let marked = |v: &NoiseVariant| -> Vec<bool> {
            quiet.apply_variant(&mut fastrand::Rng::with_seed(5), &truth, 0.0, v).iter().map(|o| o.as_ref().unwrap().1 < 0.85).collect()
        };
        let runs = |m: &[bool]| m.windows(2).filter(|w| w[1] && !w[0]).count().max(1);
        let (one, ten) = (marked(&NoiseVariant::FITTED), marked(&NoiseVariant { outlier_run: 10.0, ..NoiseVariant::FITTED }));
        let share = |m: &[bool]| m.iter().filter(|&&x| x).count() as f32 / m.len() as f32;
        assert!((share(&one) - 0.2).abs() < 0.03 && (share(&ten) - 0.2).abs() < 0.06, "{} {}", share(&one), share(&ten));
        let mean_run = |m: &[bool]| m.iter().filter(|&&x| x).count() as f32 / runs(m) as f32;
        assert!(mean_run(&one) < 1.5 && mean_run(&ten) > 6.0, "runs {} and {}", mean_run(&one), mean_run(&ten));
        // swaps: without other noise, a swapped frame is the truth with two adjacent fingers traded
        let clean = NoiseModel { outlier_rate: 0.0, ..quiet };
        let swapped = clean.apply_variant(&mut fastrand::Rng::with_seed(6), &truth, 0.0, &NoiseVariant { finger_swap: 0.05, ..NoiseVariant::FITTED });
        let mut frames = 0;
        for (o, t) in swapped.iter().zip(&truth) {
            let j = o.as_ref().unwrap().0;
            let moved: Vec<usize> = (0..NUM_JOINTS).filter(|&k| (j[k] - t[k]).length() > 1e-6).collect();
            if moved.is_empty() {
                continue;
            }
            frames += 1;
            let f = (moved[0] - 1) / 4;
            assert!((1..=3).contains(&f) && moved.len() == 8, "{moved:?}");
            assert!((0..4).all(|k| (j[1 + 4 * f + k] - t[5 + 4 * f + k]).length() < 1e-6), "finger {f} has its neighbour's joints");
        }
        let share = frames as f32 / truth.len() as f32;
        assert!(share > 0.1 && share < 0.35, "{share} of frames swapped (5 % start a run of ~5)");
    }

    #[test]
    fn correlated_variant_keeps_the_spread_and_correlates_in_time() {
        let truth: Vec<Joints> = vec![*HandTemplate::builtin_ref(Handedness::Right).joints(); 4000];
        let model = NoiseModel { outlier_rate: 0.0, dropout_start: 0.0, sequence_bias: [0.0; 3], ..NoiseModel::default_model() };
        let white = model.apply(&mut fastrand::Rng::with_seed(9), &truth, 0.0);
        let same = model.apply_variant(&mut fastrand::Rng::with_seed(9), &truth, 0.0, &NoiseVariant::FITTED);
        assert_eq!(white, same, "FITTED is apply");
        let ar = model.apply_variant(&mut fastrand::Rng::with_seed(9), &truth, 0.0, &NoiseVariant { ar1: 0.9, ..NoiseVariant::FITTED });
        let err = |obs: &[Option<(Joints, f32)>]| -> Vec<f32> { obs.iter().map(|o| o.as_ref().unwrap().0[5].x - truth[0][5].x).collect() };
        let stats = |e: &[f32]| {
            let var = e.iter().map(|x| x * x).sum::<f32>() / e.len() as f32;
            let lag1 = e.windows(2).map(|w| w[0] * w[1]).sum::<f32>() / (e.len() - 1) as f32;
            (var.sqrt(), lag1 / var)
        };
        let ((sw, rw), (sa, ra)) = (stats(&err(&white)), stats(&err(&ar)));
        assert!((sa / sw - 1.0).abs() < 0.15, "same spread: {sa} vs {sw}");
        assert!(rw.abs() < 0.1 && ra > 0.8, "lag-1 correlation white {rw}, AR(1) {ra}");
    }
}
