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

/// A camera independent of the frame size: the tracker scales frames before Ψ sees them, so its
/// camera is kept as a field of view or as intrinsics relative to the frame (fx, cx per pixel of
/// width; fy, cy per pixel of height) and made pixels for each frame ([`CameraModel::intrinsics`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CameraModel {
    /// Horizontal field of view in degrees, square pixels, principal point at the centre.
    Fov(f32),
    /// Intrinsics divided by the frame's width (fx, cx) and height (fy, cy).
    Relative {
        /// fx / width.
        fx: f32,
        /// fy / height.
        fy: f32,
        /// cx / width.
        cx: f32,
        /// cy / height.
        cy: f32,
    },
}

impl Default for CameraModel {
    fn default() -> Self {
        CameraModel::Fov(DEFAULT_HFOV_DEG)
    }
}

impl CameraModel {
    /// Intrinsics `k` of frames of `width × height` pixels, kept relative to that size; checked:
    /// positive finite focal lengths and a finite principal point, a positive size.
    pub fn from_pixels(k: Intrinsics, width: u32, height: u32) -> Result<Self, String> {
        if width == 0 || height == 0 {
            return Err(format!("the intrinsics' frame size must be positive, got {width}×{height}"));
        }
        if !(k.fx.is_finite() && k.fx > 0.0 && k.fy.is_finite() && k.fy > 0.0) {
            return Err(format!("focal lengths must be positive pixels, got fx {} fy {}", k.fx, k.fy));
        }
        if !(k.cx.is_finite() && k.cy.is_finite()) {
            return Err(format!("the principal point must be finite, got ({}, {})", k.cx, k.cy));
        }
        let (w, h) = (width as f32, height as f32);
        Ok(CameraModel::Relative { fx: k.fx / w, fy: k.fy / h, cx: k.cx / w, cy: k.cy / h })
    }

    /// A field of view in degrees, checked to lie in (1, 179).
    pub fn fov(hfov_deg: f32) -> Result<Self, String> {
        if hfov_deg.is_finite() && hfov_deg > 1.0 && hfov_deg < 179.0 {
            Ok(CameraModel::Fov(hfov_deg))
        } else {
            Err(format!("the horizontal field of view must be in (1, 179) degrees, got {hfov_deg}"))
        }
    }

    /// The intrinsics of a frame of `width × height` pixels.
    #[must_use]
    pub fn intrinsics(&self, width: u32, height: u32) -> Intrinsics {
        match *self {
            CameraModel::Fov(hfov) => Intrinsics::from_fov(width, height, hfov),
            CameraModel::Relative { fx, fy, cx, cy } => {
                let (w, h) = (width as f32, height as f32);
                Intrinsics { fx: fx * w, fy: fy * h, cx: cx * w, cy: cy * h }
            }
        }
    }
}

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

    crate::core_test!(camera_model_scales_with_the_frame, {
        // a 60° fov is the default, and the same at any size
        assert_eq!(CameraModel::default().intrinsics(640, 480), Intrinsics::from_fov(640, 480, 60.0));
        // intrinsics given for 1280×720 frames: at 640×360 (the tracker scaled the frame) half of each
        let k = Intrinsics { fx: 1000.0, fy: 1010.0, cx: 650.0, cy: 350.0 };
        let m = CameraModel::from_pixels(k, 1280, 720).unwrap();
        assert_eq!(m.intrinsics(1280, 720), k);
        let half = m.intrinsics(640, 360);
        assert!((half.fx - 500.0).abs() < 1e-3 && (half.fy - 505.0).abs() < 1e-3 && (half.cx - 325.0).abs() < 1e-3 && (half.cy - 175.0).abs() < 1e-3);
        // a point projects to the same place relative to the frame at either size
        let p = Vec3::new(0.03, -0.02, 0.5);
        let (a, b) = (k.project(p), half.project(p));
        assert!((a[0] / 1280.0 - b[0] / 640.0).abs() < 1e-6 && (a[1] / 720.0 - b[1] / 360.0).abs() < 1e-6);
        // refused by name
        assert!(CameraModel::from_pixels(Intrinsics { fx: -1.0, ..k }, 1280, 720).unwrap_err().contains("focal"));
        assert!(CameraModel::from_pixels(Intrinsics { cx: f32::NAN, ..k }, 1280, 720).unwrap_err().contains("principal"));
        assert!(CameraModel::from_pixels(k, 0, 720).unwrap_err().contains("size"));
        assert!(CameraModel::fov(179.0).is_err() && CameraModel::fov(f32::NAN).is_err());
        assert_eq!(CameraModel::fov(75.0).unwrap().intrinsics(800, 600), Intrinsics::from_fov(800, 600, 75.0));
    });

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
