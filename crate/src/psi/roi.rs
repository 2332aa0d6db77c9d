//! Regions of interest: rotated rectangles around a hand, their crops and the way back.
//!
//! All in image pixels (OpenCV convention: pixel `i` has its centre at `i`). Rules as MediaPipe's
//! hand graphs have them:
//! * from a palm: rotation that brings keypoint 0 (wrist) → 2 (middle MCP) to 90°, shift y by
//!   −0.5 box heights, square on the long side, scale 2.6;
//! * from landmarks (tracking): rotation from the wrist to the mean of the middle MCP and the
//!   index/ring MCP midpoint, the rotated bounding box of 12 palm-side landmarks, shift y by −0.1,
//!   square on the long side, scale 2.0.
//!
//! A crop maps output pixel `(u, v)` of an `S × S` tensor to `c + R(θ)·((u/S − ½)·w, (v/S − ½)·h)`
//! with bilinear sampling in OpenCV's fixed-point arithmetic, straight from the 8-bit frame; outside
//! the image the border is replicated for landmark crops and black for the palm letterbox, as
//! MediaPipe's `ImageToTensorCalculator` does.

use super::PsiError;
use image::RgbImage;

/// A rotated rectangle in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotatedRect {
    /// Centre x.
    pub cx: f32,
    /// Centre y.
    pub cy: f32,
    /// Width.
    pub w: f32,
    /// Height.
    pub h: f32,
    /// Rotation in radians (clockwise in the image, y down).
    pub rotation: f32,
}

/// Wraps an angle into [−π, π).
#[must_use]
pub fn normalize_radians(a: f32) -> f32 {
    use std::f32::consts::PI;
    a - 2.0 * PI * ((a + PI) / (2.0 * PI)).floor()
}

fn rotation_to_vertical(x0: f32, y0: f32, x1: f32, y1: f32) -> f32 {
    normalize_radians(std::f32::consts::FRAC_PI_2 - (-(y1 - y0)).atan2(x1 - x0))
}

impl RotatedRect {
    /// Shifts (in units of the rect's size, along its rotated axes), squares on the long side and
    /// scales, as MediaPipe's `RectTransformationCalculator`.
    #[must_use]
    pub fn transformed(self, scale: f32, shift_x: f32, shift_y: f32) -> Self {
        let (s, c) = self.rotation.sin_cos();
        let dx = self.w * shift_x * c - self.h * shift_y * s;
        let dy = self.w * shift_x * s + self.h * shift_y * c;
        let side = self.w.max(self.h);
        RotatedRect { cx: self.cx + dx, cy: self.cy + dy, w: side * scale, h: side * scale, rotation: self.rotation }
    }

    /// Maps a point of the unit square of the rect (0..1 in both) to image pixels.
    #[inline]
    #[must_use]
    pub fn to_image(&self, a: f32, b: f32) -> [f32; 2] {
        let (s, c) = self.rotation.sin_cos();
        let (x, y) = ((a - 0.5) * self.w, (b - 0.5) * self.h);
        [self.cx + c * x - s * y, self.cy + s * x + c * y]
    }

    /// Intersection over union of the axis-aligned bounding boxes (used to merge ROIs).
    #[must_use]
    pub fn bbox_iou(&self, o: &RotatedRect) -> f32 {
        let bb = |r: &RotatedRect| {
            let pts = [r.to_image(0.0, 0.0), r.to_image(1.0, 0.0), r.to_image(0.0, 1.0), r.to_image(1.0, 1.0)];
            let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
            for p in pts {
                x0 = x0.min(p[0]);
                y0 = y0.min(p[1]);
                x1 = x1.max(p[0]);
                y1 = y1.max(p[1]);
            }
            (x0, y0, x1, y1)
        };
        let (a, b) = (bb(self), bb(o));
        let iw = (a.2.min(b.2) - a.0.max(b.0)).max(0.0);
        let ih = (a.3.min(b.3) - a.1.max(b.1)).max(0.0);
        let inter = iw * ih;
        let union = (a.2 - a.0) * (a.3 - a.1) + (b.2 - b.0) * (b.3 - b.1) - inter;
        if union > 0.0 {
            inter / union
        } else {
            0.0
        }
    }
}

/// The landmark ROI from a palm detection given in image-normalised coordinates.
#[must_use]
pub fn rect_from_palm(cx: f32, cy: f32, w: f32, h: f32, keypoints: &[[f32; 2]; 7], width: u32, height: u32) -> RotatedRect {
    let (fw, fh) = (width as f32, height as f32);
    let rotation = rotation_to_vertical(keypoints[0][0] * fw, keypoints[0][1] * fh, keypoints[2][0] * fw, keypoints[2][1] * fh);
    RotatedRect { cx: cx * fw, cy: cy * fh, w: w * fw, h: h * fh, rotation }.transformed(2.6, 0.0, -0.5)
}

/// Landmarks used for the tracking ROI: wrist, thumb CMC/MCP/IP, and the MCP and PIP of each finger.
const TRACKING_SUBSET: [usize; 12] = [0, 1, 2, 3, 5, 6, 9, 10, 13, 14, 17, 18];

/// The next frame's ROI from this frame's landmarks (pixels).
#[must_use]
pub fn rect_from_landmarks(lm: &[[f32; 3]; 21]) -> RotatedRect {
    let (x0, y0) = (lm[0][0], lm[0][1]);
    let x1 = ((lm[5][0] + lm[13][0]) / 2.0 + lm[9][0]) / 2.0;
    let y1 = ((lm[5][1] + lm[13][1]) / 2.0 + lm[9][1]) / 2.0;
    let rotation = rotation_to_vertical(x0, y0, x1, y1);
    let (mut ax0, mut ay0, mut ax1, mut ay1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for &i in &TRACKING_SUBSET {
        ax0 = ax0.min(lm[i][0]);
        ax1 = ax1.max(lm[i][0]);
        ay0 = ay0.min(lm[i][1]);
        ay1 = ay1.max(lm[i][1]);
    }
    let (acx, acy) = ((ax0 + ax1) / 2.0, (ay0 + ay1) / 2.0);
    let (s, c) = (-rotation).sin_cos();
    let (mut px0, mut py0, mut px1, mut py1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for &i in &TRACKING_SUBSET {
        let (x, y) = (lm[i][0] - acx, lm[i][1] - acy);
        let (px, py) = (x * c - y * s, x * s + y * c);
        px0 = px0.min(px);
        px1 = px1.max(px);
        py0 = py0.min(py);
        py1 = py1.max(py);
    }
    let (pcx, pcy) = ((px0 + px1) / 2.0, (py0 + py1) / 2.0);
    let (s, c) = rotation.sin_cos();
    RotatedRect { cx: pcx * c - pcy * s + acx, cy: pcx * s + pcy * c + acy, w: px1 - px0, h: py1 - py0, rotation }.transformed(2.0, 0.0, -0.1)
}

/// Border handling of a crop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Border {
    /// Replicate the edge pixels (landmark crops).
    Replicate,
    /// Black (the palm letterbox).
    Zero,
}

/// Crops `rect` out of an 8-bit RGB frame into a `size × size` RGB tensor in [0, 1] (NHWC,
/// batch 1), with the arithmetic of OpenCV's `warpPerspective` on 8-bit images (`INTER_LINEAR`),
/// which MediaPipe's CPU `ImageToTensorCalculator` uses: source positions in f64 rounded (half to
/// even) to 1/32 pixel, the four taps blended with integer weights `(32 − fx)(32 − fy)…` and the
/// sum rounded half up to an 8-bit level. Only the taps are read, so a crop costs the same
/// whatever the frame's size.
///
/// The landmark model is that sensitive: on the test photos the largest landmark distance to
/// mediapipe is 1.46 px this way; an f32 blend without the 1/32 quantisation gave 3.6 px, without
/// the 8-bit rounding 2.6 px, and imageproc's truncating blend on u8 images 4.7 px. `tests/psi.rs`
/// checks these crops against `cv2.warpPerspective` and the landmarks against mediapipe's.
#[must_use]
pub fn crop(image: &RgbImage, rect: &RotatedRect, size: u32, border: Border) -> Vec<f32> {
    let levels: [f32; 256] = std::array::from_fn(|i| i as f32 / 255.0);
    let n = size as usize;
    let mut out = vec![0.0; n * n * 3];
    let (w, h) = (i64::from(image.width()), i64::from(image.height()));
    if w == 0 || h == 0 {
        return out;
    }
    let src = image.as_raw().as_slice();
    // output pixel (u, v) reads c + R(θ)·((u/S − ½)·w, (v/S − ½)·h): in 1/32 pixels, affine in u, v
    let (sin, cos) = f64::from(rect.rotation).sin_cos();
    let (rw, rh, s) = (f64::from(rect.w), f64::from(rect.h), f64::from(size));
    let (du, dv) = ([32.0 * cos * rw / s, 32.0 * sin * rw / s], [-32.0 * sin * rh / s, 32.0 * cos * rh / s]);
    let origin = [32.0 * (f64::from(rect.cx) - cos * rw / 2.0 + sin * rh / 2.0), 32.0 * (f64::from(rect.cy) - sin * rw / 2.0 - cos * rh / 2.0)];
    // rounds half to even (cvRound) without a libm call, exact for |p| < 2⁵¹: positions are first
    // clamped to ±10¹² (far outside any frame) and NaN becomes 0
    let round = |p: f64| {
        const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 · 2⁵²
        ((p.clamp(-1e12, 1e12) + MAGIC) - MAGIC) as i64
    };
    // the three channels of pixel (x, y) with the border rule for positions outside the image
    let tap = |x: i64, y: i64| -> [u32; 3] {
        let inside = (0..w).contains(&x) && (0..h).contains(&y);
        let (x, y) = match border {
            _ if inside => (x, y),
            Border::Replicate => (x.clamp(0, w - 1), y.clamp(0, h - 1)),
            Border::Zero => return [0; 3],
        };
        let i = 3 * (y * w + x) as usize;
        [u32::from(src[i]), u32::from(src[i + 1]), u32::from(src[i + 2])]
    };
    let row_bytes = 3 * w as usize;
    for (v, row) in out.chunks_exact_mut(3 * n).enumerate() {
        let start = [origin[0] + v as f64 * dv[0], origin[1] + v as f64 * dv[1]];
        for (u, px) in row.chunks_exact_mut(3).enumerate() {
            let (qx, qy) = (round(start[0] + u as f64 * du[0]), round(start[1] + u as f64 * du[1]));
            let (x0, y0, fx, fy) = (qx >> 5, qy >> 5, (qx & 31) as u32, (qy & 31) as u32);
            let taps = if x0 >= 0 && x0 + 1 < w && y0 >= 0 && y0 + 1 < h {
                let i = 3 * (y0 * w + x0) as usize;
                let (a, b) = (&src[i..i + 6], &src[i + row_bytes..i + row_bytes + 6]);
                let p = |t: &[u8], k: usize| [u32::from(t[k]), u32::from(t[k + 1]), u32::from(t[k + 2])];
                [p(a, 0), p(a, 3), p(b, 0), p(b, 3)]
            } else {
                [tap(x0, y0), tap(x0 + 1, y0), tap(x0, y0 + 1), tap(x0 + 1, y0 + 1)]
            };
            for (c, value) in px.iter_mut().enumerate() {
                let top = (32 - fx) * taps[0][c] + fx * taps[1][c];
                let bottom = (32 - fx) * taps[2][c] + fx * taps[3][c];
                let sum = (32 - fy) * top + fy * bottom; // ≤ 255 · 1024
                *value = levels[((sum + 512) >> 10) as usize];
            }
        }
    }
    out
}

/// The square that letterboxes the whole image (palm detection input).
#[must_use]
pub fn letterbox_rect(width: u32, height: u32) -> RotatedRect {
    let side = width.max(height) as f32;
    RotatedRect { cx: width as f32 / 2.0, cy: height as f32 / 2.0, w: side, h: side, rotation: 0.0 }
}

/// Values of one landmark output: 21 landmarks × (x, y, z).
pub const LANDMARK_VALUES: usize = 63;

/// The 21 landmarks of a landmark model output, or a [`PsiError::Inference`] for an output of
/// another size (another model's).
fn landmark_triples(raw: &[f32], what: &str) -> Result<[[f32; 3]; 21], PsiError> {
    if raw.len() != LANDMARK_VALUES {
        return Err(PsiError::Inference { name: "hand landmark", reason: format!("{} {what} values, {LANDMARK_VALUES} expected", raw.len()) });
    }
    Ok(std::array::from_fn(|i| [raw[3 * i], raw[3 * i + 1], raw[3 * i + 2]]))
}

/// Landmarks from crop pixels (`size` units) to image pixels; z scaled like x. `raw` holds the
/// 63 values of the landmark model's first output (else a [`PsiError::Inference`]).
pub fn project_landmarks(raw: &[f32], rect: &RotatedRect, size: f32) -> Result<[[f32; 3]; 21], PsiError> {
    Ok(landmark_triples(raw, "image landmark")?.map(|[x, y, z]| {
        let p = rect.to_image(x / size, y / size);
        [p[0], p[1], z / size * rect.w]
    }))
}

/// World landmarks (metres, crop orientation) rotated into image orientation. `raw` holds the
/// 63 values of the landmark model's last output (else a [`PsiError::Inference`]).
pub fn rotate_world(raw: &[f32], rotation: f32) -> Result<[[f32; 3]; 21], PsiError> {
    let (s, c) = rotation.sin_cos();
    Ok(landmark_triples(raw, "world landmark")?.map(|[x, y, z]| [c * x - s * y, s * x + c * y, z]))
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::core_test!(unrotated_crop_of_the_whole_image_is_a_resize, {
        let img = RgbImage::from_fn(64, 64, |x, y| image::Rgb([(x * 4) as u8, (y * 4) as u8, 0]));
        let rect = RotatedRect { cx: 32.0, cy: 32.0, w: 64.0, h: 64.0, rotation: 0.0 };
        let t = crop(&img, &rect, 64, Border::Replicate);
        assert_eq!(t.len(), 64 * 64 * 3);
        // output pixel (20, 10) samples source (20, 10) exactly (c + (u/S − ½)·w = u)
        assert!((t[(10 * 64 + 20) * 3] - 80.0 / 255.0).abs() < 1e-6);
        assert!((t[(10 * 64 + 20) * 3 + 1] - 40.0 / 255.0).abs() < 1e-6);
        assert!(crop(&RgbImage::new(0, 0), &rect, 4, Border::Replicate).iter().all(|&v| v == 0.0));
    });

    crate::core_test!(crop_blends_in_opencv_fixed_point, {
        // a 2 × 2 image sampled between its pixels: OpenCV's weights are multiples of 1/32 and the
        // sum is rounded half up (an f32 blend rounds 127.5 either way, depending on its errors)
        let img = RgbImage::from_fn(2, 2, |x, y| image::Rgb([(255 * x) as u8, (100 * y + 1) as u8, [[0, 3], [7, 250]][y as usize][x as usize]]));
        let at = |x: f32, y: f32, border| crop(&img, &RotatedRect { cx: x + 0.5, cy: y + 0.5, w: 1.0, h: 1.0, rotation: 0.0 }, 1, border);
        let level = |v: &[f32]| v.iter().map(|c| (c * 255.0).round() as u32).collect::<Vec<_>>();
        // x = 0.5: (16·0 + 16·255)/32 = 127.5 → 128; y = 0.25: 1·¾ + 101·¼ = 26; ((0 + 3)/2·¾ + (7 + 250)/2·¼ = 33.25 → 33
        assert_eq!(level(&at(0.5, 0.25, Border::Replicate)), [128, 26, 33]);
        // positions round to the nearest 1/32 px: just under 0.5 + 1/64 reads as 0.5, just over as 0.53125
        assert_eq!(level(&at(0.5 + 1.0 / 64.0 - 1e-4, 0.0, Border::Replicate)), [128, 1, 2]);
        assert_eq!(level(&at(0.5 + 1.0 / 64.0 + 1e-4, 0.0, Border::Replicate)), [135, 1, 2]);
        // outside: replicated edge, or black taps blended in
        assert_eq!(level(&at(-3.0, 1.0, Border::Replicate)), [0, 101, 7]);
        assert_eq!(level(&at(1.5, 1.0, Border::Zero)), [128, 51, 125]);
        assert_eq!(level(&at(f32::NAN, 0.0, Border::Zero)), [0, 1, 0]);
    });

    crate::core_test!(crop_is_within_a_level_of_an_f32_bilinear_warp, {
        // imageproc's bilinear warp in f32 (the previous implementation) at the same 1/32-pixel
        // positions: taps, weights and both borders agree, anywhere in or out of the frame (the
        // positions themselves are held to OpenCV's by tests/psi.rs)
        use imageproc::geometric_transformations::{warp_into_with, Border as ImBorder, Interpolation};
        let mut rng = crate::testing::SeededRng::new(11);
        let img = RgbImage::from_fn(120, 90, |x, y| image::Rgb([(x * 2 + y) as u8, (y * 3) as u8, ((x * y) % 251) as u8]));
        let full: image::Rgb32FImage = image::buffer::ConvertBuffer::convert(&img);
        let reference = |r: &RotatedRect, size: u32, border: Border| {
            let s = f64::from(size);
            let (sin, cos) = f64::from(r.rotation).sin_cos();
            let mut out = image::Rgb32FImage::new(size, size);
            let extend = if border == Border::Zero { ImBorder::Constant(image::Rgb([0.0; 3])) } else { ImBorder::Replicate };
            let q = |p: f64| ((p * 32.0).round_ties_even() / 32.0) as f32;
            let map = |u: f32, v: f32| {
                let (x, y) = ((f64::from(u) / s - 0.5) * f64::from(r.w), (f64::from(v) / s - 0.5) * f64::from(r.h));
                (q(f64::from(r.cx) + cos * x - sin * y), q(f64::from(r.cy) + sin * x + cos * y))
            };
            warp_into_with(&full, map, Interpolation::Bilinear, extend, &mut out);
            out.into_raw().into_iter().map(|v| (v * 255.0).round() / 255.0).collect::<Vec<f32>>()
        };
        let mut rects = vec![
            RotatedRect { cx: 60.0, cy: 45.0, w: 40.0, h: 40.0, rotation: 0.0 },
            RotatedRect { cx: 5.0, cy: 80.0, w: 50.0, h: 50.0, rotation: 0.7 },
            RotatedRect { cx: -40.0, cy: 20.0, w: 30.0, h: 30.0, rotation: -1.2 },
            RotatedRect { cx: 118.3, cy: 2.7, w: 200.0, h: 200.0, rotation: 2.9 },
            letterbox_rect(120, 90),
        ];
        for _ in 0..20 {
            let s = rng.range(10.0, 160.0);
            rects.push(RotatedRect { cx: rng.range(-10.0, 130.0), cy: rng.range(-10.0, 100.0), w: s, h: s, rotation: rng.range(-3.0, 3.0) });
        }
        for r in &rects {
            for border in [Border::Replicate, Border::Zero] {
                let (a, b) = (reference(r, 32, border), crop(&img, r, 32, border));
                let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
                assert!(worst <= 1.0 / 255.0 + 1e-6, "{r:?} {border:?}: {worst}");
                let same = a.iter().zip(&b).filter(|(x, y)| x == y).count();
                assert!(same as f32 >= 0.99 * a.len() as f32, "{r:?} {border:?}: {same} of {}", a.len());
            }
        }
    });

    crate::core_test!(projection_inverts_the_crop_mapping, {
        let rect = RotatedRect { cx: 100.0, cy: 80.0, w: 60.0, h: 60.0, rotation: 0.7 };
        let raw: Vec<f32> = (0..63).map(|i| (i * 7 % 224) as f32).collect();
        let p = project_landmarks(&raw, &rect, 224.0).unwrap();
        let q = rect.to_image(raw[0] / 224.0, raw[1] / 224.0);
        assert_eq!([p[0][0], p[0][1]], q);
        assert_eq!([p[20][0], p[20][1]], rect.to_image(raw[60] / 224.0, raw[61] / 224.0));
        let w = rotate_world(&raw, std::f32::consts::FRAC_PI_2).unwrap();
        assert!((w[1][0] + raw[4]).abs() < 1e-4 && (w[1][1] - raw[3]).abs() < 1e-4 && w[1][2] == raw[5]);
        // the rect centre maps to itself and 90° rotations swap the axes
        assert_eq!(rect.to_image(0.5, 0.5), [100.0, 80.0]);
        assert!((normalize_radians(3.0 * std::f32::consts::PI) + std::f32::consts::PI).abs() < 1e-5);
    });

    // issue #16: a landmark output of another size was indexed unchecked (a panic, in wasm a trap)
    crate::core_test!(landmark_outputs_of_the_wrong_size_are_errors, {
        let rect = RotatedRect { cx: 100.0, cy: 80.0, w: 60.0, h: 60.0, rotation: 0.7 };
        for n in [0, 3, 60, 62, 64, 126] {
            let raw = vec![1.0; n];
            assert!(matches!(project_landmarks(&raw, &rect, 224.0), Err(PsiError::Inference { .. })), "{n} values");
            let e = rotate_world(&raw, 0.3).unwrap_err().to_string();
            assert!(e.contains(&format!("{n} world landmark values, 63 expected")), "{e}");
        }
    });

    crate::core_test!(landmark_rect_is_upright_for_an_upright_hand, {
        // a hand pointing up (fingers at smaller y): rotation 0
        let mut lm = [[0.0f32; 3]; 21];
        for (i, p) in lm.iter_mut().enumerate() {
            let finger = if i == 0 { 2.0 } else { ((i - 1) / 4) as f32 };
            *p = [100.0 + 10.0 * finger, 200.0 - 8.0 * (((i + 3) % 4) as f32 + 1.0) * (i > 0) as u8 as f32, 0.0];
        }
        lm[0] = [120.0, 220.0, 0.0];
        let r = rect_from_landmarks(&lm);
        assert!(r.rotation.abs() < 0.3, "{}", r.rotation);
        assert!(r.w > 0.0 && (r.w - r.h).abs() < 1e-3);
    });
}
