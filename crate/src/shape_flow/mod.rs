//! The shape flow: per template vertex, a Fourier displacement flow added to the pose flow after
//! skinning. Always compiled: the interface the fit calls ([`WindowShaper`]) and a window's inputs
//! in the right-hand frame ([`ShapeInputs`], with the per-vertex query features,
//! [`QUERY_FEATURES`]). The network itself, `ShapeFlowNet` (`network.rs`), runs in tract and is
//! compiled with feature `tract` only.

#[cfg(feature = "tract")]
mod network;
#[cfg(feature = "tract")]
pub use network::ShapeFlowNet;

use crate::error::{Error, Result};
use crate::fourier::FourierFlow;
use crate::skeleton::{bone_transforms, NUM_BONES, NUM_JOINTS};
use crate::skinning::skin;
use crate::template::{HandTemplate, Handedness};
use glam::Vec3;

/// Inputs of the shape flow network for one window: the pose flow of every template vertex at the
/// window's `T` sample times, in the *right-hand frame* (a left hand is mirrored in x, so that one
/// network serves both hands on the right template's vertices, which the left one mirrors index
/// for index).
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeInputs {
    /// Pose-flowed (skinned) vertex positions, `[T, V, 3]`, metres.
    pub posed: Vec<f32>,
    /// Their unit normals, `[T, V, 3]`.
    pub normals: Vec<f32>,
    /// The window's joint flow at the sample times, `[T, 21, 3]`.
    pub joints: Vec<f32>,
    /// The hand was a left one (mirrored into the right-hand frame).
    pub left: bool,
    /// Samples per window `T`.
    pub window: usize,
    /// Vertices `V`.
    pub vertices: usize,
}

impl ShapeInputs {
    /// Samples the pose flow of one window: joints at τ = k/(T−1), bone transforms with the
    /// track's hand `scale`, skinned `template` (of the hand's own side), mirrored for left hands.
    pub fn of_window(template: &HandTemplate, joints: &FourierFlow, scale: f32, window: usize) -> Result<Self> {
        if joints.points() != NUM_JOINTS || window < 2 {
            return Err(Error::Argument(format!("shape flow inputs need 21 joint flows and T ≥ 2, got {} and {window}", joints.points())));
        }
        let v = template.vertex_count();
        let left = template.side() == Handedness::Left;
        let (mut posed, mut normals, mut js) = (vec![0.0f32; window * v * 3], vec![0.0f32; window * v * 3], vec![0.0f32; window * NUM_JOINTS * 3]);
        for k in 0..window {
            let tau = k as f64 / (window - 1) as f64;
            let mut j = [Vec3::ZERO; NUM_JOINTS];
            for (i, p) in j.iter_mut().enumerate() {
                *p = Vec3::from(joints.position(i, tau));
            }
            let bones = bone_transforms(template.joints(), &j, scale)?;
            let (p, n) = (&mut posed[k * v * 3..(k + 1) * v * 3], &mut normals[k * v * 3..(k + 1) * v * 3]);
            skin(template, &bones, p, Some(n));
            for (i, q) in j.iter().enumerate() {
                js[(k * NUM_JOINTS + i) * 3..][..3].copy_from_slice(&q.to_array());
            }
        }
        if left {
            for xs in [&mut posed, &mut normals, &mut js] {
                xs.iter_mut().step_by(3).for_each(|x| *x = -*x);
            }
        }
        Ok(ShapeInputs { posed, normals, joints: js, left, window, vertices: v })
    }

    /// Features per query point of the shape flow network: the canonical (right-hand) template
    /// position and its dense skinning weights over the 20 bones, `[V, 3 + 20]`.
    #[must_use]
    pub fn query_descriptors(template: &HandTemplate) -> Vec<f32> {
        let mut out = vec![0.0f32; template.vertex_count() * QUERY_FEATURES];
        for (v, q) in out.chunks_exact_mut(QUERY_FEATURES).enumerate() {
            let p = template.positions()[v];
            let x = if template.side() == Handedness::Left { -p[0] } else { p[0] };
            q[..3].copy_from_slice(&[x, p[1], p[2]]);
            let (idx, w) = (template.bone_indices()[v], template.bone_weights()[v]);
            for k in 0..4 {
                q[3 + idx[k] as usize] += w[k];
            }
        }
        out
    }

    /// Displacement coefficients from the right-hand frame back to the hand's own (camera) frame.
    pub fn unmirror(&self, mut flow: FourierFlow) -> FourierFlow {
        if self.left {
            let per = flow.basis().per_coord();
            flow.coeffs_mut().chunks_exact_mut(3 * per).for_each(|c| c[..per].iter_mut().for_each(|x| *x = -*x));
        }
        flow
    }
}

/// Features per shape flow query point ([`ShapeInputs::query_descriptors`]).
pub const QUERY_FEATURES: usize = 3 + NUM_BONES;

/// A learned per-vertex displacement flow of a window (the shape flow network).
pub trait WindowShaper {
    /// Displacement coefficients, one Fourier flow per vertex in the right-hand frame (the caller
    /// mirrors them back with [`ShapeInputs::unmirror`]).
    fn shape(&self, inputs: &ShapeInputs) -> Result<FourierFlow>;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::{FitOptions, HandFlow};
    use crate::synth::{synthesize, SynthOptions};

    crate::core_test!(shape_inputs_are_the_pose_flow_in_the_right_hand_frame, {
        let clip = synthesize(&SynthOptions { seconds: 4.0, fps: 30.0, seed: 3, two_hands: true, noise: true, ..SynthOptions::default() }).observed;
        let flow = HandFlow::fit_lpf(&clip, &FitOptions::default()).unwrap();
        for (ti, tr) in flow.tracks.iter().enumerate() {
            let template = HandTemplate::builtin_ref(tr.handedness);
            let w = &tr.segments[0].windows[0];
            let inputs = ShapeInputs::of_window(template, &w.joints, tr.scale, flow.window).unwrap();
            assert_eq!(inputs.left, tr.handedness == Handedness::Left);
            let v = template.vertex_count();
            // the sample at k = 8 is the window's own pose flow at τ = ½ (a single window there)
            let t = w.t0 + 0.5 * w.span;
            let hand = flow.sample_track(ti, t).unwrap();
            assert_eq!(hand.blend.weights[0], 1.0, "one window at the centre of the first");
            let mut mesh = vec![0.0; 3 * v];
            flow.mesh(template, &hand, &mut mesh, None).unwrap();
            let sign = if inputs.left { -1.0 } else { 1.0 };
            let posed = &inputs.posed[8 * v * 3..9 * v * 3];
            for (a, b) in posed.chunks_exact(3).zip(mesh.chunks_exact(3)) {
                assert!((a[0] * sign - b[0]).abs() < 1e-5 && (a[1] - b[1]).abs() < 1e-5 && (a[2] - b[2]).abs() < 1e-5);
            }
            assert_eq!(ShapeInputs::query_descriptors(template).len(), v * QUERY_FEATURES);
        }
    });
}
