//! The joint flow: what refines a window's LPF Fourier coefficients of the 21 joints. Always
//! compiled: the interface the fit calls ([`WindowRefiner`]), a window's inputs ([`WindowData`],
//! [`window_data`]: the T samples, their weights and the LPF fit they refine) and the global
//! translation a refined window keeps ([`keep_fit_translation`]). The network itself,
//! `JointFlowNet` (`network.rs`), runs in tract and is compiled with feature `tract` only.
//!
//! The network refines the hand's articulation only: its change to the 21 joints' centroid
//! trajectory is taken back out, so the global translation (depth included) is the
//! translation-equivariant WLS fit's. The networks trained before 2026-12-17 kept their own
//! translation as an option; measured on the out-of-distribution suite and the real-pixel clips
//! (README, "Learned joint flow") it carried a depth prior from the training depths that moved
//! hands it was not trained on, and keeping only the fit's mean position with the network's
//! centroid motion lost too (real pixels 9.88 px against 7.88 px for the fit's whole centroid
//! trajectory, 10.31 px for the network's). `models/joint_flow/train.py` now scores the fit's
//! translation in training as here (`--translation fit`), so the network's own is not trained.

#[cfg(feature = "tract")]
mod network;
#[cfg(feature = "tract")]
pub use network::JointFlowNet;

use crate::error::Result;
use crate::flow::FitOptions;
use crate::fourier::{fit_wls, Basis, FourierFlow};
use crate::joints_json::HandObservation;
use crate::skeleton::NUM_JOINTS;

/// A learned refinement of a window's joint flow (the joint flow network).
pub trait WindowRefiner {
    /// Final joint coefficients from the window's samples, weights and LPF fit.
    fn refine(&self, samples: &[f32], weights: &[f32], init: &FourierFlow) -> Result<FourierFlow>;
}

/// What a learned joint-flow network needs for one window, and the LPF fit it refines.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowData {
    /// First frame (may be fractional for evenly spread windows).
    pub start: f64,
    /// Window length in frames.
    pub span: f64,
    /// `T × 21 × 3` joints at the window's T sample times (zeros where no hand).
    pub samples: Vec<f32>,
    /// `T` confidences (0 where no hand).
    pub weights: Vec<f32>,
    /// The LPF fit over every frame in the window.
    pub init: FourierFlow,
    /// Mean confidence over the window.
    pub score: f32,
}

/// The frames of `run` (sorted by frame, as the association makes runs) from `start` to
/// `start + span`, both ends included: two binary searches, so a window visits O(window) frames,
/// not O(run). What a window's LPF fit, its network inputs, its stride score
/// ([`crate::window_choice`]) and its translation use.
pub fn frames_inside<'r, 'o>(run: &'r [(usize, &'o HandObservation)], start: f64, span: f64) -> &'r [(usize, &'o HandObservation)] {
    let first = run.partition_point(|(f, _)| (*f as f64) < start - 1e-9);
    let end = run.partition_point(|(f, _)| (*f as f64) <= start + span + 1e-9);
    &run[first..end.max(first)]
}

/// A window's LPF least-squares inputs, from the frames of a run inside it ([`frames_inside`]):
/// each frame's position in the window (τ in [0, 1]), its weight (the observation's score, at least
/// 1e-3) and its 21 joints (x, y, z each, frame-major). What the window's fit ([`window_data`]),
/// its stride scores ([`crate::window_choice`]) and nothing else build, so they fit the same data.
pub struct WindowInput {
    /// τ of each frame.
    pub taus: Vec<f32>,
    /// Weight of each frame.
    pub weights: Vec<f32>,
    /// `frames × 21 × 3` joint coordinates.
    pub values: Vec<f32>,
}

impl WindowInput {
    /// The inputs of the frames of `run` from `start` to `start + span` (`span` > 0).
    #[must_use]
    pub fn of(run: &[(usize, &HandObservation)], start: f64, span: f64) -> Self {
        let inside = frames_inside(run, start, span);
        WindowInput {
            taus: inside.iter().map(|(f, _)| ((*f as f64 - start) / span) as f32).collect(),
            weights: inside.iter().map(|(_, h)| h.score.max(1e-3)).collect(),
            values: inside.iter().flat_map(|(_, h)| h.joints.iter().flat_map(|j| j.to_array())).collect(),
        }
    }

    /// The weighted least-squares fit of the inputs (`fit_wls` with the fit's ridge).
    pub fn fit(&self, basis: Basis, ridge: f64) -> Result<FourierFlow> {
        fit_wls(basis, &self.taus, &self.values, Some(&self.weights), NUM_JOINTS, ridge)
    }
}

/// Inputs of one window starting at frame `start` and `span` frames long, from the frames of a
/// run (frame index, observation). The LPF fit uses every frame inside; the T samples are the
/// frames nearest to `start + k·span/(T−1)`.
pub fn window_data(run: &[(usize, &HandObservation)], start: f64, span: f64, basis: Basis, opts: &FitOptions) -> Result<WindowData> {
    let input = WindowInput::of(run, start, span);
    let init = input.fit(basis, opts.ridge)?;
    let score = input.weights.iter().sum::<f32>() / (span as f32 + 1.0);
    let t = opts.window;
    let mut s17 = vec![0.0f32; t * NUM_JOINTS * 3];
    let mut w17 = vec![0.0f32; t];
    for k in 0..t {
        let want = (start + k as f64 * span / (t - 1) as f64).round() as usize;
        if let Ok(i) = run.binary_search_by_key(&want, |(f, _)| *f) {
            let h = run[i].1;
            w17[k] = h.score;
            for (j, p) in h.joints.iter().enumerate() {
                s17[(k * NUM_JOINTS + j) * 3..(k * NUM_JOINTS + j) * 3 + 3].copy_from_slice(&p.to_array());
            }
        }
    }
    Ok(WindowData { start, span, samples: s17, weights: w17, init, score })
}

/// Gives a network's output `coeffs` (the coefficients of `init`'s points, point-major, in
/// `init`'s basis) the global translation of `init`, the LPF fit the network refined: the
/// network's change to the joints' centroid (every coefficient, so the centroid's whole
/// trajectory) is removed; root-relative poses stay the network's.
pub fn keep_fit_translation(coeffs: &mut [f32], init: &FourierFlow) {
    keep_centroid(coeffs, init.coeffs(), init.basis().per_point());
}

/// Sets the centroid of the points `coeffs` (point-major) to `target` (one point's coefficients),
/// per coefficient, by the same shift for every point: relative positions stay.
pub fn set_centroid(coeffs: &mut [f32], target: &[f32]) {
    let per_point = target.len();
    let points = coeffs.len() / per_point.max(1);
    let shift: Vec<f32> = (0..per_point).map(|k| target[k] - (0..points).map(|p| coeffs[p * per_point + k]).sum::<f32>() / points as f32).collect();
    for (i, v) in coeffs.iter_mut().enumerate() {
        *v += shift[i % per_point];
    }
}

/// Removes from `out` its change to the points' centroid against `init`, per coefficient (both
/// point-major, `per_point` coefficients a point): the centroid trajectory becomes `init`'s.
fn keep_centroid(out: &mut [f32], init: &[f32], per_point: usize) {
    let points = out.len() / per_point;
    let shift: Vec<f32> = (0..per_point).map(|k| (0..points).map(|p| out[p * per_point + k] - init[p * per_point + k]).sum::<f32>() / points as f32).collect();
    for (i, v) in out.iter_mut().enumerate() {
        *v -= shift[i % per_point];
    }
}

#[cfg(test)]
mod tests {
    use super::keep_centroid;

    crate::core_test!(keep_centroid_restores_the_init_centroid_and_keeps_relative_coefficients, {
        let per_point = 5;
        let points = 4;
        let init: Vec<f32> = (0..points * per_point).map(|i| (i as f32 * 0.37).sin()).collect();
        let mut out: Vec<f32> = init.iter().enumerate().map(|(i, v)| v + 0.1 * (i as f32 * 1.3).cos() + 0.25).collect();
        let before = out.clone();
        keep_centroid(&mut out, &init, per_point);
        for k in 0..per_point {
            let c = |v: &[f32]| (0..points).map(|p| v[p * per_point + k]).sum::<f32>() / points as f32;
            assert!((c(&out) - c(&init)).abs() < 1e-6, "centroid coefficient {k}");
            for p in 1..points {
                let rel = |v: &[f32]| v[p * per_point + k] - v[k];
                assert!((rel(&out) - rel(&before)).abs() < 1e-6, "point {p} relative to point 0, coefficient {k}");
            }
        }
    });
}
