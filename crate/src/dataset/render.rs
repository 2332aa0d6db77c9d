//! A small software rasteriser: skinned hands as RGB camera frames for the estimator.
//!
//! Pinhole camera (the estimator's default intrinsics), z-buffered triangles with perspective-
//! correct normals, Lambert shading with a key light, ambient and a rim term, a skin tone per
//! hand, and a cluttered background (gradient, rectangles, pixel noise). Written here because no
//! kept crate rasterises a skinned mesh into an `image::RgbImage` without a GPU; it is ~100 lines
//! and only feeds the data generator.

use crate::camera::Intrinsics;
use glam::{Vec2, Vec3};
use image::{Rgb, RgbImage};

/// How a frame is lit and coloured.
#[derive(Clone, Debug, PartialEq)]
pub struct Look {
    /// Direction the key light shines along (camera frame).
    pub light: Vec3,
    /// Ambient level.
    pub ambient: f32,
    /// Skin albedo per hand (linear 0..1).
    pub skin: Vec<[f32; 3]>,
    /// Background seed.
    pub background_seed: u64,
}

impl Look {
    /// A random look for `hands` hands.
    pub fn random(rng: &mut fastrand::Rng, hands: usize) -> Self {
        const TONES: [[f32; 3]; 6] = [[0.96, 0.80, 0.69], [0.92, 0.72, 0.58], [0.84, 0.62, 0.47], [0.70, 0.50, 0.36], [0.55, 0.38, 0.26], [0.40, 0.27, 0.19]];
        let light = Vec3::new(rng.f32() - 0.5, rng.f32() - 0.2, 0.6 + 0.4 * rng.f32()).normalize();
        Look {
            light,
            ambient: 0.25 + 0.25 * rng.f32(),
            skin: (0..hands)
                .map(|_| {
                    let t = TONES[rng.usize(..TONES.len())];
                    let j = 0.9 + 0.2 * rng.f32();
                    [t[0] * j, t[1] * j, t[2] * j].map(|c| c.min(1.0))
                })
                .collect(),
            background_seed: rng.u64(..),
        }
    }
}

fn background(w: u32, h: u32, seed: u64) -> RgbImage {
    let mut rng = fastrand::Rng::with_seed(seed);
    let c0 = [rng.u8(..), rng.u8(..), rng.u8(..)].map(f32::from);
    let c1 = [rng.u8(..), rng.u8(..), rng.u8(..)].map(f32::from);
    let mut img = RgbImage::from_fn(w, h, |_, y| {
        let a = y as f32 / h as f32;
        Rgb(std::array::from_fn(|k| (c0[k] * (1.0 - a) + c1[k] * a) as u8))
    });
    for _ in 0..rng.usize(4..14) {
        let (x0, y0) = (rng.u32(..w), rng.u32(..h));
        let (rw, rh) = (rng.u32(4..w / 2), rng.u32(4..h / 2));
        let col = Rgb([rng.u8(..), rng.u8(..), rng.u8(..)]);
        for y in y0..(y0 + rh).min(h) {
            for x in x0..(x0 + rw).min(w) {
                img.put_pixel(x, y, col);
            }
        }
    }
    for p in img.pixels_mut() {
        let n = rng.i16(-6..=6);
        p.0 = p.0.map(|c| (i16::from(c) + n).clamp(0, 255) as u8);
    }
    img
}

/// Renders hands (vertices and normals, `3 × V` each, camera frame) with shared triangles.
#[must_use]
pub fn render(k: &Intrinsics, width: u32, height: u32, hands: &[(&[f32], &[f32])], triangles: &[[u32; 3]], look: &Look) -> RgbImage {
    let mut img = background(width, height, look.background_seed);
    let mut depth = vec![f32::INFINITY; (width * height) as usize];
    for (hi, (verts, normals)) in hands.iter().enumerate() {
        let skin = look.skin.get(hi).copied().unwrap_or([0.9, 0.7, 0.6]);
        let proj: Vec<(Vec2, f32)> = verts
            .chunks_exact(3)
            .map(|p| {
                let z = p[2].max(1e-4);
                (Vec2::new(k.fx * p[0] / z + k.cx, k.fy * p[1] / z + k.cy), z)
            })
            .collect();
        for t in triangles {
            let [a, b, c] = t.map(|i| i as usize);
            let (pa, pb, pc) = (proj[a], proj[b], proj[c]);
            if pa.1 < 0.05 || pb.1 < 0.05 || pc.1 < 0.05 {
                continue;
            }
            let area = (pb.0 - pa.0).perp_dot(pc.0 - pa.0);
            if area.abs() < 1e-9 {
                continue;
            }
            let minx = pa.0.x.min(pb.0.x).min(pc.0.x).floor().max(0.0) as u32;
            let maxx = pa.0.x.max(pb.0.x).max(pc.0.x).ceil().min(width as f32 - 1.0) as i64;
            let miny = pa.0.y.min(pb.0.y).min(pc.0.y).floor().max(0.0) as u32;
            let maxy = pa.0.y.max(pb.0.y).max(pc.0.y).ceil().min(height as f32 - 1.0) as i64;
            let n = |i: usize| Vec3::from_slice(&normals[3 * i..3 * i + 3]);
            let (na, nb, nc) = (n(a), n(b), n(c));
            for y in miny as i64..=maxy {
                for x in minx as i64..=maxx {
                    let p = Vec2::new(x as f32, y as f32);
                    let w0 = (pb.0 - p).perp_dot(pc.0 - p) / area;
                    let w1 = (pc.0 - p).perp_dot(pa.0 - p) / area;
                    let w2 = 1.0 - w0 - w1;
                    if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                        continue;
                    }
                    // perspective-correct interpolation
                    let iz = w0 / pa.1 + w1 / pb.1 + w2 / pc.1;
                    let z = 1.0 / iz;
                    let di = (y as u32 * width + x as u32) as usize;
                    if z >= depth[di] {
                        continue;
                    }
                    depth[di] = z;
                    let mut nn = ((na * (w0 / pa.1) + nb * (w1 / pb.1) + nc * (w2 / pc.1)) * z).normalize_or_zero();
                    let view = -Vec3::new((x as f32 - k.cx) / k.fx, (y as f32 - k.cy) / k.fy, 1.0).normalize();
                    if nn.dot(view) < 0.0 {
                        nn = -nn;
                    }
                    let diffuse = (-look.light).dot(nn).max(0.0);
                    let rim = (1.0 - nn.dot(view).max(0.0)).powi(3) * 0.15;
                    let shade = look.ambient + (1.0 - look.ambient) * diffuse;
                    let px = skin.map(|s| ((s * shade + rim).min(1.0) * 255.0) as u8);
                    img.put_pixel(x as u32, y as u32, Rgb(px));
                }
            }
        }
    }
    img
}
