//! Synthetic hand motion of the template: the demo's bundled clip and test data.
//!
//! A right hand is posed by forward kinematics from finger curls (flexion of MCP, PIP and DIP
//! about each finger's bending axis, with the DIP coupled to the PIP and the ring finger partly
//! following the middle one), a spread that closes as the fingers curl, thumb opposition, and a
//! waving, drifting wrist in front of the camera (camera frame: x right, y down, z forward).
//! The left hand is the mirror image of a right hand driven by its own phases. Observations add
//! estimator-like noise (per-joint jitter, a per-frame depth error, scores below 1). Everything
//! is deterministic from the seed.

use crate::joints_json::{HandObservation, JointSequence};
use crate::skeleton::{bone_frames, flexion_axis, parent_bone, transforms_from_rotations, Joints, NUM_BONES};
use crate::template::{HandTemplate, Handedness};
use glam::{Mat3, Quat, Vec3};
use std::f32::consts::{PI, TAU};

/// What to synthesise.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthOptions {
    /// Clip length in seconds.
    pub seconds: f64,
    /// Frames per second.
    pub fps: f64,
    /// Seed of every random choice.
    pub seed: u64,
    /// A left hand beside the right one.
    pub two_hands: bool,
    /// Add estimator-like noise to the observations.
    pub noise: bool,
    /// Per-joint jitter (standard deviation, metres).
    pub jitter: f32,
    /// Per-frame whole-hand depth error (standard deviation, metres).
    pub depth_error: f32,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions { seconds: 8.0, fps: 30.0, seed: 1, two_hands: false, noise: true, jitter: 0.0025, depth_error: 0.006 }
    }
}

/// A synthetic clip: what the estimator would report and the ground truth.
#[derive(Clone, Debug)]
pub struct Synthetic {
    /// Noisy per-frame joints.
    pub observed: JointSequence,
    /// Exact per-frame joints.
    pub truth: JointSequence,
}

struct Motion {
    rates: [f32; 5],
    phases: [f32; 5],
    wave: f32,
    base: Vec3,
}

impl Motion {
    fn new(rng: &mut fastrand::Rng) -> Self {
        let mut r = || rng.f32();
        Motion {
            rates: std::array::from_fn(|_| 0.25 + 0.35 * r()),
            phases: std::array::from_fn(|_| TAU * r()),
            wave: 0.8 + 0.8 * r(),
            base: Vec3::new(0.09, 0.07, 0.5),
        }
    }

    /// Curl in [0, 1] of finger f (0 thumb … 4 pinky) at time t.
    fn curl(&self, f: usize, t: f32) -> f32 {
        let warp = t + 0.3 * (0.4 * t).sin();
        let own = |f: usize| 0.5 - 0.5 * (TAU * self.rates[f] * warp + self.phases[f]).cos();
        match f {
            3 => 0.6 * own(3) + 0.4 * own(2),
            4 => 0.6 * own(4) + 0.4 * own(3),
            _ => own(f),
        }
    }
}

fn gauss(rng: &mut fastrand::Rng) -> f32 {
    let (u, v) = (rng.f32().max(1e-7), rng.f32());
    (-2.0 * u.ln()).sqrt() * (TAU * v).cos()
}

/// Poses the right template: returns its joints in the camera frame.
fn pose_right(canonical: &Joints, frames: &[Mat3; NUM_BONES], m: &Motion, t: f32) -> Joints {
    let c = canonical;
    let mut local = [Quat::IDENTITY; NUM_BONES];
    // flexion angles (rad) at full curl for the three bones of each finger
    let full = [[0.35, 0.5, 0.8], [1.35, 1.55, 1.05], [1.4, 1.6, 1.05], [1.4, 1.6, 1.05], [1.45, 1.6, 1.0]];
    let spread = [0.0, -0.14, 0.0, 0.1, 0.22];
    for f in 0..5 {
        let curl = m.curl(f, t);
        let first = 1 + 4 * f; // first bone with a parent bone in this chain
        let fr = frames[first];
        let (lateral, sign) = flexion_axis(c, frames, f);
        for k in 0..3 {
            let b = first + k;
            let mut q = Quat::from_axis_angle(lateral, sign * full[f][k] * curl);
            if k == 0 {
                q = Quat::from_axis_angle(fr.y_axis, spread[f] * (1.0 - curl)) * q;
            }
            local[b] = q;
        }
    }
    let rest = Quat::from_rotation_y(-PI / 2.0);
    let wave = Quat::from_rotation_z(0.35 * (m.wave * t).sin()) * Quat::from_rotation_x(0.2 * (0.6 * t).sin());
    let root = wave * rest;
    let mut global = [Quat::IDENTITY; NUM_BONES];
    for b in 0..NUM_BONES {
        global[b] = match parent_bone(b) {
            None => root,
            Some(pb) => global[pb] * local[b],
        };
    }
    let rot: [Mat3; NUM_BONES] = global.map(Mat3::from_quat);
    let drift = Vec3::new(0.03 * (0.7 * t).sin(), 0.02 * (0.9 * t + 1.0).sin(), 0.03 * (0.5 * t).sin());
    let tf = transforms_from_rotations(c, m.base + drift, &rot, 1.0);
    let mut j = *c;
    j[0] = m.base + drift;
    for b in 0..NUM_BONES {
        j[b + 1] = tf[b].transform_point(c[b + 1]);
    }
    j
}

/// Synthesises a clip.
#[must_use]
pub fn synthesize(o: &SynthOptions) -> Synthetic {
    let mut rng = fastrand::Rng::with_seed(o.seed);
    let tmpl = HandTemplate::builtin_right();
    let canonical = *tmpl.joints();
    let frames_c = bone_frames(&canonical).expect("the template skeleton is regular");
    let right = Motion::new(&mut rng);
    let left = Motion::new(&mut rng);
    let count = (o.seconds * o.fps).round().max(1.0) as usize + 1;
    let mut observed = Vec::with_capacity(count);
    let mut truth = Vec::with_capacity(count);
    for i in 0..count {
        let t = (i as f64 / o.fps) as f32;
        let mut hands = vec![(Handedness::Right, pose_right(&canonical, &frames_c, &right, t))];
        if o.two_hands {
            let j = pose_right(&canonical, &frames_c, &left, t).map(|p| Vec3::new(-p.x, p.y, p.z));
            hands.push((Handedness::Left, j));
        }
        let mut obs_f = Vec::new();
        let mut truth_f = Vec::new();
        for (side, joints) in hands {
            truth_f.push(HandObservation { handedness: side, score: 1.0, joints });
            let (mut noisy, mut score) = (joints, 1.0);
            if o.noise {
                let dz = o.depth_error * gauss(&mut rng);
                for p in &mut noisy {
                    *p += Vec3::new(gauss(&mut rng), gauss(&mut rng), gauss(&mut rng) * 1.5) * o.jitter + Vec3::Z * dz;
                }
                score = 0.85 + 0.15 * rng.f32();
            }
            obs_f.push(HandObservation { handedness: side, score, joints: noisy });
        }
        observed.push(obs_f);
        truth.push(truth_f);
    }
    Synthetic { observed: JointSequence { fps: o.fps, frames: observed }, truth: JointSequence { fps: o.fps, frames: truth } }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::{bone_child, bone_parent};

    crate::core_test!(synthetic_hands_keep_bone_lengths_and_are_deterministic, {
        let o = SynthOptions { seconds: 1.0, two_hands: true, ..SynthOptions::default() };
        let (a, b) = (synthesize(&o), synthesize(&o));
        assert_eq!(a.observed, b.observed);
        let c = *HandTemplate::builtin_right().joints();
        for frame in &a.truth.frames {
            assert_eq!(frame.len(), 2);
            for h in frame {
                for bone in 0..NUM_BONES {
                    let l0 = (c[bone_child(bone)] - c[bone_parent(bone)]).length();
                    let l1 = (h.joints[bone_child(bone)] - h.joints[bone_parent(bone)]).length();
                    assert!((l0 - l1).abs() < 1e-5);
                }
                assert!(h.joints.iter().all(|p| p.z > 0.3 && p.z < 0.7), "in front of the camera");
            }
        }
    });
}
