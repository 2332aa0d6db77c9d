//! Window length per input: the stride of an LPF fit chosen from the input's own residuals, and
//! from it a learned fit's ([`learned_stride`], [`full_stride`]: the networks are not linear
//! smoothers, so no C_p of theirs; they keep the sample spacing they were trained around, never
//! longer than the window LPF's score allows with the noise it passes discounted to what the
//! network leaves, [`learned_cap`]).
//!
//! The LPF window (17 samples, `stride` frames apart) trades noise against the basis floor: on
//! Ψ-level noise a 96-frame window (stride 6) is 20–45 % better than the default 48 frames, on
//! nearly clean joints or fast motion a short one wins (README, "A stronger LPF baseline"), and a
//! user's input does not state its noise level or speed. So each candidate stride is scored by
//! an estimate of the mean squared error it would make at the observed frames, and the lowest
//! wins.
//!
//! The score is Mallows' C_p for a linear smoother, generalised to temporally correlated noise:
//! for fitted values `Hy` of observations `y = μ + e`, `E‖Hy − μ‖² = E‖y − Hy‖² − tr Σ + 2 tr(HΣ)`
//! with Σ the covariance of e. Each window of the fit's own tiling ([`crate::flow::window_starts`])
//! is one smoother H ([`crate::fourier::wls_hat`], the same weights and ridge as the fit), summed
//! over the 63 coordinates and every window of every segment, per frame. Ψ's errors are
//! correlated over frames (lag-1 0.78 on the real-pixel clips), and white-noise C_p (or GCV)
//! would then take the correlated part for signal and pick the shortest window; so Σ = σ²·R(ρ)
//! with `R_fg = ρ^|f−g|` (f, g in frames), an AR(1) model whose σ² and ρ are estimated from the
//! residuals of the shortest candidate (the least biased) by moments: the pooled lag-1
//! autocovariance over the variance of the residuals against its expectation under that
//! smoother, `(Σ (MRMᵀ)_{f,f+1}) / tr(MRMᵀ)` with `M = I − H`, solved for ρ by bisection, then
//! `σ² = ‖r‖² / tr(MRMᵀ)`. Residual signal the short window misses (fast motion) reads as
//! correlated noise; it only makes the choice more conservative (longer windows are penalised by
//! their own larger residuals).
//!
//! Cost: per candidate and window one `n × n` hat matrix (n ≤ 16·stride + 1 frames) and its
//! residuals, plus for the noise estimate two `n³` products per pilot window (at most
//! [`NOISE_WINDOWS`] of them); every trace against R(ρ) is a polynomial in ρ whose coefficients
//! are the matrix's sums per frame lag, so the bisection costs no matrix work. Measured by
//! `cargo bench --bench flow` (`fit/lpf_auto_ms` against `fit/lpf_ms`).

use crate::association::{associate, AssociatedHand};
use crate::error::{Error, Result};
use crate::flow::{window_starts, FitOptions};
use crate::fourier::{fit_wls, wls_hat, Basis};
use crate::joint_flow::{frames_inside, WindowInput};
use crate::joints_json::JointSequence;
use crate::skeleton::NUM_JOINTS;

/// The strides an automatic choice picks from: 32- to 96-frame windows at 17 samples.
pub const AUTO_STRIDES: [usize; 5] = [2, 3, 4, 5, 6];

/// At most this many windows of the pilot stride estimate the noise (spread over the clip).
pub const NOISE_WINDOWS: usize = 48;

/// What [`choose_stride`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct StrideChoice {
    /// The stride with the lowest estimated error.
    pub stride: usize,
    /// Estimated noise per coordinate, RMS in the joints' units (metres).
    pub sigma: f64,
    /// Estimated lag-1 correlation of the noise (per frame).
    pub rho: f64,
    /// `(stride, estimated mean squared error per frame, summed over the 63 coordinates)`, per candidate.
    pub risks: Vec<(usize, f64)>,
    /// The part of each risk (same order, same units) that is noise passed through the fit,
    /// `σ²·tr(H R Hᵀ)` per frame (the rest is the estimated bias); empty unless asked for
    /// ([`choose_stride_passing`]).
    pub passed: Vec<f64>,
}

impl StrideChoice {
    /// The candidate whose risk is lowest when only `kept` of its passed noise remains (its
    /// bias, the rest of its risk, unchanged): the window for a smoother that removes more of the
    /// noise than LPF and no more of the bias ([`learned_cap`]). `kept` = 1 is [`Self::stride`];
    /// without [`Self::passed`] it is [`Self::stride`] too.
    #[must_use]
    pub fn stride_keeping(&self, kept: f64) -> usize {
        if self.passed.len() != self.risks.len() {
            return self.stride;
        }
        self.risks
            .iter()
            .zip(&self.passed)
            .fold((self.stride, f64::INFINITY), |best, (&(s, r), &v)| {
                let r = r - (1.0 - kept) * v;
                if r < best.1 {
                    (s, r)
                } else {
                    best
                }
            })
            .0
    }
}

/// One window of a candidate tiling: its frames (indices into the clip), the smoother, the data.
struct Win {
    frames: Vec<usize>,
    hat: Vec<f64>,
    /// Residuals `y − Hy` of the window's LPF fit, coordinate-major (`63 × n`).
    residuals: Vec<f64>,
}

impl Win {
    fn len(&self) -> usize {
        self.frames.len()
    }

    /// `Σ_{f,g} mat[f·n + g]` grouped by the frame lag `|frame f − frame g|`: then
    /// `Σ_{f,g} mat_fg·ρ^|f−g|` (the trace of `mat`'s product with the AR(1) correlation matrix)
    /// is a polynomial in ρ with these coefficients, evaluated for any ρ without the matrices.
    fn lag_profile(&self, mat: &[f64], out: &mut Vec<f64>) {
        let n = self.len();
        let span = self.frames[n - 1] - self.frames[0];
        if out.len() <= span {
            out.resize(span + 1, 0.0);
        }
        for f in 0..n {
            for g in 0..n {
                out[self.frames[f].abs_diff(self.frames[g])] += mat[f * n + g];
            }
        }
    }

    /// `HᵀH` (`n × n`): `tr(H R Hᵀ) = Σ_fg R_fg (HᵀH)_fg`, the noise the smoother passes.
    fn hat_t_hat(&self) -> Vec<f64> {
        let n = self.len();
        let mut out = vec![0.0f64; n * n];
        for p in 0..n {
            let row = &self.hat[p * n..(p + 1) * n];
            for f in 0..n {
                let hpf = row[f];
                if hpf != 0.0 {
                    for (o, &hpg) in out[f * n..(f + 1) * n].iter_mut().zip(row) {
                        *o += hpf * hpg;
                    }
                }
            }
        }
        out
    }

    /// Lag profiles of the residuals' expected variance and lag-1 autocovariance under
    /// correlation R: `Σ_p (M R Mᵀ)_pp` and `Σ_{consecutive p} (M R Mᵀ)_{p,p+1}` with `M = I − H`
    /// are `Σ_fg R_fg (MᵀM)_fg` and `Σ_fg R_fg Σ_p M_pf M_{p+1,g}`.
    fn residual_profiles(&self, var: &mut Vec<f64>, lag: &mut Vec<f64>) {
        let n = self.len();
        let m: Vec<f64> = (0..n * n).map(|i| f64::from(u8::from(i / n == i % n)) - self.hat[i]).collect();
        let mut a = vec![0.0f64; n * n];
        let mut b = vec![0.0f64; n * n];
        for p in 0..n {
            let next = (p + 1 < n && self.frames[p + 1] == self.frames[p] + 1).then_some(p + 1);
            for f in 0..n {
                let mpf = m[p * n + f];
                if mpf == 0.0 {
                    continue;
                }
                for g in 0..n {
                    a[f * n + g] += mpf * m[p * n + g];
                    if let Some(q) = next {
                        b[f * n + g] += mpf * m[q * n + g];
                    }
                }
            }
        }
        self.lag_profile(&a, var);
        self.lag_profile(&b, lag);
    }
}

/// `Σ_k profile[k]·ρ^k` (Horner).
fn at(profile: &[f64], rho: f64) -> f64 {
    profile.iter().rev().fold(0.0, |acc, &c| acc * rho + c)
}

/// The windows an LPF fit at `stride` makes of the associated `hands` (the fit's segments and tiling).
fn tiling(hands: &[AssociatedHand<'_>], opts: &FitOptions, stride: usize) -> Result<Vec<Win>> {
    let basis = Basis::new(opts.harmonics);
    let l = ((opts.window - 1) * stride) as f64;
    let mut out = Vec::new();
    for run in hands.iter().flat_map(|h| &h.runs) {
        let (fa, fb) = (run[0].0, run[run.len() - 1].0);
        let len = (fb - fa) as f64;
        for start in window_starts(len, l) {
            let span = l.min(len).max(1.0);
            let s = fa as f64 + start;
            let WindowInput { taus, weights, values } = WindowInput::of(run, s, span);
            let hat = wls_hat(basis, &taus, &weights, opts.ridge)?;
            // the residuals of the window's own LPF fit (window_data's fit of the same frames, taus
            // and weights, to the bit; O(63·n·(2N+1)), not H·y's O(63·n²))
            let fit = fit_wls(basis, &taus, &values, Some(&weights), NUM_JOINTS, opts.ridge)?;
            let n = taus.len();
            let c = 3 * NUM_JOINTS;
            let mut at_frame = vec![0.0f32; c];
            let mut residuals = vec![0.0f64; c * n];
            for (f, &tau) in taus.iter().enumerate() {
                fit.positions_into(f64::from(tau), &mut at_frame);
                for d in 0..c {
                    residuals[d * n + f] = f64::from(values[f * c + d]) - f64::from(at_frame[d]);
                }
            }
            out.push(Win { frames: frames_inside(run, s, span).iter().map(|(f, _)| *f).collect(), hat, residuals });
        }
    }
    Ok(out)
}

/// σ² (summed over the coordinates) and ρ of the AR(1) noise model, from the residuals of `wins`.
fn estimate_noise(wins: &[Win]) -> (f64, f64) {
    let c = 3 * NUM_JOINTS;
    let step = wins.len().div_ceil(NOISE_WINDOWS).max(1);
    let picked: Vec<&Win> = wins.iter().step_by(step).filter(|w| w.len() >= 3).collect();
    let (mut var, mut lag) = (0.0f64, 0.0f64);
    for w in &picked {
        let r = &w.residuals;
        let n = w.len();
        for d in 0..c {
            let rd = &r[d * n..(d + 1) * n];
            var += rd.iter().map(|x| x * x).sum::<f64>();
            lag += (0..n - 1).filter(|&f| w.frames[f + 1] == w.frames[f] + 1).map(|f| rd[f] * rd[f + 1]).sum::<f64>();
        }
    }
    if picked.is_empty() || var <= 0.0 {
        return (0.0, 0.0);
    }
    let (mut var_profile, mut lag_profile) = (Vec::new(), Vec::new());
    for w in &picked {
        w.residual_profiles(&mut var_profile, &mut lag_profile);
    }
    // the expected lag-1 / variance ratio grows with ρ: bisection on [0, 0.99]
    let target = lag / var;
    let ratio = |rho: f64| at(&lag_profile, rho) / at(&var_profile, rho);
    let (mut lo, mut hi) = (0.0f64, 0.99f64);
    let rho = if target <= ratio(lo) {
        lo
    } else if target >= ratio(hi) {
        hi
    } else {
        for _ in 0..20 {
            let mid = 0.5 * (lo + hi);
            if ratio(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let v = at(&var_profile, rho);
    let sigma2 = if v > 0.0 { var / v } else { 0.0 };
    (sigma2, rho)
}

/// The sample spacing the joint flow network was trained around: 3 frames at 30 fps (training
/// spans 15–60 fps at stride 3, 0.05–0.2 s between a window's samples).
pub const LEARNED_SAMPLE_SPACING_S: f64 = 0.1;

/// The stride of a learned fit with `auto_stride`: the candidate whose sample spacing is nearest
/// [`LEARNED_SAMPLE_SPACING_S`] at `fps` (what the network was trained around), but never longer
/// than `lpf_stride`, the LPF choice for the same input (the longest window its motion allows
/// before the basis floor dominates; the network removes noise, it does not undo a window too
/// long for the motion). Measured against LPF's choice alone and the frame-rate match alone on
/// the out-of-distribution suite (README, "Window length per input"): each of those loses rows
/// this keeps (LPF's choice: 15 and 10 fps, fast motion, large hands; the frame-rate match:
/// nearly clean joints).
#[must_use]
pub fn learned_stride(lpf_stride: usize, fps: f64) -> usize {
    let spacing = |s: usize| (s as f64 / fps - LEARNED_SAMPLE_SPACING_S).abs();
    let matched = AUTO_STRIDES.iter().copied().min_by(|&a, &b| spacing(a).total_cmp(&spacing(b))).unwrap_or(3);
    lpf_stride.min(matched)
}

/// Seconds a full-length learned window (`window` samples at the longest stride [`learned_stride`]
/// gives at `fps`) spans: what a stream must keep for its networks to refine anything, since
/// they refine full-length windows only (1.6 s at 30 fps; 2.29 s at 14 fps, where the stride
/// nearest 0.1 s is 2, and 3.2 s at 10 fps). A live stream's window is at least this
/// (package/stream.js); a shorter one would be the LPF fit under the learned method's name.
#[must_use]
pub fn learned_window_seconds(fps: f64, window: usize) -> f64 {
    let longest = AUTO_STRIDES[AUTO_STRIDES.len() - 1];
    (window.saturating_sub(1) * learned_stride(longest, fps)) as f64 / fps
}

/// The share of LPF's passed noise the joint flow network leaves, for [`learned_cap`]: the
/// squared ratio of its root-relative MPJPE to LPF's on the in-distribution row of the
/// out-of-distribution suite (narrow, 30 fps, the fitted white noise, stride 3: the shipped
/// 64-wide network 12.31 against 19.90 mm, (12.31 / 19.90)² = 0.383; the basis floor there is
/// 0.91 mm, so nearly all of LPF's error is passed noise). Taken from that row, not from the
/// held-out ones; it belongs to the network (the 128-wide one before it: 13.19 mm, 0.44).
pub const NETWORK_NOISE_KEPT: f64 = 0.38;

/// The LPF-side bound of a learned fit's stride ([`learned_stride`]'s `lpf_stride`) from
/// [`choose_stride_passing`]'s scores: the window LPF's score would choose if the fit left only
/// [`NETWORK_NOISE_KEPT`] of the noise it passes. The network removes noise, not the basis's
/// bias, so its best window is at most LPF's and shorter where the bias weighs more (nearly clean
/// joints, fast motion): README, "Window length per input".
#[must_use]
pub fn learned_cap(choice: &StrideChoice) -> usize {
    choice.stride_keeping(NETWORK_NOISE_KEPT)
}

/// The stride the shape flow network was trained on (its windows: 17 samples 3 frames apart).
pub const SHAPE_FLOW_STRIDE: usize = 3;

/// The stride of a full fit (learned joint flow + shape flow) with `auto_stride`: the learned
/// stride ([`learned_stride`]), at most [`SHAPE_FLOW_STRIDE`]. Measured on the mesh rows of the
/// out-of-distribution suite (README, "Learned shape flow"): at 60 and 90 fps the learned stride
/// 6 gives better joints but the shape flow on those 96-frame windows is 14–16 % worse in
/// L1-Corr than on the 48-frame windows it was trained with; at 10 and 15 fps stride 2 is 8–11 %
/// better than 3.
#[must_use]
pub fn full_stride(lpf_stride: usize, fps: f64) -> usize {
    learned_stride(lpf_stride, fps).min(SHAPE_FLOW_STRIDE)
}

/// What both scores start from: `candidates` checked (not empty, each a usable fit stride) and
/// the fit's association of `seq`, once for every candidate; with the first candidate.
fn candidate_input<'a>(seq: &'a JointSequence, opts: &FitOptions, candidates: &[usize], what: &str) -> Result<(Vec<AssociatedHand<'a>>, usize)> {
    let Some(&first) = candidates.first() else {
        return Err(Error::Argument(format!("{what}: no candidate stride")));
    };
    for &s in candidates {
        FitOptions { stride: s, auto_stride: false, ..opts.clone() }.validate()?;
    }
    let (hands, _) = associate(seq, opts.min_score, (opts.max_gap * seq.fps).max(2.0));
    Ok((hands, first))
}

/// Chooses the stride of an LPF fit of `seq` among `candidates` (the fit's other options from
/// `opts`) by the estimated error of each (module docs). `candidates` must not be empty; the
/// first is the pilot the noise is estimated from, so give them shortest first. Ties go to the
/// earlier candidate.
pub fn choose_stride(seq: &JointSequence, opts: &FitOptions, candidates: &[usize]) -> Result<StrideChoice> {
    score_strides(seq, opts, candidates, false)
}

/// [`choose_stride`] with [`StrideChoice::passed`] filled (one more `n³` product per window and
/// candidate, `HᵀH`): what a learned fit's window is chosen by ([`learned_cap`]).
pub fn choose_stride_passing(seq: &JointSequence, opts: &FitOptions, candidates: &[usize]) -> Result<StrideChoice> {
    score_strides(seq, opts, candidates, true)
}

fn score_strides(seq: &JointSequence, opts: &FitOptions, candidates: &[usize], with_passed: bool) -> Result<StrideChoice> {
    let (hands, pilot) = candidate_input(seq, opts, candidates, "choose_stride")?;
    let pilot_wins = tiling(&hands, opts, pilot)?;
    let (sigma2, rho) = estimate_noise(&pilot_wins);
    let c = 3 * NUM_JOINTS;
    let mut risks = Vec::with_capacity(candidates.len());
    let mut passed = Vec::with_capacity(if with_passed { candidates.len() } else { 0 });
    let mut profile = Vec::new();
    for &s in candidates {
        let wins = if s == pilot { None } else { Some(tiling(&hands, opts, s)?) };
        let wins = wins.as_deref().unwrap_or(&pilot_wins);
        let (mut total, mut through, mut frames) = (0.0f64, 0.0f64, 0usize);
        for w in wins {
            let rss: f64 = w.residuals.iter().map(|x| x * x).sum();
            profile.iter_mut().for_each(|c| *c = 0.0);
            w.lag_profile(&w.hat, &mut profile);
            total += rss + sigma2 * (2.0 * at(&profile, rho) - w.len() as f64);
            if with_passed {
                profile.iter_mut().for_each(|c| *c = 0.0);
                w.lag_profile(&w.hat_t_hat(), &mut profile);
                through += sigma2 * at(&profile, rho);
            }
            frames += w.len();
        }
        let per_frame = |x: f64| if frames > 0 { x / frames as f64 } else { 0.0 };
        risks.push((s, per_frame(total)));
        if with_passed {
            passed.push(per_frame(through));
        }
    }
    let stride = risks.iter().fold((pilot, f64::INFINITY), |best, &(s, r)| if r < best.1 { (s, r) } else { best }).0;
    Ok(StrideChoice { stride, sigma: (sigma2 / c as f64).sqrt(), rho, risks, passed })
}

/// Seconds past its origin that a forward score predicts ([`forward_scores`]): the leads a stream
/// samples past its newest frame (0–50 ms) with Ψ's latency (~50 ms) on top.
pub const FORWARD_HORIZON_S: f64 = 0.1;

/// The weight [`ForwardMemory`] keeps of its scores at each refit (an exponential average over
/// about the last ten refits, a third of a second at 30 fps): the choice follows the motion
/// without jumping with each frame's noise.
pub const FORWARD_MEMORY: f64 = 0.9;

/// How well each of `candidates` predicts the newest frames of a stream's window: for every hand
/// whose newest run reaches the window's newest frame, the window (up to the candidate's length,
/// the fit's weights and ridge) ending [`FORWARD_HORIZON_S`] before that run's last frame is fitted,
/// and its Fourier extrapolation compared with the observed frames after it. The mean squared
/// difference per coordinate (joints' units squared), per candidate, NaN where no hand could be
/// scored: a candidate counts only where every candidate can fit (at least 2N+1 frames).
///
/// The observed frames are noisy, but their noise after the origin is outside the window, so for
/// noise that is white over the horizon it adds the same σ² to every candidate. [`choose_stride`]'s
/// C_p scores the fit inside the window instead, which on a stream at twice the speed chose
/// windows too long for the extrapolation the leads sample (README, "Window length per input").
pub fn forward_scores(seq: &JointSequence, opts: &FitOptions, candidates: &[usize]) -> Result<Vec<f64>> {
    let (hands, _) = candidate_input(seq, opts, candidates, "forward_scores")?;
    let basis = Basis::new(opts.harmonics);
    let horizon = (FORWARD_HORIZON_S * seq.fps).round().max(1.0) as usize;
    let newest = seq.frames.len().saturating_sub(1);
    let c = 3 * NUM_JOINTS;
    let mut sums = vec![(0.0f64, 0usize); candidates.len()];
    let mut errs = vec![(0.0f64, 0usize); candidates.len()];
    let mut at_frame = vec![0.0f32; c];
    for run in hands.iter().flat_map(|h| &h.runs) {
        let (first, last) = (run[0].0, run[run.len() - 1].0);
        if last != newest || last < first + horizon + 1 {
            continue; // a hand not in the newest frame is not what the stream extrapolates
        }
        let o = last - horizon;
        let held = frames_inside(run, (o + 1) as f64, (horizon - 1) as f64);
        let mut ok = !held.is_empty();
        for (k, &s) in candidates.iter().enumerate() {
            if !ok {
                break;
            }
            let span = (((opts.window - 1) * s) as f64).min((o - first) as f64);
            let start = o as f64 - span;
            let input = WindowInput::of(run, start, span);
            if input.taus.len() < basis.per_coord() {
                ok = false;
                break;
            }
            let fit = input.fit(basis, opts.ridge)?;
            let (mut e, mut n) = (0.0f64, 0usize);
            for (f, h) in held {
                fit.positions_into((*f as f64 - start) / span, &mut at_frame);
                for (d, j) in h.joints.iter().flat_map(|j| j.to_array()).enumerate() {
                    e += (f64::from(j) - f64::from(at_frame[d])).powi(2);
                }
                n += c;
            }
            errs[k] = (e, n);
        }
        if ok {
            for (sum, e) in sums.iter_mut().zip(&errs) {
                sum.0 += e.0;
                sum.1 += e.1;
            }
        }
    }
    Ok(sums.iter().map(|&(e, n)| if n > 0 { e / n as f64 } else { f64::NAN }).collect())
}

/// A stream's window length, chosen on every refit ([`Self::choose`]): the candidate (of
/// [`AUTO_STRIDES`]) whose exponential average of [`forward_scores`] over the refits so far is
/// lowest. The average is what makes it work: one refit's score compares 3 frames of noisy
/// joints and picks a wrong stride about as often as a right one (measured on the stream: worse
/// than stride 3 at twice the speed), and an average over origins inside one window cannot score
/// the long candidates at its older origins (their windows would reach before the window's start).
/// The state is the averages alone, so a stream fed frame by frame and one fed the same frames
/// in a burst (scored frame by frame, `HandStream.pushAll`) choose alike.
#[derive(Clone, Debug)]
pub struct ForwardMemory {
    /// The averaged score per candidate of [`AUTO_STRIDES`]; NaN until a refit scored it.
    pub scores: [f64; AUTO_STRIDES.len()],
}

impl Default for ForwardMemory {
    fn default() -> Self {
        ForwardMemory { scores: [f64::NAN; AUTO_STRIDES.len()] }
    }
}

impl ForwardMemory {
    /// Scores `seq` (the stream's window, newest frame last), folds the scores into the averages
    /// and returns the stride to fit it at: the lowest average, `opts.stride` while none is known.
    pub fn choose(&mut self, seq: &JointSequence, opts: &FitOptions) -> Result<usize> {
        let now = forward_scores(seq, opts, &AUTO_STRIDES)?;
        for (avg, x) in self.scores.iter_mut().zip(now) {
            if x.is_finite() {
                *avg = if avg.is_finite() { FORWARD_MEMORY * *avg + (1.0 - FORWARD_MEMORY) * x } else { x };
            }
        }
        Ok(self.stride(opts))
    }

    /// The stride the averages so far choose: the lowest (ties to the shorter), `opts.stride` while none is known.
    #[must_use]
    pub fn stride(&self, opts: &FitOptions) -> usize {
        AUTO_STRIDES
            .iter()
            .zip(&self.scores)
            .filter(|(_, x)| x.is_finite())
            .fold((opts.stride, f64::INFINITY), |best, (&s, &x)| if x < best.1 { (s, x) } else { best })
            .0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joints_json::HandObservation;
    use crate::template::{HandTemplate, Handedness};
    use crate::testing::SeededRng;
    use glam::Vec3;

    /// A right hand moving along a smooth path at `speed` cycles a second, observed at 30 fps with
    /// AR(1) noise of `sigma` metres and correlation `rho` per frame.
    fn clip(frames: usize, speed: f64, sigma: f32, rho: f32, seed: u64) -> JointSequence {
        let canonical = *HandTemplate::builtin_ref(Handedness::Right).joints();
        let mut rng = SeededRng::new(seed);
        let mut e = vec![Vec3::ZERO; NUM_JOINTS];
        let innov = sigma * (1.0 - rho * rho).sqrt();
        let normal = |rng: &mut SeededRng| (-2.0 * rng.range(1e-7, 1.0).ln()).sqrt() * (std::f32::consts::TAU * rng.range(0.0, 1.0)).cos();
        let gauss = |rng: &mut SeededRng| Vec3::new(normal(rng), normal(rng), normal(rng));
        for v in &mut e {
            *v = gauss(&mut rng) * sigma;
        }
        let frames = (0..frames)
            .map(|f| {
                let t = f as f64 / 30.0;
                let w = std::f64::consts::TAU * speed * t;
                let offset = Vec3::new((0.08 * w.sin()) as f32, (0.05 * (1.3 * w).cos()) as f32, 0.45 + (0.03 * (0.7 * w).sin()) as f32);
                for v in &mut e {
                    *v = *v * rho + gauss(&mut rng) * innov;
                }
                let joints: [Vec3; NUM_JOINTS] = std::array::from_fn(|j| canonical[j] + offset + e[j]);
                vec![HandObservation { handedness: Handedness::Right, score: 0.9, joints }]
            })
            .collect();
        JointSequence { fps: 30.0, frames }
    }

    crate::core_test!(noisy_slow_input_gets_a_long_window_and_clean_fast_input_a_short_one, {
        let opts = FitOptions::default();
        let noisy = choose_stride(&clip(300, 0.3, 0.01, 0.0, 1), &opts, &AUTO_STRIDES).unwrap();
        assert_eq!(noisy.stride, 6, "{noisy:?}");
        assert!((noisy.sigma - 0.01).abs() < 0.002, "σ {} against 0.01", noisy.sigma);
        assert!(noisy.rho < 0.15, "ρ {} of white noise", noisy.rho);
        let clean = choose_stride(&clip(300, 1.5, 0.0005, 0.0, 2), &opts, &AUTO_STRIDES).unwrap();
        assert!(clean.stride <= 3, "{clean:?}");
    });

    crate::core_test!(correlated_noise_is_measured_as_correlated, {
        let opts = FitOptions::default();
        let c = choose_stride(&clip(600, 0.3, 0.01, 0.8, 3), &opts, &AUTO_STRIDES).unwrap();
        assert!((c.rho - 0.8).abs() < 0.1, "ρ {} against 0.8", c.rho);
        assert!((c.sigma - 0.01).abs() < 0.003, "σ {} against 0.01", c.sigma);
    });

    crate::core_test!(an_auto_fit_is_the_fit_at_the_chosen_stride, {
        let seq = clip(300, 0.3, 0.01, 0.0, 5);
        let opts = FitOptions { auto_stride: true, ..FitOptions::default() };
        let chosen = choose_stride(&seq, &opts, &AUTO_STRIDES).unwrap();
        let auto = crate::HandFlow::fit_lpf(&seq, &opts).unwrap();
        let fixed = crate::HandFlow::fit_lpf(&seq, &FitOptions { stride: chosen.stride, ..FitOptions::default() }).unwrap();
        assert_eq!(auto.stride, chosen.stride);
        assert_eq!(auto, fixed);
        // the estimated errors order the strides as the true errors do, at the two ends
        let risk = |s: usize| chosen.risks.iter().find(|r| r.0 == s).unwrap().1;
        assert!(risk(6) < risk(2), "{:?}", chosen.risks);
    });

    crate::core_test!(the_noise_a_window_passes_falls_with_its_length_and_discounting_it_shortens_the_choice, {
        let opts = FitOptions::default();
        let seq = clip(300, 0.3, 0.01, 0.0, 6);
        let plain = choose_stride(&seq, &opts, &AUTO_STRIDES).unwrap();
        let c = choose_stride_passing(&seq, &opts, &AUTO_STRIDES).unwrap();
        assert!(plain.passed.is_empty());
        assert_eq!((c.stride, &c.risks), (plain.stride, &plain.risks), "the same scores, with the passed noise");
        assert_eq!(c.passed.len(), AUTO_STRIDES.len());
        // white noise through a 13-parameter fit of n frames: about 13/n of σ² per coordinate
        let total = 63.0 * c.sigma * c.sigma;
        for (k, &s) in AUTO_STRIDES.iter().enumerate() {
            let expected = total * 13.0 / (16 * s + 1) as f64;
            assert!((c.passed[k] / expected - 1.0).abs() < 0.35, "stride {s}: passed {} against ~{expected}", c.passed[k]);
            if k > 0 {
                assert!(c.passed[k] < c.passed[k - 1], "{:?}", c.passed);
            }
        }
        assert_eq!(c.stride_keeping(1.0), c.stride);
        let kept: Vec<usize> = [1.0, 0.5, 0.2, 0.0].iter().map(|&k| c.stride_keeping(k)).collect();
        assert!(kept.windows(2).all(|w| w[1] <= w[0]), "less noise left, no longer a window: {kept:?}");
        assert!(learned_cap(&c) <= c.stride);
        assert_eq!(learned_cap(&plain), plain.stride, "without the passed noise: LPF's choice");
    });

    crate::core_test!(a_learned_stride_keeps_the_trained_sample_spacing_within_the_lpf_choice, {
        // 0.1 s between samples: 3 frames at 30 fps, 6 at 60 (and 90: the longest candidate), 2 at 15
        assert_eq!(learned_stride(6, 30.0), 3);
        assert_eq!(learned_stride(2, 30.0), 2, "never longer than LPF's choice");
        assert_eq!(learned_stride(6, 60.0), 6);
        assert_eq!(learned_stride(4, 60.0), 4);
        assert_eq!(learned_stride(6, 90.0), 6);
        assert_eq!(learned_stride(5, 15.0), 2);
        assert_eq!(learned_stride(6, 10.0), 2);
        // a full fit: at most the shape flow's training stride
        assert_eq!(full_stride(6, 60.0), 3);
        assert_eq!(full_stride(2, 60.0), 2);
        assert_eq!(full_stride(5, 15.0), 2);
    });

    crate::core_test!(no_candidate_is_an_argument_error, {
        let e = choose_stride(&clip(60, 0.3, 0.01, 0.0, 4), &FitOptions::default(), &[]).unwrap_err();
        assert!(matches!(e, Error::Argument(_)), "{e}");
        let e = forward_scores(&clip(60, 0.3, 0.01, 0.0, 4), &FitOptions::default(), &[]).unwrap_err();
        assert!(matches!(e, Error::Argument(_)), "{e}");
    });

    /// The stream's choice after `seq` arrived frame by frame into a `window`-frame window.
    fn streamed(seq: &JointSequence, window: usize) -> (ForwardMemory, usize) {
        let opts = FitOptions::default();
        let mut memory = ForwardMemory::default();
        let mut stride = 0;
        for n in 2..=seq.frames.len() {
            let w = JointSequence { fps: seq.fps, frames: seq.frames[n.saturating_sub(window)..n].to_vec() };
            stride = memory.choose(&w, &opts).unwrap();
        }
        (memory, stride)
    }

    crate::core_test!(a_stream_predicts_best_with_a_long_window_on_noisy_slow_motion_and_a_short_one_on_clean_fast_motion, {
        // a 4 s stream window at 30 fps, so every candidate's window fits
        let (noisy, stride) = streamed(&clip(240, 0.3, 0.01, 0.0, 6), 120);
        assert!(stride >= 4, "{noisy:?}");
        // white noise of 0.01 m per coordinate adds its σ² to every score
        assert!(noisy.scores.iter().all(|&x| x > 0.9e-4), "{noisy:?}");
        let (clean, stride) = streamed(&clip(240, 1.5, 0.0005, 0.0, 7), 120);
        assert!(stride <= 3, "{clean:?}");
    });

    crate::core_test!(a_stream_window_too_short_to_score_keeps_the_default_stride, {
        let opts = FitOptions::default();
        let seq = clip(8, 0.3, 0.01, 0.0, 8);
        assert!(forward_scores(&seq, &opts, &AUTO_STRIDES).unwrap().iter().all(|s| s.is_nan()));
        let mut memory = ForwardMemory::default();
        assert_eq!(memory.choose(&seq, &opts).unwrap(), 3);
        assert!(memory.scores.iter().all(|s| s.is_nan()), "nothing scored, nothing kept: {memory:?}");
    });

    crate::core_test!(a_learned_window_spans_sixteen_strides_of_the_stride_nearest_a_tenth_of_a_second, {
        for (fps, want) in [(30.0, 48.0 / 30.0), (14.0, 32.0 / 14.0), (10.0, 3.2), (60.0, 1.6), (20.0, 1.6)] {
            assert!((learned_window_seconds(fps, 17) - want).abs() < 1e-9, "{fps} fps: {} s", learned_window_seconds(fps, 17));
        }
    });
}
