//! Plausible hand motion and identity for the synthetic 4D data set.
//!
//! Motion is a random program of gestures (open, fist, point, counting 2–4, pinch/OK, grasp,
//! thumbs-up, rock) held for 0.2–1.0 s and blended with eased transitions of 0.15–0.6 s, so the
//! speed varies; fingers carry a small tremor; the ring finger partly follows the middle one and
//! the pinky the ring (finger coupling); the DIP flexes with the PIP. Joint angles stay within the
//! limits of real hands (MCP ≤ 90°, PIP ≤ 105°, DIP ≤ 70°, small abduction). The wrist waves and
//! drifts in front of the camera with a random orientation within a cone facing it.
//!
//! Identity: global hand scale 0.85–1.15, per-bone length ±8 %, per-finger thickness ±15 %.

use crate::skeleton::{bone_frames, flexion_axis, parent_bone, Joints, NUM_BONES};
use glam::{Mat3, Quat, Vec3};
use std::f32::consts::{PI, TAU};

const GESTURES: [[f32; 5]; 10] = [
    [0.0, 0.0, 0.0, 0.0, 0.0],  // open
    [0.8, 1.0, 1.0, 1.0, 1.0],  // fist
    [0.8, 0.0, 1.0, 1.0, 1.0],  // point
    [0.8, 0.0, 0.0, 1.0, 1.0],  // two
    [0.8, 0.0, 0.0, 0.0, 1.0],  // three
    [0.9, 0.0, 0.0, 0.0, 0.0],  // four
    [0.6, 0.55, 0.1, 0.0, 0.0], // pinch / OK
    [0.5, 0.5, 0.5, 0.5, 0.5],  // grasp
    [0.0, 1.0, 1.0, 1.0, 1.0],  // thumbs up
    [0.8, 0.0, 1.0, 1.0, 0.0],  // rock
];

/// Per-hand identity: how this hand differs from the template.
#[derive(Clone, Debug, PartialEq)]
pub struct Identity {
    /// Global scale.
    pub scale: f32,
    /// Length factor per bone.
    pub bone_length: [f32; NUM_BONES],
    /// Thickness factor per finger (thumb … pinky), applied across the bone axis.
    pub thickness: [f32; 5],
}

impl Identity {
    /// The template's own identity.
    #[must_use]
    pub fn template() -> Self {
        Identity { scale: 1.0, bone_length: [1.0; NUM_BONES], thickness: [1.0; 5] }
    }

    /// A random identity.
    pub fn random(rng: &mut fastrand::Rng) -> Self {
        Identity {
            scale: 0.85 + 0.3 * rng.f32(),
            bone_length: std::array::from_fn(|_| 0.92 + 0.16 * rng.f32()),
            thickness: std::array::from_fn(|_| 0.85 + 0.3 * rng.f32()),
        }
    }

    /// Finger (0 thumb … 4 pinky) of a bone.
    #[must_use]
    pub fn finger_of(bone: usize) -> usize {
        bone / 4
    }
}

struct Key {
    t: f32,
    curls: [f32; 5],
    spread: f32,
}

/// One hand's motion over a clip.
pub struct HandMotion {
    keys: Vec<Key>,
    tremor: [(f32, f32); 5],
    orient: Quat,
    wave: (f32, f32, f32),
    base: Vec3,
    drift: [(f32, f32, f32); 3],
}

fn ease(x: f32) -> f32 {
    0.5 - 0.5 * (PI * x.clamp(0.0, 1.0)).cos()
}

impl HandMotion {
    /// A random motion program of `seconds`, placed at `base` (camera frame, metres).
    pub fn random(rng: &mut fastrand::Rng, seconds: f32, base: Vec3) -> Self {
        let mut keys = Vec::new();
        let mut t = -0.5;
        while t < seconds + 1.5 {
            let g = GESTURES[rng.usize(..GESTURES.len())];
            let curls = std::array::from_fn(|f| (g[f] + 0.15 * (rng.f32() - 0.5)).clamp(0.0, 1.0));
            keys.push(Key { t, curls, spread: rng.f32() });
            t += 0.2 + 0.8 * rng.f32(); // hold
            t += 0.15 + 0.45 * rng.f32(); // transition to the next key
        }
        let cone = |rng: &mut fastrand::Rng, a: f32| (rng.f32() - 0.5) * 2.0 * a;
        let orient = Quat::from_rotation_y(cone(rng, 1.0)) * Quat::from_rotation_x(cone(rng, 0.7)) * Quat::from_rotation_z(cone(rng, 0.8));
        HandMotion {
            keys,
            tremor: std::array::from_fn(|_| (2.0 + 4.0 * rng.f32(), TAU * rng.f32())),
            orient,
            wave: (0.1 + 0.35 * rng.f32(), 0.5 + 2.0 * rng.f32(), TAU * rng.f32()),
            base,
            drift: std::array::from_fn(|_| (0.01 + 0.04 * rng.f32(), 0.2 + 0.9 * rng.f32(), TAU * rng.f32())),
        }
    }

    fn gesture(&self, t: f32) -> ([f32; 5], f32) {
        let i = self.keys.partition_point(|k| k.t <= t).clamp(1, self.keys.len() - 1);
        let (a, b) = (&self.keys[i - 1], &self.keys[i]);
        // hold the earlier key for the first part of the gap, then ease to the next
        let gap = (b.t - a.t).max(1e-3);
        let x = ease(((t - a.t) / gap - 0.35) / 0.65);
        let mut curls = std::array::from_fn(|f| a.curls[f] + (b.curls[f] - a.curls[f]) * x);
        for (f, c) in curls.iter_mut().enumerate() {
            let (freq, ph) = self.tremor[f];
            *c = (*c + 0.02 * (TAU * freq * t + ph).sin()).clamp(0.0, 1.0);
        }
        // finger coupling
        curls[3] = 0.7 * curls[3] + 0.3 * curls[2];
        curls[4] = 0.7 * curls[4] + 0.3 * curls[3];
        (curls, a.spread + (b.spread - a.spread) * x)
    }

    /// Local bone rotations (about canonical axes) and flexion angles at time t.
    #[must_use]
    pub fn pose(&self, canonical: &Joints, frames: &[Mat3; NUM_BONES], t: f32) -> ([Quat; NUM_BONES], [f32; NUM_BONES]) {
        let (curls, spread) = self.gesture(t);
        let full = [[0.35, 0.5, 0.8], [1.45, 1.75, 1.15], [1.5, 1.8, 1.15], [1.5, 1.8, 1.15], [1.55, 1.8, 1.1]];
        let spread_max = [0.0, -0.2, 0.0, 0.15, 0.3];
        let mut local = [Quat::IDENTITY; NUM_BONES];
        let mut flex = [0.0f32; NUM_BONES];
        for f in 0..5 {
            let first = 1 + 4 * f;
            let fr = frames[first];
            let (lateral, sign) = flexion_axis(canonical, frames, f);
            for k in 0..3 {
                let b = first + k;
                let angle = full[f][k] * curls[f];
                flex[b] = angle;
                let mut q = Quat::from_axis_angle(lateral, sign * angle);
                if k == 0 {
                    q = Quat::from_axis_angle(fr.y_axis, spread_max[f] * spread * (1.0 - curls[f])) * q;
                }
                local[b] = q;
            }
        }
        (local, flex)
    }

    /// Global rotation of the palm and wrist position at time t.
    #[must_use]
    pub fn wrist(&self, t: f32) -> (Quat, Vec3) {
        let rest = Quat::from_rotation_y(-PI / 2.0);
        let (amp, freq, ph) = self.wave;
        let wave = Quat::from_rotation_z(amp * (freq * t + ph).sin());
        let d = |k: usize| self.drift[k].0 * (self.drift[k].1 * t + self.drift[k].2).sin();
        (wave * self.orient * rest, self.base + Vec3::new(d(0), d(1), d(2)))
    }

    /// Global bone rotations at time t.
    #[must_use]
    pub fn global_rotations(&self, canonical: &Joints, frames: &[Mat3; NUM_BONES], t: f32) -> ([Mat3; NUM_BONES], [f32; NUM_BONES], Vec3) {
        let (local, flex) = self.pose(canonical, frames, t);
        let (root, wrist) = self.wrist(t);
        let mut global = [Quat::IDENTITY; NUM_BONES];
        for b in 0..NUM_BONES {
            global[b] = match parent_bone(b) {
                None => root,
                Some(pb) => global[pb] * local[b],
            };
        }
        (global.map(Mat3::from_quat), flex, wrist)
    }
}

/// Bone frames of a canonical skeleton (panics only on a degenerate template, checked by tests).
#[must_use]
pub fn frames_of(canonical: &Joints) -> [Mat3; NUM_BONES] {
    bone_frames(canonical).expect("canonical skeletons are regular")
}
