//! A 4×8 f32 matrix-product kernel for tract in wasm+SIMD, registered with tract-linalg's own kernel
//! and dispatch registries (no fork of tract).
//!
//! tract-linalg 0.23.10 runs every f32 matrix product of wasm+SIMD (Ψ's 1×1 convolutions, most of
//! each model's time: bench/PROFILE.md) in its 8×8 kernel: 16 `v128` accumulators, plus two loads of
//! A, two of B and the broadcasts per k-step. V8 has 32 vector registers on arm64 but 16 on x86-64
//! (xmm0–15), fewer than that tile needs, the likely reason it runs slower there than a 4×8 tile,
//! whose 8 accumulators, one A vector, two B vectors and a broadcast fit in either. Measured in Node
//! on this repository's x86-64 VM, one build against itself (README, "Where Ψ's time goes": Ψ's
//! models 0.74–0.80× tract's 8×8); not measured on arm64.
//!
//! The kernel: A packed `[k][4]` (one `v128` per k-step, broadcast lane by lane), B packed `[k][8]`
//! (two `v128`), accumulators `acc[row][half]` holding columns 0–3 and 4–7 of each row; every fused
//! operation of [`FusedKerSpec`] with the semantics of tract's own wasm kernels (`acc = op(s, acc)`,
//! the `*SubF` variants flipped); the store is two vector stores per row where the columns are
//! contiguous. It joins tract's registry as an `MmmRoutine` (`arch = wasm32+simd128`), and a
//! dispatch tier above tract's wasm tier names it for f32 products with n ≠ 1 (matrix-vector
//! products stay with tract's GEMV kernels). Only in wasm builds with `+simd128` and tract.

use std::arch::wasm32::{
    f32x4, f32x4_add, f32x4_extract_lane, f32x4_gt, f32x4_max, f32x4_min, f32x4_mul, f32x4_splat, f32x4_sub, i32x4_shuffle, v128, v128_bitselect, v128_load,
    v128_store,
};

use std::sync::atomic::{AtomicBool, Ordering};

use tract_linalg::isa::{Arch, IsaSet};
use tract_linalg::mmm::{DynKernel, FusedKerSpec, MatMatMul, Query, Suitable};
use tract_linalg::mmm_routines::MmmRoutine;
use tract_linalg::mmm_tiers::MmmTier;
use tract_linalg::pack::Packing;
use tract_linalg::{MmmDispatch, Scaler};
use tract_onnx::prelude::DatumType;

/// The kernel's name in tract's registry (and in tract's dispatch logs).
pub const KERNEL_NAME: &str = "fhf_wasm_f32_4x8";

const MR: usize = 4;
const NR: usize = 8;

type Acc = [[v128; 2]; MR];

#[inline(always)]
fn each(acc: &mut Acc, f: impl Fn(v128) -> v128) {
    for row in acc.iter_mut() {
        row[0] = f(row[0]);
        row[1] = f(row[1]);
    }
}

/// `acc = op(splat(p[row]), acc)` (or flipped) per row.
#[inline(always)]
unsafe fn per_row(acc: &mut Acc, p: *const f32, flip: bool, op: impl Fn(v128, v128) -> v128) {
    for (r, row) in acc.iter_mut().enumerate() {
        let s = f32x4_splat(unsafe { *p.add(r) });
        for h in row.iter_mut() {
            *h = if flip { op(*h, s) } else { op(s, *h) };
        }
    }
}

/// `acc = op(cols[half], acc)` (or flipped): the 8 column values against each row.
#[inline(always)]
unsafe fn per_col(acc: &mut Acc, p: *const f32, flip: bool, op: impl Fn(v128, v128) -> v128) {
    let c = unsafe { [v128_load(p as *const v128), v128_load((p as *const v128).add(1))] };
    for row in acc.iter_mut() {
        for h in 0..2 {
            row[h] = if flip { op(row[h], c[h]) } else { op(c[h], row[h]) };
        }
    }
}

/// The kernel tract calls per tile: a null-terminated program of fused operations.
///
/// # Safety
/// `pnl` points at a program tract built for this kernel's tile (4 × 8 f32) and packings.
unsafe fn kernel_f32_4x8(mut pnl: *const FusedKerSpec<f32>) -> isize {
    let zero = f32x4_splat(0.0);
    let mut acc: Acc = [[zero; 2]; MR];
    unsafe {
        while !pnl.is_null() {
            match *pnl {
                FusedKerSpec::Done => break,
                FusedKerSpec::Clear => acc = [[zero; 2]; MR],
                FusedKerSpec::LoadTile(_cols, rows) => {
                    let p = rows as *const v128;
                    for (r, row) in acc.iter_mut().enumerate() {
                        row[0] = v128_load(p.add(2 * r));
                        row[1] = v128_load(p.add(2 * r + 1));
                    }
                }
                FusedKerSpec::ScalarMin(a) => each(&mut acc, |x| f32x4_min(f32x4_splat(a), x)),
                FusedKerSpec::ScalarMax(a) => each(&mut acc, |x| f32x4_max(f32x4_splat(a), x)),
                FusedKerSpec::ScalarAdd(a) => each(&mut acc, |x| f32x4_add(f32x4_splat(a), x)),
                FusedKerSpec::ScalarMul(a) => each(&mut acc, |x| f32x4_mul(f32x4_splat(a), x)),
                FusedKerSpec::ScalarSub(a) => each(&mut acc, |x| f32x4_sub(f32x4_splat(a), x)),
                FusedKerSpec::ScalarSubF(a) => each(&mut acc, |x| f32x4_sub(x, f32x4_splat(a))),
                FusedKerSpec::LeakyRelu(a) => each(&mut acc, |x| v128_bitselect(x, f32x4_mul(f32x4_splat(a), x), f32x4_gt(x, zero))),
                FusedKerSpec::PerRowMin(p) => per_row(&mut acc, p, false, |x, y| f32x4_min(x, y)),
                FusedKerSpec::PerRowMax(p) => per_row(&mut acc, p, false, |x, y| f32x4_max(x, y)),
                FusedKerSpec::PerRowAdd(p) => per_row(&mut acc, p, false, |x, y| f32x4_add(x, y)),
                FusedKerSpec::PerRowMul(p) => per_row(&mut acc, p, false, |x, y| f32x4_mul(x, y)),
                FusedKerSpec::PerRowSub(p) => per_row(&mut acc, p, false, |x, y| f32x4_sub(x, y)),
                FusedKerSpec::PerRowSubF(p) => per_row(&mut acc, p, true, |x, y| f32x4_sub(x, y)),
                FusedKerSpec::PerColMin(p) => per_col(&mut acc, p, false, |x, y| f32x4_min(x, y)),
                FusedKerSpec::PerColMax(p) => per_col(&mut acc, p, false, |x, y| f32x4_max(x, y)),
                FusedKerSpec::PerColAdd(p) => per_col(&mut acc, p, false, |x, y| f32x4_add(x, y)),
                FusedKerSpec::PerColMul(p) => per_col(&mut acc, p, false, |x, y| f32x4_mul(x, y)),
                FusedKerSpec::PerColSub(p) => per_col(&mut acc, p, false, |x, y| f32x4_sub(x, y)),
                FusedKerSpec::PerColSubF(p) => per_col(&mut acc, p, true, |x, y| f32x4_sub(x, y)),
                FusedKerSpec::QScale(shift, rp, mult) => {
                    let s = Scaler::from_fuse_params(shift, rp, mult).scale;
                    each(&mut acc, |x| f32x4_mul(f32x4_splat(s), x));
                }
                FusedKerSpec::RoundingShiftRight(shift, _rp) => {
                    let s = 2f32.powi(-(shift as i32));
                    each(&mut acc, |x| f32x4_mul(f32x4_splat(s), x));
                }
                FusedKerSpec::ShiftLeft(shift) => {
                    let s = 2f32.powi(shift as i32);
                    each(&mut acc, |x| f32x4_mul(f32x4_splat(s), x));
                }
                FusedKerSpec::AddUnicast(tile) => {
                    let cs = tile.col_byte_stride;
                    for (r, row) in acc.iter_mut().enumerate() {
                        let p = tile.ptr.offset(tile.row_byte_stride * r as isize);
                        let m = |c: isize| *(p.offset(cs * c) as *const f32);
                        row[0] = f32x4_add(row[0], f32x4(m(0), m(1), m(2), m(3)));
                        row[1] = f32x4_add(row[1], f32x4(m(4), m(5), m(6), m(7)));
                    }
                }
                FusedKerSpec::AddRowColProducts(rows, cols) => {
                    let c = [v128_load(cols as *const v128), v128_load((cols as *const v128).add(1))];
                    for (r, row) in acc.iter_mut().enumerate() {
                        let s = f32x4_splat(*rows.add(r));
                        row[0] = f32x4_add(row[0], f32x4_mul(s, c[0]));
                        row[1] = f32x4_add(row[1], f32x4_mul(s, c[1]));
                    }
                }
                FusedKerSpec::Store(tile) => {
                    let cs = tile.col_byte_stride;
                    for (r, row) in acc.iter().enumerate() {
                        let p = tile.ptr.offset(tile.row_byte_stride * r as isize);
                        if cs == 4 {
                            v128_store(p as *mut v128, row[0]);
                            v128_store(p.add(16) as *mut v128, row[1]);
                        } else {
                            let put = |c: isize, v: f32| *(p.offset(cs * c) as *mut f32) = v;
                            put(0, f32x4_extract_lane::<0>(row[0]));
                            put(1, f32x4_extract_lane::<1>(row[0]));
                            put(2, f32x4_extract_lane::<2>(row[0]));
                            put(3, f32x4_extract_lane::<3>(row[0]));
                            put(4, f32x4_extract_lane::<0>(row[1]));
                            put(5, f32x4_extract_lane::<1>(row[1]));
                            put(6, f32x4_extract_lane::<2>(row[1]));
                            put(7, f32x4_extract_lane::<3>(row[1]));
                        }
                    }
                }
                FusedKerSpec::AddMatMul { k, pa, pb, packing: _ } => {
                    let a = pa as *const v128;
                    let b = pb as *const v128;
                    for i in 0..k {
                        let av = v128_load(a.add(i));
                        let b0 = v128_load(b.add(2 * i));
                        let b1 = v128_load(b.add(2 * i + 1));
                        let s = [
                            i32x4_shuffle::<0, 0, 0, 0>(av, av),
                            i32x4_shuffle::<1, 1, 1, 1>(av, av),
                            i32x4_shuffle::<2, 2, 2, 2>(av, av),
                            i32x4_shuffle::<3, 3, 3, 3>(av, av),
                        ];
                        for r in 0..MR {
                            acc[r][0] = f32x4_add(acc[r][0], f32x4_mul(s[r], b0));
                            acc[r][1] = f32x4_add(acc[r][1], f32x4_mul(s[r], b1));
                        }
                    }
                }
            }
            pnl = pnl.add(1);
        }
    }
    0
}

unsafe fn kernel_entry(program: &[FusedKerSpec<f32>]) -> isize {
    unsafe { kernel_f32_4x8(program.as_ptr()) }
}

/// The kernel as tract describes one: its tile, packings (A by 4, B by 8) and architecture.
fn make_kernel() -> Box<dyn MatMatMul> {
    let mut k = DynKernel::<MR, NR, f32>::new(KERNEL_NAME, kernel_entry, f32::packing(MR), f32::packing(NR));
    k.arch = Some(Arch::Wasm32Simd128);
    k.mmm()
}

inventory::submit! { MmmRoutine { make: make_kernel } }

static ENABLED: AtomicBool = AtomicBool::new(true);

/// Whether models optimised from now on use this kernel (on by default). A plan keeps the kernel it
/// was optimised with, so two models loaded either side of a switch compare the kernels in one
/// process (`bench/psi_builds.mjs` with `DIR@8x8`, tests/node/matmul-kernel.test.mjs).
pub fn set_enabled(on: bool) {
    ENABLED.store(on, Ordering::Relaxed);
}

/// The kernel tract's dispatch picks now for an f32 product of `m × k` by `k × n`.
#[must_use]
pub fn kernel_for(m: usize, k: usize, n: usize) -> Option<String> {
    MmmDispatch::native().preferred_kernel(DatumType::F32, Some(m), Some(k), Some(n)).map(|kernel| kernel.name().to_string())
}

/// The dispatch tier: this kernel for every f32 matrix product with more than one column; `None`
/// (tract's own tiers decide) for everything else, and while switched off.
fn preferred(_isa: &IsaSet, dt: DatumType, query: &Query, _suitable: &[Suitable]) -> Option<&'static str> {
    if !ENABLED.load(Ordering::Relaxed) {
        return None;
    }
    match (dt, query.n) {
        (DatumType::F32, Some(1)) => None,
        (DatumType::F32, _) => Some(KERNEL_NAME),
        _ => None,
    }
}

inventory::submit! {
    MmmTier { arch: Some(Arch::Wasm32Simd128), precedence: 2, name: "fhf-wasm-4x8", applies: |_| true, preferred }
}
