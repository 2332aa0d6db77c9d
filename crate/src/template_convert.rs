//! Conversion of the WebXR generic hand (glTF binary) into the template asset (native only).
//!
//! The WebXR hand has 25 joints (wrist; thumb metacarpal, phalanx-proximal, phalanx-distal, tip;
//! then metacarpal, phalanx-proximal, -intermediate, -distal, tip for each finger), all direct
//! children of the armature, so inverse bind matrices give their bind-pose positions. A WebXR
//! joint node skins the segment that starts at it (measured: the weighted centroid of its
//! vertices lies between it and its child), so each node's weights go to our bone that starts at
//! the same MediaPipe joint. The four finger metacarpal nodes have no MediaPipe landmark; they
//! skin the wrist → MCP palm bones. The wrist node skins the middle-finger palm bone (0 → 9).

use crate::error::{Error, Result};
use crate::skeleton::{Joints, NUM_BONES};
use crate::template::HandTemplate;
use glam::{Mat4, Vec3};

/// MediaPipe joint of each WebXR joint (`None` for the finger metacarpals).
const WEBXR_TO_MEDIAPIPE: [Option<usize>; 25] = crate::xr_joints::XR_TO_MEDIAPIPE;

/// Our bone (0..20) that each WebXR joint's skin weights go to.
const WEBXR_TO_BONE: [u8; 25] = [
    8, // wrist → palm bone 0→9
    1, 2, 3, 3, // thumb metacarpal → 1→2, proximal → 2→3, distal and tip → 3→4
    4, 5, 6, 7, 7, // index metacarpal → 0→5, proximal → 5→6, intermediate → 6→7, distal/tip → 7→8
    8, 9, 10, 11, 11, 12, 13, 14, 15, 15, 16, 17, 18, 19, 19,
];

/// Joints of the WebXR hand skin.
const WEBXR_JOINTS: usize = WEBXR_TO_MEDIAPIPE.len();

/// An accessor the glTF reader can read: it computes `count − 1` (an overflow panic in debug
/// builds) for an empty accessor or an empty sparse part.
fn readable<'a>(accessor: Option<gltf::Accessor<'a>>, what: &str) -> Result<gltf::Accessor<'a>> {
    let a = accessor.ok_or_else(|| Error::Template(format!("primitive has no {what}")))?;
    if a.count() == 0 || a.sparse().is_some_and(|s| s.count() == 0) {
        return Err(Error::Template(format!("the {what} accessor is empty (no vertices?)")));
    }
    Ok(a)
}

/// Reads a WebXR generic-hand `.glb` (right hand) and builds the template. Anything else (other
/// joints, another count of inverse bind matrices, empty accessors, indices past their arrays,
/// data outside the buffer, non-finite values) is an [`Error::Template`].
pub fn convert_webxr_hand(glb: &[u8]) -> Result<HandTemplate> {
    let g = gltf::Gltf::from_slice(glb).map_err(|e| Error::Template(format!("not a readable glb: {e}")))?;
    let blob = g.blob.as_deref().ok_or_else(|| Error::Template("glb has no binary chunk".into()))?;
    let skin = g.skins().next().ok_or_else(|| Error::Template("glb has no skin".into()))?;
    let names: Vec<String> = skin.joints().map(|n| n.name().unwrap_or("").to_string()).collect();
    if names.len() != WEBXR_JOINTS || names[0] != "wrist" || names[WEBXR_JOINTS - 1] != "pinky-finger-tip" {
        return Err(Error::Template(format!("expected the 25 WebXR hand joints, found {names:?}")));
    }
    let ibm_accessor = readable(skin.inverse_bind_matrices(), "inverse bind matrices")?;
    if ibm_accessor.count() != WEBXR_JOINTS {
        return Err(Error::Template(format!("{} inverse bind matrices for the {WEBXR_JOINTS} joints of the skin", ibm_accessor.count())));
    }
    let ibm: Vec<[[f32; 4]; 4]> = skin
        .reader(|_| Some(blob))
        .read_inverse_bind_matrices()
        .ok_or_else(|| Error::Template("the inverse bind matrices lie outside the buffer".into()))?
        .collect();
    if ibm.len() != WEBXR_JOINTS {
        return Err(Error::Template(format!("{} inverse bind matrices for the {WEBXR_JOINTS} joints of the skin", ibm.len())));
    }
    let mut joints: Joints = [Vec3::ZERO; 21];
    for (w, m) in ibm.iter().enumerate() {
        if let Some(mp) = WEBXR_TO_MEDIAPIPE[w] {
            joints[mp] = Mat4::from_cols_array_2d(m).inverse().w_axis.truncate();
        }
    }
    let mesh = g.meshes().next().ok_or_else(|| Error::Template("glb has no mesh".into()))?;
    let prim = mesh.primitives().next().ok_or_else(|| Error::Template("mesh has no primitive".into()))?;
    for (semantic, what) in [
        (gltf::Semantic::Positions, "POSITION"),
        (gltf::Semantic::Normals, "NORMAL"),
        (gltf::Semantic::TexCoords(0), "TEXCOORD_0"),
        (gltf::Semantic::Joints(0), "JOINTS_0"),
        (gltf::Semantic::Weights(0), "WEIGHTS_0"),
    ] {
        readable(prim.get(&semantic), what)?;
    }
    readable(prim.indices(), "indices")?;
    let r = prim.reader(|_| Some(blob));
    let missing = |what: &str| Error::Template(format!("primitive has no {what} (or its data lies outside the buffer)"));
    let positions: Vec<[f32; 3]> = r.read_positions().ok_or_else(|| missing("POSITION"))?.collect();
    let normals: Vec<[f32; 3]> = r.read_normals().ok_or_else(|| missing("NORMAL"))?.collect();
    let uvs: Vec<[f32; 2]> = r.read_tex_coords(0).ok_or_else(|| missing("TEXCOORD_0"))?.into_f32().collect();
    let wj: Vec<[u16; 4]> = r.read_joints(0).ok_or_else(|| missing("JOINTS_0"))?.into_u16().collect();
    let ww: Vec<[f32; 4]> = r.read_weights(0).ok_or_else(|| missing("WEIGHTS_0"))?.into_f32().collect();
    let idx: Vec<u32> = r.read_indices().ok_or_else(|| missing("indices"))?.into_u32().collect();
    if idx.len() % 3 != 0 {
        return Err(Error::Template("index count is not a multiple of 3".into()));
    }
    if wj.len() != positions.len() || ww.len() != positions.len() {
        return Err(Error::Template(format!(
            "{} vertices, {} JOINTS_0 and {} WEIGHTS_0: per-vertex arrays differ in length",
            positions.len(),
            wj.len(),
            ww.len()
        )));
    }
    let mut bone_indices = Vec::with_capacity(wj.len());
    let mut bone_weights = Vec::with_capacity(wj.len());
    for (v, (j, w)) in wj.iter().zip(&ww).enumerate() {
        let mut acc = [0.0f32; NUM_BONES];
        for k in 0..4 {
            let b =
                *WEBXR_TO_BONE.get(j[k] as usize).ok_or_else(|| Error::Template(format!("vertex {v}: joint index {} past the skin's {WEBXR_JOINTS}", j[k])))?;
            acc[b as usize] += w[k];
        }
        let mut order: Vec<usize> = (0..NUM_BONES).collect();
        order.sort_by(|&a, &b| acc[b].total_cmp(&acc[a]));
        let top: [usize; 4] = [order[0], order[1], order[2], order[3]];
        let sum: f32 = top.iter().map(|&b| acc[b]).sum();
        if !(sum.is_finite() && sum > 0.0) {
            return Err(Error::Template(format!("vertex {v} has skin weights {w:?}")));
        }
        bone_indices.push(top.map(|b| b as u8));
        bone_weights.push(top.map(|b| acc[b] / sum));
    }
    let triangles = idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    // the template's own checks: triangle indices within the vertices, finite values, sizes
    HandTemplate::from_parts(joints, positions, normals, uvs, bone_indices, bone_weights, triangles)
}

#[cfg(test)]
mod tests {
    use super::*;
    use gltf_json as json;
    use json::accessor::{ComponentType, GenericComponentType, Type};
    use json::validation::{Checked::Valid, USize64};
    use json::Index;
    use std::borrow::Cow;

    /// WebXR hand joint names, in skin order (the spec's, as the generic hand's skin lists them).
    const WEBXR_NAMES: [&str; 25] = crate::xr_joints::XR_JOINT_NAMES;

    /// What a minimal WebXR-like hand glb holds; tests break one part at a time.
    #[derive(Clone)]
    struct Parts {
        names: Vec<String>,
        ibm: Vec<[f32; 16]>,
        positions: Vec<[f32; 3]>,
        normals: Vec<[f32; 3]>,
        uvs: Vec<[f32; 2]>,
        joints: Vec<[u16; 4]>,
        weights: Vec<[f32; 4]>,
        indices: Vec<u32>,
    }

    impl Parts {
        /// 25 joints on the built-in template's joint positions, one triangle.
        fn valid() -> Self {
            let t = HandTemplate::builtin_ref(crate::template::Handedness::Right);
            let ibm = (0..25)
                .map(|w| {
                    let at = WEBXR_TO_MEDIAPIPE[w].or_else(|| WEBXR_TO_MEDIAPIPE[w + 1]).map_or(Vec3::ZERO, |mp| t.joints()[mp]);
                    Mat4::from_translation(at).inverse().to_cols_array()
                })
                .collect();
            Parts {
                names: WEBXR_NAMES.iter().map(|s| (*s).to_string()).collect(),
                ibm,
                positions: vec![[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.0, 0.01, 0.0]],
                normals: vec![[0.0, 0.0, 1.0]; 3],
                uvs: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
                joints: vec![[0, 6, 11, 0], [1, 2, 0, 0], [24, 0, 0, 0]],
                weights: vec![[0.5, 0.3, 0.2, 0.0], [0.9, 0.1, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]],
                indices: vec![0, 1, 2],
            }
        }

        fn glb(&self) -> Vec<u8> {
            let mut root = json::Root::default();
            let mut bin: Vec<u8> = Vec::new();
            let mut accessor = |root: &mut json::Root, bytes: &[u8], count: usize, component: ComponentType, ty: Type, bounds: Option<(Vec<f32>, Vec<f32>)>| {
                while bin.len() % 4 != 0 {
                    bin.push(0);
                }
                let view = root.push(json::buffer::View {
                    buffer: Index::new(0),
                    byte_length: USize64::from(bytes.len().max(4)),
                    byte_offset: Some(USize64::from(bin.len())),
                    byte_stride: None,
                    name: None,
                    target: None,
                    extensions: None,
                    extras: Default::default(),
                });
                // an empty view still gets 4 bytes (glTF views are never empty)
                bin.extend_from_slice(if bytes.is_empty() { &[0; 4] } else { bytes });
                root.push(json::Accessor {
                    buffer_view: Some(view),
                    byte_offset: None,
                    count: USize64::from(count),
                    component_type: Valid(GenericComponentType(component)),
                    extensions: None,
                    extras: Default::default(),
                    type_: Valid(ty),
                    min: bounds.as_ref().map(|b| json::Value::from(b.0.clone())),
                    max: bounds.map(|b| json::Value::from(b.1)),
                    name: None,
                    normalized: false,
                    sparse: None,
                })
            };
            let ibm = accessor(&mut root, bytemuck::cast_slice(&self.ibm), self.ibm.len(), ComponentType::F32, Type::Mat4, None);
            let mut attributes = std::collections::BTreeMap::new();
            // bounds of the positions (zeros when there are none, so that the JSON stays valid)
            let lo = (0..3).map(|k| self.positions.iter().map(|p| p[k]).reduce(f32::min).unwrap_or(0.0)).collect();
            let hi = (0..3).map(|k| self.positions.iter().map(|p| p[k]).reduce(f32::max).unwrap_or(0.0)).collect();
            let pos = accessor(&mut root, bytemuck::cast_slice(&self.positions), self.positions.len(), ComponentType::F32, Type::Vec3, Some((lo, hi)));
            attributes.insert(Valid(json::mesh::Semantic::Positions), pos);
            let nrm = accessor(&mut root, bytemuck::cast_slice(&self.normals), self.normals.len(), ComponentType::F32, Type::Vec3, None);
            attributes.insert(Valid(json::mesh::Semantic::Normals), nrm);
            let uv = accessor(&mut root, bytemuck::cast_slice(&self.uvs), self.uvs.len(), ComponentType::F32, Type::Vec2, None);
            attributes.insert(Valid(json::mesh::Semantic::TexCoords(0)), uv);
            let ji = accessor(&mut root, bytemuck::cast_slice(&self.joints), self.joints.len(), ComponentType::U16, Type::Vec4, None);
            attributes.insert(Valid(json::mesh::Semantic::Joints(0)), ji);
            let jw = accessor(&mut root, bytemuck::cast_slice(&self.weights), self.weights.len(), ComponentType::F32, Type::Vec4, None);
            attributes.insert(Valid(json::mesh::Semantic::Weights(0)), jw);
            let idx = accessor(&mut root, bytemuck::cast_slice(&self.indices), self.indices.len(), ComponentType::U32, Type::Scalar, None);
            let joints: Vec<Index<json::Node>> = self.names.iter().map(|n| root.push(json::Node { name: Some(n.clone()), ..Default::default() })).collect();
            let skin =
                root.push(json::Skin { extensions: None, extras: Default::default(), inverse_bind_matrices: Some(ibm), joints, name: None, skeleton: None });
            let mesh = root.push(json::Mesh {
                extensions: None,
                extras: Default::default(),
                name: None,
                primitives: vec![json::mesh::Primitive {
                    attributes,
                    extensions: None,
                    extras: Default::default(),
                    indices: Some(idx),
                    material: None,
                    mode: Valid(json::mesh::Mode::Triangles),
                    targets: None,
                }],
                weights: None,
            });
            root.push(json::Node { mesh: Some(mesh), skin: Some(skin), ..Default::default() });
            while bin.len() % 4 != 0 {
                bin.push(0);
            }
            root.push(json::Buffer { byte_length: USize64::from(bin.len()), name: None, uri: None, extensions: None, extras: Default::default() });
            let text = json::serialize::to_string(&root).unwrap();
            let length = (12 + 8 + text.len().next_multiple_of(4) + 8 + bin.len()) as u32;
            let glb = gltf::binary::Glb {
                header: gltf::binary::Header { magic: *b"glTF", version: 2, length },
                json: Cow::Owned(text.into_bytes()),
                bin: Some(Cow::Owned(bin)),
            };
            glb.to_vec().unwrap()
        }
    }

    #[test]
    fn a_minimal_webxr_hand_converts() {
        let t = convert_webxr_hand(&Parts::valid().glb()).unwrap();
        assert_eq!(t.vertex_count(), 3);
        let want = HandTemplate::builtin_ref(crate::template::Handedness::Right).joints();
        for (a, b) in t.joints().iter().zip(want) {
            assert!((*a - *b).length() < 1e-6, "{a} vs {b}");
        }
        // the wrist (WebXR 0) skins palm bone 8, the index proximal (6) bone 5, the middle proximal (11) bone 9
        assert_eq!(t.bone_indices()[0][..3], [8, 5, 9]);
    }

    // issue #16: a glb with more than 25 inverse bind matrices indexed the joint table past its
    // end (a panic); fewer left joints at the origin, a singular matrix gave NaN joints, an empty
    // accessor underflowed in the glTF reader. Each is now an Error::Template.
    #[test]
    fn broken_hands_are_template_errors() {
        type Edit = fn(&mut Parts);
        let cases: [(&str, Edit, &str); 12] = [
            ("26 inverse bind matrices", |p| p.ibm.push(Mat4::IDENTITY.to_cols_array()), "26 inverse bind matrices for the 25 joints"),
            ("40 inverse bind matrices", |p| p.ibm.extend(vec![Mat4::IDENTITY.to_cols_array(); 15]), "40 inverse bind matrices for the 25 joints"),
            (
                "24 inverse bind matrices",
                |p| {
                    p.ibm.pop();
                },
                "24 inverse bind matrices for the 25 joints",
            ),
            ("no inverse bind matrix", |p| p.ibm.clear(), "the inverse bind matrices accessor is empty"),
            ("a singular inverse bind matrix", |p| p.ibm[3] = [0.0; 16], "joint 3 is not finite"),
            ("26 joints", |p| p.names.push("extra".into()), "25 WebXR hand joints"),
            ("a joint index past the skin", |p| p.joints[1][2] = 25, "vertex 1: joint index 25 past the skin's 25"),
            ("a triangle past the vertices", |p| p.indices[2] = 3, "triangle 0 indexes past 3 vertices"),
            (
                "no vertex",
                |p| {
                    p.positions.clear();
                    p.normals.clear();
                    p.uvs.clear();
                    p.joints.clear();
                    p.weights.clear();
                    p.indices.clear();
                },
                "the POSITION accessor is empty",
            ),
            (
                "fewer weights than joints",
                |p| {
                    p.weights.pop();
                },
                "3 vertices, 3 JOINTS_0 and 2 WEIGHTS_0",
            ),
            ("a vertex without weight", |p| p.weights[2] = [0.0; 4], "vertex 2 has skin weights"),
            ("a NaN position", |p| p.positions[1][2] = f32::NAN, "position 1 is not finite"),
        ];
        for (what, edit, want) in cases {
            let mut p = Parts::valid();
            edit(&mut p);
            match convert_webxr_hand(&p.glb()) {
                Err(Error::Template(m)) => assert!(m.contains(want), "{what}: {m}"),
                other => panic!("{what}: {:?}", other.map(|t| t.vertex_count())),
            }
        }
    }
}
