//! Shape flow carried over from an older fit of the same hands: what a live `full` stream draws.
//!
//! The shape flow network costs one run per window (about 0.1 s in wasm), too slow to rerun on
//! every frame a stream refits. A live stream therefore refits the joint flow on every frame and
//! the shape flow, in a worker, only as fast as it can; [`HandFlow::take_shape_flow`] gives the
//! newest joint fit the displacement of the newest shaped fit. The displacement is a function of
//! absolute time, so a window of the new fit takes the one the shaped fit has *at its own sample
//! times* — sampled, then least-squares fitted in the window's basis — not the coefficients of
//! whichever old window started nearest (a window's coefficients are in its own clip time τ,
//! and the stream's windows move on by a frame at every refit). Times past the shaped fit's end
//! take its value at the end of its extrapolation. The displacement is taken as it is, in the
//! camera frame (the shaped fit's pose, a few frames old); at a hand turning 30°/s and a shaped
//! fit 0.3 s old that turns a displacement of a few millimetres by 9°, a fraction of a millimetre.

use crate::error::{Error, Result};
use crate::flow::{Blend, HandFlow, Method, Segment};
use crate::fourier::{wls_projection, Basis, FourierFlow};

/// Ridge of the refit: the sample times are the window's 17 evenly spread ones, which determine
/// its 13 coefficients per coordinate, so a negligible damping (against round-off only).
const RIDGE: f64 = 1e-6;

impl HandFlow {
    /// Gives every full-length window of this (learned) fit that has no shape flow the displacement
    /// `from` (a fit with shape flow of the same hands, on a clock `offset` seconds ahead of this
    /// one's: `from`'s time of this fit's `t` is `t + offset`) has at the window's sample times,
    /// from `from`'s track of the same side. Short windows (a segment shorter than a window) stay
    /// without, as in a full fit (the networks refine full-length windows only), and so do windows
    /// ending before `refine_from` (the fit's [`crate::flow::FitOptions::refine_from`]: those kept
    /// the LPF fit). Returns how many windows were given one; the method becomes [`Method::Full`]
    /// when any was.
    ///
    /// # Errors
    /// [`Error::Argument`] when this fit is not a learned one (raw and LPF fits have no shape
    /// flow to carry), or `offset` is not finite or `refine_from` NaN.
    pub fn take_shape_flow(&mut self, from: &HandFlow, offset: f64, refine_from: f64) -> Result<usize> {
        if !matches!(self.method, Method::Learned | Method::Full) {
            return Err(Error::Argument(format!("a shape flow is taken by a learned fit, not a {} one", self.method.as_str())));
        }
        if !offset.is_finite() || refine_from.is_nan() {
            return Err(Error::Argument(format!("the clock offset must be finite and refine_from a time or −∞, got {offset} and {refine_from}")));
        }
        let full_frames = ((self.window - 1) * self.stride) as f64;
        let (fps, samples) = (self.fps, self.window);
        let taus: Vec<f32> = (0..samples).map(|k| k as f32 / (samples - 1) as f32).collect();
        let mut given = 0;
        for track in &mut self.tracks {
            let Some(fi) = from.shaped_track(track.handedness) else { continue };
            let src = &from.tracks[fi];
            let lo = src.segments.first().map_or(0.0, |s| s.t_start) - from.extrapolation;
            let hi = src.segments.last().map_or(0.0, |s| s.t_end) + from.extrapolation;
            for w in track.segments.iter_mut().flat_map(|s| &mut s.windows) {
                if w.vertices.is_some() || w.span * fps + 1e-6 < full_frames || w.t0 + w.span < refine_from {
                    continue;
                }
                // which of `from`'s shaped windows each sample time blends, and with what weight (a
                // time between two of its segments, or where only unshaped windows are, is left out)
                let times: Vec<f64> = taus.iter().map(|&tau| (w.t0 + tau as f64 * w.span + offset).clamp(lo, hi)).collect();
                let picks: Vec<Option<(usize, Blend)>> = times
                    .iter()
                    .map(|&t| {
                        let (seg, blend) = from.blend_at(fi, t)?;
                        shaped_blend(&from.tracks[fi].segments[seg], blend).map(|b| (seg, b))
                    })
                    .collect();
                let weights: Vec<f32> = picks.iter().map(|p| if p.is_some() { 1.0 } else { 0.0 }).collect();
                if weights.iter().filter(|&&x| x > 0.0).count() < 2 {
                    continue;
                }
                let basis = w.joints.basis();
                let projection = wls_projection(basis, &taus, &weights, RIDGE)?;
                w.vertices = compose(from, fi, basis, &picks, &projection, &times)?;
                given += usize::from(w.vertices.is_some());
            }
        }
        if given > 0 {
            self.method = Method::Full;
        }
        Ok(given)
    }

    /// The first track of `side` with shape flow in any window.
    fn shaped_track(&self, side: crate::template::Handedness) -> Option<usize> {
        self.tracks.iter().position(|t| t.handedness == side && t.segments.iter().flat_map(|s| &s.windows).any(|w| w.vertices.is_some()))
    }
}

/// `blend` (of `seg`'s windows) restricted to the windows with shape flow, renormalised; `None`
/// when none has. A window's shape flow is its own displacement, blended with its neighbour's when
/// drawn: a neighbour without one (a window its fit left LPF, `FitOptions::refine_from`) must not
/// fade it, or the window that takes it and is blended again would show it faded twice.
fn shaped_blend(seg: &Segment, blend: Blend) -> Option<Blend> {
    let shaped = |j: usize| blend.weights[j] > 0.0 && seg.windows[blend.windows[j]].vertices.is_some();
    let alone = |j: usize| Blend { windows: [blend.windows[j]; 2], weights: [1.0, 0.0] };
    match (shaped(0), shaped(1)) {
        (true, true) => Some(blend),
        (true, false) => Some(alone(0)),
        (false, true) => Some(alone(1)),
        (false, false) => None,
    }
}

/// The coefficients, in `basis` over a window's samples (at `times` on `from`'s clock), of
/// the displacement `from`'s track `fi` has there (`picks`: the blend of its shaped windows at each sample, `projection`:
/// [`wls_projection`] for those samples), or `None` when no picked window has shape flow. The
/// sampled displacement is linear in each source window's coefficients, and so is the fit: each
/// source window s contributes `A_s · c` to every coordinate's coefficients c, with the small
/// matrix `A_s = P · diag(β_s) · Φ_s` (β_s its blend weight at each sample, Φ_s its basis there).
/// So the cost is one m × m' product per vertex coordinate and source window, not a sampling
/// and a least-squares solve per vertex.
fn compose(from: &HandFlow, fi: usize, basis: Basis, picks: &[Option<(usize, Blend)>], projection: &[f64], times: &[f64]) -> Result<Option<FourierFlow>> {
    let (m, n) = (basis.per_coord(), times.len());
    // A_s for every (segment, window) of `from` a sample picks, in the order first picked
    let mut sources: Vec<((usize, usize), Vec<f32>)> = Vec::new();
    for (k, pick) in picks.iter().enumerate() {
        let Some((seg, blend)) = pick else { continue };
        let t = times[k];
        for j in 0..2 {
            let (wi, beta) = (blend.windows[j], blend.weights[j] as f64);
            let win = &from.tracks[fi].segments[*seg].windows[wi];
            let Some(vf) = win.vertices.as_ref().filter(|_| beta > 0.0) else { continue };
            let ms = vf.basis().per_coord();
            let mut phi = vec![0.0f64; ms];
            vf.basis().eval(win.tau(t), &mut phi);
            // A_s stored by columns (aᵀ[j·m + i] = A_s[i, j]): the product below is then a sum of
            // scaled columns, element-wise work the compiler vectorises (a dot product's sum is not)
            let at = match sources.iter_mut().find(|(key, _)| *key == (*seg, wi)) {
                Some((_, at)) => at,
                None => {
                    sources.push(((*seg, wi), vec![0.0f32; m * ms]));
                    &mut sources.last_mut().expect("just pushed").1
                }
            };
            for (j, &f) in phi.iter().enumerate() {
                for (i, x) in at[j * m..(j + 1) * m].iter_mut().enumerate() {
                    *x += (projection[i * n + k] * beta * f) as f32;
                }
            }
        }
    }
    let Some(points) = sources.first().and_then(|((seg, wi), _)| from.tracks[fi].segments[*seg].windows[*wi].vertices.as_ref()).map(FourierFlow::points) else {
        return Ok(None);
    };
    let mut out = vec![0.0f32; points * 3 * m];
    for ((seg, wi), at) in &sources {
        let vf = from.tracks[fi].segments[*seg].windows[*wi].vertices.as_ref().expect("picked for its shape flow");
        if vf.points() != points {
            return Err(Error::Argument(format!("the shape flow's windows have {} and {points} points", vf.points())));
        }
        let ms = vf.basis().per_coord();
        for (c, o) in vf.coeffs().chunks_exact(ms).zip(out.chunks_exact_mut(m)) {
            for (&cj, col) in c.iter().zip(at.chunks_exact(m)) {
                for (x, &a) in o.iter_mut().zip(col) {
                    *x += a * cj;
                }
            }
        }
    }
    FourierFlow::from_coeffs(basis, out).map(Some)
}

#[cfg(test)]
mod tests {
    use crate::error::Result;
    use crate::flow::{FitOptions, HandFlow, Method};
    use crate::fourier::FourierFlow;
    use crate::joints_json::JointSequence;
    use crate::shape_flow::{ShapeInputs, WindowShaper};
    use crate::synth::{synthesize, SynthOptions};
    use crate::template::HandTemplate;
    use crate::testing::KeepLpf;

    /// A displacement that moves with the hand: every vertex by 5 % of the wrist's trajectory (in
    /// the right-hand frame), so it varies in time as a network's does.
    struct FollowWrist;
    impl WindowShaper for FollowWrist {
        fn shape(&self, inputs: &ShapeInputs) -> Result<FourierFlow> {
            let taus: Vec<f32> = (0..inputs.window).map(|k| k as f32 / (inputs.window - 1) as f32).collect();
            let mut samples = Vec::with_capacity(inputs.window * inputs.vertices * 3);
            for k in 0..inputs.window {
                let wrist = &inputs.joints[k * 63..k * 63 + 3];
                for _ in 0..inputs.vertices {
                    samples.extend(wrist.iter().map(|x| 0.05 * x));
                }
            }
            crate::fourier::fit_wls(crate::fourier::Basis::default(), &taus, &samples, None, inputs.vertices, 0.0)
        }
    }

    fn clip(seconds: f64) -> JointSequence {
        synthesize(&SynthOptions { seconds, fps: 30.0, seed: 5, two_hands: true, noise: true, ..SynthOptions::default() }).observed
    }

    /// The frames of `seq` from `first` to before `end`, on their own clock (frame `first` at t = 0).
    fn frames(seq: &JointSequence, first: usize, end: usize) -> JointSequence {
        JointSequence { frames: seq.frames[first..end].to_vec(), ..seq.clone() }
    }

    /// Worst vertex distance between the meshes of `a` at t and `b` at t + offset, both hands.
    fn worst(a: &HandFlow, b: &HandFlow, times: impl Iterator<Item = f64>, offset: f64) -> f32 {
        let mut worst = 0.0f32;
        for t in times {
            for (ha, hb) in a.sample(t).iter().zip(b.sample(t + offset)) {
                let template = HandTemplate::builtin_ref(ha.observation.handedness);
                let v = template.vertex_count();
                let (mut pa, mut pb) = (vec![0.0; 3 * v], vec![0.0; 3 * v]);
                a.mesh(template, ha, &mut pa, None).unwrap();
                b.mesh(template, &hb, &mut pb, None).unwrap();
                worst = pa.iter().zip(&pb).map(|(x, y)| (x - y).abs()).fold(worst, f32::max);
            }
        }
        worst
    }

    crate::core_test!(a_learned_fit_takes_the_shape_flow_of_a_full_fit_of_the_same_frames, {
        let seq = clip(5.0);
        let opts = FitOptions::default();
        let full = HandFlow::fit_full(&seq, &opts, Some(&KeepLpf), Some(&FollowWrist)).unwrap();
        let mut pose = HandFlow::fit(&seq, &opts, Some(&KeepLpf)).unwrap();
        let before = worst(&pose, &full, (0..140).map(|k| 0.2 + k as f64 / 30.0), 0.0);
        let shaped = full.tracks.iter().flat_map(|t| &t.segments).flat_map(|s| &s.windows).filter(|w| w.vertices.is_some()).count();
        assert_eq!(pose.take_shape_flow(&full, 0.0, f64::NEG_INFINITY).unwrap(), shaped);
        assert_eq!(pose.method, Method::Full);
        // the same displacement: refitted in the same windows, off only where two windows blend
        let after = worst(&pose, &full, (0..140).map(|k| 0.2 + k as f64 / 30.0), 0.0);
        assert!(before > 5e-3, "the shape flow moves the mesh ({before} m)");
        assert!(after < 0.02 * before, "{after} m off the full fit's mesh (without shape flow {before} m)");
        // a fit refined from its last window on takes it there only
        let mut newest = HandFlow::fit(&seq, &opts, Some(&KeepLpf)).unwrap();
        let last = newest.tracks[0].segments[0].windows.last().unwrap().clone();
        let from = last.t0 + last.span - 1e-3;
        let per_track = |f: &HandFlow| f.tracks.iter().map(|t| t.segments[0].windows.iter().filter(|w| w.vertices.is_some()).count()).collect::<Vec<_>>();
        assert!(newest.take_shape_flow(&full, 0.0, from).unwrap() >= 1);
        assert_eq!(per_track(&newest)[0], 1, "track 0: its last window only");
        assert!(newest.take_shape_flow(&full, 0.0, f64::NAN).is_err());
        // a second take gives nothing more (every full-length window has its shape flow)
        assert_eq!(pose.take_shape_flow(&full, 0.0, f64::NEG_INFINITY).unwrap(), 0);
    });

    crate::core_test!(a_newer_fit_takes_the_older_fits_shape_flow_at_the_same_absolute_times, {
        // `from` fitted to frames 0..126, the new fit to frames 9..150 on a clock 0.3 s behind:
        // where both have the hands, the new mesh is the old one at the same absolute time; past the
        // old fit's end its displacement is held at the end of its extrapolation
        let seq = clip(5.0);
        let opts = FitOptions::default();
        let from = HandFlow::fit_full(&frames(&seq, 0, 126), &opts, Some(&KeepLpf), Some(&FollowWrist)).unwrap();
        let mut pose = HandFlow::fit(&frames(&seq, 9, 150), &opts, Some(&KeepLpf)).unwrap();
        let offset = 9.0 / 30.0;
        let plain = pose.clone();
        assert!(pose.take_shape_flow(&from, offset, f64::NEG_INFINITY).unwrap() > 0);
        // the poses differ a little (different windows), the displacement follows the absolute time
        let pose_only = worst(&plain, &from, (0..60).map(|k| 0.5 + k as f64 / 30.0), offset);
        let with_shape = worst(&pose, &from, (0..60).map(|k| 0.5 + k as f64 / 30.0), offset);
        assert!(with_shape < pose_only + 2e-3, "{with_shape} m (poses alone {pose_only} m)");
        // past the old fit's end: finite, and a displacement still there
        let end = pose.end_time();
        for h in pose.sample(end) {
            let template = HandTemplate::builtin_ref(h.observation.handedness);
            let v = template.vertex_count();
            let (mut a, mut b) = (vec![0.0; 3 * v], vec![0.0; 3 * v]);
            pose.mesh(template, &h, &mut a, None).unwrap();
            plain.mesh(template, &plain.sample_track(h.track, end).unwrap(), &mut b, None).unwrap();
            let moved = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
            assert!(a.iter().all(|x| x.is_finite()) && moved > 1e-3, "moved {moved} m at the end");
        }
    });

    crate::core_test!(a_fit_refined_from_its_last_window_takes_that_windows_shape_flow_unfaded, {
        // a stream's fits (FitOptions::refine_from): only the last window refined and shaped; where it
        // blends with the LPF window before it, the taken shape flow is the window's own, not faded
        let seq = clip(5.0);
        let probe = HandFlow::fit(&seq, &FitOptions::default(), Some(&KeepLpf)).unwrap();
        let last = probe.tracks[0].segments[0].windows.last().unwrap().clone();
        let opts = FitOptions { refine_from: last.t0 + last.span - 1e-3, ..FitOptions::default() };
        let full = HandFlow::fit_full(&seq, &opts, Some(&KeepLpf), Some(&FollowWrist)).unwrap();
        let mut pose = HandFlow::fit(&seq, &opts, Some(&KeepLpf)).unwrap();
        let plain = pose.clone();
        assert!(pose.take_shape_flow(&full, 0.0, opts.refine_from).unwrap() >= 1);
        let times = || (0..40).map(|k| last.t0 + 0.05 + k as f64 * (last.span - 0.05) / 39.0);
        let (moved, off) = (worst(&plain, &full, times(), 0.0), worst(&pose, &full, times(), 0.0));
        assert!(moved > 5e-3 && off < 0.02 * moved, "{off} m off the full fit's mesh (the shape flow moves it {moved} m)");
    });

    crate::core_test!(only_a_learned_fit_takes_a_shape_flow, {
        let seq = clip(3.0);
        let opts = FitOptions::default();
        let full = HandFlow::fit_full(&seq, &opts, Some(&KeepLpf), Some(&FollowWrist)).unwrap();
        let mut lpf = HandFlow::fit_lpf(&seq, &opts).unwrap();
        assert!(lpf.take_shape_flow(&full, 0.0, f64::NEG_INFINITY).unwrap_err().to_string().contains("not a lpf one"));
        let mut pose = HandFlow::fit(&seq, &opts, Some(&KeepLpf)).unwrap();
        assert!(pose.take_shape_flow(&full, f64::NAN, f64::NEG_INFINITY).is_err());
        // a fit without shape flow has nothing to give
        let other = HandFlow::fit(&seq, &opts, Some(&KeepLpf)).unwrap();
        assert_eq!(pose.take_shape_flow(&other, 0.0, f64::NEG_INFINITY).unwrap(), 0);
        assert_eq!(pose.method, Method::Learned);
    });
}
