//! HandFlow: a whole clip as overlapping Fourier windows, sampled continuously at any t.
//!
//! Observations are grouped into hands by spatial continuity ([`crate::association`]: a flipped
//! handedness label or a hand reported twice is not a second hand), each hand one *track* whose
//! side is its frames' vote; gaps longer than [`FitOptions::max_gap`] split it into *segments*
//! (short gaps are bridged by the fit). A segment
//! is covered by windows of `(window − 1) × stride` frames (17 samples at stride 3 = 48 frames,
//! 1.6 s at 30 fps, as in the authors' training). Window starts are spread evenly with a hop
//! between half and one window length, so at most two windows overlap at any t.
//!
//! Windows are blended with weights `sin²(πτ)` (τ the window's clip time), held at 1 in the outer
//! half of the first and last window, and normalised. Every weight is continuous with zero slope
//! at the window edges, so sampled joints are C¹ across seams; outside a segment only its first
//! or last window is used, which is the Fourier extrapolation (allowed for
//! [`HandFlow::extrapolation`] seconds).
//!
//! The LPF fit of a window is [`crate::fourier::fit_wls`] over *every* frame inside it, weighted by
//! the estimator's score (missing frames weigh 0; [`crate::joint_flow::window_data`]). A learned fit
//! refines it with a [`WindowRefiner`] ([`crate::joint_flow`]) and adds a [`WindowShaper`]'s
//! displacement ([`crate::shape_flow`]). The bone palette of a hand at t comes from the
//! sampled joints ([`crate::skeleton::bone_transforms`], with the track's hand scale), and the
//! optional per-vertex displacement coefficients (shape flow) are added after skinning.

use crate::association::associate;
use crate::error::{Error, Result};
use crate::fourier::{Basis, FourierFlow, DEFAULT_HARMONICS, MAX_HARMONICS};
use crate::joint_flow::{window_data, WindowRefiner};
use crate::joints_json::{HandObservation, JointSequence};
use crate::shape_flow::{ShapeInputs, WindowShaper};
use crate::skeleton::{bone_transforms, estimate_scale, BoneTransform, NUM_BONES, NUM_JOINTS};
use crate::skinning::{blended, skin};
use crate::template::{HandTemplate, Handedness};
use glam::Vec3;

/// Format version of the HandFlow JSON written by this build.
pub const FORMAT_VERSION: u32 = 1;

/// How a flow was made: its windows' source.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// The per-frame joints themselves, one constant window per observation ([`HandFlow::fit_raw`]).
    Raw,
    /// Weighted least-squares Fourier fit per window (the low-pass baseline).
    Lpf,
    /// The LPF fit refined by the joint flow network.
    Learned,
    /// Learned joint flow plus the shape flow network's per-vertex displacement.
    Full,
}

impl Method {
    /// Every method, in the order above.
    pub const ALL: [Method; 4] = [Method::Raw, Method::Lpf, Method::Learned, Method::Full];

    /// The name used in the HandFlow JSON, the CLI and the JS API.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Raw => "raw",
            Method::Lpf => "lpf",
            Method::Learned => "learned",
            Method::Full => "full",
        }
    }

    /// The method of a name (`as_str`'s inverse).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.as_str() == name)
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Options of a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// Harmonics N (6).
    pub harmonics: usize,
    /// Samples per window T (17).
    pub window: usize,
    /// Source frames between window samples (3).
    pub stride: usize,
    /// Ridge of the least-squares fit, see [`crate::fourier::fit_wls`] (1e-5).
    pub ridge: f64,
    /// Longest gap in seconds that is bridged inside one segment (0.5); one missing frame is
    /// bridged at any frame rate (below 4 fps a single lost Ψ result is already longer than 0.5 s,
    /// and splitting the track there leaves a hole where a live display clock can stand).
    pub max_gap: f64,
    /// How far past a segment's ends sampling may extrapolate, seconds (0.25).
    pub extrapolation: f64,
    /// Observations with a lower score are ignored (0.0).
    pub min_score: f32,
    /// The fit chooses its stride itself among [`crate::window_choice::AUTO_STRIDES`] and
    /// `stride` is not used (false): an LPF fit from the input's residuals
    /// ([`crate::window_choice::choose_stride`]), a learned fit the stride nearest its network's
    /// trained sample spacing up to the choice for the noise the network leaves
    /// ([`crate::window_choice::learned_stride`] of [`crate::window_choice::learned_cap`]), a
    /// full fit at most the shape flow's stride ([`crate::window_choice::full_stride`]).
    pub auto_stride: bool,
    /// The networks refine only the windows that end at or after this time (seconds, the
    /// sequence's clock); earlier ones keep the LPF fit (−∞: every window). A live stream draws
    /// its newest frames and a lead past them, where only its last window has weight (the one
    /// before ends a hop earlier, 0.14–0.37 s at 14–30 fps, and its weight is 0 after its end), so
    /// it refines that one: half the network runs of a two-window refit, the same flow where it
    /// is drawn.
    pub refine_from: f64,
    /// The share of the joint flow network's correction a refined window keeps: its
    /// coefficients are the window's LPF fit plus this times (network output − LPF fit) (1: the
    /// network's output). An experiment's knob, not a tuned default (`fhf eval --refine-gain`):
    /// with the network trained down to noise ×0.1, 0.5 was better than 1 on nearly clean joints
    /// (×0.05) and worse on every noisier row of the out-of-distribution suite; the network
    /// fine-tuned down to ×0.02 (shipped since 2026-12-25) is 0.93× LPF there at 1 (README,
    /// "Learned joint flow").
    pub refine_gain: f32,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            harmonics: DEFAULT_HARMONICS,
            window: 17,
            stride: 3,
            ridge: 1e-5,
            max_gap: 0.5,
            extrapolation: 0.25,
            min_score: 0.0,
            auto_stride: false,
            refine_from: f64::NEG_INFINITY,
            refine_gain: 1.0,
        }
    }
}

impl FitOptions {
    /// Checks every option a fit reads (the fits call it first; a caller that drops failed fits,
    /// as the evaluation tables do, calls it to reject bad options once instead).
    pub fn validate(&self) -> Result<()> {
        if self.harmonics == 0 || self.harmonics > MAX_HARMONICS {
            return Err(Error::Argument(format!("harmonics must be 1..={MAX_HARMONICS}, got {}", self.harmonics)));
        }
        if self.window < 2 || self.stride == 0 || self.window.checked_mul(self.stride).is_none_or(|n| n > 100_000) {
            return Err(Error::Argument(format!("window {} × stride {} is not usable", self.window, self.stride)));
        }
        for (name, v) in [("ridge", self.ridge), ("max_gap", self.max_gap), ("extrapolation", self.extrapolation)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Argument(format!("{name} must be finite and ≥ 0, got {v}")));
            }
        }
        if self.refine_from.is_nan() {
            return Err(Error::Argument("refine_from must be a time or −∞, got NaN".into()));
        }
        if !(0.0..=1.0).contains(&self.refine_gain) {
            return Err(Error::Argument(format!("refine_gain must be in [0, 1], got {}", self.refine_gain)));
        }
        // what the flow JSON reads back (flow_json::MAX_TIME)
        if self.extrapolation > crate::flow_json::MAX_TIME {
            return Err(Error::Argument(format!("extrapolation must be at most {:e} s, got {}", crate::flow_json::MAX_TIME, self.extrapolation)));
        }
        Ok(())
    }
}

/// One window: coefficients valid for clip time τ = (t − t0) / span.
#[derive(Clone, Debug, PartialEq)]
pub struct Window {
    /// Start time, seconds.
    pub t0: f64,
    /// Length, seconds (> 0).
    pub span: f64,
    /// Mean estimator score of the frames inside.
    pub score: f32,
    /// Fourier coefficients of the 21 joints.
    pub joints: FourierFlow,
    /// Optional per-vertex displacement coefficients (shape flow), one point per template vertex.
    pub vertices: Option<FourierFlow>,
}

impl Window {
    /// The window's clip time of `t`.
    #[must_use]
    pub fn tau(&self, t: f64) -> f64 {
        (t - self.t0) / self.span
    }
}

/// A run of frames with one hand and no long gap.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// First frame time with the hand.
    pub t_start: f64,
    /// Last frame time with the hand.
    pub t_end: f64,
    /// Windows, by start time.
    pub windows: Vec<Window>,
}

/// One hand over the clip.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Which hand.
    pub handedness: Handedness,
    /// Hand scale relative to the template (median bone-length ratio).
    pub scale: f32,
    /// Segments, by time.
    pub segments: Vec<Segment>,
}

/// Weights of at most two windows at a time (the GPU path's limit, which the layout respects).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Blend {
    /// Window indices in the segment.
    pub windows: [usize; 2],
    /// Their normalised weights (the second is 0 when one window is used).
    pub weights: [f32; 2],
}

impl Blend {
    /// The (at most) two heaviest of `(window, weight)` picks, weights normalised; ties go to the
    /// earlier window. `None` when no weight is positive.
    fn of_heaviest(picks: &mut [(usize, f64)]) -> Option<Blend> {
        picks.sort_unstable_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let picks = &picks[..picks.len().min(2)];
        let total: f64 = picks.iter().map(|p| p.1).sum();
        if picks.is_empty() || total <= 0.0 {
            return None;
        }
        let mut blend = Blend { windows: [picks[0].0; 2], weights: [1.0, 0.0] };
        for (k, &(i, w)) in picks.iter().enumerate() {
            blend.windows[k] = i;
            blend.weights[k] = (w / total) as f32;
        }
        Some(blend)
    }
}

/// A sampled hand.
#[derive(Clone, Debug, PartialEq)]
pub struct HandSample {
    /// Time it was sampled at, seconds.
    pub time: f64,
    /// Index of the track.
    pub track: usize,
    /// Segment within the track.
    pub segment: usize,
    /// Window blend at t.
    pub blend: Blend,
    /// Joints at t.
    pub observation: HandObservation,
}

/// The whole clip's representation.
#[derive(Clone, Debug, PartialEq)]
pub struct HandFlow {
    /// How the windows were made.
    pub method: Method,
    /// Frame rate of the source clip.
    pub fps: f64,
    /// Number of source frames.
    pub frame_count: usize,
    /// The Fourier basis of every window.
    pub basis: Basis,
    /// Window samples T and stride used (recorded for reproducibility).
    pub window: usize,
    /// Stride between window samples, in source frames.
    pub stride: usize,
    /// Seconds of allowed extrapolation past each segment.
    pub extrapolation: f64,
    /// Tracks.
    pub tracks: Vec<Track>,
}

fn window_weight(index: usize, count: usize, tau: f64) -> f64 {
    let inside = if tau > 0.0 && tau < 1.0 { (std::f64::consts::PI * tau).sin().powi(2) } else { 0.0 };
    if (index == 0 && tau <= 0.5) || (index + 1 == count && tau >= 0.5) {
        1.0
    } else {
        inside
    }
}

/// Evenly spread window starts (frames from the first) over `len` frames with window length `l`.
pub fn window_starts(len: f64, l: f64) -> Vec<f64> {
    if len <= l {
        return vec![0.0];
    }
    // Whole-frame starts, so that a window's T samples fall on frames exactly `stride` apart, as
    // in training (measured: fractional starts cost the learned flow 5 mm). With
    // extra = ⌈(len − l)/(l − 1)⌉ the hop is at most l − 1, so rounded starts stay < l apart (every
    // t lies inside a window), and starts two apart stay ≥ l apart (at most two windows overlap).
    let extra = ((len - l) / (l - 1.0).max(1.0)).ceil().max(1.0) as usize;
    let hop = (len - l) / extra as f64;
    (0..=extra).map(|i| (i as f64 * hop).round()).collect()
}

/// The learned stages of a fit and the hand they run for.
struct Learned<'a> {
    refiner: Option<&'a dyn WindowRefiner>,
    shaper: Option<&'a dyn WindowShaper>,
    side: Handedness,
    scale: f32,
    /// The LPF fit (stride chosen per input) and its track of this run: a refined window's
    /// joints' centroid trajectory is set to that fit's ([`crate::joint_flow::set_centroid`]).
    translation: Option<(&'a HandFlow, usize)>,
}

impl HandFlow {
    /// Fits the LPF flow (weighted least squares per window) to a clip of per-frame joints.
    pub fn fit_lpf(seq: &JointSequence, opts: &FitOptions) -> Result<Self> {
        Self::fit(seq, opts, None)
    }

    /// Fits the flow; with a refiner (the learned joint flow network) every full-length window's
    /// LPF fit is refined by it and the method is "learned".
    pub fn fit(seq: &JointSequence, opts: &FitOptions, refiner: Option<&dyn WindowRefiner>) -> Result<Self> {
        Self::fit_full(seq, opts, refiner, None)
    }

    /// The full model: learned joint flow, pose flow, and (with a `shaper`, on windows the joint
    /// flow network refined) the shape flow network's per-vertex displacement flow.
    pub fn fit_full(seq: &JointSequence, opts: &FitOptions, refiner: Option<&dyn WindowRefiner>, shaper: Option<&dyn WindowShaper>) -> Result<Self> {
        let method = match (refiner, shaper) {
            (Some(_), Some(_)) => Method::Full,
            (Some(_), None) => Method::Learned,
            _ => Method::Lpf,
        };
        opts.validate()?;
        if refiner.is_none() {
            if !opts.auto_stride {
                return Self::fit_at(seq, opts, method, None, None, None);
            }
            let chosen = crate::window_choice::choose_stride(seq, opts, &crate::window_choice::AUTO_STRIDES)?;
            return Self::fit_at(seq, &FitOptions { stride: chosen.stride, auto_stride: false, ..opts.clone() }, method, None, None, None);
        }
        // a learned fit's global translation is the default LPF fit's (the stride chosen per
        // input); with auto_stride its own stride follows that choice (learned_stride, full_stride)
        // (the passed noise only where the learned stride is chosen: learned_cap)
        let chosen = if opts.auto_stride {
            crate::window_choice::choose_stride_passing(seq, opts, &crate::window_choice::AUTO_STRIDES)?
        } else {
            crate::window_choice::choose_stride(seq, opts, &crate::window_choice::AUTO_STRIDES)?
        };
        Self::fit_with_strides(seq, opts, chosen.stride, crate::window_choice::learned_cap(&chosen), refiner, shaper)
    }

    /// [`Self::fit_full`] with the LPF stride already chosen (`lpf_stride`, instead of
    /// [`crate::window_choice::choose_stride`]'s): an LPF fit at it; a learned or full fit whose
    /// translation is the LPF fit at it and whose own stride, with `opts.auto_stride`, follows it
    /// ([`crate::window_choice::learned_stride`], [`crate::window_choice::full_stride`]), else
    /// `opts.stride`. A live stream passes its own choice ([`crate::window_choice::ForwardMemory`]).
    pub fn fit_with_lpf_stride(
        seq: &JointSequence,
        opts: &FitOptions,
        lpf_stride: usize,
        refiner: Option<&dyn WindowRefiner>,
        shaper: Option<&dyn WindowShaper>,
    ) -> Result<Self> {
        Self::fit_with_strides(seq, opts, lpf_stride, lpf_stride, refiner, shaper)
    }

    /// [`Self::fit_with_lpf_stride`] whose learned stride (with `opts.auto_stride`) follows `cap`
    /// instead of `lpf_stride` ([`crate::window_choice::learned_cap`] in [`Self::fit_full`]).
    fn fit_with_strides(
        seq: &JointSequence,
        opts: &FitOptions,
        lpf_stride: usize,
        cap: usize,
        refiner: Option<&dyn WindowRefiner>,
        shaper: Option<&dyn WindowShaper>,
    ) -> Result<Self> {
        let lpf_opts = FitOptions { stride: lpf_stride, auto_stride: false, ..opts.clone() };
        lpf_opts.validate()?;
        let lpf = Self::fit_at(seq, &lpf_opts, Method::Lpf, None, None, None)?;
        let method = match (refiner, shaper) {
            (Some(_), Some(_)) => Method::Full,
            (Some(_), None) => Method::Learned,
            _ => return Ok(lpf),
        };
        let stride = match (opts.auto_stride, method) {
            (false, _) => opts.stride,
            (true, Method::Full) => crate::window_choice::full_stride(cap, seq.fps),
            (true, _) => crate::window_choice::learned_stride(cap, seq.fps),
        };
        Self::fit_at(seq, &FitOptions { stride, auto_stride: false, ..opts.clone() }, method, refiner, shaper, Some(&lpf))
    }

    /// [`Self::fit_full`] at `opts.stride` (not auto), a learned fit's translation from `translation`.
    fn fit_at(
        seq: &JointSequence,
        opts: &FitOptions,
        method: Method,
        refiner: Option<&dyn WindowRefiner>,
        shaper: Option<&dyn WindowShaper>,
        translation: Option<&HandFlow>,
    ) -> Result<Self> {
        let basis = Basis::new(opts.harmonics.clamp(1, MAX_HARMONICS));
        let order: Vec<usize> =
            translation.iter().flat_map(|f| f.tracks.iter().enumerate().flat_map(|(i, t)| std::iter::repeat_n(i, t.segments.len()))).collect();
        let mut next = 0;
        Self::fit_tracks(seq, opts, method, |run, side, scale| {
            let track = order.get(next).copied();
            next += 1;
            let learned = Learned { refiner, shaper, side, scale, translation: translation.zip(track) };
            Self::fit_segment(seq.fps, run, basis, opts, &learned)
        })
    }

    /// "raw": the per-frame joints themselves as a flow, no temporal model — one constant window
    /// per observation (a₀ = the joints), 1.02 frames long and one frame apart, so at most two
    /// overlap (the renderer's limit) and each frame's joints are drawn exactly around its time;
    /// the hands and their sides are the fit's ([`crate::association`]), extrapolation half a
    /// frame. What a viewer compares the temporal models against.
    pub fn fit_raw(seq: &JointSequence, opts: &FitOptions) -> Result<Self> {
        let basis = Basis::new(opts.harmonics.clamp(1, MAX_HARMONICS));
        let fps = seq.fps;
        let mut flow = Self::fit_tracks(seq, opts, Method::Raw, |run, _, _| {
            let mut windows = Vec::with_capacity(run.len());
            for &(f, h) in run {
                let mut joints = FourierFlow::zeros(basis, NUM_JOINTS);
                let per = basis.per_coord();
                for (j, p) in h.joints.iter().enumerate() {
                    for (d, v) in p.to_array().into_iter().enumerate() {
                        joints.coeffs_mut()[(3 * j + d) * per] = v;
                    }
                }
                windows.push(Window { t0: (f as f64 - 0.51) / fps, span: 1.02 / fps, score: h.score, joints, vertices: None });
            }
            Ok(Segment { t_start: run[0].0 as f64 / fps, t_end: run[run.len() - 1].0 as f64 / fps, windows })
        })?;
        flow.extrapolation = 0.5 / fps;
        Ok(flow)
    }

    /// The tracks of a fit: observations associated to hands ([`crate::association`]), each
    /// hand's scale, and every run of frames made a segment by `segment(run, side, scale)`.
    fn fit_tracks(
        seq: &JointSequence,
        opts: &FitOptions,
        method: Method,
        mut segment: impl FnMut(&[(usize, &HandObservation)], Handedness, f32) -> Result<Segment>,
    ) -> Result<Self> {
        opts.validate()?;
        let basis = Basis::new(opts.harmonics);
        let mut tracks = Vec::new();
        // observations to hands by spatial continuity, each hand's side by its frames' votes
        // (crate::association): a flipped label or a hand reported twice is not a second track
        let max_gap_frames = (opts.max_gap * seq.fps).max(2.0);
        let (hands, best) = associate(seq, opts.min_score, max_gap_frames);
        for hand in hands {
            let side = hand.handedness;
            let canonical = *HandTemplate::builtin_ref(side).joints();
            let mut scales: Vec<f32> = hand.runs.iter().flatten().map(|(_, h)| estimate_scale(&canonical, &h.joints)).collect();
            scales.sort_by(f32::total_cmp);
            let scale = scales[scales.len() / 2];
            let segments = hand.runs.iter().map(|run| segment(run, side, scale)).collect::<Result<Vec<_>>>()?;
            tracks.push(Track { handedness: side, scale, segments });
        }
        if tracks.is_empty() {
            return Err(Error::TooFewFrames { found: best, needed: 2 });
        }
        Ok(HandFlow {
            method,
            fps: seq.fps,
            frame_count: seq.frames.len(),
            basis,
            window: opts.window,
            stride: opts.stride,
            extrapolation: opts.extrapolation,
            tracks,
        })
    }

    fn fit_segment(fps: f64, run: &[(usize, &HandObservation)], basis: Basis, opts: &FitOptions, learned: &Learned<'_>) -> Result<Segment> {
        let (fa, fb) = (run[0].0, run[run.len() - 1].0);
        let len = (fb - fa) as f64;
        let l = ((opts.window - 1) * opts.stride) as f64;
        let mut windows = Vec::new();
        for start in window_starts(len, l) {
            let span_frames = l.min(len).max(1.0);
            let data = window_data(run, fa as f64 + start, span_frames, basis, opts)?;
            // the network is trained on full-length windows; shorter segments keep the LPF fit, and
            // so do windows ending before `refine_from` (a stream's older windows)
            let (joints, vertices) = match learned.refiner {
                Some(r) if span_frames >= l && (data.start + span_frames) / fps >= opts.refine_from => {
                    let mut joints = r.refine(&data.samples, &data.weights, &data.init)?;
                    if opts.refine_gain != 1.0 {
                        let g = opts.refine_gain;
                        for (c, i) in joints.coeffs_mut().iter_mut().zip(data.init.coeffs()) {
                            *c = i + g * (*c - i);
                        }
                    }
                    if let Some((lpf, track)) = learned.translation {
                        Self::take_translation(&mut joints, lpf, track, run, data.start, span_frames, fps, opts)?;
                    }
                    let vertices = match learned.shaper {
                        Some(s) => {
                            let inputs = ShapeInputs::of_window(HandTemplate::builtin_ref(learned.side), &joints, learned.scale, opts.window)?;
                            Some(inputs.unmirror(s.shape(&inputs)?))
                        }
                        None => None,
                    };
                    (joints, vertices)
                }
                _ => (data.init, None),
            };
            windows.push(Window { t0: data.start / fps, span: span_frames / fps, score: data.score, joints, vertices });
        }
        Ok(Segment { t_start: fa as f64 / fps, t_end: fb as f64 / fps, windows })
    }

    /// Sets the centroid trajectory of a refined window (`joints`, from frame `start`, `span`
    /// frames) to the one `lpf`'s `track` has at the window's frames of `run`, fitted in the
    /// window's basis: the learned flow refines the hand's articulation, its global translation
    /// is the default LPF fit's (README, "Window length per input").
    #[allow(clippy::too_many_arguments)]
    fn take_translation(
        joints: &mut FourierFlow,
        lpf: &HandFlow,
        track: usize,
        run: &[(usize, &HandObservation)],
        start: f64,
        span: f64,
        fps: f64,
        opts: &FitOptions,
    ) -> Result<()> {
        let (mut taus, mut centroid) = (Vec::new(), Vec::new());
        for &(f, _) in crate::joint_flow::frames_inside(run, start, span) {
            if let Some(h) = lpf.sample_track(track, f as f64 / fps) {
                taus.push(((f as f64 - start) / span) as f32);
                let c = h.observation.joints.iter().copied().sum::<Vec3>() / NUM_JOINTS as f32;
                centroid.extend(c.to_array());
            }
        }
        if taus.len() < 2 {
            return Ok(());
        }
        let target = crate::fourier::fit_wls(joints.basis(), &taus, &centroid, None, 1, opts.ridge)?;
        crate::joint_flow::set_centroid(joints.coeffs_mut(), target.coeffs());
        Ok(())
    }

    /// First time any hand is present.
    #[must_use]
    pub fn start_time(&self) -> f64 {
        self.tracks.iter().flat_map(|t| t.segments.first()).map(|s| s.t_start).fold(f64::INFINITY, f64::min)
    }

    /// Last time any hand is present.
    #[must_use]
    pub fn end_time(&self) -> f64 {
        self.tracks.iter().flat_map(|t| t.segments.last()).map(|s| s.t_end).fold(f64::NEG_INFINITY, f64::max)
    }

    /// Clip duration (last source frame time).
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.frame_count.saturating_sub(1) as f64 / self.fps
    }

    /// Window blend of `track` at `t`, if the track is present (or extrapolable) then.
    ///
    /// O(log n) in the segments and windows (binary searches; segments and windows are sorted by
    /// time and at most two windows overlap), so sampling a clip costs O(frames · log windows).
    #[must_use]
    pub fn blend_at(&self, track: usize, t: f64) -> Option<(usize, Blend)> {
        let tr = self.tracks.get(track)?;
        // the first segment that has not ended (with extrapolation) by t, if it has begun
        let seg_i = tr.segments.partition_point(|s| s.t_end + self.extrapolation < t);
        let seg = tr.segments.get(seg_i).filter(|s| t >= s.t_start - self.extrapolation)?;
        let n = seg.windows.len();
        // the windows whose clip time of t is inside (0, 1): from the first that has not ended by t,
        // at most two (three checked for rounding); and the first/last, held at 1 outside
        let first = seg.windows.partition_point(|w| w.tau(t) >= 1.0);
        // at most five candidates: a stack buffer, no allocation per sample
        let mut buf = [(0usize, 0.0f64); 5];
        let mut len = 0;
        for i in (first..n.min(first + 3)).chain([0, n.saturating_sub(1)]) {
            if i < n && !buf[..len].iter().any(|p| p.0 == i) {
                let w = window_weight(i, n, seg.windows[i].tau(t));
                if w > 0.0 {
                    buf[len] = (i, w);
                    len += 1;
                }
            }
        }
        Blend::of_heaviest(&mut buf[..len]).map(|b| (seg_i, b))
    }

    /// Joints of `track` at `t` (blended windows), if present then.
    #[must_use]
    pub fn sample_track(&self, track: usize, t: f64) -> Option<HandSample> {
        let (segment, blend) = self.blend_at(track, t)?;
        let tr = &self.tracks[track];
        let seg = &tr.segments[segment];
        let mut joints = [Vec3::ZERO; NUM_JOINTS];
        let mut score = 0.0;
        for k in 0..2 {
            let w = blend.weights[k];
            if w == 0.0 {
                continue;
            }
            let win = &seg.windows[blend.windows[k]];
            // the basis once per window (not once per joint): 21 joints share its cos/sin
            let mut at = [0.0f32; 3 * NUM_JOINTS];
            win.joints.positions_into(win.tau(t), &mut at);
            for (j, out) in joints.iter_mut().enumerate() {
                *out += Vec3::from_slice(&at[3 * j..3 * j + 3]) * w;
            }
            score += win.score * w;
        }
        Some(HandSample { time: t, track, segment, blend, observation: HandObservation { handedness: tr.handedness, score, joints } })
    }

    /// All hands present at `t`.
    #[must_use]
    pub fn sample(&self, t: f64) -> Vec<HandSample> {
        (0..self.tracks.len()).filter_map(|i| self.sample_track(i, t)).collect()
    }

    /// Bone palette (canonical → posed) of a sampled hand.
    pub fn bones(&self, hand: &HandSample) -> Result<[BoneTransform; NUM_BONES]> {
        let tr = &self.tracks[hand.track];
        let canonical = HandTemplate::builtin_ref(tr.handedness);
        bone_transforms(canonical.joints(), &hand.observation.joints, tr.scale)
    }

    /// Skinned vertex positions (and normals) of a sampled hand, plus shape-flow displacement.
    pub fn mesh(&self, template: &HandTemplate, hand: &HandSample, positions: &mut [f32], normals: Option<&mut [f32]>) -> Result<()> {
        let tr = &self.tracks[hand.track];
        if template.side() != tr.handedness {
            return Err(Error::Argument(format!("a {} template for a {} hand", template.side().as_str(), tr.handedness.as_str())));
        }
        let v = template.vertex_count();
        if positions.len() != 3 * v || normals.as_ref().is_some_and(|n| n.len() != 3 * v) {
            return Err(Error::Argument(format!("output buffers must hold 3 × {v} floats")));
        }
        let bones = bone_transforms(template.joints(), &hand.observation.joints, tr.scale)?;
        skin(template, &bones, positions, normals);
        self.add_shape_flow(hand, v, positions)
    }

    /// Adds a sampled hand's shape-flow displacement (the blend of its windows', camera frame) to
    /// `out` (`3 × v` floats, `v` the template's vertex count).
    fn add_shape_flow(&self, hand: &HandSample, v: usize, out: &mut [f32]) -> Result<()> {
        let seg = &self.tracks[hand.track].segments[hand.segment];
        let mut disp = vec![0.0f32; 3 * v];
        for k in 0..2 {
            let win = &seg.windows[hand.blend.windows[k]];
            let (w, Some(vf)) = (hand.blend.weights[k], win.vertices.as_ref()) else { continue };
            if w == 0.0 {
                continue;
            }
            if vf.points() != v {
                return Err(Error::Argument(format!("shape flow has {} points, the template {v} vertices", vf.points())));
            }
            vf.positions_into(win.tau(hand.time), &mut disp);
            for (p, d) in out.iter_mut().zip(&disp) {
                *p += w * d;
            }
        }
        Ok(())
    }

    /// The shape flow of a sampled hand in bind (template) space: `d` with `skin(template + d)` =
    /// [`HandFlow::mesh`], i.e. `d = (Σ wᵢ Lᵢ)⁻¹ · displacement` with `Σ wᵢ Lᵢ` the linear part of the
    /// vertex's blended skin transform. What a renderer that skins on its own adds to the rest
    /// positions before skinning (a three.js `SkinnedMesh`, glTF morph targets); zeros without shape
    /// flow. A singular blended transform is a [`Error::Degenerate`].
    pub fn bind_displacements(&self, template: &HandTemplate, hand: &HandSample, out: &mut [f32]) -> Result<()> {
        let tr = &self.tracks[hand.track];
        if template.side() != tr.handedness {
            return Err(Error::Argument(format!("a {} template for a {} hand", template.side().as_str(), tr.handedness.as_str())));
        }
        let v = template.vertex_count();
        if out.len() != 3 * v {
            return Err(Error::Argument(format!("the output buffer must hold 3 × {v} floats")));
        }
        let bones = bone_transforms(template.joints(), &hand.observation.joints, tr.scale)?;
        out.fill(0.0);
        self.add_shape_flow(hand, v, out)?;
        for i in 0..v {
            let linear = blended(template, &bones, i).linear;
            let det = linear.determinant();
            if !(det.is_finite() && det.abs() > 1e-9) {
                return Err(Error::Degenerate(format!("vertex {i} at t = {:.4} s: the blended skin transform is singular", hand.time)));
            }
            let d = Vec3::from_slice(&out[3 * i..]);
            out[3 * i..3 * i + 3].copy_from_slice(&(linear.inverse() * d).to_array());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{synthesize, SynthOptions};

    fn clip(seconds: f64, noise: bool) -> JointSequence {
        let o = SynthOptions { seconds, fps: 30.0, seed: 3, two_hands: true, noise, ..SynthOptions::default() };
        synthesize(&o).observed
    }

    crate::core_test!(window_layout_covers_every_time_with_at_most_two_windows, {
        for frames in [2usize, 30, 48, 49, 60, 96, 97, 240, 241, 500, 1000] {
            let len = (frames - 1) as f64;
            let l = 48.0;
            let starts = window_starts(len, l);
            for k in 0..=(len as usize * 4) {
                let f = k as f64 / 4.0;
                let inside = starts.iter().filter(|&&s| f > s && f < s + l.min(len)).count();
                let at_edge = starts.iter().any(|&s| f == s || f == s + l.min(len));
                assert!(inside <= 2, "{frames} frames: {inside} windows at {f}");
                assert!(inside >= 1 || (at_edge && (f == 0.0 || f == len)), "{frames} frames: no window inside at {f}");
            }
        }
    });

    crate::core_test!(window_seams_are_continuous, {
        // 8 s at 30 fps = 240 frame intervals, a multiple of the 48-frame window
        let flow = HandFlow::fit_lpf(&clip(8.0, true), &FitOptions::default()).unwrap();
        for f in 0..flow.frame_count {
            assert_eq!(flow.sample(f as f64 / 30.0).len(), 2, "both hands at frame {f}");
        }
        assert_eq!(flow.tracks.len(), 2);
        for (ti, tr) in flow.tracks.iter().enumerate() {
            let seg = &tr.segments[0];
            assert!(seg.windows.len() >= 3, "{} windows", seg.windows.len());
            // around every window edge the sampled joints move continuously: the step across
            // an edge over 1 µs is tiny compared with the motion over a frame
            for w in &seg.windows {
                for edge in [w.t0, w.t0 + w.span] {
                    if edge <= seg.t_start || edge >= seg.t_end {
                        continue;
                    }
                    let h = 1e-6;
                    let a = flow.sample_track(ti, edge - h).unwrap().observation.joints;
                    let b = flow.sample_track(ti, edge + h).unwrap().observation.joints;
                    for j in 0..NUM_JOINTS {
                        assert!((a[j] - b[j]).length() < 1e-5, "jump of {} m at t = {edge}", (a[j] - b[j]).length());
                    }
                }
            }
        }
    });

    crate::core_test!(lpf_fit_tracks_noise_free_motion, {
        let o = SynthOptions { seconds: 4.0, fps: 30.0, seed: 9, noise: false, ..SynthOptions::default() };
        let s = synthesize(&o);
        let flow = HandFlow::fit_lpf(&s.observed, &FitOptions { stride: 1, ..FitOptions::default() }).unwrap();
        let mut worst = 0.0f32;
        for (f, truth) in s.truth.frames.iter().enumerate() {
            let got = flow.sample_track(0, f as f64 / 30.0).unwrap().observation.joints;
            for j in 0..NUM_JOINTS {
                worst = worst.max((got[j] - truth[0].joints[j]).length());
            }
        }
        assert!(worst < 3e-3, "worst joint error {worst} m");
    });

    crate::core_test!(extrapolation_is_bounded_and_then_absent, {
        let flow = HandFlow::fit_lpf(&clip(3.0, false), &FitOptions::default()).unwrap();
        let end = flow.end_time();
        let last = flow.sample_track(0, end).unwrap().observation.joints;
        let ahead = flow.sample_track(0, end + 0.1).unwrap().observation.joints;
        assert!((last[0] - ahead[0]).length() < 0.05);
        assert!(flow.sample_track(0, end + 1.0).is_none());
    });

    /// The linear scan `blend_at` was before it searched (the reference its answers must equal).
    fn blend_at_by_scan(flow: &HandFlow, track: usize, t: f64) -> Option<(usize, Blend)> {
        let tr = flow.tracks.get(track)?;
        let seg_i = tr.segments.iter().position(|s| t >= s.t_start - flow.extrapolation && t <= s.t_end + flow.extrapolation)?;
        let seg = &tr.segments[seg_i];
        let n = seg.windows.len();
        let mut picks: Vec<(usize, f64)> = seg.windows.iter().enumerate().map(|(i, w)| (i, window_weight(i, n, w.tau(t)))).filter(|&(_, w)| w > 0.0).collect();
        Blend::of_heaviest(&mut picks).map(|b| (seg_i, b))
    }

    crate::core_test!(blend_search_equals_the_scan_everywhere, {
        // a clip with gaps (several segments) and many windows; every frame time, between and
        // around them, and past both ends
        let mut seq = clip(40.0, true);
        for f in (300..340).chain(700..760) {
            seq.frames[f].clear();
        }
        let flow = HandFlow::fit_lpf(&seq, &FitOptions::default()).unwrap();
        assert!(flow.tracks[0].segments.len() >= 3 && flow.tracks[0].segments[0].windows.len() >= 5);
        for k in -100..(40 * 30 * 4 + 100) {
            let t = f64::from(k) / 120.0 + 0.0037;
            for tr in 0..flow.tracks.len() {
                assert_eq!(flow.blend_at(tr, t), blend_at_by_scan(&flow, tr, t), "track {tr}, t = {t}");
            }
        }
    });

    /// One hand of a clip, its labels flipped on the given frames.
    fn one_hand(seconds: f64) -> JointSequence {
        let o = SynthOptions { seconds, fps: 30.0, seed: 5, two_hands: false, noise: true, ..SynthOptions::default() };
        synthesize(&o).observed
    }

    fn flip(h: Handedness) -> Handedness {
        if h == Handedness::Left {
            Handedness::Right
        } else {
            Handedness::Left
        }
    }

    crate::core_test!(flipped_labels_stay_one_hand_of_the_voted_side, {
        let seq = one_hand(6.0);
        let side = seq.frames.iter().flatten().next().unwrap().handedness;
        let clean = HandFlow::fit_lpf(&seq, &FitOptions::default()).unwrap();
        assert_eq!(clean.tracks.len(), 1);
        // a third of the frames labelled the other side, in runs and single frames (as the full
        // landmark model does on real pixels)
        let mut flipped = seq.clone();
        let mut rng = fastrand::Rng::with_seed(9);
        for (f, hands) in flipped.frames.iter_mut().enumerate() {
            if (40..70).contains(&f) || rng.f32() < 0.2 {
                for h in hands.iter_mut() {
                    h.handedness = flip(h.handedness);
                }
            }
        }
        let n_flipped = flipped.frames.iter().flatten().filter(|h| h.handedness != side).count();
        assert!(n_flipped > flipped.frames.len() / 4, "{n_flipped} flipped");
        let flow = HandFlow::fit_lpf(&flipped, &FitOptions::default()).unwrap();
        assert_eq!(flow.tracks.len(), 1, "one hand, not a ghost track of the flipped frames");
        assert_eq!(flow.tracks[0].handedness, side, "the majority label wins");
        for k in 0..150 {
            let t = 0.1 + f64::from(k) * 0.038;
            let (a, b) = (clean.sample(t), flow.sample(t));
            assert_eq!(a.len(), b.len(), "t = {t}");
            for (x, y) in a.iter().zip(&b) {
                for j in 0..NUM_JOINTS {
                    assert!((x.observation.joints[j] - y.observation.joints[j]).length() < 1e-5, "t = {t}");
                }
            }
        }
    });

    crate::core_test!(a_hand_reported_twice_is_one_hand_and_two_hands_stay_two, {
        let seq = one_hand(4.0);
        let side = seq.frames.iter().flatten().next().unwrap().handedness;
        // on 20 frames a second report of the same hand, a third of a palm length off, labelled
        // the other side (as two ROIs on one small fist)
        let mut twice = seq.clone();
        for f in (10..110).step_by(5) {
            let Some(h) = twice.frames[f].first().cloned() else { continue };
            let palm = (h.joints[9] - h.joints[0]).length();
            let mut ghost = h.clone();
            ghost.handedness = flip(side);
            ghost.score = h.score * 0.9;
            for j in &mut ghost.joints {
                *j += Vec3::new(0.33 * palm, 0.0, 0.0);
            }
            twice.frames[f].push(ghost);
        }
        let flow = HandFlow::fit_lpf(&twice, &FitOptions::default()).unwrap();
        assert_eq!(flow.tracks.len(), 1, "a duplicate report is not a second hand");
        assert_eq!(flow.tracks[0].handedness, side);
        // two real hands at once stay two tracks, of their own sides
        let two = clip(4.0, true);
        let flow = HandFlow::fit_lpf(&two, &FitOptions::default()).unwrap();
        let mut sides: Vec<_> = flow.tracks.iter().map(|t| t.handedness).collect();
        sides.sort_by_key(|s| s.as_str());
        assert_eq!(sides, [Handedness::Left, Handedness::Right]);
        // …even when both are labelled the same side all along
        let mut same = two.clone();
        for hands in &mut same.frames {
            hands.sort_by_key(|h| h.handedness.as_str());
            for h in hands.iter_mut() {
                h.handedness = Handedness::Right;
            }
        }
        let flow = HandFlow::fit_lpf(&same, &FitOptions::default()).unwrap();
        assert_eq!(flow.tracks.len(), 2, "two hands seen at once are two tracks");
        assert_ne!(flow.tracks[0].handedness, flow.tracks[1].handedness);
    });

    crate::core_test!(a_hand_reappearing_after_a_gap_is_not_taken_by_the_other_hand_s_track, {
        // both hands absent together, the right one longer (gone past max_gap): when the right
        // hand comes back first, the left hand's still-live tracklet must not take it (the swap
        // the synthetic test set showed: the left hand then became the "right" track)
        let mut seq = clip(6.0, true);
        for (f, hands) in seq.frames.iter_mut().enumerate() {
            hands.retain(|h| !((32..50).contains(&f) && h.handedness == Handedness::Right || (44..70).contains(&f) && h.handedness == Handedness::Left));
        }
        let (hands, _) = associate(&seq, 0.0, 15.0);
        for h in &hands {
            for run in &h.runs {
                let wrong = run.iter().filter(|(_, o)| o.handedness != h.handedness).count();
                assert_eq!(wrong, 0, "a {:?} run of frames {}..{} took {wrong} observations of the other hand", h.handedness, run[0].0, run.last().unwrap().0);
            }
        }
        let flow = HandFlow::fit_lpf(&seq, &FitOptions::default()).unwrap();
        let mut sides: Vec<_> = flow.tracks.iter().map(|t| t.handedness).collect();
        sides.sort_by_key(|s| s.as_str());
        assert_eq!(sides, [Handedness::Left, Handedness::Right]);
    });

    crate::core_test!(one_missing_frame_never_splits_a_track_even_below_4_fps, {
        // 3 fps (a loaded machine's live Ψ): frame 6 lost is a gap of 0.67 s > max_gap, still one segment
        let mut seq = one_hand(6.0);
        let keep: Vec<_> = seq.frames.iter().step_by(10).cloned().collect();
        seq.frames = keep;
        seq.fps = 3.0;
        assert!(seq.frames.iter().all(|h| h.len() == 1), "every kept frame has the hand");
        seq.frames[6].clear();
        let flow = HandFlow::fit_lpf(&seq, &FitOptions::default()).unwrap();
        assert_eq!(flow.tracks.len(), 1);
        assert_eq!(flow.tracks[0].segments.len(), 1, "one lost frame is bridged");
        assert!(flow.sample_track(0, 6.0 / 3.0).is_some(), "the hand is there at the lost frame's time");
        // two lost frames (1 s) still split it
        seq.frames[7].clear();
        let flow = HandFlow::fit_lpf(&seq, &FitOptions::default()).unwrap();
        assert_eq!(flow.tracks[0].segments.len(), 2, "a longer gap splits");
    });

    crate::core_test!(raw_flow_draws_each_frame_s_joints_at_its_time, {
        let mut seq = clip(3.0, true);
        seq.frames[40].clear();
        let flow = HandFlow::fit_raw(&seq, &FitOptions::default()).unwrap();
        assert_eq!(flow.method, Method::Raw);
        assert_eq!(flow.tracks.len(), 2);
        for (tr, track) in flow.tracks.iter().enumerate() {
            for (f, hands) in seq.frames.iter().enumerate() {
                let t = f as f64 / seq.fps;
                let got = flow.sample_track(tr, t);
                match hands.iter().find(|h| h.handedness == track.handedness) {
                    Some(h) => {
                        let got = got.unwrap_or_else(|| panic!("frame {f}: no sample"));
                        for j in 0..NUM_JOINTS {
                            assert!((got.observation.joints[j] - h.joints[j]).length() < 1e-6, "frame {f}");
                        }
                        // a quarter frame later the same joints (held, not blended)
                        let later = flow.sample_track(tr, t + 0.25 / seq.fps).unwrap();
                        assert!((later.observation.joints[8] - h.joints[8]).length() < 1e-6);
                    }
                    // a missing frame has no raw hand
                    None => assert!(got.is_none(), "frame {f}"),
                }
            }
        }
    });

    crate::core_test!(too_few_frames_is_an_error, {
        let mut s = clip(1.0, false);
        s.frames.truncate(1);
        assert!(matches!(HandFlow::fit_lpf(&s, &FitOptions::default()), Err(Error::TooFewFrames { found: 1, .. })));
        s.frames[0].clear();
        assert!(matches!(HandFlow::fit_lpf(&s, &FitOptions::default()), Err(Error::TooFewFrames { found: 0, .. })));
    });

    crate::core_test!(long_gaps_split_segments_and_short_ones_are_bridged, {
        let mut s = clip(4.0, false);
        for f in 30..36 {
            s.frames[f].clear(); // 0.2 s: bridged
        }
        for f in 60..90 {
            s.frames[f].clear(); // 1 s: split
        }
        let flow = HandFlow::fit_lpf(&s, &FitOptions::default()).unwrap();
        assert_eq!(flow.tracks[0].segments.len(), 2);
        assert!(flow.sample_track(0, 33.0 / 30.0).is_some());
        assert!(flow.sample_track(0, 75.0 / 30.0).is_none());
    });

    use crate::testing::KeepLpf as Keep;

    /// A constant +x displacement in the right-hand frame (with `Keep`, the identity refiner).
    struct PushX(f32);
    impl WindowShaper for PushX {
        fn shape(&self, inputs: &ShapeInputs) -> Result<FourierFlow> {
            let b = Basis::new(DEFAULT_HARMONICS);
            let mut f = FourierFlow::zeros(b, inputs.vertices);
            f.coeffs_mut().chunks_exact_mut(b.per_point()).for_each(|c| c[0] = self.0);
            Ok(f)
        }
    }

    /// A "network" that moves joint 8 by 1 cm in x (its a₀), so refined windows are told apart.
    struct Nudge;
    impl WindowRefiner for Nudge {
        fn refine(&self, _: &[f32], _: &[f32], init: &FourierFlow) -> Result<FourierFlow> {
            let mut out = init.clone();
            let per = out.basis().per_coord();
            out.coeffs_mut()[8 * 3 * per] += 0.01;
            Ok(out)
        }
    }

    crate::core_test!(refine_from_leaves_the_windows_ending_before_it_to_the_lpf_fit, {
        let seq = clip(4.0, false);
        let opts = FitOptions::default();
        let all = HandFlow::fit(&seq, &opts, Some(&Nudge)).unwrap();
        let windows = &all.tracks[0].segments[0].windows;
        assert!(windows.len() >= 2, "{} windows", windows.len());
        let last = windows.last().unwrap();
        // from just before the last window's end: only it is refined
        let newest = FitOptions { refine_from: last.t0 + last.span - 1e-3, ..opts.clone() };
        let some = HandFlow::fit(&seq, &newest, Some(&Nudge)).unwrap();
        let lpf = HandFlow::fit_lpf(&seq, &opts).unwrap();
        let (w_all, w_some, w_lpf) = (&all.tracks[0].segments[0].windows, &some.tracks[0].segments[0].windows, &lpf.tracks[0].segments[0].windows);
        for i in 0..w_all.len() - 1 {
            assert_eq!(w_some[i].joints, w_lpf[i].joints, "window {i} keeps the LPF fit");
        }
        assert_eq!(w_some.last().unwrap().joints, w_all.last().unwrap().joints, "the last window is refined");
        // where a stream draws (its newest frame and a lead past it) the flow is the all-refined one
        let t_end = (seq.frames.len() - 1) as f64 / seq.fps;
        for t in [t_end - 0.05, t_end, t_end + 0.1] {
            assert_eq!(some.sample_track(0, t).unwrap().observation.joints, all.sample_track(0, t).unwrap().observation.joints, "at {t}");
        }
        assert!(HandFlow::fit(&seq, &FitOptions { refine_from: f64::NAN, ..opts }, Some(&Nudge)).is_err());
    });

    crate::core_test!(refine_gain_keeps_that_share_of_the_networks_correction, {
        // Nudge's correction against the identity refiner's fit (the same LPF fit and translation)
        let seq = clip(4.0, false);
        let opts = FitOptions::default();
        let a0 = |f: &HandFlow| f.tracks[0].segments[0].windows[0].joints.coeffs()[8 * 3 * Basis::new(DEFAULT_HARMONICS).per_coord()];
        let fit = |g: f32, r: &dyn WindowRefiner| HandFlow::fit(&seq, &FitOptions { refine_gain: g, ..opts.clone() }, Some(r));
        let keep = a0(&fit(1.0, &Keep).unwrap());
        let full = a0(&fit(1.0, &Nudge).unwrap()) - keep;
        assert!(full > 0.009, "the whole correction: {full}");
        assert!((a0(&fit(0.0, &Nudge).unwrap()) - keep).abs() < 1e-7, "gain 0 is the LPF fit");
        assert!((a0(&fit(0.25, &Nudge).unwrap()) - keep - 0.25 * full).abs() < 1e-6, "gain 0.25 keeps a quarter");
        for g in [-0.1f32, 1.5, f32::NAN] {
            assert!(fit(g, &Nudge).is_err(), "gain {g}");
        }
    });

    crate::core_test!(a_learned_fit_takes_its_translation_from_the_auto_stride_lpf_fit, {
        // with an identity refiner the refined windows are the stride-3 LPF fit's, except for the
        // joints' centroid trajectory, which is the automatic-stride LPF fit's (refitted in the window)
        let seq = clip(6.0, true);
        let opts = FitOptions::default();
        let learned = HandFlow::fit(&seq, &opts, Some(&Keep)).unwrap();
        let lpf3 = HandFlow::fit_lpf(&seq, &opts).unwrap();
        let auto = HandFlow::fit_lpf(&seq, &FitOptions { auto_stride: true, ..opts.clone() }).unwrap();
        let centroid = |f: &HandFlow, t: f64| f.sample_track(0, t).unwrap().observation.joints.iter().copied().sum::<Vec3>() / NUM_JOINTS as f32;
        let rel = |f: &HandFlow, t: f64| {
            let h = f.sample_track(0, t).unwrap().observation.joints;
            h[8] - h[0]
        };
        let (mut to_auto, mut auto_to_3) = (0.0f32, 0.0f32);
        for k in 0..150 {
            let t = 0.5 + k as f64 / 30.0;
            to_auto = to_auto.max((centroid(&learned, t) - centroid(&auto, t)).length());
            auto_to_3 = auto_to_3.max((centroid(&auto, t) - centroid(&lpf3, t)).length());
            assert!((rel(&learned, t) - rel(&lpf3, t)).length() < 1e-5, "the articulation is the refiner's at {t}");
        }
        assert!(to_auto < 2e-4, "centroid {to_auto} m from the auto fit's");
        assert!(auto_to_3 > 5.0 * to_auto, "the auto fit's centroid differs from stride 3's ({auto_to_3} m): the test tells them apart");
    });

    crate::core_test!(a_learned_fit_with_auto_stride_refines_at_the_learned_stride_of_the_lpf_choice, {
        // 60 fps, where the learned stride is not the default 3 (the test tells them apart)
        let seq = synthesize(&SynthOptions { seconds: 6.0, fps: 60.0, seed: 3, two_hands: true, noise: true, ..SynthOptions::default() }).observed;
        let opts = FitOptions { auto_stride: true, ..FitOptions::default() };
        let chosen = crate::window_choice::choose_stride_passing(&seq, &opts, &crate::window_choice::AUTO_STRIDES).unwrap();
        let cap = crate::window_choice::learned_cap(&chosen);
        assert!(cap <= chosen.stride, "the cap {cap} is at most LPF's choice {}", chosen.stride);
        let stride = crate::window_choice::learned_stride(cap, seq.fps);
        assert_ne!(stride, 3, "LPF chose {}, the cap {cap}", chosen.stride);
        let auto = HandFlow::fit(&seq, &opts, Some(&Keep)).unwrap();
        let fixed = HandFlow::fit(&seq, &FitOptions { stride, ..FitOptions::default() }, Some(&Keep)).unwrap();
        assert_eq!(auto.stride, stride);
        assert_eq!(auto.method, Method::Learned);
        assert_eq!(auto, fixed, "the auto fit is the fit at the stride it chose (translation from the same LPF fit)");
        // a full fit: at most the shape flow's stride 3
        let full = HandFlow::fit_full(&seq, &opts, Some(&Keep), Some(&PushX(0.0))).unwrap();
        assert_eq!(full.stride, crate::window_choice::full_stride(cap, seq.fps));
        assert!(full.stride <= 3 && full.method == Method::Full, "full at stride {}", full.stride);
    });

    crate::core_test!(a_fit_with_its_lpf_stride_given_is_the_fit_that_chose_it, {
        // what a stream passes (its forward choice) stands in for choose_stride's, for every method
        let seq = synthesize(&SynthOptions { seconds: 6.0, fps: 60.0, seed: 3, two_hands: true, noise: true, ..SynthOptions::default() }).observed;
        let opts = FitOptions { auto_stride: true, ..FitOptions::default() };
        let chosen = crate::window_choice::choose_stride(&seq, &opts, &crate::window_choice::AUTO_STRIDES).unwrap().stride;
        // the learned stride follows the given LPF stride (a stream has no C_p scores for learned_cap)
        let given = HandFlow::fit_with_lpf_stride(&seq, &opts, chosen, Some(&Keep), None).unwrap();
        let at = crate::window_choice::learned_stride(chosen, seq.fps);
        assert_eq!(given, HandFlow::fit(&seq, &FitOptions { stride: at, ..FitOptions::default() }, Some(&Keep)).unwrap());
        assert_eq!(HandFlow::fit_with_lpf_stride(&seq, &opts, chosen, None, None).unwrap(), HandFlow::fit_lpf(&seq, &opts).unwrap());
        // another LPF stride: the LPF fit at it, and the learned fit's translation and stride follow it
        let other = if chosen == 2 { 5 } else { 2 };
        let lpf = HandFlow::fit_with_lpf_stride(&seq, &opts, other, None, None).unwrap();
        assert_eq!(lpf, HandFlow::fit_lpf(&seq, &FitOptions { stride: other, ..FitOptions::default() }).unwrap());
        let learned = HandFlow::fit_with_lpf_stride(&seq, &opts, other, Some(&Keep), None).unwrap();
        assert_eq!(learned.stride, crate::window_choice::learned_stride(other, seq.fps));
        assert_ne!(learned, HandFlow::fit(&seq, &opts, Some(&Keep)).unwrap(), "the translation is the other LPF fit's");
        let full = HandFlow::fit_with_lpf_stride(&seq, &opts, other, Some(&Keep), Some(&PushX(0.0))).unwrap();
        assert_eq!(full.stride, crate::window_choice::full_stride(other, seq.fps));
        assert!(HandFlow::fit_with_lpf_stride(&seq, &opts, 0, None, None).is_err(), "stride 0 is an argument error");
    });

    crate::core_test!(shape_flow_displacement_is_mirrored_back_and_added_after_skinning, {
        let seq = clip(4.0, true);
        let opts = FitOptions::default();
        let pose = HandFlow::fit(&seq, &opts, Some(&Keep)).unwrap();
        let full = HandFlow::fit_full(&seq, &opts, Some(&Keep), Some(&PushX(0.004))).unwrap();
        for (ti, tr) in full.tracks.iter().enumerate() {
            let template = HandTemplate::builtin_ref(tr.handedness);
            let v = template.vertex_count();
            let hand = full.sample_track(ti, 1.3).unwrap();
            let (mut a, mut b) = (vec![0.0; 3 * v], vec![0.0; 3 * v]);
            full.mesh(template, &hand, &mut a, None).unwrap();
            pose.mesh(template, &pose.sample_track(ti, 1.3).unwrap(), &mut b, None).unwrap();
            let want = if tr.handedness == Handedness::Left { -0.004 } else { 0.004 };
            for (p, q) in a.chunks_exact(3).zip(b.chunks_exact(3)) {
                assert!((p[0] - q[0] - want).abs() < 1e-6 && (p[1] - q[1]).abs() < 1e-6, "{} vs {}", p[0] - q[0], want);
            }
        }
    });

    crate::core_test!(bind_displacements_skinned_give_the_mesh_with_shape_flow, {
        let seq = clip(4.0, true);
        let opts = FitOptions::default();
        let full = HandFlow::fit_full(&seq, &opts, Some(&Keep), Some(&PushX(0.004))).unwrap();
        for (ti, tr) in full.tracks.iter().enumerate() {
            let template = HandTemplate::builtin_ref(tr.handedness);
            let v = template.vertex_count();
            let hand = full.sample_track(ti, 2.1).unwrap();
            let mut d = vec![0.0; 3 * v];
            full.bind_displacements(template, &hand, &mut d).unwrap();
            assert!(d.iter().any(|x| x.abs() > 1e-3), "the displacement is there in bind space");
            // rest positions + d, skinned with the same bones = HandFlow::mesh
            let moved: Vec<[f32; 3]> = template.positions().iter().zip(d.chunks_exact(3)).map(|(p, q)| [p[0] + q[0], p[1] + q[1], p[2] + q[2]]).collect();
            let bones = full.bones(&hand).unwrap();
            let (mut got, mut want) = (vec![0.0; 3 * v], vec![0.0; 3 * v]);
            crate::skinning::skin_from(template, &moved, template.normals(), &bones, &mut got, None);
            full.mesh(template, &hand, &mut want, None).unwrap();
            let worst = got.iter().zip(&want).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
            assert!(worst < 1e-5, "{worst}");
            assert!(full.bind_displacements(template, &hand, &mut d[..3]).is_err());
        }
    });
}
