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
const WEBXR_TO_MEDIAPIPE: [Option<usize>; 25] = [
    Some(0), Some(1), Some(2), Some(3), Some(4),
    None, Some(5), Some(6), Some(7), Some(8),
    None, Some(9), Some(10), Some(11), Some(12),
    None, Some(13), Some(14), Some(15), Some(16),
    None, Some(17), Some(18), Some(19), Some(20),
];

/// Our bone (0..20) that each WebXR joint's skin weights go to.
const WEBXR_TO_BONE: [u8; 25] = [
    8, // wrist → palm bone 0→9
    1, 2, 3, 3, // thumb metacarpal → 1→2, proximal → 2→3, distal and tip → 3→4
    4, 5, 6, 7, 7, // index metacarpal → 0→5, proximal → 5→6, intermediate → 6→7, distal/tip → 7→8
    8, 9, 10, 11, 11,
    12, 13, 14, 15, 15,
    16, 17, 18, 19, 19,
];

/// Reads a WebXR generic-hand `.glb` (right hand) and builds the template.
pub fn convert_webxr_hand(glb: &[u8]) -> Result<HandTemplate> {
    let g = gltf::Gltf::from_slice(glb).map_err(|e| Error::Template(format!("not a readable glb: {e}")))?;
    let blob = g.blob.as_deref().ok_or_else(|| Error::Template("glb has no binary chunk".into()))?;
    let skin = g.skins().next().ok_or_else(|| Error::Template("glb has no skin".into()))?;
    let names: Vec<String> = skin.joints().map(|n| n.name().unwrap_or("").to_string()).collect();
    if names.len() != 25 || names[0] != "wrist" || names[24] != "pinky-finger-tip" {
        return Err(Error::Template(format!("expected the 25 WebXR hand joints, found {names:?}")));
    }
    let ibm: Vec<[[f32; 4]; 4]> = skin
        .reader(|_| Some(blob))
        .read_inverse_bind_matrices()
        .ok_or_else(|| Error::Template("skin has no inverse bind matrices".into()))?
        .collect();
    let mut joints: Joints = [Vec3::ZERO; 21];
    for (w, m) in ibm.iter().enumerate() {
        if let Some(mp) = WEBXR_TO_MEDIAPIPE[w] {
            joints[mp] = Mat4::from_cols_array_2d(m).inverse().w_axis.truncate();
        }
    }
    let mesh = g.meshes().next().ok_or_else(|| Error::Template("glb has no mesh".into()))?;
    let prim = mesh.primitives().next().ok_or_else(|| Error::Template("mesh has no primitive".into()))?;
    let r = prim.reader(|_| Some(blob));
    let missing = |what: &str| Error::Template(format!("primitive has no {what}"));
    let positions: Vec<[f32; 3]> = r.read_positions().ok_or_else(|| missing("POSITION"))?.collect();
    let normals: Vec<[f32; 3]> = r.read_normals().ok_or_else(|| missing("NORMAL"))?.collect();
    let uvs: Vec<[f32; 2]> = r.read_tex_coords(0).ok_or_else(|| missing("TEXCOORD_0"))?.into_f32().collect();
    let wj: Vec<[u16; 4]> = r.read_joints(0).ok_or_else(|| missing("JOINTS_0"))?.into_u16().collect();
    let ww: Vec<[f32; 4]> = r.read_weights(0).ok_or_else(|| missing("WEIGHTS_0"))?.into_f32().collect();
    let idx: Vec<u32> = r.read_indices().ok_or_else(|| missing("indices"))?.into_u32().collect();
    if idx.len() % 3 != 0 {
        return Err(Error::Template("index count is not a multiple of 3".into()));
    }
    let mut bone_indices = Vec::with_capacity(wj.len());
    let mut bone_weights = Vec::with_capacity(wj.len());
    for (j, w) in wj.iter().zip(&ww) {
        let mut acc = [0.0f32; NUM_BONES];
        for k in 0..4 {
            let b = *WEBXR_TO_BONE.get(j[k] as usize).ok_or_else(|| Error::Template(format!("joint index {}", j[k])))?;
            acc[b as usize] += w[k];
        }
        let mut order: Vec<usize> = (0..NUM_BONES).collect();
        order.sort_by(|&a, &b| acc[b].total_cmp(&acc[a]));
        let top: [usize; 4] = [order[0], order[1], order[2], order[3]];
        let sum: f32 = top.iter().map(|&b| acc[b]).sum();
        bone_indices.push(top.map(|b| b as u8));
        bone_weights.push(top.map(|b| acc[b] / sum));
    }
    let triangles = idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    HandTemplate::from_parts(joints, positions, normals, uvs, bone_indices, bone_weights, triangles)
}
