//! The camera model: from a hand landmark model's outputs to metric joints in camera space.
//!
//! Pure glam, no tract: the tracker (Ψ), the data set and the npm package (`placeJoints`, which
//! `fromMediaPipe` uses) share it, fallback included ([`place_or_fallback`]).
//!
//! The landmark model gives world landmarks in metres around the hand's centre (already rotated
//! into image orientation: x right, y down, z away from the camera) and image landmarks in pixels.
//! We place the world landmarks in the camera frame by the translation `T` that best projects
//! `Wᵢ + T` onto the image landmarks through pinhole intrinsics: each joint gives two equations
//! linear in `T` (`fx·(Wx+Tx) = (u−cx)·(Wz+Tz)` and the same for y), solved by least squares.
//! Each joint is then put on its own image ray at the depth `Wz + Tz`, so the joints reproject
//! exactly onto the image landmarks (what an AR overlay needs; world and image landmarks of the
//! model do not agree perfectly, by 17–23 px on average on the 480×640 test photos) while keeping
//! the world landmarks' depth structure.
//! Without calibration the intrinsics assume a 60° horizontal field of view (typical of webcams)
//! and the principal point at the image centre; both can be given.

use glam::{DMat3, DVec3, Vec3};

/// Pinhole intrinsics in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    /// Focal length x.
    pub fx: f32,
    /// Focal length y.
    pub fy: f32,
    /// Principal point x.
    pub cx: f32,
    /// Principal point y.
    pub cy: f32,
}

impl Intrinsics {
    /// Intrinsics for an image of `width × height` with horizontal field of view `hfov_deg`.
    #[must_use]
    pub fn from_fov(width: u32, height: u32, hfov_deg: f32) -> Self {
        let f = width as f32 / 2.0 / (hfov_deg.to_radians() / 2.0).tan();
        Intrinsics { fx: f, fy: f, cx: width as f32 / 2.0, cy: height as f32 / 2.0 }
    }

    /// Projects a camera-frame point to pixels.
    #[must_use]
    pub fn project(&self, p: Vec3) -> [f32; 2] {
        [self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy]
    }
}

/// Default horizontal field of view, degrees.
pub const DEFAULT_HFOV_DEG: f32 = 60.0;

/// World landmarks placed in the camera frame (metres). `None` when the system is degenerate
/// or the hand would be behind the camera.
#[must_use]
pub fn place_in_camera(world: &[[f32; 3]; 21], image: &[[f32; 3]; 21], k: &Intrinsics) -> Option<[Vec3; 21]> {
    let mut a = DMat3::ZERO;
    let mut b = DVec3::ZERO;
    for (w, px) in world.iter().zip(image) {
        let (wx, wy, wz) = (f64::from(w[0]), f64::from(w[1]), f64::from(w[2]));
        let du = f64::from(px[0] - k.cx);
        let dv = f64::from(px[1] - k.cy);
        // rows: [fx, 0, -du]·T = du·wz − fx·wx ;  [0, fy, -dv]·T = dv·wz − fy·wy
        for (row, rhs) in
            [(DVec3::new(f64::from(k.fx), 0.0, -du), du * wz - f64::from(k.fx) * wx), (DVec3::new(0.0, f64::from(k.fy), -dv), dv * wz - f64::from(k.fy) * wy)]
        {
            a += DMat3::from_cols(row * row.x, row * row.y, row * row.z);
            b += row * rhs;
        }
    }
    if a.determinant().abs() < 1e-12 {
        return None;
    }
    let t = a.inverse() * b;
    if !(t.is_finite() && t.z > 0.0) {
        return None;
    }
    let t = t.as_vec3();
    Some(std::array::from_fn(|i| {
        let z = (world[i][2] + t.z).max(0.01);
        Vec3::new((image[i][0] - k.cx) / k.fx * z, (image[i][1] - k.cy) / k.fy * z, z)
    }))
}

/// [`place_in_camera`], or where that is degenerate (landmarks on one point, a solve that is not
/// finite) the world landmarks half a metre in front of the camera: the one fallback every user
/// of the camera model shares.
#[must_use]
pub fn place_or_fallback(world: &[[f32; 3]; 21], image: &[[f32; 3]; 21], k: &Intrinsics) -> [Vec3; 21] {
    place_in_camera(world, image, k).unwrap_or_else(|| std::array::from_fn(|i| Vec3::from(world[i]) + Vec3::Z * 0.5))
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::core_test!(placement_recovers_the_translation, {
        let k = Intrinsics::from_fov(640, 480, 60.0);
        let world: [[f32; 3]; 21] = std::array::from_fn(|i| {
            let a = i as f32 * 0.7;
            [0.04 * a.cos(), 0.05 * a.sin() - 0.02, 0.01 * (i % 3) as f32]
        });
        let t = Vec3::new(0.05, -0.03, 0.45);
        let image: [[f32; 3]; 21] = std::array::from_fn(|i| {
            let p = k.project(Vec3::from(world[i]) + t);
            [p[0], p[1], 0.0]
        });
        let placed = place_in_camera(&world, &image, &k).unwrap();
        assert!((placed[0] - (Vec3::from(world[0]) + t)).length() < 1e-4);
        // world landmarks that disagree with the image: joints still reproject exactly
        let skewed: [[f32; 3]; 21] = std::array::from_fn(|i| [world[i][0] * 1.2, world[i][1] * 0.9, world[i][2]]);
        let placed = place_in_camera(&skewed, &image, &k).unwrap();
        for i in 0..21 {
            let p = k.project(placed[i]);
            assert!((p[0] - image[i][0]).abs() < 1e-2 && (p[1] - image[i][1]).abs() < 1e-2);
        }
    });
}
