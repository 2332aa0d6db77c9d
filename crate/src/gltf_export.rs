//! Export of a [`HandFlow`] as an animated, skinned glTF 2.0 binary (`.glb`), native only.
//!
//! Layout, per exported hand track (one left and/or one right hand):
//!
//! * **Mesh**: the template of that side ([`HandTemplate::builtin_ref`]): `POSITION`, `NORMAL`,
//!   `TEXCOORD_0`, `JOINTS_0` (u8) and `WEIGHTS_0` (f32) from the template's bone indices and
//!   weights, u16 (or u32) triangle indices, one shared "skin" material.
//! * **Skeleton**: a root node `<side>_hand` with one child node per bone (flat hierarchy,
//!   [`NUM_BONES`] nodes named `<side>_<start joint>-<end joint>`). A bone node's rest (bind)
//!   transform is the canonical bone frame `M_b` (x along the bone, origin at its start joint;
//!   [`bone_frames`]) and the skin's inverse bind matrix is `M_b⁻¹`. At time t the node is
//!   `B_b(t) · M_b`, `B_b` the flow's canonical → posed bone transform ([`HandFlow::bones`]), so
//!   `node · M_b⁻¹ = B_b(t)` and glTF skinning equals [`crate::skinning::skin`]. `B_b` is a
//!   similarity (rotation × the track's hand scale), so `B_b · M_b` splits exactly into
//!   translation, rotation and uniform scale; the split is checked (relative residual of the
//!   linear part ≤ [`MAX_SIMILARITY_RESIDUAL`], else [`Error::Export`]) and the worst residual
//!   is reported ([`Exported::max_similarity_residual`], ~1e-7 in practice).
//! * **Axes**: the flow lives in the camera frame (x right, y down, z forward, metres). The root
//!   node carries a static 180° rotation about x, i.e. `(x, y, z) ↦ (x, −y, −z)`, into glTF's
//!   y-up frame: a viewer camera at the origin looking down −z sees the hand as the source
//!   camera did (the same flip as the demo's camera overlay).
//! * **Animation**: one animation (`fhf`), sampled at `fps` over `[start_time, end_time]` of the
//!   flow ([`HandFlow::start_time`], [`HandFlow::end_time`]; the end time is always the last key).
//!   **glTF time 0 is the flow's `start_time`.** Per bone node translation, rotation and scale
//!   channels (LINEAR; rotations are kept in one hemisphere so slerp takes the short way). A
//!   hand is present at t where [`HandFlow::sample_track`] returns a sample (its segments plus
//!   the allowed extrapolation); elsewhere its root node's scale is 0 (a STEP channel, 1 or 0
//!   per key), which collapses the hand to a point, and its bones hold the nearest present pose.
//! * **Shape flow** (per-window per-vertex Fourier displacement, added *after* skinning in the
//!   camera frame by [`HandFlow::mesh`]): glTF applies morph targets *before* skinning, so a
//!   track whose windows carry `vertices` gets one morph target per morph frame (sampled at
//!   `morph_fps`, default `min(fps, 30)`), holding the displacement in bind space,
//!   `d_bind = (Σ wᵢ L_bᵢ)⁻¹ · d_camera` (the blended skin linear part at that vertex and time),
//!   and a weights channel that is one-hot at each morph frame and LINEAR between consecutive
//!   ones. The one-hot weights are a sparse accessor (O(frames), not O(frames²)). Tracks
//!   without shape flow get no morph targets.
//!
//! Accuracy (unit tests below: the GLB read back by the `gltf` crate and skinned by our own
//! evaluation of glTF's node, skin and morph rules, against [`HandFlow::mesh`] at every key):
//! ≤ 2.1e-7 m at animation keys, with or without shape flow as long as morph frames coincide
//! with keys. Between morph frames the displacement is interpolated linearly; with the tests'
//! random shape flow (±1 mm per coefficient, all harmonics) that costs up to 2.1e-4 m at
//! 30 morph fps (bones at 60) and 4.9e-4 m at 15 (bones at 30).
//!
//! Size: bones cost `frames × 20 × 10 × 4` bytes per hand (4 s at 60 fps: 193 kB per hand),
//! the mesh about 90 kB per hand, and morph targets `morph frames × vertices × 12` bytes per
//! hand (1360 vertices: 16 kB per morph frame, 2 MB per hand for 4 s at 30 morph fps). Viewers
//! upload every morph target, so long clips with shape flow want a lower `morph_fps`.
//!
//! Limits: the key and morph frame counts and an upper bound of the file size follow from the
//! flow's time span and the rates alone, and are checked before anything is sampled or allocated
//! (a small HandFlow JSON can name any time span): at most [`MAX_KEYS`] animation keys,
//! [`MAX_MORPH_FRAMES`] morph frames and [`MAX_GLB_BYTES`] bytes, else an [`Error::Export`] that
//! says which rate to lower, and to what.

use crate::error::{Error, Result};
use crate::flow::HandFlow;
use crate::skeleton::{bone_child, bone_frames, bone_parent, BoneTransform, JOINT_NAMES, NUM_BONES};
use crate::template::HandTemplate;
use glam::{Mat3, Quat, Vec3};
use gltf_json as json;
use json::accessor::{ComponentType, GenericComponentType, Type};
use json::animation::{Interpolation, Property};
use json::buffer::Target;
use json::mesh::Semantic;
use json::validation::{Checked::Valid, USize64};
use json::Index;
use std::borrow::Cow;
use std::collections::BTreeMap;

/// Default animation frame rate of [`ExportOptions`].
pub const DEFAULT_FPS: f64 = 60.0;
/// The default morph frame rate is `min(fps, DEFAULT_MAX_MORPH_FPS)`.
pub const DEFAULT_MAX_MORPH_FPS: f64 = 30.0;
/// Largest relative residual `|s·R − L| / s` accepted when a bone's linear part is split into
/// a rotation R and a uniform scale s.
pub const MAX_SIMILARITY_RESIDUAL: f32 = 1e-3;

/// Most animation keys an export writes, shared by every hand: 2¹⁹ = 524 288 (2 h 25 min at
/// 60 fps). Each key costs 812 bytes per hand and one sample of the flow.
pub const MAX_KEYS: usize = 1 << 19;
/// Most morph frames of a hand with shape flow: 4096 (2 min 16 s at the default 30 morph fps).
/// Each is a morph target that viewers upload (16 kB with the built-in template), and the one-hot
/// weights accessor holds `frames²` values: sparse in the file, but expanded by viewers (three.js:
/// 4096² floats = 64 MiB). Longer clips with shape flow want a lower `morph_fps`.
pub const MAX_MORPH_FRAMES: usize = 4096;
/// Largest `.glb` written, 512 MiB: the file is built in memory (and copied once into the
/// container), so the limit bounds the export's memory to about 1 GiB.
pub const MAX_GLB_BYTES: u64 = 512 << 20;

/// Camera frame (y down, z forward) → glTF (y up, −z forward): 180° about x.
const CAMERA_TO_GLTF: Quat = Quat::from_xyzw(1.0, 0.0, 0.0, 0.0);

/// What to export.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportOptions {
    /// Animation keys per second (bones, presence), in (0, 1000].
    pub fps: f64,
    /// Morph frames per second for shape flow, in (0, 1000]; `None`: `min(fps, 30)`.
    pub morph_fps: Option<f64>,
    /// Track indices to export; `None`: every track.
    pub tracks: Option<Vec<usize>>,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions { fps: DEFAULT_FPS, morph_fps: None, tracks: None }
    }
}

/// An exported file and what it holds.
#[derive(Clone, Debug)]
pub struct Exported {
    /// The `.glb` bytes.
    pub glb: Vec<u8>,
    /// Animation keys (shared by every hand).
    pub frames: usize,
    /// Morph targets of each exported hand (0 without shape flow).
    pub morph_targets: Vec<usize>,
    /// Worst relative residual of the TRS split of a bone's linear part.
    pub max_similarity_residual: f32,
}

/// Key times from `start` to `end` at `fps`, `end` always the last one.
fn time_grid(start: f64, end: f64, fps: f64) -> Vec<f64> {
    let n = ((end - start) * fps + 1e-6).floor().max(0.0) as usize;
    let mut t: Vec<f64> = (0..=n).map(|k| start + k as f64 / fps).collect();
    if end - t[n] > 1e-6 / fps {
        t.push(end);
    }
    t
}

/// The number of keys of [`time_grid`], in f64 (a huge span must not wrap a usize).
fn grid_len(start: f64, end: f64, fps: f64) -> f64 {
    let n = ((end - start) * fps + 1e-6).floor().max(0.0);
    n + if end - (start + n / fps) > 1e-6 / fps { 2.0 } else { 1.0 }
}

/// What an export will hold, computed from the time span before anything is built.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Plan {
    /// Animation keys (at most).
    keys: f64,
    /// Morph frames per hand with shape flow (at most).
    morph_frames: f64,
    /// Bytes of the `.glb` (an upper bound).
    bytes: f64,
}

impl Plan {
    /// The plan of `tracks` (whether each has shape flow) over `[start, end]`, or an
    /// [`Error::Export`] when it passes [`MAX_KEYS`], [`MAX_MORPH_FRAMES`] or [`MAX_GLB_BYTES`].
    fn new(start: f64, end: f64, fps: f64, morph_fps: f64, shape: &[bool]) -> Result<Plan> {
        let span = end - start;
        let keys = grid_len(start, end, fps);
        let morph_frames = if shape.iter().any(|&s| s) { grid_len(start, end, morph_fps) } else { 0.0 };
        let template = HandTemplate::builtin_ref(crate::template::Handedness::Right);
        let (v, tris) = (template.vertex_count() as f64, template.triangles().len() as f64);
        // JSON per accessor, view, sampler or node, generously (names included)
        let json = 600.0;
        let per_hand = |shape: bool| {
            let bones = keys * (NUM_BONES as f64 * 40.0 + 12.0) + (3.0 * NUM_BONES as f64 + 1.0) * 2.0 * json;
            let mesh = v * 52.0 + tris * 12.0 + NUM_BONES as f64 * (64.0 + json) + 20.0 * json;
            let morphs = if shape { morph_frames * (v * 12.0 + 12.0 + 2.0 * json) + 4.0 * json } else { 0.0 };
            bones + mesh + morphs
        };
        let bytes = 4096.0 + keys * 4.0 + shape.iter().map(|&s| per_hand(s)).sum::<f64>();
        // the rate that keeps `limit` keys over the span (grid_len adds at most 2 to span × rate)
        let at_most = |limit: usize, rate: f64| {
            let r = ((limit as f64 - 2.0) / span.max(1e-9) * 0.999).min(rate);
            if r >= 0.01 {
                format!("{r:.3}")
            } else {
                format!("{r:.3e}")
            }
        };
        if keys > MAX_KEYS as f64 {
            return Err(Error::Export(format!(
                "{keys:.0} animation keys ({span:.1} s at {fps} fps) is over the limit of {MAX_KEYS}; lower fps to {} or less",
                at_most(MAX_KEYS, fps)
            )));
        }
        if morph_frames > MAX_MORPH_FRAMES as f64 {
            return Err(Error::Export(format!(
                "{morph_frames:.0} morph frames ({span:.1} s at {morph_fps} morph fps) is over the limit of {MAX_MORPH_FRAMES}; lower morph fps to {} or less",
                at_most(MAX_MORPH_FRAMES, morph_fps)
            )));
        }
        if bytes > MAX_GLB_BYTES as f64 {
            return Err(Error::Export(format!(
                "the file would be about {:.0} MB, over the limit of {} MB; lower fps or morph fps, or export one track",
                bytes / 1e6,
                MAX_GLB_BYTES / 1_000_000
            )));
        }
        Ok(Plan { keys, morph_frames, bytes })
    }
}

/// Splits a similarity into (uniform scale, rotation), with the relative residual of the split.
fn split_similarity(linear: Mat3) -> (f32, Quat, f32) {
    let s = linear.determinant().cbrt();
    if !(s.is_finite() && s > 0.0) {
        return (1.0, Quat::IDENTITY, f32::INFINITY);
    }
    let q = Quat::from_mat3(&(linear * (1.0 / s))).normalize();
    let back = Mat3::from_quat(q) * s;
    let residual = (back - linear).to_cols_array().iter().fold(0.0f32, |m, x| m.max(x.abs())) / s;
    (s, q, if residual.is_finite() { residual } else { f32::INFINITY })
}

/// A bone node's pose: translation, rotation, uniform scale.
#[derive(Clone, Copy)]
struct Trs {
    t: Vec3,
    r: Quat,
    s: f32,
}

/// The document and its binary chunk under construction.
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
}

impl Builder {
    fn view(&mut self, bytes: &[u8], target: Option<Target>) -> Index<json::buffer::View> {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn accessor(
        &mut self,
        bytes: &[u8],
        count: usize,
        component: ComponentType,
        ty: Type,
        target: Option<Target>,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
        name: Option<String>,
    ) -> Index<json::Accessor> {
        let view = self.view(bytes, target);
        let (min, max) = match bounds {
            Some((lo, hi)) => (Some(json::Value::from(lo)), Some(json::Value::from(hi))),
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(ty),
            min,
            max,
            name,
            normalized: false,
            sparse: None,
        })
    }

    /// f32 data of `width` components per element, with min/max when `bounds`.
    fn floats(&mut self, data: &[f32], ty: Type, width: usize, target: Option<Target>, bounds: bool, name: Option<String>) -> Index<json::Accessor> {
        let b = bounds.then(|| {
            let mut lo = vec![f32::INFINITY; width];
            let mut hi = vec![f32::NEG_INFINITY; width];
            for c in data.chunks_exact(width) {
                for k in 0..width {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            (lo, hi)
        });
        self.accessor(bytemuck::cast_slice(data), data.len() / width, ComponentType::F32, ty, target, b, name)
    }

    /// `m × m` one-hot weights (key k has weight 1 on target k) as a sparse accessor.
    fn one_hot(&mut self, m: usize) -> Result<Index<json::Accessor>> {
        let idx: Vec<u32> = (0..m)
            .map(|k| u32::try_from(k * (m + 1)).map_err(|_| Error::Export(format!("{m} morph frames is too many (at most 65535)"))))
            .collect::<Result<_>>()?;
        let ones = vec![1.0f32; m];
        let iv = self.view(bytemuck::cast_slice(&idx), None);
        let vv = self.view(bytemuck::cast_slice(&ones), None);
        Ok(self.root.push(json::Accessor {
            buffer_view: None,
            byte_offset: None,
            count: USize64::from(m * m),
            component_type: Valid(GenericComponentType(ComponentType::F32)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(Type::Scalar),
            min: None,
            max: None,
            name: Some("morph weights (one-hot per morph frame)".into()),
            normalized: false,
            sparse: Some(json::accessor::sparse::Sparse {
                count: USize64::from(m),
                indices: json::accessor::sparse::Indices {
                    buffer_view: iv,
                    byte_offset: USize64(0),
                    component_type: Valid(json::accessor::IndexComponentType(ComponentType::U32)),
                    extensions: None,
                    extras: Default::default(),
                },
                values: json::accessor::sparse::Values { buffer_view: vv, byte_offset: USize64(0), extensions: None, extras: Default::default() },
                extensions: None,
                extras: Default::default(),
            }),
        }))
    }

    fn sampler(
        &mut self,
        anim: &mut json::Animation,
        input: Index<json::Accessor>,
        output: Index<json::Accessor>,
        interp: Interpolation,
        node: Index<json::Node>,
        path: Property,
    ) {
        let sampler = Index::new(anim.samplers.len() as u32);
        anim.samplers.push(json::animation::Sampler { input, output, interpolation: Valid(interp), extensions: None, extras: Default::default() });
        anim.channels.push(json::animation::Channel {
            sampler,
            target: json::animation::Target { node, path: Valid(path), extensions: None, extras: Default::default() },
            extensions: None,
            extras: Default::default(),
        });
    }
}

fn extras(value: serde_json::Value) -> json::Extras {
    serde_json::value::to_raw_value(&value).ok()
}

/// Bone poses of `track` at `times` (`None` where the hand is absent), and the worst TRS residual.
fn bone_keys(flow: &HandFlow, track: usize, rest: &[BoneTransform; NUM_BONES], times: &[f64]) -> Result<(Vec<Option<[Trs; NUM_BONES]>>, f32)> {
    let mut worst = 0.0f32;
    let mut keys = Vec::with_capacity(times.len());
    for &t in times {
        let Some(hand) = flow.sample_track(track, t) else {
            keys.push(None);
            continue;
        };
        let bones = flow.bones(&hand)?;
        let mut pose = [Trs { t: Vec3::ZERO, r: Quat::IDENTITY, s: 1.0 }; NUM_BONES];
        for b in 0..NUM_BONES {
            let linear = bones[b].linear * rest[b].linear;
            let (s, r, residual) = split_similarity(linear);
            if residual > MAX_SIMILARITY_RESIDUAL {
                return Err(Error::Export(format!(
                    "track {track}, bone {b} at t = {t:.4} s: the bone transform is not a rotation × uniform scale (relative residual {residual:.2e})"
                )));
            }
            worst = worst.max(residual);
            pose[b] = Trs { t: bones[b].transform_point(rest[b].translation), r, s };
        }
        keys.push(Some(pose));
    }
    Ok((keys, worst))
}

/// Bind-space morph displacements (`3 × V` floats) of `track` at each of `times` (zeros where
/// the hand is absent).
fn morph_keys(flow: &HandFlow, track: usize, template: &HandTemplate, times: &[f64]) -> Result<Vec<Vec<f32>>> {
    let v = template.vertex_count();
    let mut out = Vec::with_capacity(times.len());
    for &t in times {
        let mut d = vec![0.0f32; 3 * v];
        if let Some(hand) = flow.sample_track(track, t) {
            flow.bind_displacements(template, &hand, &mut d).map_err(|e| Error::Export(format!("track {track}: {e}")))?;
        }
        out.push(d);
    }
    Ok(out)
}

/// Builds the `.glb` of `flow`'s hands, see the module doc for the layout.
pub fn export_glb(flow: &HandFlow, opts: &ExportOptions) -> Result<Exported> {
    let ok_rate = |r: f64| r.is_finite() && r > 0.0 && r <= 1000.0;
    if !ok_rate(opts.fps) {
        return Err(Error::Argument(format!("fps must be in (0, 1000], got {}", opts.fps)));
    }
    let morph_fps = opts.morph_fps.unwrap_or(opts.fps.min(DEFAULT_MAX_MORPH_FPS));
    if !ok_rate(morph_fps) {
        return Err(Error::Argument(format!("morph fps must be in (0, 1000], got {morph_fps}")));
    }
    let tracks: Vec<usize> = opts.tracks.clone().unwrap_or_else(|| (0..flow.tracks.len()).collect());
    if tracks.is_empty() {
        return Err(Error::Argument("no track to export".into()));
    }
    if let Some(&bad) = tracks.iter().find(|&&i| i >= flow.tracks.len()) {
        return Err(Error::Argument(format!("track {bad} does not exist (the flow has {} track(s))", flow.tracks.len())));
    }
    let (start, end) = (flow.start_time(), flow.end_time());
    if !(start.is_finite() && end.is_finite() && end >= start) {
        return Err(Error::Argument("the flow has no segment to export".into()));
    }
    // counts and bytes from the flow's time span alone, refused before anything is allocated
    let shape: Vec<bool> = tracks.iter().map(|&i| has_shape_flow(flow, i)).collect();
    let plan = Plan::new(start, end, opts.fps, morph_fps, &shape)?;
    let times = time_grid(start, end, opts.fps);
    let rel: Vec<f32> = times.iter().map(|t| (t - start) as f32).collect();
    let mut b = Builder { root: json::Root::default(), bin: Vec::new() };
    b.root.asset.generator = Some(format!("fourier-hand-flow {} (fhf export)", env!("CARGO_PKG_VERSION")));
    let material = b.root.push(json::Material {
        name: Some("skin".into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([0.87, 0.67, 0.56, 1.0]),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.6),
            ..Default::default()
        },
        ..Default::default()
    });
    let time_acc = b.floats(&rel, Type::Scalar, 1, None, true, Some("time (s after the flow's start_time)".into()));
    let mut anim = json::Animation { extensions: None, extras: Default::default(), channels: Vec::new(), name: Some("fhf".into()), samplers: Vec::new() };
    let mut scene_nodes = Vec::new();
    let mut morph_counts = Vec::new();
    let mut worst = 0.0f32;
    for &ti in &tracks {
        let side = flow.tracks[ti].handedness;
        let name = side.as_str();
        let template = HandTemplate::builtin_ref(side);
        let frames = bone_frames(template.joints())?;
        let rest: [BoneTransform; NUM_BONES] = std::array::from_fn(|k| BoneTransform { linear: frames[k], translation: template.joints()[bone_parent(k)] });

        // skeleton: bone nodes at rest, under the root
        let mut joints = Vec::with_capacity(NUM_BONES);
        for (k, r) in rest.iter().enumerate() {
            joints.push(b.root.push(json::Node {
                name: Some(format!("{name}_{}-{}", JOINT_NAMES[bone_parent(k)], JOINT_NAMES[bone_child(k)])),
                translation: Some(r.translation.to_array()),
                rotation: Some(json::scene::UnitQuaternion(Quat::from_mat3(&r.linear).normalize().to_array())),
                ..Default::default()
            }));
        }
        let root = b.root.push(json::Node {
            name: Some(format!("{name}_hand")),
            rotation: Some(json::scene::UnitQuaternion(CAMERA_TO_GLTF.to_array())),
            children: Some(joints.clone()),
            ..Default::default()
        });
        // affine inverses with an exact (0, 0, 0, 1) last row, as the validator requires
        let ibm: Vec<f32> = rest
            .iter()
            .flat_map(|r| {
                let mut m = r.to_mat4().inverse();
                m.x_axis.w = 0.0;
                m.y_axis.w = 0.0;
                m.z_axis.w = 0.0;
                m.w_axis.w = 1.0;
                m.to_cols_array()
            })
            .collect();
        let ibm = b.floats(&ibm, Type::Mat4, 16, None, false, Some(format!("{name} inverse bind matrices")));
        let skin_i = b.root.push(json::Skin {
            extensions: None,
            extras: Default::default(),
            inverse_bind_matrices: Some(ibm),
            joints: joints.clone(),
            name: Some(format!("{name}_skin")),
            skeleton: Some(root),
        });

        // mesh
        let v = template.vertex_count();
        let mut attributes = BTreeMap::new();
        let pos: Vec<f32> = template.positions().iter().flatten().copied().collect();
        attributes.insert(Valid(Semantic::Positions), b.floats(&pos, Type::Vec3, 3, Some(Target::ArrayBuffer), true, None));
        let nrm: Vec<f32> = template.normals().iter().flat_map(|n| Vec3::from(*n).normalize_or(Vec3::Z).to_array()).collect();
        attributes.insert(Valid(Semantic::Normals), b.floats(&nrm, Type::Vec3, 3, Some(Target::ArrayBuffer), false, None));
        let uv: Vec<f32> = template.uvs().iter().flatten().copied().collect();
        attributes.insert(Valid(Semantic::TexCoords(0)), b.floats(&uv, Type::Vec2, 2, Some(Target::ArrayBuffer), false, None));
        let (ji, jw) = skin_attributes(template);
        let ja = b.accessor(&ji, v, ComponentType::U8, Type::Vec4, Some(Target::ArrayBuffer), None, None);
        attributes.insert(Valid(Semantic::Joints(0)), ja);
        attributes.insert(Valid(Semantic::Weights(0)), b.floats(&jw, Type::Vec4, 4, Some(Target::ArrayBuffer), false, None));
        let tri = template.triangles();
        let indices = if v <= usize::from(u16::MAX) {
            let ix: Vec<u16> = tri.iter().flatten().map(|&i| i as u16).collect();
            b.accessor(bytemuck::cast_slice(&ix), ix.len(), ComponentType::U16, Type::Scalar, Some(Target::ElementArrayBuffer), None, None)
        } else {
            let ix: Vec<u32> = tri.iter().flatten().copied().collect();
            b.accessor(bytemuck::cast_slice(&ix), ix.len(), ComponentType::U32, Type::Scalar, Some(Target::ElementArrayBuffer), None, None)
        };

        // shape flow → morph targets and their one-hot weights
        let mut targets = None;
        let mut weights_anim = None;
        if has_shape_flow(flow, ti) {
            let mtimes = time_grid(start, end, morph_fps);
            let disp = morph_keys(flow, ti, template, &mtimes)?;
            let mut t = Vec::with_capacity(disp.len());
            for (m, d) in disp.iter().enumerate() {
                let acc = b.floats(d, Type::Vec3, 3, Some(Target::ArrayBuffer), true, Some(format!("{name} shape flow at morph frame {m}")));
                t.push(json::mesh::MorphTarget { positions: Some(acc), normals: None, tangents: None });
            }
            let mrel: Vec<f32> = mtimes.iter().map(|x| (x - start) as f32).collect();
            let input = b.floats(&mrel, Type::Scalar, 1, None, true, Some(format!("{name} morph frame times")));
            weights_anim = Some((input, b.one_hot(mtimes.len())?));
            morph_counts.push(t.len());
            targets = Some(t);
        } else {
            morph_counts.push(0);
        }
        let mesh = b.root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some(format!("{name}_hand")),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets,
            }],
            weights: None,
        });
        let mesh_node = b.root.push(json::Node { name: Some(format!("{name}_hand_mesh")), mesh: Some(mesh), skin: Some(skin_i), ..Default::default() });
        scene_nodes.extend([mesh_node, root]);
        if let Some((input, output)) = weights_anim {
            b.sampler(&mut anim, input, output, Interpolation::Linear, mesh_node, Property::MorphTargetWeights);
        }

        // bone and presence channels
        let (keys, w) = bone_keys(flow, ti, &rest, &times)?;
        worst = worst.max(w);
        let fill = keys
            .iter()
            .flatten()
            .next()
            .copied()
            .unwrap_or_else(|| std::array::from_fn(|k| Trs { t: rest[k].translation, r: Quat::from_mat3(&rest[k].linear).normalize(), s: 1.0 }));
        let mut held = Vec::with_capacity(keys.len());
        let mut last = fill;
        for k in &keys {
            let mut pose = k.unwrap_or(last);
            for (p, l) in pose.iter_mut().zip(&last) {
                if p.r.dot(l.r) < 0.0 {
                    p.r = -p.r;
                }
            }
            held.push(pose);
            last = pose;
        }
        for (k, &node) in joints.iter().enumerate() {
            let label = |what: &str| Some(format!("{name} bone {k} {what}"));
            let tr: Vec<f32> = held.iter().flat_map(|p| p[k].t.to_array()).collect();
            let out = b.floats(&tr, Type::Vec3, 3, None, false, label("translation"));
            b.sampler(&mut anim, time_acc, out, Interpolation::Linear, node, Property::Translation);
            let rot: Vec<f32> = held.iter().flat_map(|p| p[k].r.to_array()).collect();
            let out = b.floats(&rot, Type::Vec4, 4, None, false, label("rotation"));
            b.sampler(&mut anim, time_acc, out, Interpolation::Linear, node, Property::Rotation);
            let sc: Vec<f32> = held.iter().flat_map(|p| [p[k].s; 3]).collect();
            let out = b.floats(&sc, Type::Vec3, 3, None, false, label("scale"));
            b.sampler(&mut anim, time_acc, out, Interpolation::Linear, node, Property::Scale);
        }
        let shown: Vec<f32> = keys.iter().flat_map(|k| [if k.is_some() { 1.0 } else { 0.0 }; 3]).collect();
        let out = b.floats(&shown, Type::Vec3, 3, None, false, Some(format!("{name} presence (root scale)")));
        b.sampler(&mut anim, time_acc, out, Interpolation::Step, root, Property::Scale);
    }
    b.root.push(anim);
    let scene = b.root.push(json::Scene {
        extensions: None,
        extras: extras(serde_json::json!({
            "fourier_hand_flow": {
                "time_origin": "glTF time 0 is the flow's start_time",
                "start_time": start, "end_time": end, "fps": opts.fps, "morph_fps": morph_fps,
                "method": flow.method.as_str(), "tracks": tracks,
                "axes": "camera frame (x right, y down, z forward) rotated 180° about x by each hand's root node",
            }
        })),
        name: Some("hands".into()),
        nodes: scene_nodes,
    });
    b.root.scene = Some(scene);
    while b.bin.len() % 4 != 0 {
        b.bin.push(0);
    }
    b.root.push(json::Buffer { byte_length: USize64::from(b.bin.len()), name: None, uri: None, extensions: None, extras: Default::default() });
    let text = json::serialize::to_string(&b.root).map_err(|e| Error::Export(format!("cannot serialise the glTF JSON: {e}")))?;
    let total = 12 + 8 + text.len().next_multiple_of(4) + 8 + b.bin.len();
    let length = u32::try_from(total).map_err(|_| Error::Export(format!("{total} bytes is over the 4 GB GLB limit; lower fps or morph fps")))?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header { magic: *b"glTF", version: 2, length },
        json: Cow::Owned(text.into_bytes()),
        bin: Some(Cow::Owned(b.bin)),
    };
    let glb = glb.to_vec().map_err(|e| Error::Export(format!("cannot write the GLB container: {e}")))?;
    debug_assert!(times.len() as f64 <= plan.keys && morph_counts.iter().all(|&m| m as f64 <= plan.morph_frames), "{plan:?}");
    debug_assert!(glb.len() as f64 <= plan.bytes, "{} bytes, planned {plan:?}", glb.len());
    Ok(Exported { glb, frames: times.len(), morph_targets: morph_counts, max_similarity_residual: worst })
}

/// Whether any window of `track` carries shape flow.
fn has_shape_flow(flow: &HandFlow, track: usize) -> bool {
    flow.tracks[track].segments.iter().flat_map(|s| &s.windows).any(|w| w.vertices.is_some())
}

/// `JOINTS_0` (u8 × 4) and `WEIGHTS_0` (f32 × 4) from the template: repeated bones merged,
/// unused slots pointing at bone 0 with weight 0, weights renormalised in f32.
fn skin_attributes(template: &HandTemplate) -> (Vec<u8>, Vec<f32>) {
    let mut ji = Vec::with_capacity(4 * template.vertex_count());
    let mut jw = Vec::with_capacity(4 * template.vertex_count());
    for (idx, w) in template.bone_indices().iter().zip(template.bone_weights()) {
        let (mut i4, mut w4) = ([0u8; 4], [0.0f32; 4]);
        let mut n = 0;
        for k in 0..4 {
            if w[k] <= 0.0 {
                continue;
            }
            match i4[..n].iter().position(|&j| j == idx[k]) {
                Some(p) => w4[p] += w[k],
                None => {
                    i4[n] = idx[k];
                    w4[n] = w[k];
                    n += 1;
                }
            }
        }
        let s: f32 = w4.iter().sum();
        w4.iter_mut().for_each(|x| *x /= s);
        ji.extend_from_slice(&i4);
        jw.extend_from_slice(&w4);
    }
    (ji, jw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::FitOptions;
    use crate::fourier::FourierFlow;
    use crate::synth::{synthesize, SynthOptions};
    use crate::testing::SeededRng;
    use glam::Mat4;
    use gltf::animation::util::ReadOutputs;

    /// A fitted two-hand flow, optionally with random shape flow (±`amp` m per coefficient).
    pub(crate) fn test_flow(seconds: f64, shape_amp: Option<f32>) -> HandFlow {
        let o = SynthOptions { seconds, fps: 30.0, seed: 4, two_hands: true, noise: true, ..SynthOptions::default() };
        let mut flow = HandFlow::fit_lpf(&synthesize(&o).observed, &FitOptions::default()).unwrap();
        if let Some(amp) = shape_amp {
            let mut rng = SeededRng::new(11);
            let basis = flow.basis;
            for w in flow.tracks.iter_mut().flat_map(|t| &mut t.segments).flat_map(|s| &mut s.windows) {
                let n = HandTemplate::builtin_ref(crate::template::Handedness::Right).vertex_count() * basis.per_point();
                w.vertices = Some(FourierFlow::from_coeffs(basis, (0..n).map(|_| rng.range(-amp, amp)).collect()).unwrap());
            }
        }
        flow
    }

    fn trs(t: [f32; 3], r: [f32; 4], s: [f32; 3]) -> Mat4 {
        Mat4::from_scale_rotation_translation(Vec3::from(s), Quat::from_array(r), Vec3::from(t))
    }

    /// Skins the exported GLB at every animation key with our own glTF evaluator (node TRS from
    /// the channels, joint matrices, morph targets with the weights channel interpolated) and
    /// returns the worst distance to `HandFlow::mesh` (in glTF axes), metres; also checks counts.
    fn max_error(flow: &HandFlow, e: &Exported) -> f32 {
        let g = gltf::Gltf::from_slice(&e.glb).expect("the gltf crate reads and validates the GLB");
        let blob = g.blob.as_deref().unwrap();
        let anim = g.animations().next().unwrap();
        // node → (translation, rotation, scale keys), mesh node → (times, weights)
        let mut tk: BTreeMap<usize, Vec<[f32; 3]>> = BTreeMap::new();
        let mut rk: BTreeMap<usize, Vec<[f32; 4]>> = BTreeMap::new();
        let mut sk: BTreeMap<usize, Vec<[f32; 3]>> = BTreeMap::new();
        let mut wk: BTreeMap<usize, (Vec<f32>, Vec<f32>)> = BTreeMap::new();
        let mut times = Vec::new();
        for ch in anim.channels() {
            let r = ch.reader(|_| Some(blob));
            let input: Vec<f32> = r.read_inputs().unwrap().collect();
            let node = ch.target().node().index();
            match r.read_outputs().unwrap() {
                ReadOutputs::Translations(o) => {
                    tk.insert(node, o.collect());
                }
                ReadOutputs::Rotations(o) => {
                    rk.insert(node, o.into_f32().collect());
                }
                ReadOutputs::Scales(o) => {
                    sk.insert(node, o.collect());
                }
                ReadOutputs::MorphTargetWeights(o) => {
                    wk.insert(node, (input.clone(), o.into_f32().collect()));
                }
            }
            if ch.target().property() != gltf::animation::Property::MorphTargetWeights {
                times = input;
            }
        }
        assert_eq!(times.len(), e.frames);
        let mut worst = 0.0f32;
        let mut meshes = 0;
        for node in g.nodes().filter(|n| n.mesh().is_some()) {
            meshes += 1;
            let skin = node.skin().unwrap();
            let joints: Vec<_> = skin.joints().collect();
            assert_eq!(joints.len(), NUM_BONES);
            let ibm: Vec<Mat4> = skin.reader(|_| Some(blob)).read_inverse_bind_matrices().unwrap().map(|m| Mat4::from_cols_array_2d(&m)).collect();
            let root = skin.skeleton().unwrap();
            let prim = node.mesh().unwrap().primitives().next().unwrap();
            let r = prim.reader(|_| Some(blob));
            let pos: Vec<Vec3> = r.read_positions().unwrap().map(Vec3::from).collect();
            let ji: Vec<[u16; 4]> = r.read_joints(0).unwrap().into_u16().collect();
            let jw: Vec<[f32; 4]> = r.read_weights(0).unwrap().into_f32().collect();
            let targets: Vec<Vec<Vec3>> = r.read_morph_targets().map(|(p, _, _)| p.unwrap().map(Vec3::from).collect()).collect();
            let track = flow.tracks.iter().position(|t| node.name().unwrap().starts_with(t.handedness.as_str())).unwrap();
            let template = HandTemplate::builtin_ref(flow.tracks[track].handedness);
            assert_eq!(pos.len(), template.vertex_count());
            assert_eq!(prim.indices().unwrap().count(), 3 * template.triangles().len());
            let (rt, rr, _) = root.transform().decomposed();
            for (k, &tt) in times.iter().enumerate() {
                let t = flow.start_time() + f64::from(tt);
                let root_m = trs(rt, rr, sk[&root.index()][k]);
                let Some(hand) = flow.sample_track(track, t) else {
                    assert_eq!(sk[&root.index()][k], [0.0; 3], "hidden while absent");
                    continue;
                };
                assert_eq!(sk[&root.index()][k], [1.0; 3]);
                let jm: Vec<Mat4> =
                    joints.iter().zip(&ibm).map(|(j, inv)| root_m * trs(tk[&j.index()][k], rk[&j.index()][k], sk[&j.index()][k]) * *inv).collect();
                // morph weights at tt: linear between the keys around it
                let mut mw = vec![0.0f32; targets.len()];
                if let Some((mt, w)) = wk.get(&node.index()) {
                    let m = mt.len();
                    let i = mt.iter().rposition(|&x| x <= tt).unwrap_or(0);
                    let (j, f) = if i + 1 < m { (i + 1, ((tt - mt[i]) / (mt[i + 1] - mt[i])).clamp(0.0, 1.0)) } else { (i, 0.0) };
                    for (q, out) in mw.iter_mut().enumerate() {
                        *out = w[i * m + q] * (1.0 - f) + w[j * m + q] * f;
                    }
                }
                let mut want = vec![0.0f32; 3 * pos.len()];
                flow.mesh(template, &hand, &mut want, None).unwrap();
                for (v, p) in pos.iter().enumerate() {
                    let morphed = *p + targets.iter().zip(&mw).map(|(d, &w)| d[v] * w).sum::<Vec3>();
                    let m: Mat4 = (0..4).map(|q| jm[ji[v][q] as usize] * jw[v][q]).fold(Mat4::ZERO, |a, b| a + b);
                    let got = m.transform_point3(morphed);
                    let exp = CAMERA_TO_GLTF * Vec3::from_slice(&want[3 * v..]);
                    worst = worst.max((got - exp).length());
                }
            }
        }
        assert_eq!(meshes, e.morph_targets.len());
        worst
    }

    #[test]
    fn pose_flow_round_trips_through_gltf() {
        let flow = test_flow(2.0, None);
        let e = export_glb(&flow, &ExportOptions { fps: 30.0, ..ExportOptions::default() }).unwrap();
        assert_eq!(e.morph_targets, vec![0, 0]);
        let g = gltf::Gltf::from_slice(&e.glb).unwrap();
        assert_eq!(g.meshes().count(), 2);
        assert_eq!(g.skins().count(), 2);
        assert_eq!(g.nodes().count(), 2 * (NUM_BONES + 2));
        let anim = g.animations().next().unwrap();
        assert_eq!(anim.channels().count(), 2 * (3 * NUM_BONES + 1));
        let err = max_error(&flow, &e);
        eprintln!("pose flow: max position error {err:.2e} m, TRS residual {:.2e}, {} bytes", e.max_similarity_residual, e.glb.len());
        assert!(err <= 1e-4, "{err}");
        assert!(e.max_similarity_residual < 1e-5);
    }

    #[test]
    fn shape_flow_becomes_per_frame_morph_targets() {
        let flow = test_flow(2.0, Some(1e-3));
        let e = export_glb(&flow, &ExportOptions { fps: 30.0, morph_fps: Some(30.0), tracks: None }).unwrap();
        let frames = e.frames;
        assert_eq!(e.morph_targets, vec![frames, frames]);
        let g = gltf::Gltf::from_slice(&e.glb).unwrap();
        assert_eq!(g.animations().next().unwrap().channels().count(), 2 * (3 * NUM_BONES + 2));
        let err = max_error(&flow, &e);
        eprintln!("shape flow, morph frames = bone frames: max position error {err:.2e} m, {} bytes", e.glb.len());
        assert!(err <= 1e-4, "{err}");
        // fewer morph frames: the displacement is interpolated linearly in between
        let e = export_glb(&flow, &ExportOptions { fps: 30.0, morph_fps: Some(15.0), tracks: Some(vec![1]) }).unwrap();
        assert_eq!(e.morph_targets.len(), 1);
        let err = max_error(&flow, &e);
        eprintln!("shape flow at 15 morph fps, bones at 30 fps: max position error {err:.2e} m");
        assert!(err <= 1e-3, "{err}");
        let e = export_glb(&flow, &ExportOptions::default()).unwrap();
        assert_eq!(e.morph_targets, vec![e.frames / 2 + 1; 2]);
        let err = max_error(&flow, &e);
        eprintln!("shape flow, defaults (bones at 60 fps, morph frames at 30): max position error {err:.2e} m");
        assert!(err <= 5e-4, "{err}");
    }

    #[test]
    fn absent_hands_are_hidden() {
        let o = SynthOptions { seconds: 4.0, fps: 30.0, seed: 2, two_hands: true, noise: false, ..SynthOptions::default() };
        let mut clip = synthesize(&o).observed;
        for f in 40..80 {
            clip.frames[f].retain(|h| h.handedness != crate::template::Handedness::Left);
        }
        let flow = HandFlow::fit_lpf(&clip, &FitOptions::default()).unwrap();
        let e = export_glb(&flow, &ExportOptions::default()).unwrap();
        let g = gltf::Gltf::from_slice(&e.glb).unwrap();
        let blob = g.blob.as_deref().unwrap();
        let root = g.nodes().find(|n| n.name() == Some("left_hand")).unwrap().index();
        let ch = g.animations().next().unwrap().channels().find(|c| c.target().node().index() == root).unwrap();
        assert_eq!(ch.sampler().interpolation(), gltf::animation::Interpolation::Step);
        let ReadOutputs::Scales(s) = ch.reader(|_| Some(blob)).read_outputs().unwrap() else { panic!() };
        let hidden = s.filter(|s| s[0] == 0.0).count();
        assert!(hidden > 50, "{hidden} hidden keys of {}", e.frames); // ~0.83 s absent at 60 fps
        assert!(max_error(&flow, &e) <= 1e-4);
    }

    #[test]
    fn bad_options_are_typed_errors() {
        let flow = test_flow(1.0, None);
        for o in [
            ExportOptions { fps: 0.0, ..ExportOptions::default() },
            ExportOptions { fps: f64::NAN, ..ExportOptions::default() },
            ExportOptions { morph_fps: Some(-1.0), ..ExportOptions::default() },
            ExportOptions { tracks: Some(vec![7]), ..ExportOptions::default() },
            ExportOptions { tracks: Some(vec![]), ..ExportOptions::default() },
        ] {
            assert!(matches!(export_glb(&flow, &o), Err(Error::Argument(_))), "{o:?}");
        }
        let mut long = flow.clone();
        long.tracks[0].segments[0].t_end = 1e7;
        assert!(matches!(export_glb(&long, &ExportOptions { fps: 1000.0, ..ExportOptions::default() }), Err(Error::Export(_))));
        assert!(split_similarity(Mat3::from_diagonal(Vec3::new(1.0, 2.0, 1.0))).2 > 0.1);
        assert!(split_similarity(Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0))).2.is_infinite());
    }

    /// `flow` with every segment stretched to `span` seconds from its start (the windows stay: a
    /// small document over a long time, as a HandFlow JSON can be).
    fn stretched(flow: &HandFlow, span: f64) -> HandFlow {
        let mut long = flow.clone();
        for tr in &mut long.tracks {
            let s = tr.segments.last_mut().unwrap();
            s.t_end = s.t_start + span;
        }
        long
    }

    // issue #16: the only bound was the 4 GB GLB limit, estimated after the fact: a one-second
    // flow stretched over minutes built GBs of keys, or thousands of morph targets (up to 263 k
    // before the one-hot weights overflowed). Counts and bytes are now refused up front.
    #[test]
    fn long_time_spans_are_refused_before_anything_is_built() {
        let flow = test_flow(1.0, Some(1e-3));
        let span = (MAX_MORPH_FRAMES + 100) as f64 / 30.0; // 4196 morph frames at the default rate
        let long = stretched(&flow, span);
        let opts = ExportOptions { fps: 30.0, ..ExportOptions::default() };
        let e = export_glb(&long, &opts).unwrap_err();
        assert!(matches!(&e, Error::Export(m) if m.contains("4197 morph frames") && m.contains("limit of 4096; lower morph fps to 29.")), "{e}");
        // the suggested rate is under the limit
        let Error::Export(m) = &e else { unreachable!() };
        let suggested: f64 = m.rsplit("lower morph fps to ").next().unwrap().split(' ').next().unwrap().parse().unwrap();
        assert!(grid_len(long.start_time(), long.end_time(), suggested) <= MAX_MORPH_FRAMES as f64, "{m}");
        assert!(Plan::new(long.start_time(), long.end_time(), 30.0, suggested, &[true, true]).is_ok(), "{m}");
        // the same span is fine with fewer morph frames, or without shape flow
        let e = export_glb(&long, &ExportOptions { morph_fps: Some(2.0), tracks: Some(vec![0]), ..opts.clone() }).unwrap();
        assert_eq!(e.morph_targets, vec![grid_len(long.start_time(), long.end_time(), 2.0) as usize]);
        assert!(e.morph_targets[0] > 250);
        let mut pose = long.clone();
        pose.tracks.iter_mut().flat_map(|t| &mut t.segments).flat_map(|s| &mut s.windows).for_each(|w| w.vertices = None);
        assert_eq!(export_glb(&pose, &ExportOptions { tracks: Some(vec![1]), ..opts.clone() }).unwrap().morph_targets, vec![0]);
        // keys: 10⁴ s at 60 fps (the old estimate, 1 GB, was under 4 GB)
        let e = export_glb(&stretched(&pose.clone(), 1e4), &ExportOptions::default()).unwrap_err();
        assert!(matches!(&e, Error::Export(m) if m.contains("600001 animation keys") && m.contains("lower fps to")), "{e}");
        // bytes: 400 k keys for two hands is 650 MB (one hand would be 325 MB)
        let e = export_glb(&stretched(&pose, 400.0), &ExportOptions { fps: 1000.0, ..ExportOptions::default() }).unwrap_err();
        assert!(matches!(&e, Error::Export(m) if m.contains("MB, over the limit of 536 MB")), "{e}");
        // whatever the span, the plan is computed in f64 and refused
        for end in [1e12, 1e300, f64::MAX, f64::INFINITY] {
            assert!(matches!(Plan::new(0.0, end, 1000.0, 30.0, &[true, true]), Err(Error::Export(_))), "{end}");
        }
        let p = Plan::new(2.0, 2.0, 60.0, 30.0, &[false]).unwrap();
        assert_eq!((p.keys, p.morph_frames), (1.0, 0.0));
        for (a, b, fps) in [(0.0, 1.0, 30.0), (0.3, 2.05, 60.0), (1.0 / 3.0, 7.0, 7.0), (0.0, 0.0, 1.0)] {
            assert_eq!(grid_len(a, b, fps), time_grid(a, b, fps).len() as f64, "{a}..{b} at {fps}");
        }
    }

    // the plan's byte count bounds the real file (also a debug assertion in every export above)
    #[test]
    fn the_planned_size_bounds_the_file() {
        let flow = test_flow(2.0, Some(1e-3));
        for (fps, morph) in [(30.0, Some(30.0)), (60.0, None), (7.0, Some(1.0))] {
            let e = export_glb(&flow, &ExportOptions { fps, morph_fps: morph, tracks: None }).unwrap();
            let shape = [true, true];
            let p = Plan::new(flow.start_time(), flow.end_time(), fps, morph.unwrap_or(fps.min(30.0)), &shape).unwrap();
            eprintln!("{fps} fps, morph {morph:?}: {} bytes, planned {p:?}", e.glb.len());
            assert!(e.glb.len() as f64 <= p.bytes && p.bytes < 1.2 * e.glb.len() as f64 + 300e3, "{} bytes, planned {p:?}", e.glb.len());
            assert!(e.frames as f64 <= p.keys && e.morph_targets.iter().all(|&m| m as f64 <= p.morph_frames));
        }
    }
}
