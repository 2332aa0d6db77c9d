//! A synthetic hand of some identity, posed at time t: ground-truth joints and vertices.
//!
//! The identity's canonical joints come from forward kinematics of the template's bone vectors
//! scaled per bone and globally; its canonical mesh is the template deformed by per-bone
//! transforms that scale along the bone (length) and across it (thickness), blended by the
//! template's skin weights. Posed vertices add a pose-dependent bulge along the normal that grows
//! with the square of each bone's flexion (knuckles, palm creases): plain LBS of the template
//! reproduces neither the identity nor this, which is what shape flow has to learn.

use super::motion::{frames_of, HandMotion, Identity};
use crate::skeleton::{bone_child, bone_parent, transforms_from_rotations, BoneTransform, Joints, NUM_BONES};
use crate::skinning::skin_from;
use crate::template::{HandTemplate, Handedness};
use glam::{Mat3, Vec3};

/// Bulge per rad² of flexion, metres.
pub const BULGE: f32 = 0.0025;

/// A hand of one identity.
pub struct SyntheticHand {
    template: &'static HandTemplate,
    side: Handedness,
    joints: Joints,
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    frames: [Mat3; NUM_BONES],
}

/// Ground truth of one hand at one time (camera frame, metres; left hands already mirrored).
pub struct PosedHand {
    /// Which hand.
    pub side: Handedness,
    /// 21 joints.
    pub joints: Joints,
    /// Vertex positions, `3 × V`.
    pub vertices: Vec<f32>,
    /// Unit vertex normals, `3 × V`.
    pub normals: Vec<f32>,
}

impl SyntheticHand {
    /// A right hand of this identity (left hands are mirrored at posing time).
    #[must_use]
    pub fn new(id: &Identity, side: Handedness) -> Self {
        let template = HandTemplate::builtin_ref(Handedness::Right);
        let c = template.joints();
        let mut joints = *c;
        let mut tf = [BoneTransform::IDENTITY; NUM_BONES];
        for b in 0..NUM_BONES {
            let (p, ch) = (bone_parent(b), bone_child(b));
            let v = c[ch] - c[p];
            let d = v.normalize();
            let along = id.scale * id.bone_length[b];
            let across = id.scale * id.thickness[Identity::finger_of(b)];
            let outer = Mat3::from_cols(d * d.x, d * d.y, d * d.z);
            let m = outer * along + (Mat3::IDENTITY - outer) * across;
            joints[ch] = joints[p] + v * along;
            tf[b] = BoneTransform { linear: m, translation: joints[p] - m * c[p] };
        }
        let mut pos = vec![0.0f32; 3 * template.vertex_count()];
        let mut nrm = vec![0.0f32; 3 * template.vertex_count()];
        skin_from(template, template.positions(), template.normals(), &tf, &mut pos, Some(&mut nrm));
        let positions = pos.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let normals = nrm.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        SyntheticHand { template, side, frames: frames_of(&joints), joints, positions, normals }
    }

    /// Which hand.
    #[must_use]
    pub fn side(&self) -> Handedness {
        self.side
    }

    /// Posed at time t by `motion` (camera frame).
    #[must_use]
    pub fn pose(&self, motion: &HandMotion, t: f32) -> PosedHand {
        let (rot, flex, wrist) = motion.global_rotations(&self.joints, &self.frames, t);
        // a left hand is the mirror image of a right hand posed with the mirrored wrist
        let mirror = self.side == Handedness::Left;
        let wrist_r = if mirror { Vec3::new(-wrist.x, wrist.y, wrist.z) } else { wrist };
        let tf = transforms_from_rotations(&self.joints, wrist_r, &rot, 1.0);
        let v = self.template.vertex_count();
        let (mut vertices, mut normals) = (vec![0.0f32; 3 * v], vec![0.0f32; 3 * v]);
        skin_from(self.template, &self.positions, &self.normals, &tf, &mut vertices, Some(&mut normals));
        for i in 0..v {
            let (idx, w) = (self.template.bone_indices()[i], self.template.bone_weights()[i]);
            let bulge: f32 = (0..4).map(|k| w[k] * flex[idx[k] as usize].powi(2)).sum::<f32>() * BULGE;
            for d in 0..3 {
                vertices[3 * i + d] += bulge * normals[3 * i + d];
            }
        }
        let mut joints = self.joints;
        joints[0] = wrist_r;
        for b in 0..NUM_BONES {
            joints[bone_child(b)] = tf[b].transform_point(self.joints[bone_child(b)]);
        }
        if mirror {
            for p in joints.iter_mut() {
                p.x = -p.x;
            }
            for c in vertices.chunks_exact_mut(3).chain(normals.chunks_exact_mut(3)) {
                c[0] = -c[0];
            }
        }
        PosedHand { side: self.side, joints, vertices, normals }
    }
}
