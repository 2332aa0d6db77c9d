//! Test support shared by every core module: one macro runs a test natively (`cargo test`)
//! and under wasm-bindgen-test in Node (`cargo test --target wasm32-unknown-unknown`), in the
//! manner of glam's `glam_test!`; plus approximate comparisons and a seeded generator.

/// Declares a test that runs natively and under wasm-bindgen-test.
#[macro_export]
#[doc(hidden)]
macro_rules! core_test {
    ($name:ident, $body:block) => {
        #[cfg_attr(not(target_arch = "wasm32"), test)]
        #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
        fn $name() $body
    };
}

/// Panics unless `|a − b| ≤ tol × max(1, |a|, |b|)`.
#[track_caller]
pub fn assert_close(a: f32, b: f32, tol: f32) {
    let scale = 1f32.max(a.abs()).max(b.abs());
    assert!((a - b).abs() <= tol * scale, "{a} and {b} differ by more than {tol} (relative)");
}

/// Seeded random numbers for property tests (fastrand underneath, so the same cases run
/// natively and in wasm).
pub struct SeededRng(fastrand::Rng);

impl SeededRng {
    /// A generator from a fixed seed.
    pub fn new(seed: u64) -> Self {
        SeededRng(fastrand::Rng::with_seed(seed))
    }
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.0.f32()
    }
}

/// A joint flow "network" that keeps the LPF fit: a learned fit without a network, for tests of
/// what a learned or full fit does around its refiner (translation, shape flow, serialisation).
pub struct KeepLpf;

impl crate::joint_flow::WindowRefiner for KeepLpf {
    fn refine(&self, _: &[f32], _: &[f32], init: &crate::fourier::FourierFlow) -> crate::error::Result<crate::fourier::FourierFlow> {
        Ok(init.clone())
    }
}
