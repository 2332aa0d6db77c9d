//! The 21-joint MediaPipe hand skeleton, its 20 bones and bone transforms from joints.
//!
//! Joint order (used everywhere in the product): 0 wrist; 1–4 thumb CMC, MCP, IP, TIP;
//! 5–8 index MCP, PIP, DIP, TIP; 9–12 middle; 13–16 ring; 17–20 pinky.
//! Bone `b` (0..20) is the segment from joint `PARENT[b+1]` to joint `b+1`.
//!
//! Bone rotations follow the spirit of HALO's conversion: every bone gets a local frame
//! (x along the bone, y from the palm-plane normal, z = x × y). Palm bones (wrist → thumb CMC and
//! the four wrist → MCP bones) take their normal from the palm triangles next to them; finger
//! bones inherit their parent's frame by parallel transport (the minimal rotation from the
//! parent's direction to theirs), so twist is fixed by the palm rather than left free. The
//! rotation of a bone is `R = F_posed · F_canonicalᵀ`.
//!
//! Translations are forward kinematics with the template's bone lengths times one hand scale:
//! observed bone lengths that differ from the template's never tear or stretch the mesh (that
//! difference is shape flow's job).

use crate::error::{Error, Result};
use glam::{Mat3, Mat4, Quat, Vec3};

/// Number of joints.
pub const NUM_JOINTS: usize = 21;
/// Number of bones.
pub const NUM_BONES: usize = 20;

/// Parent of each joint (the wrist is its own parent).
pub const PARENT: [usize; NUM_JOINTS] = [0, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19];

/// Joint names in MediaPipe order.
pub const JOINT_NAMES: [&str; NUM_JOINTS] = [
    "wrist",
    "thumb_cmc",
    "thumb_mcp",
    "thumb_ip",
    "thumb_tip",
    "index_mcp",
    "index_pip",
    "index_dip",
    "index_tip",
    "middle_mcp",
    "middle_pip",
    "middle_dip",
    "middle_tip",
    "ring_mcp",
    "ring_pip",
    "ring_dip",
    "ring_tip",
    "pinky_mcp",
    "pinky_pip",
    "pinky_dip",
    "pinky_tip",
];

/// The joint that bone `b` ends at.
#[must_use]
pub const fn bone_child(b: usize) -> usize {
    b + 1
}

/// The joint that bone `b` starts at.
#[must_use]
pub const fn bone_parent(b: usize) -> usize {
    PARENT[b + 1]
}

/// The bone that ends at `bone_parent(b)`, if any (palm bones have none).
#[must_use]
pub const fn parent_bone(b: usize) -> Option<usize> {
    let p = bone_parent(b);
    if p == 0 {
        None
    } else {
        Some(p - 1)
    }
}

/// Joint positions of one hand.
pub type Joints = [Vec3; NUM_JOINTS];

/// A similarity transform `x ↦ linear · x + translation` (rotation × uniform scale).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoneTransform {
    /// Rotation times the hand scale.
    pub linear: Mat3,
    /// Translation.
    pub translation: Vec3,
}

impl BoneTransform {
    /// The identity.
    pub const IDENTITY: Self = BoneTransform { linear: Mat3::IDENTITY, translation: Vec3::ZERO };

    /// Applies the transform to a point.
    #[inline]
    #[must_use]
    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        self.linear * p + self.translation
    }

    /// As a column-major 4×4 matrix (the GPU bone palette layout).
    #[must_use]
    pub fn to_mat4(&self) -> Mat4 {
        Mat4::from_cols(self.linear.x_axis.extend(0.0), self.linear.y_axis.extend(0.0), self.linear.z_axis.extend(0.0), self.translation.extend(1.0))
    }
}

fn unit(v: Vec3, what: impl FnOnce() -> String) -> Result<Vec3> {
    let len = v.length();
    if !(len.is_finite() && len > 1e-6) {
        return Err(Error::Degenerate(what()));
    }
    Ok(v / len)
}

/// Local frames (columns x = bone direction, y ≈ palm normal, z = x × y) of the 20 bones.
pub fn bone_frames(j: &Joints) -> Result<[Mat3; NUM_BONES]> {
    if let Some(i) = j.iter().position(|p| !p.is_finite()) {
        return Err(Error::input(format!("joint {i}"), "not a finite position"));
    }
    let dir = |b: usize| {
        unit(j[bone_child(b)] - j[bone_parent(b)], || format!("bone {b} ({} → {}) has zero length", JOINT_NAMES[bone_parent(b)], JOINT_NAMES[bone_child(b)]))
    };
    let tri = |a: usize, b: usize| (j[a] - j[0]).cross(j[b] - j[0]);
    let palm = [tri(5, 9), tri(9, 13), tri(13, 17)];
    let root_normal = |b: usize| -> Vec3 {
        match bone_child(b) {
            1 | 5 => palm[0],
            9 => palm[0].normalize_or_zero() + palm[1].normalize_or_zero(),
            13 => palm[1].normalize_or_zero() + palm[2].normalize_or_zero(),
            _ => palm[2],
        }
    };
    let palm_normal = unit(palm[0] + palm[1] + palm[2], || "the palm (wrist and MCP joints) is collapsed".into())?;
    let mut frames = [Mat3::IDENTITY; NUM_BONES];
    for b in 0..NUM_BONES {
        let d = dir(b)?;
        frames[b] = match parent_bone(b) {
            None => {
                let mut n = root_normal(b);
                let mut y = n - n.dot(d) * d;
                if y.length() < 1e-6 {
                    n = palm_normal;
                    y = n - n.dot(d) * d;
                }
                let y = unit(y, || format!("bone {b} is parallel to the palm normal"))?;
                Mat3::from_cols(d, y, d.cross(y))
            }
            Some(pb) => {
                let dp = frames[pb].x_axis;
                Mat3::from_quat(Quat::from_rotation_arc(dp, d)) * frames[pb]
            }
        };
    }
    Ok(frames)
}

/// One hand scale from posed and canonical joints: total bone length ratio.
#[must_use]
pub fn estimate_scale(canonical: &Joints, posed: &Joints) -> f32 {
    let len = |j: &Joints| -> f32 { (0..NUM_BONES).map(|b| (j[bone_child(b)] - j[bone_parent(b)]).length()).sum() };
    let (c, p) = (len(canonical), len(posed));
    if c > 0.0 && p.is_finite() && p > 0.0 {
        p / c
    } else {
        1.0
    }
}

/// Bone rotations taking the canonical pose to the posed one.
pub fn bone_rotations(canonical: &Joints, posed: &Joints) -> Result<[Mat3; NUM_BONES]> {
    let fc = bone_frames(canonical)?;
    let fp = bone_frames(posed)?;
    let mut r = [Mat3::IDENTITY; NUM_BONES];
    for b in 0..NUM_BONES {
        r[b] = fp[b] * fc[b].transpose();
    }
    Ok(r)
}

/// Bone transforms (canonical → posed): rotation from the frames, uniform `scale`, and forward
/// kinematics from the posed wrist with the template's bone lengths.
pub fn bone_transforms(canonical: &Joints, posed: &Joints, scale: f32) -> Result<[BoneTransform; NUM_BONES]> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::Argument(format!("hand scale must be positive, got {scale}")));
    }
    let rot = bone_rotations(canonical, posed)?;
    Ok(transforms_from_rotations(canonical, posed[0], &rot, scale))
}

/// Forward kinematics: transforms from bone rotations, with the wrist placed at `wrist`.
#[must_use]
pub fn transforms_from_rotations(canonical: &Joints, wrist: Vec3, rot: &[Mat3; NUM_BONES], scale: f32) -> [BoneTransform; NUM_BONES] {
    let mut placed = [Vec3::ZERO; NUM_JOINTS];
    placed[0] = wrist;
    let mut out = [BoneTransform::IDENTITY; NUM_BONES];
    for b in 0..NUM_BONES {
        let (p, c) = (bone_parent(b), bone_child(b));
        let linear = rot[b] * scale;
        out[b] = BoneTransform { linear, translation: placed[p] - linear * canonical[p] };
        placed[c] = placed[p] + linear * (canonical[c] - canonical[p]);
    }
    out
}

/// Joints reached by forward kinematics from bone transforms (where the mesh's joints are).
#[must_use]
pub fn joints_from_transforms(canonical: &Joints, t: &[BoneTransform; NUM_BONES]) -> Joints {
    let mut j = [Vec3::ZERO; NUM_JOINTS];
    j[0] = t[8].transform_point(canonical[0]);
    for b in 0..NUM_BONES {
        j[bone_child(b)] = t[b].transform_point(canonical[bone_child(b)]);
    }
    j
}

/// The flexion axis of finger `f` (0 thumb … 4 pinky) and the sign that makes a positive angle
/// curl the finger towards the palm: the lateral axis of its first jointed bone's frame, signed
/// by the palm side (the side the thumb tip lies on).
#[must_use]
pub fn flexion_axis(canonical: &Joints, frames: &[Mat3; NUM_BONES], f: usize) -> (Vec3, f32) {
    let n = frames[8].y_axis;
    let palm_side = if (canonical[4] - canonical[0]).dot(n) >= 0.0 { n } else { -n };
    let first = 1 + 4 * f;
    let lateral = frames[first].z_axis;
    let tip = canonical[4 + 4 * f] - canonical[first];
    (lateral, if lateral.cross(tip).dot(palm_side) >= 0.0 { 1.0 } else { -1.0 })
}

/// The joints of bone `b`'s subtree (the joints a rotation at its start moves).
#[must_use]
pub fn subtree_joints(b: usize) -> Vec<usize> {
    let mut out = vec![bone_child(b)];
    let mut i = 0;
    while i < out.len() {
        let j = out[i];
        out.extend((1..NUM_JOINTS).filter(|&k| PARENT[k] == j));
        i += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::template::HandTemplate;
    use crate::testing::SeededRng;

    fn mat_close(a: Mat3, b: Mat3, tol: f32) -> bool {
        (a - b).to_cols_array().iter().all(|x| x.abs() <= tol)
    }

    fn random_rotation(rng: &mut SeededRng) -> Quat {
        let axis = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)).normalize();
        Quat::from_axis_angle(axis, rng.range(-3.0, 3.0))
    }

    crate::core_test!(canonical_joints_give_identity_transforms, {
        let t = HandTemplate::builtin_right();
        let tf = bone_transforms(t.joints(), t.joints(), 1.0).unwrap();
        for b in 0..NUM_BONES {
            assert!(mat_close(tf[b].linear, Mat3::IDENTITY, 1e-5), "bone {b}: {:?}", tf[b]);
            assert!(tf[b].translation.length() < 1e-5, "bone {b}");
        }
    });

    crate::core_test!(rotated_bones_are_recovered, {
        // Property: pose the template by a random global rigid motion plus random flexions of
        // whole finger chains about their bending axis; the recovered bone rotations are those
        // rotations, and the FK joints hit the posed joints.
        let tmpl = HandTemplate::builtin_right();
        let c = *tmpl.joints();
        let mut rng = SeededRng::new(5);
        for _ in 0..25 {
            let g = random_rotation(&mut rng);
            let shift = Vec3::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2), rng.range(0.2, 0.6));
            let mut local = c;
            let mut expect = [Quat::IDENTITY; NUM_BONES];
            for b in (0..NUM_BONES).filter(|&b| parent_bone(b).is_some()) {
                if rng.range(0.0, 1.0) < 0.4 {
                    continue;
                }
                // bend the chain below bone b about the axis it and its parent span, taken
                // from the current (already bent) geometry
                let pb = parent_bone(b).unwrap();
                let dp = (local[bone_child(pb)] - local[bone_parent(pb)]).normalize();
                let d = (local[bone_child(b)] - local[bone_parent(b)]).normalize();
                let axis = dp.cross(d);
                let axis = if axis.length() > 1e-3 { axis.normalize() } else { d.any_orthonormal_vector() };
                let q = Quat::from_axis_angle(axis, rng.range(-0.8, 0.8));
                let pivot = local[bone_parent(b)];
                for j in subtree_joints(b) {
                    local[j] = pivot + q * (local[j] - pivot);
                    expect[j - 1] = q * expect[j - 1];
                }
            }
            let posed: Joints = std::array::from_fn(|j| g * local[j] + shift);
            let rot = bone_rotations(&c, &posed).unwrap();
            for b in 0..NUM_BONES {
                let want = Mat3::from_quat(g * expect[b]);
                assert!(mat_close(rot[b], want, 2e-4), "bone {b}: {:?} vs {:?}", rot[b], want);
            }
            let tf = bone_transforms(&c, &posed, 1.0).unwrap();
            let fk = joints_from_transforms(&c, &tf);
            for j in 0..NUM_JOINTS {
                assert!((fk[j] - posed[j]).length() < 1e-5, "joint {j}");
            }
        }
    });

    crate::core_test!(other_bone_lengths_keep_template_lengths, {
        let tmpl = HandTemplate::builtin_right();
        let c = *tmpl.joints();
        let mut posed = c;
        // a longer index finger and a shorter pinky: rotations stay identity, FK keeps lengths
        for j in 6..=8 {
            posed[j] = c[5] + (c[j] - c[5]) * 1.3;
        }
        for j in 18..=20 {
            posed[j] = c[17] + (c[j] - c[17]) * 0.8;
        }
        let tf = bone_transforms(&c, &posed, 1.0).unwrap();
        let fk = joints_from_transforms(&c, &tf);
        for b in 0..NUM_BONES {
            let l0 = (c[bone_child(b)] - c[bone_parent(b)]).length();
            let l1 = (fk[bone_child(b)] - fk[bone_parent(b)]).length();
            assert!((l0 - l1).abs() < 1e-5);
            assert!(tf[b].linear.is_finite());
        }
        assert!(estimate_scale(&c, &posed) > 1.0);
    });

    crate::core_test!(degenerate_input_is_an_error, {
        let tmpl = HandTemplate::builtin_right();
        let mut j = *tmpl.joints();
        j[6] = j[5];
        assert!(matches!(bone_frames(&j), Err(Error::Degenerate(_))));
        let mut j = *tmpl.joints();
        j[3].x = f32::NAN;
        assert!(matches!(bone_frames(&j), Err(Error::InvalidInput { .. })));
        assert!(bone_transforms(tmpl.joints(), tmpl.joints(), 0.0).is_err());
    });
}
