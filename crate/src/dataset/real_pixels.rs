//! Real-pixel clips with an exact 2D track: a real hand photo moved by a smooth similarity warp
//! (rotation, scale, translation about the image centre: rigid motion of the whole picture), Ψ run
//! on every frame in tracking mode, and its 2D landmarks compared with the photo's own landmarks
//! (Ψ in static mode on the unwarped photo) moved by the same warp.
//!
//! Because the motion is known exactly, the error of Ψ on each frame is measured without any
//! annotation: `e_t = Ψ(frame_t) − A_t(Ψ(photo))`. Its per-clip mean is the fixed offset between
//! tracking and the static reference (no smoother removes it); the rest is how Ψ's error moves in
//! time, reported as a spectrum ([`ErrorSpectrum`]) and a lag-1 autocorrelation. The same clips
//! score the flows' 2D reprojection and 2D acceleration against the exact track
//! (`fhf real-pixels`, README).

use crate::camera::{Intrinsics, DEFAULT_HFOV_DEG};
use crate::psi::{HandTracker, PsiError};
use crate::skeleton::Joints;
use crate::template::Handedness;
use image::{Rgb, RgbImage};
use imageproc::geometric_transformations::{warp, Border, Interpolation, Projection};
use std::f32::consts::TAU;

/// One clip's motion: a similarity transform of the image per frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Warp {
    /// Rotation amplitude (rad), scale amplitude (fraction), translation amplitudes (fraction of
    /// the width and height).
    pub amplitude: [f32; 4],
    /// Frequencies (Hz) of the rotation, scale, x and y motions.
    pub frequency: [f32; 4],
    /// Phases (rad).
    pub phase: [f32; 4],
}

impl Warp {
    /// A smooth random warp: up to ±0.25 rad, ±15 % scale, ±10 % / ±7 % of the frame, at
    /// 0.15–0.6 Hz (a hand moving in front of a webcam, slowly enough for Ψ's tracking).
    pub fn random(rng: &mut fastrand::Rng) -> Self {
        let r = |rng: &mut fastrand::Rng, lo: f32, hi: f32| lo + (hi - lo) * rng.f32();
        Warp {
            amplitude: [r(rng, 0.1, 0.25), r(rng, 0.05, 0.15), r(rng, 0.04, 0.1), r(rng, 0.03, 0.07)],
            frequency: std::array::from_fn(|_| r(rng, 0.15, 0.6)),
            phase: std::array::from_fn(|_| r(rng, 0.0, TAU)),
        }
    }

    /// The similarity at time `t` (s) for a `w × h` image: maps photo pixels to frame pixels.
    #[must_use]
    pub fn at(&self, t: f32, w: u32, h: u32) -> [f32; 6] {
        let s = |k: usize| self.amplitude[k] * (TAU * self.frequency[k] * t + self.phase[k]).sin();
        let (theta, scale) = (s(0), 1.0 + s(1));
        let (c, sn) = (scale * theta.cos(), scale * theta.sin());
        let (cx, cy) = (w as f32 / 2.0, h as f32 / 2.0);
        let (tx, ty) = (s(2) * w as f32, s(3) * h as f32);
        // p' = R·s·(p − c) + c + t
        [c, -sn, cx - c * cx + sn * cy + tx, sn, c, cy - sn * cx - c * cy + ty]
    }
}

/// Applies a 2×3 affine matrix to a point.
#[must_use]
pub fn apply(m: &[f32; 6], p: [f32; 2]) -> [f32; 2] {
    [m[0] * p[0] + m[1] * p[1] + m[2], m[3] * p[0] + m[4] * p[1] + m[5]]
}

/// The photo moved by `m` (photo → frame), the uncovered border gray.
#[must_use]
pub fn warp_photo(photo: &RgbImage, m: &[f32; 6]) -> RgbImage {
    let p = Projection::from_matrix([m[0], m[1], m[2], m[3], m[4], m[5], 0.0, 0.0, 1.0]).expect("a similarity of scale > 0 is invertible");
    warp(photo, p, Interpolation::Bilinear, Border::Constant(Rgb([90, 95, 102])))
}

/// One real-pixel clip: Ψ per frame and the exact track.
#[derive(Clone, Debug)]
pub struct Clip {
    /// Frame size.
    pub size: (u32, u32),
    /// Frames per second.
    pub fps: f64,
    /// The exact 2D track: the photo's landmarks moved by each frame's warp (px).
    pub truth: Vec<[[f32; 2]; 21]>,
    /// Ψ per frame (tracking mode): image landmarks (px) and metric joints, `None` without a hand.
    pub psi: Vec<Option<([[f32; 2]; 21], Joints)>>,
    /// The hand's side (Ψ's label on the photo).
    pub side: Handedness,
}

/// Makes a clip of `frames` frames at `fps` from `photo` (one hand in it) and runs Ψ on it.
/// `reference` is a tracker in static mode for the photo itself; `tracker` (tracking mode, one
/// hand) runs the clip, reset first. Returns `None` when Ψ finds no hand in the photo.
pub fn make_clip(
    photo: &RgbImage,
    reference: &mut HandTracker,
    tracker: &mut HandTracker,
    warp_motion: &Warp,
    frames: usize,
    fps: f64,
) -> Result<Option<Clip>, PsiError> {
    let (w, h) = photo.dimensions();
    let Some(refs) = reference.process(photo)?.into_iter().next() else { return Ok(None) };
    let l0: [[f32; 2]; 21] = refs.image_landmarks.map(|p| [p[0], p[1]]);
    tracker.reset();
    let mut truth = Vec::with_capacity(frames);
    let mut psi = Vec::with_capacity(frames);
    for f in 0..frames {
        let m = warp_motion.at((f as f64 / fps) as f32, w, h);
        truth.push(l0.map(|p| apply(&m, p)));
        let frame = warp_photo(photo, &m);
        let hand = tracker.process(&frame)?.into_iter().next();
        psi.push(hand.map(|h| (h.image_landmarks.map(|p| [p[0], p[1]]), h.joints)));
    }
    Ok(Some(Clip { size: (w, h), fps, truth, psi, side: refs.handedness }))
}

/// The camera Ψ placed the joints with (the default field of view), for reprojection.
#[must_use]
pub fn intrinsics(size: (u32, u32)) -> Intrinsics {
    Intrinsics::from_fov(size.0, size.1, DEFAULT_HFOV_DEG)
}

/// 2D errors of one method over clips: reprojection (px) and acceleration (px/frame²).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Errors2d {
    err: f64,
    n: usize,
    acc: f64,
    n_acc: usize,
}

impl Errors2d {
    /// Mean 2D landmark error against the exact track, px.
    #[must_use]
    pub fn px(&self) -> f64 {
        self.err / self.n.max(1) as f64
    }
    /// Mean 2D acceleration error, px/frame².
    #[must_use]
    pub fn accel(&self) -> f64 {
        self.acc / self.n_acc.max(1) as f64
    }
    /// Landmark samples scored.
    #[must_use]
    pub fn samples(&self) -> usize {
        self.n
    }

    /// Adds one clip's predictions (None where the method has none).
    pub fn add(&mut self, pred: &[Option<[[f32; 2]; 21]>], truth: &[[[f32; 2]; 21]]) {
        let d = |a: [f32; 2], b: [f32; 2]| f64::from((a[0] - b[0]).hypot(a[1] - b[1]));
        for (f, (p, t)) in pred.iter().zip(truth).enumerate() {
            let Some(p) = p else { continue };
            for j in 0..21 {
                self.err += d(p[j], t[j]);
            }
            self.n += 21;
            if f >= 1 && f + 1 < pred.len() {
                if let (Some(a), Some(c)) = (&pred[f - 1], &pred[f + 1]) {
                    for j in 0..21 {
                        let acc = |x: &[[f32; 2]; 21], y: &[[f32; 2]; 21], z: &[[f32; 2]; 21], k: usize| x[j][k] - 2.0 * y[j][k] + z[j][k];
                        let ap = [acc(a, p, c, 0), acc(a, p, c, 1)];
                        let at = [acc(&truth[f - 1], t, &truth[f + 1], 0), acc(&truth[f - 1], t, &truth[f + 1], 1)];
                        self.acc += d(ap, at);
                        self.n_acc += 1;
                    }
                }
            }
        }
    }
}

/// Joints projected through the camera, per frame.
#[must_use]
pub fn project(k: &Intrinsics, joints: &[Option<Joints>]) -> Vec<Option<[[f32; 2]; 21]>> {
    joints.iter().map(|j| j.map(|j| j.map(|p| k.project(p)))).collect()
}

/// How Ψ's 2D error moves in time over a set of clips (runs of consecutive detections).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ErrorSpectrum {
    /// Band edges (Hz) and the error power in each band, px² (one-sided, summed over the band,
    /// mean over joints, axes and clips): the variance of the error about its per-clip mean.
    pub bands: Vec<(f64, f64, f64)>,
    /// Mean squared per-clip offset (px²): the fixed part of the error.
    pub offset_power: f64,
    /// Lag-1 autocorrelation of the error about its per-clip mean (0 for white noise).
    pub lag1: f64,
}

/// The error spectrum of Ψ's landmarks against the exact track: per clip, joint and axis, the
/// error series less its mean, its DFT power binned into `edges` (Hz).
#[must_use]
pub fn error_spectrum(clips: &[Clip], edges: &[f64]) -> ErrorSpectrum {
    let mut bands = vec![0.0f64; edges.len().saturating_sub(1)];
    let (mut offset, mut n_series) = (0.0f64, 0usize);
    let (mut c0, mut c1) = (0.0f64, 0.0f64);
    for clip in clips {
        // the longest run of frames with a detection
        let (mut best, mut start) = ((0, 0), None);
        for f in 0..=clip.psi.len() {
            let on = f < clip.psi.len() && clip.psi[f].is_some();
            match (on, start) {
                (true, None) => start = Some(f),
                (false, Some(s)) => {
                    if f - s > best.1 - best.0 {
                        best = (s, f);
                    }
                    start = None;
                }
                _ => {}
            }
        }
        let (a, b) = best;
        let n = b - a;
        if n < 8 {
            continue;
        }
        for j in 0..21 {
            for k in 0..2 {
                let e: Vec<f64> = (a..b).map(|f| f64::from(clip.psi[f].as_ref().unwrap().0[j][k] - clip.truth[f][j][k])).collect();
                let mean = e.iter().sum::<f64>() / n as f64;
                offset += mean * mean;
                n_series += 1;
                let x: Vec<f64> = e.iter().map(|v| v - mean).collect();
                c0 += x.iter().map(|v| v * v).sum::<f64>() / n as f64;
                c1 += x.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / n as f64;
                // one-sided power per DFT bin m (Parseval: the bins sum to the variance)
                for m in 1..=n / 2 {
                    let (mut re, mut im) = (0.0f64, 0.0f64);
                    for (i, v) in x.iter().enumerate() {
                        let ph = std::f64::consts::TAU * (m * i) as f64 / n as f64;
                        re += v * ph.cos();
                        im -= v * ph.sin();
                    }
                    let two = if 2 * m == n { 1.0 } else { 2.0 };
                    let p = two * (re * re + im * im) / (n * n) as f64;
                    let hz = m as f64 * clip.fps / n as f64;
                    if let Some(bi) = (0..bands.len()).find(|&bi| hz >= edges[bi] && hz < edges[bi + 1]) {
                        bands[bi] += p;
                    }
                }
            }
        }
    }
    let norm = n_series.max(1) as f64;
    ErrorSpectrum {
        bands: bands.iter().enumerate().map(|(i, p)| (edges[i], edges[i + 1], p / norm)).collect(),
        offset_power: offset / norm,
        lag1: if c0 > 0.0 { c1 / c0 } else { 0.0 },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warp_is_a_similarity_about_the_centre() {
        let w = Warp { amplitude: [0.2, 0.1, 0.05, 0.05], frequency: [0.5; 4], phase: [1.0; 4] };
        let m = w.at(0.3, 400, 300);
        // lengths scale by one factor, angles are kept
        let (a, b, c) = (apply(&m, [10.0, 20.0]), apply(&m, [110.0, 20.0]), apply(&m, [10.0, 120.0]));
        let (ab, ac) = ([b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]);
        assert!((ab[0].hypot(ab[1]) - ac[0].hypot(ac[1])).abs() < 1e-3);
        assert!((ab[0] * ac[0] + ab[1] * ac[1]).abs() < 1e-2);
        // at zero amplitude the identity
        let id = Warp { amplitude: [0.0; 4], ..w }.at(0.3, 400, 300);
        assert_eq!(apply(&id, [12.5, 7.0]), [12.5, 7.0]);
    }

    #[test]
    fn warped_photo_moves_a_dot_where_the_matrix_says() {
        let mut img = RgbImage::from_pixel(120, 90, Rgb([0, 0, 0]));
        for y in 28..33 {
            for x in 38..43 {
                img.put_pixel(x, y, Rgb([255, 255, 255]));
            }
        }
        let w = Warp { amplitude: [0.3, 0.1, 0.1, 0.1], frequency: [0.25; 4], phase: [1.2, 0.4, 2.0, 0.7] };
        let m = w.at(0.0, 120, 90);
        let out = warp_photo(&img, &m);
        let (mut sx, mut sy, mut s) = (0.0f32, 0.0f32, 0.0f32);
        for (x, y, p) in out.enumerate_pixels() {
            let v = f32::from(p[0]) * f32::from(p[0] > 120);
            sx += v * x as f32;
            sy += v * y as f32;
            s += v;
        }
        let want = apply(&m, [40.0, 30.0]);
        assert!((sx / s - want[0]).abs() < 1.0 && (sy / s - want[1]).abs() < 1.0, "dot at ({}, {}), expected {want:?}", sx / s, sy / s);
    }

    #[test]
    fn spectrum_of_white_and_of_constant_errors() {
        let mut rng = fastrand::Rng::with_seed(3);
        let n = 128;
        let truth = vec![[[0.0f32; 2]; 21]; n];
        let psi: Vec<_> = (0..n).map(|_| Some((std::array::from_fn(|_| [5.0 + rng.f32() - 0.5, -2.0 + rng.f32() - 0.5]), [glam::Vec3::ZERO; 21]))).collect();
        let clip = Clip { size: (64, 64), fps: 32.0, truth, psi, side: Handedness::Right };
        let s = error_spectrum(&[clip], &[0.0, 4.0, 8.0, 12.0, 16.01]);
        // the offset (5, −2) is the fixed part; the rest is uniform noise of variance 1/12, flat
        assert!((s.offset_power - 14.5).abs() < 0.1, "{}", s.offset_power);
        let total: f64 = s.bands.iter().map(|b| b.2).sum();
        assert!((total - 1.0 / 12.0).abs() < 0.01, "{total}");
        for b in &s.bands {
            assert!((b.2 / total - 0.25).abs() < 0.08, "{:?}", s.bands);
        }
        assert!(s.lag1.abs() < 0.1);
    }
}
