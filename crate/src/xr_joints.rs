//! WebXR Hand Input joint poses from the 21 MediaPipe joints of a sampled hand.
//!
//! The WebXR Hand Input module describes a hand by 25 joints ([`XR_JOINT_NAMES`], in the spec's
//! order), each an `XRJointSpace` whose native origin is the joint, with its **-Z axis along the
//! joint's associated bone, away from the wrist** and its **-Y axis perpendicular to the skin,
//! outwards from the palm** (so +Y leaves through the back of the hand or finger); X completes a
//! right-handed frame (`X = Y × Z`). A `*-tip` joint has no bone of its own and takes the
//! orientation of its `*-phalanx-distal` joint. `XRJointPose.radius` is the distance from the
//! joint to the skin. [`xr_joint_poses`] writes the 25 poses the way `XRFrame.fillPoses` does
//! (column-major 4×4 matrices, 16 floats each, 400 in all) and, optionally, the 25 radii (the way
//! `XRFrame.fillJointRadii` does).
//!
//! **Frame.** Poses are in the frame of the joints they are made from: for a [`HandFlow`], the
//! camera frame and metres of `HandFlow::sample` (x right, y down, z forward: right-handed, so
//! every rotation is proper, det +1). A WebXR application applies its own reference-space
//! transform on top.
//!
//! **Positions.** The 21 joints that MediaPipe has map one to one and are copied exactly: wrist
//! = 0; thumb CMC, MCP, IP, TIP = `thumb-metacarpal`, `-phalanx-proximal`, `-phalanx-distal`,
//! `-tip`; each finger's MCP, PIP, DIP, TIP = `-phalanx-proximal`, `-intermediate`, `-distal`,
//! `-tip`. The four finger `*-metacarpal` joints (index … pinky) have no MediaPipe joint. They are
//! placed from the rest skeleton of the template's source, the WebXR generic hand
//! (`@webxr-input-profiles/assets` 1.0.20, `generic-hand/right.glb`, whose other 21 bind-pose
//! joints are the template's canonical joints; the template asset does not store the four, so
//! their bind positions are [`REST_METACARPALS`] here): at rest each lies at a fraction `f` of
//! the way from the wrist to its knuckle (0.34, 0.32, 0.33, 0.50 for index … pinky) plus a
//! 5–7 mm offset perpendicular to that line. Posed, it keeps the fraction of the *posed* wrist →
//! knuckle segment and the perpendicular offset is carried by that palm bone's rotation and the
//! track's hand scale (the bone transform that skins the metacarpal's vertices, see
//! `template_convert.rs`): the joint always lies between the wrist and the knuckle, even when the
//! observed palm is longer or shorter than the template's.
//!
//! **Orientations.** -Z points from each joint at the next joint towards the fingertip (the
//! wrist: at the middle finger's knuckle, where the generic hand's wrist -Z points within 2°;
//! a metacarpal: at its knuckle). +Y is the generic hand's bind-pose +Y of that joint
//! ([`REST_BACK`], out of the back of the hand; for the thumb out of its nail, which is not the
//! palm normal), turned by the rotation of the bone that carries the joint (`F_posed · F_restᵀ`,
//! the rotation [`crate::skeleton`] gives the mesh's bones) and made exactly perpendicular to -Z
//! (Gram–Schmidt); X = Y × Z. So at the template's rest pose the frames are the generic hand's
//! own (within 6°: its metacarpal -Z is not exactly along wrist → knuckle), and a posed hand's
//! frames twist and curl with its bones. The left hand's rest data are the right hand's mirrored
//! in x, like the left template ([`HandTemplate::mirrored`]): a mirror maps the back of a hand
//! to the back of the mirrored hand, and the bone rotations of a left hand are computed against
//! the left template, so +Y leaves the back of the hand for either side.
//!
//! **Radii.** The radius of a joint is the distance from its rest position to the template's skin
//! — the minimum over the mesh's triangles of the point-to-triangle distance (5–20 mm: 5–7 mm at
//! the fingertips, whose WebXR joints lie inside the pad, 15 mm at the wrist, 13–20 mm at the
//! metacarpals, half the palm's thickness) — computed once per template ([`XrRest`]) and
//! multiplied by the track's hand scale (the scale of its bone transforms). The minimum rather
//! than a median: the skin's nearest point is what a hand-collision sphere must not cross, and a
//! median over nearby vertices would grow with the mesh's density across the palm.

use crate::error::{Error, Result};
use crate::flow::{HandFlow, HandSample};
use crate::skeleton::{bone_frames, Joints, NUM_BONES};
use crate::template::{HandTemplate, Handedness};
use glam::{Mat3, Vec3};

/// Number of WebXR hand joints.
pub const XR_JOINT_COUNT: usize = 25;
/// Floats of the 25 column-major 4×4 poses.
pub const XR_POSE_FLOATS: usize = 16 * XR_JOINT_COUNT;

/// The WebXR Hand Input joint names (`XRHandJoint`), in the spec's order.
pub const XR_JOINT_NAMES: [&str; XR_JOINT_COUNT] = [
    "wrist",
    "thumb-metacarpal",
    "thumb-phalanx-proximal",
    "thumb-phalanx-distal",
    "thumb-tip",
    "index-finger-metacarpal",
    "index-finger-phalanx-proximal",
    "index-finger-phalanx-intermediate",
    "index-finger-phalanx-distal",
    "index-finger-tip",
    "middle-finger-metacarpal",
    "middle-finger-phalanx-proximal",
    "middle-finger-phalanx-intermediate",
    "middle-finger-phalanx-distal",
    "middle-finger-tip",
    "ring-finger-metacarpal",
    "ring-finger-phalanx-proximal",
    "ring-finger-phalanx-intermediate",
    "ring-finger-phalanx-distal",
    "ring-finger-tip",
    "pinky-finger-metacarpal",
    "pinky-finger-phalanx-proximal",
    "pinky-finger-phalanx-intermediate",
    "pinky-finger-phalanx-distal",
    "pinky-finger-tip",
];

/// The MediaPipe joint of each WebXR joint; `None` for the four finger metacarpals.
pub const XR_TO_MEDIAPIPE: [Option<usize>; XR_JOINT_COUNT] = [
    Some(0),
    Some(1),
    Some(2),
    Some(3),
    Some(4),
    None,
    Some(5),
    Some(6),
    Some(7),
    Some(8),
    None,
    Some(9),
    Some(10),
    Some(11),
    Some(12),
    None,
    Some(13),
    Some(14),
    Some(15),
    Some(16),
    None,
    Some(17),
    Some(18),
    Some(19),
    Some(20),
];

/// The WebXR joints that are tips (they take the orientation of the joint before them).
const IS_TIP: [bool; XR_JOINT_COUNT] = {
    let mut t = [false; XR_JOINT_COUNT];
    t[4] = true;
    let mut f = 0;
    while f < 4 {
        t[9 + 5 * f] = true;
        f += 1;
    }
    t
};

/// The joint that -Z of each (non-tip) WebXR joint points at: the next one towards the
/// fingertip; the wrist's is the middle finger's knuckle (`middle-finger-phalanx-proximal`).
const NEXT: [usize; XR_JOINT_COUNT] = {
    let mut n = [0; XR_JOINT_COUNT];
    n[0] = 11;
    let mut k = 1;
    while k < XR_JOINT_COUNT {
        n[k] = if IS_TIP[k] { k } else { k + 1 };
        k += 1;
    }
    n
};

/// The bone (0..20, see [`crate::skeleton`]) whose rotation turns each WebXR joint's rest frame:
/// the bone that starts at it (its associated bone); the palm bone wrist → knuckle for a finger
/// metacarpal; wrist → middle knuckle for the wrist; a tip's is its distal joint's.
const CARRIER: [usize; XR_JOINT_COUNT] = [
    8, // wrist: 0 → 9
    1, 2, 3, 3, // thumb: CMC → MCP, MCP → IP, IP → TIP, tip as distal
    4, 5, 6, 7, 7, // index: metacarpal on 0 → 5, then 5 → 6, 6 → 7, 7 → 8, tip as distal
    8, 9, 10, 11, 11, // middle
    12, 13, 14, 15, 15, // ring
    16, 17, 18, 19, 19, // pinky
];

/// The bind-pose +Y of each joint of the WebXR generic hand (right hand, the template's frame):
/// the rotation part of the inverse of its inverse bind matrix (`generic-hand/right.glb` of
/// `@webxr-input-profiles/assets` 1.0.20, sha256 291790c1…1f2b96, the template's source).
pub const REST_BACK: [[f32; 3]; XR_JOINT_COUNT] = [
    [1.000000, 0.000000, 0.000000],   // wrist
    [0.207230, 0.481128, -0.851805],  // thumb-metacarpal
    [0.416316, 0.519090, -0.746476],  // thumb-phalanx-proximal
    [0.304030, 0.674976, -0.672290],  // thumb-phalanx-distal
    [0.311319, 0.671729, -0.672205],  // thumb-tip
    [0.999080, -0.006061, -0.042445], // index-finger-metacarpal
    [0.993539, -0.094663, -0.062601], // index-finger-phalanx-proximal
    [0.995680, -0.092679, -0.005644], // index-finger-phalanx-intermediate
    [0.998381, 0.055712, 0.011443],   // index-finger-phalanx-distal
    [0.998401, 0.055070, 0.012773],   // index-finger-tip
    [0.993358, -0.014411, 0.114156],  // middle-finger-metacarpal
    [0.994197, -0.104896, 0.023858],  // middle-finger-phalanx-proximal
    [0.994808, -0.092092, 0.043308],  // middle-finger-phalanx-intermediate
    [0.991068, 0.100477, 0.087681],   // middle-finger-phalanx-distal
    [0.990770, 0.098542, 0.093085],   // middle-finger-tip
    [0.967745, -0.006400, 0.251851],  // ring-finger-metacarpal
    [0.989217, -0.091359, 0.114466],  // ring-finger-phalanx-proximal
    [0.980244, -0.078934, 0.181358],  // ring-finger-phalanx-intermediate
    [0.983049, -0.031036, 0.180697],  // ring-finger-phalanx-distal
    [0.981581, -0.033175, 0.188146],  // ring-finger-tip
    [0.910858, 0.005999, 0.412676],   // pinky-finger-metacarpal
    [0.963973, -0.086945, 0.251391],  // pinky-finger-phalanx-proximal
    [0.949091, -0.031711, 0.313402],  // pinky-finger-phalanx-intermediate
    [0.954544, 0.011373, 0.297853],   // pinky-finger-phalanx-distal
    [0.953363, 0.011108, 0.301623],   // pinky-finger-tip
];

/// Bind-pose positions (metres, right hand, the template's frame) of the four finger metacarpal
/// joints of the WebXR generic hand (index, middle, ring, pinky), from the same inverse bind
/// matrices; the template keeps the other 21.
pub const REST_METACARPALS: [[f32; 3]; 4] = [
    [0.032062, 0.026563, -0.001006], // index-finger-metacarpal
    [0.033072, 0.026669, 0.005730],  // middle-finger-metacarpal
    [0.033072, 0.028785, 0.017255],  // ring-finger-metacarpal
    [0.029706, 0.021702, 0.032156],  // pinky-finger-metacarpal
];

/// The WebXR joint of finger `f`'s metacarpal (0 index … 3 pinky).
const fn metacarpal_joint(f: usize) -> usize {
    5 + 5 * f
}

/// What a template contributes to every pose, computed once: its canonical bone frames, each
/// joint's rest +Y, the metacarpals' placement and the radii.
#[derive(Clone, Debug, PartialEq)]
pub struct XrRest {
    side: Handedness,
    frames: [Mat3; NUM_BONES],
    back: [Vec3; XR_JOINT_COUNT],
    /// Per finger metacarpal: the fraction of the way from the wrist to the knuckle, and the
    /// offset perpendicular to that line (canonical frame, metres).
    metacarpals: [(f32, Vec3); 4],
    positions: [Vec3; XR_JOINT_COUNT],
    radii: [f32; XR_JOINT_COUNT],
}

fn unit(v: Vec3, what: impl FnOnce() -> String) -> Result<Vec3> {
    let len = v.length();
    if !(len.is_finite() && len > 1e-9) {
        return Err(Error::Degenerate(what()));
    }
    Ok(v / len)
}

/// `y` without its component along the unit `z`, normalised (any perpendicular when parallel).
fn perpendicular(y: Vec3, z: Vec3) -> Vec3 {
    let p = y - y.dot(z) * z;
    let len = p.length();
    if len.is_finite() && len > 1e-6 {
        p / len
    } else {
        z.any_orthonormal_vector()
    }
}

/// The closest point to `p` on triangle `abc` (Ericson, *Real-Time Collision Detection* 5.1.5).
fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Distance from `p` to the template's surface (its triangles).
fn distance_to_skin(template: &HandTemplate, p: Vec3) -> f32 {
    let v = template.positions();
    template
        .triangles()
        .iter()
        .map(|t| {
            let q = closest_on_triangle(p, Vec3::from(v[t[0] as usize]), Vec3::from(v[t[1] as usize]), Vec3::from(v[t[2] as usize]));
            (q - p).length_squared()
        })
        .fold(f32::INFINITY, f32::min)
        .sqrt()
}

/// The 25 frames (columns X, Y, Z) and positions from joint positions, their carriers'
/// rotations and the rest +Y of each joint.
fn frames_of(positions: &[Vec3; XR_JOINT_COUNT], back: impl Fn(usize) -> Vec3) -> Result<[Mat3; XR_JOINT_COUNT]> {
    let mut out = [Mat3::IDENTITY; XR_JOINT_COUNT];
    for k in 0..XR_JOINT_COUNT {
        if IS_TIP[k] {
            out[k] = out[k - 1];
            continue;
        }
        let z = -unit(positions[NEXT[k]] - positions[k], || format!("{} and {} coincide", XR_JOINT_NAMES[k], XR_JOINT_NAMES[NEXT[k]]))?;
        let y = perpendicular(back(k), z);
        out[k] = Mat3::from_cols(y.cross(z), y, z);
    }
    Ok(out)
}

impl XrRest {
    /// The rest data of a template (its side's mirror of the generic hand's bind pose), with the
    /// radii measured on its mesh. Costs a point-to-triangle pass per joint: keep the result
    /// (see [`XrRest::builtin`]).
    pub fn of_template(template: &HandTemplate) -> Result<Self> {
        let side = template.side();
        let mirror = |a: [f32; 3]| match side {
            Handedness::Right => Vec3::from(a),
            Handedness::Left => Vec3::new(-a[0], a[1], a[2]),
        };
        let c = template.joints();
        let frames = bone_frames(c)?;
        let mut positions = [Vec3::ZERO; XR_JOINT_COUNT];
        let mut metacarpals = [(0.0, Vec3::ZERO); 4];
        for k in 0..XR_JOINT_COUNT {
            if let Some(m) = XR_TO_MEDIAPIPE[k] {
                positions[k] = c[m];
            }
        }
        for (f, mc) in metacarpals.iter_mut().enumerate() {
            let p = mirror(REST_METACARPALS[f]);
            let (w, knuckle) = (c[0], c[5 + 4 * f]);
            let along = knuckle - w;
            let frac = (p - w).dot(along) / along.length_squared();
            if !(frac > 0.0 && frac < 1.0) {
                return Err(Error::Template(format!("the {} rest position is not between the wrist and the knuckle", XR_JOINT_NAMES[metacarpal_joint(f)])));
            }
            *mc = (frac, p - (w + frac * along));
            positions[metacarpal_joint(f)] = p;
        }
        let rest = frames_of(&positions, |k| mirror(REST_BACK[k]))?;
        let back = std::array::from_fn(|k| rest[k].y_axis);
        let radii = std::array::from_fn(|k| distance_to_skin(template, positions[k]));
        Ok(XrRest { side, frames, back, metacarpals, positions, radii })
    }

    /// The rest data of the built-in template of a side, computed once and kept.
    #[must_use]
    pub fn builtin(side: Handedness) -> &'static Self {
        static RIGHT: std::sync::OnceLock<XrRest> = std::sync::OnceLock::new();
        static LEFT: std::sync::OnceLock<XrRest> = std::sync::OnceLock::new();
        let cell = match side {
            Handedness::Right => &RIGHT,
            Handedness::Left => &LEFT,
        };
        cell.get_or_init(|| Self::of_template(HandTemplate::builtin_ref(side)).expect("the built-in template has WebXR rest poses"))
    }

    /// Which hand.
    #[must_use]
    pub fn side(&self) -> Handedness {
        self.side
    }

    /// Rest positions of the 25 joints (the template's joints and the placed metacarpals).
    #[must_use]
    pub fn positions(&self) -> &[Vec3; XR_JOINT_COUNT] {
        &self.positions
    }

    /// Radii at hand scale 1 (metres): distance from each rest joint to the template's skin.
    #[must_use]
    pub fn radii(&self) -> &[f32; XR_JOINT_COUNT] {
        &self.radii
    }
}

/// Writes the 25 WebXR joint poses of a hand with joints `posed` (MediaPipe order, the frame they
/// are in) and hand scale `scale` into `poses` (at least 400 floats: 25 column-major 4×4
/// matrices in [`XR_JOINT_NAMES`] order, the first 400 written) and, if given, the radii
/// (`radii`, at least 25 floats, metres). `rest` is the template's ([`XrRest::builtin`] for the
/// side of the hand). Errors: short buffers or a non-positive scale ([`Error::Argument`]),
/// non-finite joints or degenerate geometry (as [`bone_frames`]); nothing is written then.
pub fn xr_joint_poses(rest: &XrRest, posed: &Joints, scale: f32, poses: &mut [f32], radii: Option<&mut [f32]>) -> Result<()> {
    if poses.len() < XR_POSE_FLOATS {
        return Err(Error::Argument(format!("the poses buffer must hold {XR_POSE_FLOATS} floats, it has {}", poses.len())));
    }
    if let Some(r) = radii.as_deref() {
        if r.len() < XR_JOINT_COUNT {
            return Err(Error::Argument(format!("the radii buffer must hold {XR_JOINT_COUNT} floats, it has {}", r.len())));
        }
    }
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::Argument(format!("hand scale must be positive, got {scale}")));
    }
    let fp = bone_frames(posed)?;
    let rot = |b: usize| fp[b] * rest.frames[b].transpose();
    let mut pos = [Vec3::ZERO; XR_JOINT_COUNT];
    for k in 0..XR_JOINT_COUNT {
        if let Some(m) = XR_TO_MEDIAPIPE[k] {
            pos[k] = posed[m];
        }
    }
    for (f, &(frac, perp)) in rest.metacarpals.iter().enumerate() {
        let (w, knuckle) = (posed[0], posed[5 + 4 * f]);
        pos[metacarpal_joint(f)] = w + frac * (knuckle - w) + scale * (rot(4 + 4 * f) * perp);
    }
    let frames = frames_of(&pos, |k| rot(CARRIER[k]) * rest.back[k])?;
    for k in 0..XR_JOINT_COUNT {
        let m = frames[k];
        let out = &mut poses[16 * k..16 * k + 16];
        out[..3].copy_from_slice(&m.x_axis.to_array());
        out[4..7].copy_from_slice(&m.y_axis.to_array());
        out[8..11].copy_from_slice(&m.z_axis.to_array());
        out[12..15].copy_from_slice(&pos[k].to_array());
        out[3] = 0.0;
        out[7] = 0.0;
        out[11] = 0.0;
        out[15] = 1.0;
    }
    if let Some(r) = radii {
        for (o, &r0) in r.iter_mut().zip(&rest.radii) {
            *o = r0 * scale;
        }
    }
    Ok(())
}

impl HandFlow {
    /// The WebXR joint poses (and radii) of a sampled hand: [`xr_joint_poses`] with its joints,
    /// its track's side and hand scale. Poses in the flow's frame (camera frame, metres).
    pub fn xr_joint_poses(&self, hand: &HandSample, poses: &mut [f32], radii: Option<&mut [f32]>) -> Result<()> {
        let tr = self.tracks.get(hand.track).ok_or_else(|| Error::Argument(format!("no track {} (the flow has {})", hand.track, self.tracks.len())))?;
        xr_joint_poses(XrRest::builtin(tr.handedness), &hand.observation.joints, tr.scale, poses, radii)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::FitOptions;
    use crate::skeleton::{parent_bone, subtree_joints, NUM_JOINTS};
    use crate::synth::{synthesize, SynthOptions};
    use crate::testing::SeededRng;
    use glam::{Mat4, Quat};

    fn random_rotation(rng: &mut SeededRng) -> Quat {
        let axis = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)).normalize();
        Quat::from_axis_angle(axis, rng.range(-3.0, 3.0))
    }

    fn poses_of(rest: &XrRest, j: &Joints, scale: f32) -> ([Mat4; XR_JOINT_COUNT], [f32; XR_JOINT_COUNT]) {
        let mut p = [0.0; XR_POSE_FLOATS];
        let mut r = [0.0; XR_JOINT_COUNT];
        xr_joint_poses(rest, j, scale, &mut p, Some(&mut r)).unwrap();
        (std::array::from_fn(|k| Mat4::from_cols_slice(&p[16 * k..16 * k + 16])), r)
    }

    /// Out of the back of the hand, from the wrist and the index and pinky knuckles alone: for a
    /// right hand in a right-handed frame (index − wrist) × (pinky − wrist) leaves the palm.
    fn back_of_hand(j: &Joints, side: Handedness) -> Vec3 {
        let n = (j[17] - j[0]).cross(j[5] - j[0]).normalize();
        match side {
            Handedness::Right => n,
            Handedness::Left => -n,
        }
    }

    /// A hand of `side`: its template's joints under a random rigid motion and random flexions of
    /// the finger chains (towards the palm, up to 60° a joint), scaled by `scale`.
    fn random_hand(side: Handedness, rng: &mut SeededRng, scale: f32) -> Joints {
        let c = *HandTemplate::builtin_ref(side).joints();
        let mut local = c;
        for b in (0..NUM_BONES).filter(|&b| parent_bone(b).is_some() && b > 3) {
            let d = (local[b + 1] - local[crate::skeleton::bone_parent(b)]).normalize();
            let back = back_of_hand(&local, side);
            // curl: rotate the chain about the lateral axis so the bone dips towards the palm
            let axis = d.cross(-back).normalize();
            let q = Quat::from_axis_angle(axis, rng.range(0.0, 1.0));
            let pivot = local[crate::skeleton::bone_parent(b)];
            for j in subtree_joints(b) {
                local[j] = pivot + q * (local[j] - pivot);
            }
        }
        let g = random_rotation(rng);
        let shift = Vec3::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2), rng.range(0.3, 0.8));
        std::array::from_fn(|j| g * (local[j] * scale) + shift)
    }

    crate::core_test!(names_are_the_webxr_enum_in_order, {
        assert_eq!(XR_JOINT_NAMES.len(), 25);
        assert_eq!(XR_JOINT_NAMES[0], "wrist");
        assert_eq!(XR_JOINT_NAMES[24], "pinky-finger-tip");
        for (k, n) in XR_JOINT_NAMES.iter().enumerate() {
            assert_eq!(IS_TIP[k], n.ends_with("-tip"), "{n}");
            assert_eq!(XR_TO_MEDIAPIPE[k].is_none(), n.ends_with("-finger-metacarpal"), "{n}");
        }
        // every MediaPipe joint appears once, in order
        let mapped: Vec<usize> = XR_TO_MEDIAPIPE.iter().flatten().copied().collect();
        assert_eq!(mapped, (0..NUM_JOINTS).collect::<Vec<_>>());
    });

    crate::core_test!(mapped_joints_are_copied_and_frames_are_proper, {
        let mut rng = SeededRng::new(11);
        for side in [Handedness::Right, Handedness::Left] {
            let rest = XrRest::builtin(side);
            for _ in 0..20 {
                let scale = rng.range(0.8, 1.2);
                let j = random_hand(side, &mut rng, scale);
                let (m, r) = poses_of(rest, &j, scale);
                for k in 0..XR_JOINT_COUNT {
                    let p = m[k].w_axis;
                    if let Some(mp) = XR_TO_MEDIAPIPE[k] {
                        assert_eq!(p.truncate(), j[mp], "{} is joint {mp}", XR_JOINT_NAMES[k]);
                    }
                    assert_eq!(p.w, 1.0);
                    let rot = Mat3::from_mat4(m[k]);
                    assert!((rot * rot.transpose() - Mat3::IDENTITY).to_cols_array().iter().all(|e| e.abs() < 1e-5), "{} not orthonormal", XR_JOINT_NAMES[k]);
                    assert!((rot.determinant() - 1.0).abs() < 1e-5, "{} det {}", XR_JOINT_NAMES[k], rot.determinant());
                    assert_eq!([m[k].x_axis.w, m[k].y_axis.w, m[k].z_axis.w], [0.0; 3]);
                    assert!((r[k] - rest.radii()[k] * scale).abs() < 1e-7);
                }
            }
        }
    });

    crate::core_test!(minus_z_points_at_the_next_joint_and_tips_copy_their_distal, {
        let mut rng = SeededRng::new(12);
        for side in [Handedness::Right, Handedness::Left] {
            for _ in 0..20 {
                let j = random_hand(side, &mut rng, 1.0);
                let (m, _) = poses_of(XrRest::builtin(side), &j, 1.0);
                for k in 0..XR_JOINT_COUNT {
                    let minus_z = -m[k].z_axis.truncate();
                    if IS_TIP[k] {
                        assert!(Mat3::from_mat4(m[k]).abs_diff_eq(Mat3::from_mat4(m[k - 1]), 0.0), "{} orientation", XR_JOINT_NAMES[k]);
                    } else {
                        let want = (m[NEXT[k]].w_axis - m[k].w_axis).truncate().normalize();
                        assert!(minus_z.dot(want) > 1.0 - 1e-5, "{}: -Z · to next = {}", XR_JOINT_NAMES[k], minus_z.dot(want));
                    }
                }
                // the tips' -Z: along distal → tip
                for tip in [4, 9, 14, 19, 24] {
                    let want = (m[tip].w_axis - m[tip - 1].w_axis).truncate().normalize();
                    assert!((-m[tip].z_axis.truncate()).dot(want) > 1.0 - 1e-5);
                }
            }
        }
    });

    crate::core_test!(plus_y_leaves_the_back_of_the_hand_for_both_sides, {
        let mut rng = SeededRng::new(13);
        for side in [Handedness::Right, Handedness::Left] {
            // the rest pose: every joint has +Y on the back's side; the thumb's nail faces
            // sideways (the generic hand's thumb +Y is 75–88° from the palm normal), still not
            // into the palm
            let c = HandTemplate::builtin_ref(side).joints();
            let back = back_of_hand(c, side);
            let (m, _) = poses_of(XrRest::builtin(side), c, 1.0);
            for k in 0..XR_JOINT_COUNT {
                let y = m[k].y_axis.truncate();
                let min = if (1..=4).contains(&k) { 0.0 } else { 0.85 };
                assert!(y.dot(back) > min, "{side:?} rest {}: Y · back = {}", XR_JOINT_NAMES[k], y.dot(back));
            }
            // the palm's side is where the fingers curl and the thumb tip is
            assert!((c[4] - c[0]).dot(m[0].y_axis.truncate()) < 0.0);
            // posed hands: the wrist and the palm joints keep +Y out of the back; curled fingers
            // keep +Y away from the side they curl to (their tips lie on -Y of the knuckle)
            for _ in 0..20 {
                let j = random_hand(side, &mut rng, 1.0);
                let back = back_of_hand(&j, side);
                let (m, _) = poses_of(XrRest::builtin(side), &j, 1.0);
                for k in [0, 5, 10, 15, 20] {
                    let y = m[k].y_axis.truncate();
                    assert!(y.dot(back) > 0.85, "{side:?} {}: Y · back = {}", XR_JOINT_NAMES[k], y.dot(back));
                }
                for f in 0..4 {
                    let (knuckle, tip) = (6 + 5 * f, 9 + 5 * f);
                    let to_tip = (m[tip].w_axis - m[knuckle].w_axis).truncate();
                    assert!(to_tip.dot(m[knuckle].y_axis.truncate()) < 0.0, "{side:?} finger {f} curls to -Y");
                }
            }
        }
    });

    crate::core_test!(rest_frames_are_the_generic_hands, {
        // the right template's own rest pose gives the glb's bind orientations (within 6°; its
        // metacarpals' -Z is ~5.5° off wrist → knuckle, every other -Z within 2°)
        let c = HandTemplate::builtin_ref(Handedness::Right).joints();
        let (m, _) = poses_of(XrRest::builtin(Handedness::Right), c, 1.0);
        for k in 0..XR_JOINT_COUNT {
            let y = m[k].y_axis.truncate();
            let angle = y.dot(Vec3::from(REST_BACK[k])).clamp(-1.0, 1.0).acos().to_degrees();
            assert!(angle < 6.0, "{}: {angle}°", XR_JOINT_NAMES[k]);
        }
        // and the left template's are their mirror images
        let cl = HandTemplate::builtin_ref(Handedness::Left).joints();
        let (ml, _) = poses_of(XrRest::builtin(Handedness::Left), cl, 1.0);
        for k in 0..XR_JOINT_COUNT {
            let (p, pl) = (m[k].w_axis, ml[k].w_axis);
            assert!((Vec3::new(-p.x, p.y, p.z) - pl.truncate()).length() < 1e-6);
            let (y, yl) = (m[k].y_axis, ml[k].y_axis);
            assert!((Vec3::new(-y.x, y.y, y.z) - yl.truncate()).length() < 1e-5, "{}", XR_JOINT_NAMES[k]);
        }
    });

    crate::core_test!(metacarpals_lie_between_wrist_and_knuckle, {
        let mut rng = SeededRng::new(14);
        for side in [Handedness::Right, Handedness::Left] {
            for _ in 0..20 {
                let scale = rng.range(0.8, 1.2);
                let mut j = random_hand(side, &mut rng, scale);
                // an observed palm up to 20 % longer or shorter than the template's
                let stretch = rng.range(0.8, 1.2);
                let w = j[0];
                for p in j.iter_mut().skip(1) {
                    *p = w + (*p - w) * stretch;
                }
                let (m, _) = poses_of(XrRest::builtin(side), &j, scale);
                for f in 0..4 {
                    let p = m[metacarpal_joint(f)].w_axis.truncate();
                    let (a, b) = (j[0], j[5 + 4 * f]);
                    let along = (p - a).dot(b - a) / (b - a).length_squared();
                    assert!(along > 0.25 && along < 0.55, "{side:?} finger {f}: at {along} of wrist → knuckle");
                    let off = (p - (a + along * (b - a))).length();
                    assert!(off < 0.008 * scale, "{side:?} finger {f}: {off} m off the line");
                }
            }
        }
    });

    crate::core_test!(radii_are_distances_to_the_skin, {
        let rest = XrRest::builtin(Handedness::Right);
        for (k, &r) in rest.radii().iter().enumerate() {
            assert!(r > 0.004 && r < 0.022, "{}: {r} m", XR_JOINT_NAMES[k]);
        }
        // fingertips are thinner than knuckles, knuckles than the palm
        assert!(rest.radii()[9] < rest.radii()[6] && rest.radii()[6] < rest.radii()[5]);
        for (l, r) in XrRest::builtin(Handedness::Left).radii().iter().zip(rest.radii()) {
            assert!((l - r).abs() < 1e-7, "a mirror keeps distances");
        }
        // the nearest skin is at that distance: some vertex no nearer, a triangle point at it
        let t = HandTemplate::builtin_ref(Handedness::Right);
        for (k, p) in rest.positions().iter().enumerate() {
            let nearest_vertex = t.positions().iter().map(|v| (Vec3::from(*v) - *p).length()).fold(f32::INFINITY, f32::min);
            assert!(nearest_vertex >= rest.radii()[k] - 1e-6 && nearest_vertex < rest.radii()[k] + 0.004, "{}", XR_JOINT_NAMES[k]);
        }
    });

    crate::core_test!(closest_point_on_a_triangle, {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        assert!((closest_on_triangle(Vec3::new(0.2, 0.2, 1.0), a, b, c) - Vec3::new(0.2, 0.2, 0.0)).length() < 1e-6);
        assert_eq!(closest_on_triangle(Vec3::new(-1.0, -1.0, 0.0), a, b, c), a);
        assert_eq!(closest_on_triangle(Vec3::new(2.0, -0.5, 0.0), a, b, c), b);
        assert!((closest_on_triangle(Vec3::new(0.5, -1.0, 3.0), a, b, c) - Vec3::new(0.5, 0.0, 0.0)).length() < 1e-6);
        let q = closest_on_triangle(Vec3::new(1.0, 1.0, 0.0), a, b, c);
        assert!((q - Vec3::new(0.5, 0.5, 0.0)).length() < 1e-6);
    });

    crate::core_test!(bad_buffers_and_joints_are_errors, {
        let rest = XrRest::builtin(Handedness::Right);
        let c = *HandTemplate::builtin_ref(Handedness::Right).joints();
        let mut p = vec![7.0; XR_POSE_FLOATS];
        assert!(matches!(xr_joint_poses(rest, &c, 1.0, &mut p[..399], None), Err(Error::Argument(_))));
        assert!(matches!(xr_joint_poses(rest, &c, 1.0, &mut p, Some(&mut [0.0; 24])), Err(Error::Argument(_))));
        assert!(matches!(xr_joint_poses(rest, &c, 0.0, &mut p, None), Err(Error::Argument(_))));
        let mut bad = c;
        bad[7].y = f32::NAN;
        assert!(xr_joint_poses(rest, &bad, 1.0, &mut p, None).is_err());
        let mut bad = c;
        bad[8] = bad[7];
        assert!(matches!(xr_joint_poses(rest, &bad, 1.0, &mut p, None), Err(Error::Degenerate(_))));
        assert!(p.iter().all(|&x| x == 7.0), "nothing written on error");
        // a longer buffer: the first 400 floats
        let mut long = vec![7.0; XR_POSE_FLOATS + 3];
        xr_joint_poses(rest, &c, 1.0, &mut long, None).unwrap();
        assert!(long[XR_POSE_FLOATS..].iter().all(|&x| x == 7.0));
    });

    crate::core_test!(a_fitted_flow_gives_poses_at_its_joints, {
        let clip = synthesize(&SynthOptions { seconds: 2.0, two_hands: true, ..SynthOptions::default() }).observed;
        let flow = HandFlow::fit_lpf(&clip, &FitOptions::default()).unwrap();
        assert_eq!(flow.tracks.len(), 2);
        let mut poses = [0.0; XR_POSE_FLOATS];
        let mut radii = [0.0; XR_JOINT_COUNT];
        let mut seen = [false; 2];
        for i in 0..40 {
            let t = 0.05 * i as f64;
            for hand in flow.sample(t) {
                flow.xr_joint_poses(&hand, &mut poses, Some(&mut radii)).unwrap();
                let side = flow.tracks[hand.track].handedness;
                seen[side as usize] = true;
                let j = &hand.observation.joints;
                for k in 0..XR_JOINT_COUNT {
                    let m = Mat4::from_cols_slice(&poses[16 * k..16 * k + 16]);
                    if let Some(mp) = XR_TO_MEDIAPIPE[k] {
                        assert_eq!(m.w_axis.truncate(), j[mp]);
                    }
                    assert!((Mat3::from_mat4(m).determinant() - 1.0).abs() < 1e-5);
                }
                let back = back_of_hand(j, side);
                let y = Vec3::from_slice(&poses[4..7]);
                assert!(y.dot(back) > 0.85, "{side:?} at {t}: wrist Y · back = {}", y.dot(back));
                assert!((radii[0] - XrRest::builtin(side).radii()[0] * flow.tracks[hand.track].scale).abs() < 1e-7);
            }
        }
        assert_eq!(seen, [true, true], "both hands sampled");
    });
}
