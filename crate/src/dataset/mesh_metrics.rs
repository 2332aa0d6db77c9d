//! Mesh reconstruction metrics against ground truth of the same topology: correspondence error
//! (L1-Corr), Chamfer L1 distance (CD) and volumetric IoU, as the paper reports them.
//!
//! - **L1-Corr**: mean Euclidean distance between each predicted vertex and the ground-truth
//!   position of the *same* vertex (dense correspondence; the template's vertices are the queries).
//! - **CD**: symmetric Chamfer-L1 of Occupancy Networks, ½ (mean‖x → Y‖ + mean‖y → X‖), between
//!   [`SURFACE_SAMPLES`] points sampled area-uniformly on each surface (k-d tree nearest neighbours).
//! - **IoU**: of the two solids on a [`VOXEL`] grid over their joint bounding box. The template is
//!   open at the wrist, so each boundary loop is sealed by a fan around its centroid
//!   ([`Sealer`]); inside-ness is the parity of ray crossings along z through each voxel column.

use glam::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};

/// Points sampled on each surface for the Chamfer distance.
pub const SURFACE_SAMPLES: usize = 4096;
/// Voxel edge for the IoU, metres.
pub const VOXEL: f32 = 0.002;

/// Seals a triangle mesh's boundary loops with fans (the same loops for every pose).
pub struct Sealer {
    triangles: Vec<[u32; 3]>,
    loops: Vec<Vec<u32>>,
}

impl Sealer {
    /// Finds the boundary loops of `triangles` (edges used once, chained head to tail).
    #[must_use]
    pub fn new(triangles: &[[u32; 3]]) -> Self {
        use std::collections::HashMap;
        let mut count: HashMap<(u32, u32), i32> = HashMap::new();
        for t in triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *count.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        // directed boundary edges, in the triangles' winding
        let mut next: HashMap<u32, u32> = HashMap::new();
        for t in triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if count[&(a.min(b), a.max(b))] == 1 {
                    next.insert(a, b);
                }
            }
        }
        let mut loops = Vec::new();
        while let Some(&start) = next.keys().min() {
            let mut lp = vec![start];
            let mut v = next.remove(&start).expect("present");
            while v != start {
                lp.push(v);
                match next.remove(&v) {
                    Some(n) => v = n,
                    None => break,
                }
            }
            if lp.len() >= 3 {
                loops.push(lp);
            }
        }
        Sealer { triangles: triangles.to_vec(), loops }
    }

    /// Boundary loops found.
    #[must_use]
    pub fn loops(&self) -> usize {
        self.loops.len()
    }

    /// The sealed triangles of a mesh with these `positions` (`3 × V`).
    #[must_use]
    pub fn sealed(&self, positions: &[f32]) -> Vec<[Vec3; 3]> {
        let p = |i: u32| Vec3::from_slice(&positions[3 * i as usize..]);
        let mut out: Vec<[Vec3; 3]> = self.triangles.iter().map(|t| [p(t[0]), p(t[1]), p(t[2])]).collect();
        for lp in &self.loops {
            let c = lp.iter().map(|&i| p(i)).sum::<Vec3>() / lp.len() as f32;
            for k in 0..lp.len() {
                // reversed winding: the cap closes the surface the loop bounds
                out.push([p(lp[(k + 1) % lp.len()]), p(lp[k]), c]);
            }
        }
        out
    }
}

/// Mean distance between corresponding vertices (`3 × V` each), metres.
#[must_use]
pub fn correspondence_error(pred: &[f32], truth: &[f32]) -> f64 {
    let n = pred.len() / 3;
    let sum: f64 = pred.chunks_exact(3).zip(truth.chunks_exact(3)).map(|(a, b)| f64::from((Vec3::from_slice(a) - Vec3::from_slice(b)).length())).sum();
    sum / n.max(1) as f64
}

/// `count` points sampled area-uniformly on `triangles` (deterministic in `seed`).
#[must_use]
pub fn surface_samples(triangles: &[[Vec3; 3]], count: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut cum = Vec::with_capacity(triangles.len());
    let mut total = 0.0f64;
    for t in triangles {
        total += f64::from((t[1] - t[0]).cross(t[2] - t[0]).length()) * 0.5;
        cum.push(total);
    }
    let mut rng = fastrand::Rng::with_seed(seed);
    (0..count)
        .map(|_| {
            let r = rng.f64() * total;
            let i = cum.partition_point(|&c| c < r).min(triangles.len() - 1);
            let (mut u, mut v) = (rng.f32(), rng.f32());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            let t = &triangles[i];
            (t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v).to_array()
        })
        .collect()
}

/// Symmetric Chamfer-L1 distance between two point sets, metres.
#[must_use]
pub fn chamfer_l1(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    let one_way = |from: &[[f32; 3]], to: &[[f32; 3]]| -> f64 {
        let tree: ImmutableKdTree<f32, 3> = ImmutableKdTree::new_from_slice(to);
        from.iter().map(|q| f64::from(tree.nearest_one::<SquaredEuclidean>(q).distance.sqrt())).sum::<f64>() / from.len().max(1) as f64
    };
    0.5 * (one_way(a, b) + one_way(b, a))
}

/// Volumetric IoU of two closed triangle soups on a `voxel` grid.
#[must_use]
pub fn volume_iou(a: &[[Vec3; 3]], b: &[[Vec3; 3]], voxel: f32) -> f64 {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for t in a.iter().chain(b) {
        for p in t {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return 0.0;
    }
    lo -= Vec3::splat(voxel);
    let dims = ((hi - lo) / voxel).ceil().as_uvec3() + 1;
    let (nx, ny, nz) = (dims.x as usize, dims.y as usize, dims.z as usize);
    let occ_a = occupancy(a, lo, voxel, nx, ny, nz);
    let occ_b = occupancy(b, lo, voxel, nx, ny, nz);
    let (mut inter, mut union) = (0usize, 0usize);
    for (x, y) in occ_a.iter().zip(&occ_b) {
        inter += usize::from(*x && *y);
        union += usize::from(*x || *y);
    }
    if union == 0 {
        0.0
    } else {
        inter as f64 / union as f64
    }
}

/// Inside-ness of voxel centres by the parity of crossings of a ray along +z per column.
fn occupancy(tris: &[[Vec3; 3]], lo: Vec3, voxel: f32, nx: usize, ny: usize, nz: usize) -> Vec<bool> {
    let mut hits: Vec<Vec<f32>> = vec![Vec::new(); nx * ny];
    for t in tris {
        let (a, b, c) = (t[0], t[1], t[2]);
        let det = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
        if det.abs() < 1e-14 {
            continue;
        }
        let cell = |v: f32, o: f32| ((v - o) / voxel - 0.5).ceil().max(0.0) as usize;
        let (i0, i1) = (cell(a.x.min(b.x).min(c.x), lo.x), cell(a.x.max(b.x).max(c.x), lo.x).min(nx));
        let (j0, j1) = (cell(a.y.min(b.y).min(c.y), lo.y), cell(a.y.max(b.y).max(c.y), lo.y).min(ny));
        for j in j0..j1 {
            let y = lo.y + (j as f32 + 0.5) * voxel;
            for i in i0..i1 {
                let x = lo.x + (i as f32 + 0.5) * voxel;
                let u = ((x - a.x) * (c.y - a.y) - (c.x - a.x) * (y - a.y)) / det;
                let v = ((b.x - a.x) * (y - a.y) - (x - a.x) * (b.y - a.y)) / det;
                // half-open edge rule: a column through a shared edge counts once
                if u >= 0.0 && v >= 0.0 && u + v < 1.0 {
                    hits[j * nx + i].push(a.z + u * (b.z - a.z) + v * (c.z - a.z));
                }
            }
        }
    }
    let mut occ = vec![false; nx * ny * nz];
    for (col, zs) in hits.iter_mut().enumerate() {
        if zs.len() < 2 {
            continue;
        }
        zs.sort_by(f32::total_cmp);
        for k in 0..nz {
            let z = lo.z + (k as f32 + 0.5) * voxel;
            let below = zs.partition_point(|&h| h < z);
            occ[col * nz + k] = below % 2 == 1;
        }
    }
    occ
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::template::{HandTemplate, Handedness};

    #[test]
    fn identical_meshes_score_perfectly_and_a_shift_is_measured() {
        let t = HandTemplate::builtin(Handedness::Right);
        let sealer = Sealer::new(t.triangles());
        assert!(sealer.loops() >= 1, "the template is open at the wrist");
        let p: Vec<f32> = t.positions().iter().flatten().copied().collect();
        let tris = sealer.sealed(&p);
        assert!((volume_iou(&tris, &tris, VOXEL) - 1.0).abs() < 1e-12);
        let shifted: Vec<f32> = p.chunks_exact(3).flat_map(|c| [c[0] + 0.003, c[1], c[2]]).collect();
        assert!((correspondence_error(&shifted, &p) - 0.003).abs() < 1e-6);
        let (sa, sb) = (surface_samples(&tris, SURFACE_SAMPLES, 1), surface_samples(&sealer.sealed(&shifted), SURFACE_SAMPLES, 1));
        let cd = chamfer_l1(&sa, &sb);
        assert!(cd > 0.0005 && cd < 0.003, "{cd}");
        let iou = volume_iou(&tris, &sealer.sealed(&shifted), VOXEL);
        assert!(iou > 0.2 && iou < 0.95, "{iou}");
    }

    #[test]
    fn sealed_template_is_a_closed_solid_of_hand_volume() {
        let t = HandTemplate::builtin(Handedness::Right);
        let p: Vec<f32> = t.positions().iter().flatten().copied().collect();
        let tris = Sealer::new(t.triangles()).sealed(&p);
        // volume by the divergence theorem: a closed, consistently wound hand is 250–600 ml
        let vol: f32 = tris.iter().map(|t| t[0].dot(t[1].cross(t[2])) / 6.0).sum();
        assert!(vol.abs() > 250e-6 && vol.abs() < 600e-6, "{} ml", vol * 1e6);
    }
}
