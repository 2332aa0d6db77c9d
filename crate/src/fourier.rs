//! Fourier query flow: the basis, coefficient fits and evaluation.
//!
//! A clip of normalised time τ ∈ [0, 1] sits in the middle half of a period-2 domain,
//! z = τ − 0.5 ∈ [−0.5, 0.5], as in the authors' code. Each coordinate of a point is
//!
//! ```text
//! f(z) = a₀ + Σₙ₌₁..N aₙ cos(nπz) + bₙ sin(nπz)
//! ```
//!
//! so a coordinate has `2N+1` coefficients laid out `[a₀, a₁..a_N, b₁..b_N]` and a point has
//! `3(2N+1)` (39 for N = 6) laid out x, y, z. Because the period is two clip lengths the first and
//! last frames are not forced equal and a short extrapolation past the clip stays smooth.
//!
//! The fit is [`fit_wls`]: weighted least squares with a small frequency-weighted ridge (a₀ free).
//! Per-sample confidences let missing (weight 0) or doubtful frames be bridged. This is the "LPF"
//! baseline and the learned joint flow network's input. (The paper's initial coefficients by
//! `torch.trapz` are not used: the network refines the WLS fit, which bridges gaps and weighs
//! confidences, where the trapezoidal projection of a half-period window is neither.)
//!
//! ```
//! use fourier_hand_flow::fourier::{Basis, fit_wls, FourierFlow};
//! let basis = Basis::new(6);
//! let taus: Vec<f32> = (0..17).map(|k| k as f32 / 16.0).collect();
//! // one point moving along x
//! let samples: Vec<f32> = taus.iter().flat_map(|&t| [t, 0.0, 0.0]).collect();
//! let flow = fit_wls(basis, &taus, &samples, None, 1, 0.0).unwrap();
//! let p = flow.position(0, 0.5);
//! assert!((p[0] - 0.5).abs() < 1e-4);
//! ```

use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Default number of harmonics (the paper's N = 6).
pub const DEFAULT_HARMONICS: usize = 6;

/// Largest supported number of harmonics (keeps the GPU layout and stack buffers bounded).
pub const MAX_HARMONICS: usize = 16;

/// The truncated Fourier basis of N harmonics on the half-period clip domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Basis {
    harmonics: usize,
}

impl Basis {
    /// A basis of `harmonics` (N) harmonics, clamped to `1..=MAX_HARMONICS`.
    #[must_use]
    pub fn new(harmonics: usize) -> Self {
        Basis { harmonics: harmonics.clamp(1, MAX_HARMONICS) }
    }

    /// N.
    #[must_use]
    pub fn harmonics(self) -> usize {
        self.harmonics
    }

    /// Coefficients per coordinate: 2N+1.
    #[must_use]
    pub fn per_coord(self) -> usize {
        2 * self.harmonics + 1
    }

    /// Coefficients per 3D point: 3(2N+1).
    #[must_use]
    pub fn per_point(self) -> usize {
        3 * self.per_coord()
    }

    /// Harmonic number of coefficient `i` of a coordinate (0 for a₀, n for aₙ and bₙ).
    #[must_use]
    pub fn harmonic_of(self, i: usize) -> usize {
        if i <= self.harmonics {
            i
        } else {
            i - self.harmonics
        }
    }

    /// Basis values at clip time τ into `out` (length 2N+1).
    pub fn eval(self, tau: f64, out: &mut [f64]) {
        let z = tau - 0.5;
        let n = self.harmonics;
        out[0] = 1.0;
        for k in 1..=n {
            let (s, c) = (k as f64 * PI * z).sin_cos();
            out[k] = c;
            out[n + k] = s;
        }
    }

    /// Derivatives of the basis with respect to τ at clip time τ into `out` (length 2N+1).
    pub fn eval_derivative(self, tau: f64, out: &mut [f64]) {
        let z = tau - 0.5;
        let n = self.harmonics;
        out[0] = 0.0;
        for k in 1..=n {
            let w = k as f64 * PI;
            let (s, c) = (w * z).sin_cos();
            out[k] = -w * s;
            out[n + k] = w * c;
        }
    }
}

impl Default for Basis {
    fn default() -> Self {
        Basis::new(DEFAULT_HARMONICS)
    }
}

/// Fourier coefficients of a set of 3D points that share one clip (a window).
#[derive(Clone, Debug, PartialEq)]
pub struct FourierFlow {
    basis: Basis,
    /// `points × 3 × (2N+1)` coefficients, point-major, then x, y, z.
    coeffs: Vec<f32>,
}

impl FourierFlow {
    /// Wraps coefficients; their length must be a multiple of `basis.per_point()`.
    pub fn from_coeffs(basis: Basis, coeffs: Vec<f32>) -> Result<Self> {
        if coeffs.len() % basis.per_point() != 0 {
            return Err(Error::Argument(format!("{} coefficients is not a multiple of {} per point", coeffs.len(), basis.per_point())));
        }
        if let Some(i) = coeffs.iter().position(|c| !c.is_finite()) {
            return Err(Error::input(format!("coefficient {i}"), "not a finite number"));
        }
        Ok(FourierFlow { basis, coeffs })
    }

    /// All-zero coefficients for `points` points.
    #[must_use]
    pub fn zeros(basis: Basis, points: usize) -> Self {
        FourierFlow { basis, coeffs: vec![0.0; points * basis.per_point()] }
    }

    /// The basis.
    #[must_use]
    pub fn basis(&self) -> Basis {
        self.basis
    }

    /// Number of points.
    #[must_use]
    pub fn points(&self) -> usize {
        self.coeffs.len() / self.basis.per_point()
    }

    /// The flat coefficient buffer (see the type's layout).
    #[must_use]
    pub fn coeffs(&self) -> &[f32] {
        &self.coeffs
    }

    /// Mutable coefficient buffer.
    pub fn coeffs_mut(&mut self) -> &mut [f32] {
        &mut self.coeffs
    }

    /// Position of point `p` at clip time τ.
    #[must_use]
    pub fn position(&self, p: usize, tau: f64) -> [f32; 3] {
        let mut phi = [0.0f64; 2 * MAX_HARMONICS + 1];
        self.basis.eval(tau, &mut phi);
        self.apply(p, &phi)
    }

    /// Velocity of point `p` in units per clip length (d/dτ) at clip time τ.
    #[must_use]
    pub fn velocity(&self, p: usize, tau: f64) -> [f32; 3] {
        let mut phi = [0.0f64; 2 * MAX_HARMONICS + 1];
        self.basis.eval_derivative(tau, &mut phi);
        self.apply(p, &phi)
    }

    /// Positions of all points at τ into `out` (`3 × points` floats, xyz interleaved).
    pub fn positions_into(&self, tau: f64, out: &mut [f32]) {
        let mut phi = [0.0f64; 2 * MAX_HARMONICS + 1];
        self.basis.eval(tau, &mut phi);
        self.apply_all(&phi, out);
    }

    /// Velocities (d/dτ) of all points at τ into `out` (`3 × points` floats).
    pub fn velocities_into(&self, tau: f64, out: &mut [f32]) {
        let mut phi = [0.0f64; 2 * MAX_HARMONICS + 1];
        self.basis.eval_derivative(tau, &mut phi);
        self.apply_all(&phi, out);
    }

    fn apply(&self, p: usize, phi: &[f64]) -> [f32; 3] {
        let m = self.basis.per_coord();
        let base = p * 3 * m;
        let mut out = [0.0f32; 3];
        for (d, o) in out.iter_mut().enumerate() {
            let c = &self.coeffs[base + d * m..base + (d + 1) * m];
            *o = c.iter().zip(phi).map(|(&c, &f)| c * f as f32).sum();
        }
        out
    }

    fn apply_all(&self, phi: &[f64], out: &mut [f32]) {
        let m = self.basis.per_coord();
        // on the stack: sampling allocates nothing (per frame, per window)
        let mut phi32 = [0.0f32; 2 * MAX_HARMONICS + 1];
        for (p, &f) in phi32.iter_mut().zip(&phi[..m]) {
            *p = f as f32;
        }
        let phi32 = &phi32[..m];
        for (c, o) in self.coeffs.chunks_exact(m).zip(out.iter_mut()) {
            *o = c.iter().zip(phi32).map(|(a, b)| a * b).sum();
        }
    }
}

/// Weighted least-squares fit with a frequency-weighted ridge (the LPF baseline).
///
/// * `taus`: clip time of each sample (any values; outside [0, 1] is allowed).
/// * `samples`: `taus.len() × points × 3` floats.
/// * `weights`: per-sample confidence ≥ 0 (`None` = all 1). Weight-0 samples are ignored,
///   so missing frames are bridged by the neighbouring ones.
/// * `ridge`: penalty `ridge × Σw × (1 + n²)²` on each coefficient of harmonic n ≥ 1. It keeps the
///   system solvable when few samples are confident and damps the highest harmonics first;
///   `0.0` gives the plain least-squares projection. The constant a₀ is not penalised, so the fit
///   is translation-equivariant: `fit(x + d) = fit(x) + d` for any offset d, whatever the weights
///   (a penalised a₀ pulled gappy windows towards the camera origin and leaked absolute depth into
///   the harmonics).
pub fn fit_wls(basis: Basis, taus: &[f32], samples: &[f32], weights: Option<&[f32]>, points: usize, ridge: f64) -> Result<FourierFlow> {
    let frames = taus.len();
    if samples.len() != frames * points * 3 {
        return Err(Error::Argument(format!("{} samples given, {} frames × {} points × 3 expected", samples.len(), frames, points)));
    }
    if let Some(w) = weights {
        if w.len() != frames {
            return Err(Error::Argument("one weight per sample frame is needed".into()));
        }
    }
    if !(ridge.is_finite() && ridge >= 0.0) {
        return Err(Error::Argument(format!("ridge must be finite and ≥ 0, got {ridge}")));
    }
    let m = basis.per_coord();
    // a sample's weight, 0 for an unusable one (non-positive weight or a non-finite value)
    let used: Vec<f64> = (0..frames)
        .map(|k| {
            let w = weights.map_or(1.0, |w| w[k] as f64);
            let finite = samples[k * points * 3..(k + 1) * points * 3].iter().all(|x| x.is_finite());
            if w.is_finite() && w > 0.0 && finite {
                w
            } else {
                0.0
            }
        })
        .collect();
    let chol = ridged_normal_factor(basis, taus, &used, ridge)?;
    let mut rhs = vec![0.0f64; points * 3 * m];
    let mut phi = vec![0.0f64; m];
    for (k, &w) in used.iter().enumerate() {
        if w == 0.0 {
            continue;
        }
        basis.eval(taus[k] as f64, &mut phi);
        for (pd, &x) in samples[k * points * 3..(k + 1) * points * 3].iter().enumerate() {
            let dst = &mut rhs[pd * m..(pd + 1) * m];
            for (a, &f) in dst.iter_mut().zip(&phi) {
                *a += w * f * x as f64;
            }
        }
    }
    let mut coeffs = Vec::with_capacity(rhs.len());
    for b in rhs.chunks_exact(m) {
        let x = cholesky_solve(&chol, m, b);
        coeffs.extend(x.iter().map(|&v| v as f32));
    }
    FourierFlow::from_coeffs(basis, coeffs)
}

/// Cholesky factor L (row-major, lower) of a symmetric positive definite `m × m` matrix.
///
/// Hand-written on purpose: the system is at most 33 × 33 and a linear-algebra crate would add
/// build time and wasm size for twenty lines.
/// The Cholesky factor of `fit_wls`'s normal matrix `ΦᵀWΦ + ridge·Σw·diag((1 + n²)²)` (a₀ free)
/// for samples at `taus` with weights `used` (0 = not used).
fn ridged_normal_factor(basis: Basis, taus: &[f32], used: &[f64], ridge: f64) -> Result<Vec<f64>> {
    let m = basis.per_coord();
    let mut gram = vec![0.0f64; m * m];
    let mut phi = vec![0.0f64; m];
    let mut total = 0.0f64;
    for (k, &w) in used.iter().enumerate() {
        if w == 0.0 {
            continue;
        }
        total += w;
        basis.eval(taus[k] as f64, &mut phi);
        for i in 0..m {
            for j in 0..m {
                gram[i * m + j] += w * phi[i] * phi[j];
            }
        }
    }
    if total <= 0.0 {
        return Err(Error::Fit("no sample has a positive weight".into()));
    }
    // a₀ (i = 0) stays free: translation equivariance; its diagonal Σw·1² > 0 keeps it solvable
    for i in 1..m {
        let n = basis.harmonic_of(i) as f64;
        gram[i * m + i] += ridge * total * (1.0 + n * n).powi(2);
    }
    cholesky(&gram, m).ok_or_else(|| {
        Error::Fit(format!(
            "the normal equations are singular ({} samples, {m} unknowns per coordinate); \
             use a positive ridge",
            taus.len()
        ))
    })
}

/// The hat matrix of [`fit_wls`] for samples at `taus` with `weights` (every sample finite):
/// `H[f·n + g]` is how much sample g moves the fit at sample f, so the fitted values are `H·x`
/// for each coordinate x. Row-major `n × n`, n = `taus.len()`; a weight-0 sample's column is 0.
/// What a choice of the smoother (its window length) is scored with ([`crate::window_choice`]).
pub fn wls_hat(basis: Basis, taus: &[f32], weights: &[f32], ridge: f64) -> Result<Vec<f64>> {
    let n = taus.len();
    let m = basis.per_coord();
    let projection = wls_projection(basis, taus, weights, ridge)?;
    let mut phi = vec![0.0f64; m];
    let mut hat = vec![0.0f64; n * n];
    for f in 0..n {
        basis.eval(taus[f] as f64, &mut phi);
        for g in 0..n {
            hat[f * n + g] = (0..m).map(|i| phi[i] * projection[i * n + g]).sum();
        }
    }
    Ok(hat)
}

/// The linear map of [`fit_wls`] from samples at `taus` with `weights` (every sample finite) to
/// coefficients: `P[i·n + g]` is how much sample g adds to coefficient i of each coordinate, so a
/// coordinate's coefficients are `P·x`. Row-major `m × n` (m = [`Basis::per_coord`], n =
/// `taus.len()`); a weight-0 sample's column is 0. For many coordinates sampled at the same times
/// (a shape flow's every vertex, [`crate::shape_transfer`]) one `P` serves them all.
pub fn wls_projection(basis: Basis, taus: &[f32], weights: &[f32], ridge: f64) -> Result<Vec<f64>> {
    let n = taus.len();
    if weights.len() != n {
        return Err(Error::Argument("one weight per sample is needed".into()));
    }
    if !(ridge.is_finite() && ridge >= 0.0) {
        return Err(Error::Argument(format!("ridge must be finite and ≥ 0, got {ridge}")));
    }
    let used: Vec<f64> = weights.iter().map(|&w| if w.is_finite() && w > 0.0 { w as f64 } else { 0.0 }).collect();
    let chol = ridged_normal_factor(basis, taus, &used, ridge)?;
    let m = basis.per_coord();
    let mut phi = vec![0.0f64; m];
    let mut projection = vec![0.0f64; m * n];
    for (g, &w) in used.iter().enumerate() {
        if w > 0.0 {
            basis.eval(taus[g] as f64, &mut phi);
            for (i, x) in cholesky_solve(&chol, m, &phi).into_iter().enumerate() {
                projection[i * n + g] = w * x;
            }
        }
    }
    Ok(projection)
}

fn cholesky(a: &[f64], m: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0f64; m * m];
    let scale = (0..m).map(|i| a[i * m + i].abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    for i in 0..m {
        for j in 0..=i {
            let mut s = a[i * m + j];
            for k in 0..j {
                s -= l[i * m + k] * l[j * m + k];
            }
            if i == j {
                if s <= scale * 1e-13 {
                    return None;
                }
                l[i * m + i] = s.sqrt();
            } else {
                l[i * m + j] = s / l[j * m + j];
            }
        }
    }
    Some(l)
}

fn cholesky_solve(l: &[f64], m: usize, b: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0f64; m];
    for i in 0..m {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * m + k] * y[k];
        }
        y[i] = s / l[i * m + i];
    }
    let mut x = vec![0.0f64; m];
    for i in (0..m).rev() {
        let mut s = y[i];
        for k in i + 1..m {
            s -= l[k * m + i] * x[k];
        }
        x[i] = s / l[i * m + i];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_close, SeededRng};

    fn random_flow(rng: &mut SeededRng, basis: Basis, points: usize) -> FourierFlow {
        let coeffs = (0..points * basis.per_point()).map(|_| rng.range(-0.1, 0.1)).collect();
        FourierFlow::from_coeffs(basis, coeffs).unwrap()
    }

    fn sample(flow: &FourierFlow, taus: &[f32]) -> Vec<f32> {
        let mut out = vec![0.0; taus.len() * flow.points() * 3];
        for (k, &t) in taus.iter().enumerate() {
            flow.positions_into(t as f64, &mut out[k * flow.points() * 3..(k + 1) * flow.points() * 3]);
        }
        out
    }

    crate::core_test!(wls_recovers_band_limited_signal_exactly, {
        // Property: for random band-limited signals and random sample times, the plain
        // least-squares fit (ridge 0) gives back the coefficients.
        let mut rng = SeededRng::new(7);
        for case in 0..20 {
            let basis = Basis::new(2 + case % 7);
            let flow = random_flow(&mut rng, basis, 3);
            let frames = basis.per_coord() + 4 + case;
            let taus: Vec<f32> = (0..frames).map(|k| k as f32 / (frames - 1) as f32).collect();
            let fit = fit_wls(basis, &taus, &sample(&flow, &taus), None, 3, 0.0).unwrap();
            for t in [0.0, 0.13, 0.5, 0.77, 1.0] {
                for p in 0..3 {
                    let (a, b) = (flow.position(p, t), fit.position(p, t));
                    for d in 0..3 {
                        assert_close(a[d], b[d], 2e-4);
                    }
                }
            }
        }
    });

    crate::core_test!(wls_bridges_missing_frames, {
        let basis = Basis::new(6);
        let mut rng = SeededRng::new(11);
        let flow = random_flow(&mut rng, basis, 1);
        let taus: Vec<f32> = (0..49).map(|k| k as f32 / 48.0).collect();
        let mut samples = sample(&flow, &taus);
        let mut w = vec![1.0f32; 49];
        for k in (3..49).step_by(5) {
            w[k] = 0.0;
            samples[k * 3] = 1e6; // garbage in a weight-0 frame must not matter
        }
        let fit = fit_wls(basis, &taus, &samples, Some(&w), 1, 1e-9).unwrap();
        for k in 0..49 {
            let (a, b) = (flow.position(0, taus[k] as f64), fit.position(0, taus[k] as f64));
            assert_close(a[0], b[0], 1e-3);
        }
    });

    crate::core_test!(wls_hat_times_the_samples_is_the_fit, {
        // H·x = the WLS fit at the sample times, for uneven weights, a gap and a strong ridge
        let basis = Basis::new(6);
        let mut rng = SeededRng::new(13);
        let taus: Vec<f32> = (0..41).map(|k| k as f32 / 40.0).collect();
        let x: Vec<f32> = (0..41 * 3).map(|_| rng.range(-1.0, 1.0)).collect();
        let w: Vec<f32> = (0..41).map(|k| if (10..14).contains(&k) { 0.0 } else { rng.range(0.2, 1.0) }).collect();
        let fit = fit_wls(basis, &taus, &x, Some(&w), 1, 1e-3).unwrap();
        let hat = wls_hat(basis, &taus, &w, 1e-3).unwrap();
        for f in 0..41 {
            let want = fit.position(0, taus[f] as f64);
            for d in 0..3 {
                let got: f64 = (0..41).map(|g| hat[f * 41 + g] * x[g * 3 + d] as f64).sum();
                assert_close(got as f32, want[d], 1e-4);
            }
        }
        // a weight-0 sample moves nothing
        assert!((0..41).all(|f| hat[f * 41 + 11] == 0.0));
    });

    crate::core_test!(wls_is_translation_equivariant, {
        // fit(x + d) = fit(x) + d at every t, with a strong ridge, gaps and uneven weights: the
        // ridge leaves a₀ alone, so an offset moves only a₀ (and the harmonics not at all)
        let basis = Basis::new(6);
        let mut rng = SeededRng::new(5);
        let flow = random_flow(&mut rng, basis, 2);
        let taus: Vec<f32> = (0..17).map(|k| k as f32 / 16.0).collect();
        let samples = sample(&flow, &taus);
        let w: Vec<f32> = (0..17).map(|k| if k % 4 == 1 { 0.0 } else { rng.range(0.2, 1.0) }).collect();
        let d = [0.31f32, -0.12, 0.9];
        let shifted: Vec<f32> = samples.iter().enumerate().map(|(i, &x)| x + d[i % 3]).collect();
        for ridge in [1e-5, 1e-2, 1.0] {
            let a = fit_wls(basis, &taus, &samples, Some(&w), 2, ridge).unwrap();
            let b = fit_wls(basis, &taus, &shifted, Some(&w), 2, ridge).unwrap();
            for p in 0..2 {
                for t in [-0.2, 0.0, 0.37, 1.0, 1.3] {
                    let (pa, pb) = (a.position(p, t), b.position(p, t));
                    for k in 0..3 {
                        assert_close(pb[k], pa[k] + d[k], 2e-5);
                    }
                }
            }
            let m = basis.per_coord();
            for (i, (ca, cb)) in a.coeffs().iter().zip(b.coeffs()).enumerate() {
                if i % m != 0 {
                    assert_close(*cb, *ca, 2e-5);
                }
            }
        }
    });

    crate::core_test!(wls_without_confident_samples_is_an_error, {
        let taus = [0.0, 1.0];
        let r = fit_wls(Basis::new(6), &taus, &[0.0; 6], Some(&[0.0, 0.0]), 1, 1e-5);
        assert!(matches!(r, Err(Error::Fit(_))));
        let r = fit_wls(Basis::new(6), &taus, &[0.0; 6], None, 1, 0.0);
        assert!(matches!(r, Err(Error::Fit(_))), "2 samples cannot fix 13 unknowns without ridge");
        assert!(fit_wls(Basis::new(6), &taus, &[0.0; 6], None, 1, 1e-5).is_ok());
    });

    crate::core_test!(velocity_is_derivative_of_position, {
        let mut rng = SeededRng::new(3);
        let flow = random_flow(&mut rng, Basis::new(6), 2);
        let h = 1e-3;
        for t in [0.1, 0.4, 0.9, 1.1] {
            let v = flow.velocity(1, t);
            let (a, b) = (flow.position(1, t + h), flow.position(1, t - h));
            for d in 0..3 {
                assert_close(v[d], (a[d] - b[d]) / (2.0 * h as f32), 2e-2);
            }
        }
    });
}
