//! Linear blend skinning on the CPU: the reference that the GPU vertex shader must agree with.
//!
//! Like three.js's `SkinnedMesh.applyBoneTransform`, the blended matrix `Σ wᵢ Bᵢ` is applied to
//! the canonical vertex; normals use its linear part and are renormalised.

use crate::skeleton::{BoneTransform, NUM_BONES};
use crate::template::HandTemplate;
use glam::{Mat3, Vec3};

/// The blended transform of vertex `v`.
#[inline]
#[must_use]
pub fn blended(template: &HandTemplate, bones: &[BoneTransform; NUM_BONES], v: usize) -> BoneTransform {
    let (idx, w) = (template.bone_indices()[v], template.bone_weights()[v]);
    let mut linear = Mat3::ZERO;
    let mut translation = Vec3::ZERO;
    for k in 0..4 {
        if w[k] != 0.0 {
            let b = &bones[idx[k] as usize];
            linear += b.linear * w[k];
            translation += b.translation * w[k];
        }
    }
    BoneTransform { linear, translation }
}

/// Skinned positions (`3 × V` floats) and, if `normals` is given, unit normals (`3 × V`).
pub fn skin(template: &HandTemplate, bones: &[BoneTransform; NUM_BONES], positions: &mut [f32], normals: Option<&mut [f32]>) {
    skin_from(template, template.positions(), template.normals(), bones, positions, normals);
}

/// Like [`skin`] but from other canonical positions and normals with the template's weights
/// (a hand of another identity).
pub fn skin_from(
    template: &HandTemplate,
    canonical: &[[f32; 3]],
    canonical_normals: &[[f32; 3]],
    bones: &[BoneTransform; NUM_BONES],
    positions: &mut [f32],
    mut normals: Option<&mut [f32]>,
) {
    for v in 0..template.vertex_count() {
        let m = blended(template, bones, v);
        let p = m.transform_point(Vec3::from(canonical[v]));
        positions[3 * v..3 * v + 3].copy_from_slice(&p.to_array());
        if let Some(n) = normals.as_deref_mut() {
            let nn = (m.linear * Vec3::from(canonical_normals[v])).normalize_or_zero();
            n[3 * v..3 * v + 3].copy_from_slice(&nn.to_array());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::bone_transforms;
    use glam::Quat;

    crate::core_test!(skinned_canonical_mesh_equals_template, {
        let t = HandTemplate::builtin_right();
        let bones = bone_transforms(t.joints(), t.joints(), 1.0).unwrap();
        let mut p = vec![0.0; 3 * t.vertex_count()];
        let mut n = vec![0.0; 3 * t.vertex_count()];
        skin(&t, &bones, &mut p, Some(&mut n));
        for v in 0..t.vertex_count() {
            for d in 0..3 {
                assert!((p[3 * v + d] - t.positions()[v][d]).abs() < 1e-5);
            }
        }
    });

    crate::core_test!(rigid_motion_moves_mesh_rigidly, {
        let t = HandTemplate::builtin_right();
        let q = Quat::from_axis_angle(Vec3::new(0.3, 1.0, -0.2).normalize(), 1.1);
        let shift = Vec3::new(0.05, -0.02, 0.4);
        let posed = t.joints().map(|j| q * j + shift);
        let bones = bone_transforms(t.joints(), &posed, 1.0).unwrap();
        let mut p = vec![0.0; 3 * t.vertex_count()];
        skin(&t, &bones, &mut p, None);
        for v in 0..t.vertex_count() {
            let want = q * Vec3::from(t.positions()[v]) + shift;
            assert!((Vec3::from_slice(&p[3 * v..]) - want).length() < 1e-5);
        }
    });
}
