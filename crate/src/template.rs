//! The canonical hand template: mesh, UVs, skin weights over the 20 bones, canonical joints.
//!
//! The asset `models/template/hand_template.fhft` is made from the MIT-licensed WebXR generic
//! hand by `models/template/convert.sh` (which runs `fhf convert-template`). Its binary layout,
//! all little-endian:
//!
//! ```text
//! 0   magic  b"FHFT"
//! 4   u32    version (1)
//! 8   u32    vertex count V
//! 12  u32    triangle count F
//! 16  f32    canonical joints      21 × 3
//!     f32    positions             V × 3   (metres, right hand)
//!     f32    normals               V × 3
//!     f32    uvs                   V × 2
//!     u8     bone indices          V × 4   (0..20)
//!     f32    bone weights          V × 4   (sum 1)
//!     u32    triangle indices      F × 3   (counter-clockwise)
//! ```
//!
//! Left hands are the right template mirrored in x (winding flipped), see [`HandTemplate::mirrored`].

use crate::error::{Error, Result};
use crate::skeleton::{Joints, NUM_BONES, NUM_JOINTS};
use glam::Vec3;

/// Magic bytes at the start of a template asset.
pub const MAGIC: &[u8; 4] = b"FHFT";
/// Template asset format version.
pub const VERSION: u32 = 1;

// Empty until `models/template/convert.sh` has made the asset (see build.rs).
static BUILTIN: &[u8] = include_bytes!(env!("FHF_TEMPLATE_PATH"));

/// Which hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Handedness {
    /// Left hand.
    Left,
    /// Right hand.
    Right,
}

impl Handedness {
    /// "left" or "right".
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Handedness::Left => "left",
            Handedness::Right => "right",
        }
    }
}

/// A skinned canonical hand mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct HandTemplate {
    side: Handedness,
    joints: Joints,
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    bone_indices: Vec<[u8; 4]>,
    bone_weights: Vec<[f32; 4]>,
    triangles: Vec<[u32; 3]>,
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| Error::Template(format!("truncated: {what} needs {n} bytes at offset {}, file has {}", self.at, self.bytes.len())))?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u32(&mut self, what: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    fn f32s<const K: usize>(&mut self, count: usize, what: &str) -> Result<Vec<[f32; K]>> {
        let n = count.checked_mul(K * 4).ok_or_else(|| Error::Template(format!("{what}: count overflows")))?;
        let raw = self.take(n, what)?;
        let v: Vec<[f32; K]> = raw.chunks_exact(4 * K).map(|c| std::array::from_fn(|k| f32::from_le_bytes(c[4 * k..4 * k + 4].try_into().unwrap()))).collect();
        if let Some(i) = v.iter().position(|a| a.iter().any(|x| !x.is_finite())) {
            return Err(Error::Template(format!("{what} {i} is not finite")));
        }
        Ok(v)
    }
}

impl HandTemplate {
    /// The template shipped in the crate (right hand).
    #[must_use]
    pub fn builtin_right() -> Self {
        Self::from_bytes(BUILTIN).expect("the shipped template asset is valid (run models/template/convert.sh if it is missing)")
    }

    /// The shipped template for either hand.
    #[must_use]
    pub fn builtin(side: Handedness) -> Self {
        Self::builtin_ref(side).clone()
    }

    /// The shipped template for either hand, parsed once and kept.
    #[must_use]
    pub fn builtin_ref(side: Handedness) -> &'static Self {
        static RIGHT: std::sync::OnceLock<HandTemplate> = std::sync::OnceLock::new();
        static LEFT: std::sync::OnceLock<HandTemplate> = std::sync::OnceLock::new();
        match side {
            Handedness::Right => RIGHT.get_or_init(Self::builtin_right),
            Handedness::Left => LEFT.get_or_init(|| Self::builtin_ref(Handedness::Right).mirrored()),
        }
    }

    /// Parses a template asset (right hand), checking every count, index and weight.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let mut r = Reader { bytes, at: 0 };
        if r.take(4, "magic")? != MAGIC {
            return Err(Error::Template("not a template asset (bad magic)".into()));
        }
        let version = r.u32("version")?;
        if version != VERSION {
            return Err(Error::Template(format!("version {version}, this build reads {VERSION}")));
        }
        let v = r.u32("vertex count")? as usize;
        let f = r.u32("triangle count")? as usize;
        if v == 0 || f == 0 || v > 1 << 20 || f > 1 << 21 {
            return Err(Error::Template(format!("implausible sizes: {v} vertices, {f} triangles")));
        }
        let joints_v = r.f32s::<3>(NUM_JOINTS, "joint")?;
        let positions = r.f32s::<3>(v, "position")?;
        let normals = r.f32s::<3>(v, "normal")?;
        let uvs = r.f32s::<2>(v, "uv")?;
        let bone_indices: Vec<[u8; 4]> = r.take(v * 4, "bone indices")?.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
        let mut bone_weights = r.f32s::<4>(v, "bone weight")?;
        let tri_raw = r.take(f.saturating_mul(12), "triangles")?;
        if r.at != bytes.len() {
            return Err(Error::Template(format!("{} trailing bytes", bytes.len() - r.at)));
        }
        let triangles: Vec<[u32; 3]> =
            tri_raw.chunks_exact(12).map(|c| std::array::from_fn(|k| u32::from_le_bytes(c[4 * k..4 * k + 4].try_into().unwrap()))).collect();
        if let Some(t) = triangles.iter().position(|t| t.iter().any(|&i| i as usize >= v)) {
            return Err(Error::Template(format!("triangle {t} indexes past {v} vertices")));
        }
        if let Some(i) = bone_indices.iter().position(|b| b.iter().any(|&k| k as usize >= NUM_BONES)) {
            return Err(Error::Template(format!("vertex {i} names a bone ≥ {NUM_BONES}")));
        }
        for (i, w) in bone_weights.iter_mut().enumerate() {
            let s: f32 = w.iter().sum();
            if w.iter().any(|&x| x < 0.0) || !(s > 0.5 && s < 1.5) {
                return Err(Error::Template(format!("vertex {i} has skin weights {w:?}")));
            }
            if (s - 1.0).abs() > 1e-5 {
                w.iter_mut().for_each(|x| *x /= s);
            }
        }
        let joints: Joints = std::array::from_fn(|k| Vec3::from(joints_v[k]));
        Ok(HandTemplate { side: Handedness::Right, joints, positions, normals, uvs, bone_indices, bone_weights, triangles })
    }

    /// Serialises to the asset layout (right hands only; the asset is always a right hand).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        if self.side != Handedness::Right {
            return Err(Error::Argument("the template asset stores a right hand".into()));
        }
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        for x in [VERSION, self.positions.len() as u32, self.triangles.len() as u32] {
            out.extend_from_slice(&x.to_le_bytes());
        }
        let mut put = |xs: &[f32]| xs.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
        put(bytemuck::cast_slice(&self.joints));
        put(bytemuck::cast_slice(&self.positions));
        put(bytemuck::cast_slice(&self.normals));
        put(bytemuck::cast_slice(&self.uvs));
        out.extend_from_slice(bytemuck::cast_slice(&self.bone_indices));
        let mut put = |xs: &[f32]| xs.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
        put(bytemuck::cast_slice(&self.bone_weights));
        for t in &self.triangles {
            for i in t {
                out.extend_from_slice(&i.to_le_bytes());
            }
        }
        Ok(out)
    }

    /// Builds a template from parts (used by the converter); validates like [`Self::from_bytes`].
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        joints: Joints,
        positions: Vec<[f32; 3]>,
        normals: Vec<[f32; 3]>,
        uvs: Vec<[f32; 2]>,
        bone_indices: Vec<[u8; 4]>,
        bone_weights: Vec<[f32; 4]>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<Self> {
        let n = positions.len();
        if normals.len() != n || uvs.len() != n || bone_indices.len() != n || bone_weights.len() != n {
            return Err(Error::Template("per-vertex arrays differ in length".into()));
        }
        let t = HandTemplate { side: Handedness::Right, joints, positions, normals, uvs, bone_indices, bone_weights, triangles };
        Self::from_bytes(&t.to_bytes()?)
    }

    /// The mirror image in x: a right template becomes a left one and vice versa.
    #[must_use]
    pub fn mirrored(&self) -> Self {
        let flip = |p: &[f32; 3]| [-p[0], p[1], p[2]];
        HandTemplate {
            side: match self.side {
                Handedness::Left => Handedness::Right,
                Handedness::Right => Handedness::Left,
            },
            joints: self.joints.map(|j| Vec3::new(-j.x, j.y, j.z)),
            positions: self.positions.iter().map(flip).collect(),
            normals: self.normals.iter().map(flip).collect(),
            uvs: self.uvs.clone(),
            bone_indices: self.bone_indices.clone(),
            bone_weights: self.bone_weights.clone(),
            triangles: self.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect(),
        }
    }

    /// Which hand this template is.
    #[must_use]
    pub fn side(&self) -> Handedness {
        self.side
    }
    /// Canonical joint positions.
    #[must_use]
    pub fn joints(&self) -> &Joints {
        &self.joints
    }
    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }
    /// Canonical vertex positions.
    #[must_use]
    pub fn positions(&self) -> &[[f32; 3]] {
        &self.positions
    }
    /// Canonical vertex normals.
    #[must_use]
    pub fn normals(&self) -> &[[f32; 3]] {
        &self.normals
    }
    /// Texture coordinates.
    #[must_use]
    pub fn uvs(&self) -> &[[f32; 2]] {
        &self.uvs
    }
    /// Up to four bones per vertex.
    #[must_use]
    pub fn bone_indices(&self) -> &[[u8; 4]] {
        &self.bone_indices
    }
    /// Their weights (sum 1).
    #[must_use]
    pub fn bone_weights(&self) -> &[[f32; 4]] {
        &self.bone_weights
    }
    /// Triangles, counter-clockwise seen from outside.
    #[must_use]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::core_test!(builtin_template_is_valid_and_round_trips, {
        let t = HandTemplate::builtin_right();
        assert_eq!(t.vertex_count(), 1360);
        assert_eq!(t.triangles().len(), 2314);
        assert!(HandTemplate::from_bytes(&t.to_bytes().unwrap()).unwrap() == t, "asset round trip");
        // the wrist is the lowest joint of the palm and fingers are about 18 cm long in total
        let len = (t.joints()[12] - t.joints()[0]).length();
        assert!(len > 0.12 && len < 0.25, "{len}");
    });

    crate::core_test!(corrupt_assets_are_typed_errors, {
        let good = HandTemplate::builtin_right().to_bytes().unwrap();
        for cut in [0, 3, 10, 100, good.len() - 1] {
            assert!(matches!(HandTemplate::from_bytes(&good[..cut]), Err(Error::Template(_))), "cut {cut}");
        }
        let mut bad = good.clone();
        bad[0] = b'X';
        assert!(HandTemplate::from_bytes(&bad).is_err());
        let mut bad = good.clone();
        let last = bad.len() - 4;
        bad[last..].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(HandTemplate::from_bytes(&bad), Err(Error::Template(_))));
        let mut bad = good;
        bad.push(0);
        assert!(HandTemplate::from_bytes(&bad).is_err());
    });

    crate::core_test!(mirror_is_an_involution, {
        let t = HandTemplate::builtin_right();
        let l = t.mirrored();
        assert_eq!(l.side(), Handedness::Left);
        assert!(l.mirrored() == t, "mirror twice");
    });
}
