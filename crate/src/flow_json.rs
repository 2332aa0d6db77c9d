//! The HandFlow JSON document (format `fourier-hand-flow`, version 1).
//!
//! ```json
//! {"format": "fourier-hand-flow", "version": 1, "method": "lpf",
//!  "fps": 30, "frame_count": 240, "harmonics": 6, "window": 17, "stride": 3,
//!  "extrapolation": 0.25,
//!  "tracks": [{"handedness": "right", "scale": 1.03, "segments": [
//!     {"t_start": 0.0, "t_end": 7.97, "windows": [
//!        {"t0": 0.0, "span": 1.6, "score": 0.97,
//!         "joints": [819 numbers], "vertices": null}]}]}]}
//! ```
//!
//! `joints` holds 21 × 3 × (2N+1) coefficients (joint-major, then x, y, z, each
//! `[a₀, a₁..a_N, b₁..b_N]`) valid for clip time τ = (t − t0) / span, see [`crate::fourier`].
//! `vertices` is null or the same layout for every template vertex (shape-flow displacement in
//! metres, camera frame, added after skinning). Unknown fields are ignored, so later minor
//! additions stay readable; a different `version` is refused. The same document with its
//! coefficients as raw floats is the binary form ([`crate::flow_binary`]).
//!
//! Limits ([`HandFlow::from_json`] refuses anything outside them with an
//! [`Error::InvalidInput`] naming the place):
//! * `fps` from [`MIN_FPS`] to [`MAX_FPS`] (as per-frame joints), `frame_count` 1 to
//!   [`MAX_FRAME_COUNT`], `harmonics` 1 to [`MAX_HARMONICS`], `window` ≥ 2 and `stride` ≥ 1 with
//!   `window × stride` ≤ [`MAX_WINDOW_FRAMES`] (as a fit's options);
//! * at most [`MAX_TRACKS`] tracks, [`MAX_SEGMENTS`] segments and [`MAX_WINDOWS`] windows in all,
//!   and [`MAX_POINTS`] points in a window's `vertices`;
//! * every time (`t_start`, `t_end`, `t0`, `extrapolation`) finite and within ±[`MAX_TIME`]
//!   seconds, every `span` from [`MIN_SPAN`] to [`MAX_TIME`];
//! * every coefficient finite and at most [`MAX_COEFFICIENT`] in magnitude, `scale` in
//!   (0, [`MAX_SCALE`]].
//!
//! So sampling an accepted flow anywhere gives finite joints (each coordinate is a sum of at most
//! 2N+1 = 33 coefficients times a cosine or sine, at most 3.3 × 10⁸ m), and clip times τ stay
//! finite. A flow fitted to any accepted per-frame joints document (of at most [`MAX_FRAME_COUNT`]
//! frames) reads back: joints lie within
//! 10 km, and the fit's frequency-weighted ridge (its default, 10⁻⁵) bounds its coefficients by
//! 5 × 10⁶ m.

use crate::error::{Error, Result};
use crate::flow::{HandFlow, Method, Segment, Track, Window, FORMAT_VERSION};
use crate::fourier::{Basis, FourierFlow, MAX_HARMONICS};
use crate::joints_json::{MAX_FPS, MIN_FPS};
use crate::skeleton::NUM_JOINTS;
use crate::template::Handedness;
use serde::{Deserialize, Serialize};

const FORMAT: &str = "fourier-hand-flow";

/// Most tracks in a document: a fit makes at most two (one per hand), and a renderer spends GPU
/// memory on each.
pub const MAX_TRACKS: usize = 16;
/// Most segments in a document, all tracks together.
pub const MAX_SEGMENTS: usize = 1 << 20;
/// Most windows in a document, all tracks together (4 194 304: a flow of one window per frame, as
/// the demo's "raw" method writes, of 38 h at 30 fps).
pub const MAX_WINDOWS: usize = 1 << 22;
/// Most points of a window's shape flow (`vertices`), the template asset's vertex limit.
pub const MAX_POINTS: usize = 1 << 20;
/// Largest `frame_count` (10⁹: frame times at the lowest frame rate stay within [`MAX_TIME`]).
pub const MAX_FRAME_COUNT: usize = 1_000_000_000;
/// Largest `window × stride`, in frames (as a fit's options).
pub const MAX_WINDOW_FRAMES: usize = 100_000;
/// Largest magnitude of a time in seconds (`t_start`, `t_end`, `t0`, `extrapolation`): 10¹² s,
/// the last frame of [`MAX_FRAME_COUNT`] frames at [`MIN_FPS`].
pub const MAX_TIME: f64 = 1e12;
/// Shortest window `span`, seconds (a fit's windows span at least one frame, ≥ 10⁻⁴ s).
pub const MIN_SPAN: f64 = 1e-6;
/// Largest magnitude of a coefficient, metres (joints and `vertices`): 10⁷ m, above what a fit of
/// joints within 10 km can give, far below what would overflow f32 when summed.
pub const MAX_COEFFICIENT: f32 = 1e7;
/// Largest hand `scale` (relative to the template): 10⁷, above the bone-length ratio of any
/// accepted joints (10 km bones against the template's centimetres).
pub const MAX_SCALE: f32 = 1e7;

#[derive(Serialize, Deserialize)]
pub(crate) struct Doc {
    pub(crate) format: String,
    pub(crate) version: u32,
    pub(crate) method: String,
    pub(crate) fps: f64,
    pub(crate) frame_count: usize,
    pub(crate) harmonics: usize,
    pub(crate) window: usize,
    pub(crate) stride: usize,
    pub(crate) extrapolation: f64,
    pub(crate) tracks: Vec<TrackDoc>,
}

#[derive(Serialize, Deserialize)]
pub(crate) struct TrackDoc {
    pub(crate) handedness: Handedness,
    pub(crate) scale: f32,
    pub(crate) segments: Vec<SegmentDoc>,
}

#[derive(Serialize, Deserialize)]
pub(crate) struct SegmentDoc {
    pub(crate) t_start: f64,
    pub(crate) t_end: f64,
    pub(crate) windows: Vec<WindowDoc>,
}

#[derive(Serialize, Deserialize)]
pub(crate) struct WindowDoc {
    pub(crate) t0: f64,
    pub(crate) span: f64,
    pub(crate) score: f32,
    pub(crate) joints: Vec<f32>,
    #[serde(default)]
    pub(crate) vertices: Option<Vec<f32>>,
}

impl HandFlow {
    /// Serialises to the documented JSON.
    #[must_use]
    pub fn to_json(&self) -> String {
        serde_json::to_string(&self.doc(true)).expect("plain data serialises")
    }

    /// The document of this flow; without `coefficients`, every `joints` and `vertices` left empty
    /// (the binary form's header, [`crate::flow_binary`]).
    pub(crate) fn doc(&self, coefficients: bool) -> Doc {
        let some = |c: &[f32]| if coefficients { c.to_vec() } else { Vec::new() };
        Doc {
            format: FORMAT.into(),
            version: FORMAT_VERSION,
            method: self.method.as_str().to_string(),
            fps: self.fps,
            frame_count: self.frame_count,
            harmonics: self.basis.harmonics(),
            window: self.window,
            stride: self.stride,
            extrapolation: self.extrapolation,
            tracks: self
                .tracks
                .iter()
                .map(|t| TrackDoc {
                    handedness: t.handedness,
                    scale: t.scale,
                    segments: t
                        .segments
                        .iter()
                        .map(|s| SegmentDoc {
                            t_start: s.t_start,
                            t_end: s.t_end,
                            windows: s
                                .windows
                                .iter()
                                .map(|w| WindowDoc {
                                    t0: w.t0,
                                    span: w.span,
                                    score: w.score,
                                    joints: some(w.joints.coeffs()),
                                    vertices: w.vertices.as_ref().map(|v| some(v.coeffs())),
                                })
                                .collect(),
                        })
                        .collect(),
                })
                .collect(),
        }
    }

    /// Parses and validates a HandFlow document (limits in the module documentation).
    pub fn from_json(text: &str) -> Result<Self> {
        let doc: Doc = serde_json::from_str(text).map_err(|source| Error::Json { what: "HandFlow", source })?;
        Self::from_doc(doc)
    }

    /// Validates a parsed document (JSON, or the binary form's header with its coefficients).
    pub(crate) fn from_doc(doc: Doc) -> Result<Self> {
        if doc.format != FORMAT {
            return Err(Error::input("format", format!("expected \"{FORMAT}\", got {:?}", doc.format)));
        }
        if doc.version != FORMAT_VERSION {
            return Err(Error::UnsupportedVersion { found: doc.version, supported: FORMAT_VERSION });
        }
        let method = Method::from_name(&doc.method)
            .ok_or_else(|| Error::input("method", format!("must be \"raw\", \"lpf\", \"learned\" or \"full\", got {:?}", doc.method)))?;
        if !(doc.fps.is_finite() && (MIN_FPS..=MAX_FPS).contains(&doc.fps)) {
            return Err(Error::input("fps", format!("must be {MIN_FPS} to {MAX_FPS} frames per second, got {}", doc.fps)));
        }
        if !(1..=MAX_FRAME_COUNT).contains(&doc.frame_count) {
            return Err(Error::input("frame_count", format!("must be 1 to {MAX_FRAME_COUNT}, got {}", doc.frame_count)));
        }
        if doc.harmonics == 0 || doc.harmonics > MAX_HARMONICS {
            return Err(Error::input("harmonics", format!("must be 1..={MAX_HARMONICS}")));
        }
        if doc.window < 2 || doc.stride == 0 || doc.window.saturating_mul(doc.stride) > MAX_WINDOW_FRAMES {
            return Err(Error::input(
                "window",
                format!("window {} × stride {} is not usable (window ≥ 2, stride ≥ 1, window × stride ≤ {MAX_WINDOW_FRAMES})", doc.window, doc.stride),
            ));
        }
        if !(doc.extrapolation.is_finite() && (0.0..=MAX_TIME).contains(&doc.extrapolation)) {
            return Err(Error::input("extrapolation", format!("must be 0 to {MAX_TIME:e} seconds, got {}", doc.extrapolation)));
        }
        let segments: usize = doc.tracks.iter().map(|t| t.segments.len()).sum();
        let windows: usize = doc.tracks.iter().flat_map(|t| &t.segments).map(|s| s.windows.len()).sum();
        check_counts(doc.tracks.len(), segments, windows)?;
        let time = |x: f64| x.is_finite() && x.abs() <= MAX_TIME;
        let basis = Basis::new(doc.harmonics);
        let mut tracks = Vec::with_capacity(doc.tracks.len());
        for (ti, t) in doc.tracks.into_iter().enumerate() {
            if !(t.scale.is_finite() && t.scale > 0.0 && t.scale <= MAX_SCALE) {
                return Err(Error::input(format!("track {ti}"), format!("scale must be positive and at most {MAX_SCALE:e}, got {}", t.scale)));
            }
            let mut segments = Vec::with_capacity(t.segments.len());
            for (si, s) in t.segments.into_iter().enumerate() {
                let at = format!("track {ti}, segment {si}");
                if !(time(s.t_start) && time(s.t_end) && s.t_end >= s.t_start) || s.windows.is_empty() {
                    return Err(Error::input(at, format!("needs t_start ≤ t_end within ±{MAX_TIME:e} s and at least one window")));
                }
                // HandFlow::blend_at searches segments by time: sorted, not overlapping
                if segments.last().is_some_and(|p: &Segment| p.t_end > s.t_start) {
                    return Err(Error::input(at, "segments must be sorted by time and not overlap"));
                }
                let mut windows = Vec::with_capacity(s.windows.len());
                for (wi, w) in s.windows.into_iter().enumerate() {
                    let at = format!("{at}, window {wi}");
                    if !(time(w.t0) && w.span.is_finite() && (MIN_SPAN..=MAX_TIME).contains(&w.span) && w.score.is_finite()) {
                        return Err(Error::input(at, format!("needs t0 within ±{MAX_TIME:e} s, span {MIN_SPAN:e} to {MAX_TIME:e} s and a finite score")));
                    }
                    // HandFlow::blend_at searches windows by start and by end
                    if windows.last().is_some_and(|p: &Window| p.t0 > w.t0 || p.t0 + p.span > w.t0 + w.span) {
                        return Err(Error::input(at, "windows must be sorted by t0 and by t0 + span"));
                    }
                    if w.joints.len() != NUM_JOINTS * basis.per_point() {
                        return Err(Error::input(at, format!("joints needs {} coefficients, has {}", NUM_JOINTS * basis.per_point(), w.joints.len())));
                    }
                    check_coefficients(&w.joints, "joints", &at)?;
                    let joints = FourierFlow::from_coeffs(basis, w.joints).map_err(|e| Error::input(at.clone(), e.to_string()))?;
                    let vertices = match w.vertices {
                        Some(v) if v.is_empty() => None,
                        Some(v) => {
                            check_points(v.len(), basis, &at)?;
                            check_coefficients(&v, "vertices", &at)?;
                            Some(FourierFlow::from_coeffs(basis, v).map_err(|e| Error::input(at.clone(), e.to_string()))?)
                        }
                        None => None,
                    };
                    windows.push(Window { t0: w.t0, span: w.span, score: w.score, joints, vertices });
                }
                segments.push(Segment { t_start: s.t_start, t_end: s.t_end, windows });
            }
            tracks.push(Track { handedness: t.handedness, scale: t.scale, segments });
        }
        Ok(HandFlow {
            method,
            fps: doc.fps,
            frame_count: doc.frame_count,
            basis,
            window: doc.window,
            stride: doc.stride,
            extrapolation: doc.extrapolation,
            tracks,
        })
    }
}

/// At most [`MAX_TRACKS`] tracks, [`MAX_SEGMENTS`] segments and [`MAX_WINDOWS`] windows.
fn check_counts(tracks: usize, segments: usize, windows: usize) -> Result<()> {
    for (what, n, max) in [("tracks", tracks, MAX_TRACKS), ("segments", segments, MAX_SEGMENTS), ("windows", windows, MAX_WINDOWS)] {
        if n > max {
            return Err(Error::input("tracks", format!("{n} {what}, at most {max}")));
        }
    }
    Ok(())
}

/// At most [`MAX_POINTS`] points in `coefficients` numbers of a window's `vertices`.
fn check_points(coefficients: usize, basis: Basis, at: &str) -> Result<()> {
    if coefficients > MAX_POINTS * basis.per_point() {
        return Err(Error::input(at, format!("vertices holds {coefficients} coefficients: more than {MAX_POINTS} points of {}", basis.per_point())));
    }
    Ok(())
}

/// Every coefficient finite and within ±[`MAX_COEFFICIENT`].
fn check_coefficients(c: &[f32], what: &str, at: &str) -> Result<()> {
    match c.iter().position(|x| !(x.is_finite() && x.abs() <= MAX_COEFFICIENT)) {
        Some(i) => Err(Error::input(at, format!("{what} coefficient {i} is {}: coefficients must be finite metres within ±{MAX_COEFFICIENT:e}", c[i]))),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::FitOptions;
    use crate::synth::{synthesize, SynthOptions};

    crate::core_test!(round_trips_and_refuses_bad_documents, {
        let s = synthesize(&SynthOptions { seconds: 2.0, ..SynthOptions::default() });
        let flow = HandFlow::fit_lpf(&s.observed, &FitOptions::default()).unwrap();
        let text = flow.to_json();
        let back = HandFlow::from_json(&text).unwrap();
        assert_eq!(back.tracks.len(), flow.tracks.len());
        let (a, b) = (flow.sample(0.7), back.sample(0.7));
        assert_eq!(a[0].observation.joints, b[0].observation.joints);
        assert!(matches!(HandFlow::from_json("[]"), Err(Error::Json { .. })));
        let v2 = text.replacen("\"version\":1", "\"version\":2", 1);
        assert!(matches!(HandFlow::from_json(&v2), Err(Error::UnsupportedVersion { found: 2, .. })));
        let short = text.replacen("\"joints\":[", "\"joints\":[1.0,", 1);
        assert!(HandFlow::from_json(&short).unwrap_err().to_string().contains("coefficients"));
    });

    // found by fuzz/fit_joints: serde_json's default float parser may land one ulp off, so a
    // flow's times (here t_end = span = 0.014285714285714284) did not read back as written;
    // the crate enables serde_json's float_roundtrip
    crate::core_test!(times_round_trip_to_the_last_bit, {
        let s = synthesize(&SynthOptions { seconds: 1.0, ..SynthOptions::default() });
        let mut flow = HandFlow::fit_lpf(&s.observed, &FitOptions::default()).unwrap();
        let t = f64::from_bits(0.014285714285714284f64.to_bits());
        let seg = &mut flow.tracks[0].segments[0];
        seg.t_end = t;
        seg.windows.truncate(1);
        seg.windows[0].span = t;
        for x in [t, 1.0 / 3.0, 0.1 + 0.2, 7.0 / 30.0, 2.0f64.sqrt(), 1e-300, 123_456.789_012_345_67] {
            // frame rates outside [MIN_FPS, MAX_FPS] are refused (1e300, 8.1e-6)
            if (MIN_FPS..=MAX_FPS).contains(&(1.0 / x)) {
                flow.fps = 1.0 / x;
            }
            flow.extrapolation = x;
            let back = HandFlow::from_json(&flow.to_json()).unwrap();
            assert_eq!(back, flow, "{x:e}");
        }
        let text = flow.to_json();
        assert!(text.contains("0.014285714285714284"), "written as is");
    });

    /// A fitted two-hand flow as a JSON value, to edit.
    fn doc() -> serde_json::Value {
        let o = SynthOptions { seconds: 2.0, two_hands: true, ..SynthOptions::default() };
        let flow = HandFlow::fit_lpf(&synthesize(&o).observed, &FitOptions::default()).unwrap();
        serde_json::from_str(&flow.to_json()).unwrap()
    }

    fn edited(f: impl FnOnce(&mut serde_json::Value)) -> Result<HandFlow> {
        let mut d = doc();
        f(&mut d);
        HandFlow::from_json(&d.to_string())
    }

    // issue #16: frame rate, frame count, window layout, extrapolation, counts, times, spans,
    // scales and coefficient magnitudes were unchecked (coefficients up to f32::MAX sampled to
    // inf / NaN); each is now refused with its place
    crate::core_test!(documents_past_the_limits_are_refused_with_their_place, {
        use serde_json::json;
        type Edit = Box<dyn FnOnce(&mut serde_json::Value)>;
        let cases: Vec<(Edit, &str, &str)> = vec![
            (Box::new(|d| d["method"] = json!("magic")), "method", "must be \"raw\", \"lpf\""),
            (Box::new(|d| d["fps"] = json!(0.0009)), "fps", "0.001 to 10000"),
            (Box::new(|d| d["fps"] = json!(1e300)), "fps", "0.001 to 10000"),
            (Box::new(|d| d["frame_count"] = json!(0)), "frame_count", "1 to 1000000000"),
            (Box::new(|d| d["frame_count"] = json!(1_000_000_001u64)), "frame_count", "1 to 1000000000"),
            (Box::new(|d| d["frame_count"] = json!(u32::MAX)), "frame_count", "1 to"),
            (Box::new(|d| d["window"] = json!(1)), "window", "window ≥ 2"),
            (Box::new(|d| d["stride"] = json!(0)), "window", "stride ≥ 1"),
            (Box::new(|d| d["stride"] = json!(5883)), "window", "≤ 100000"), // 17 × 5883 = 100 011
            (Box::new(|d| d["stride"] = json!(u32::MAX)), "window", "≤ 100000"),
            (Box::new(|d| d["extrapolation"] = json!(-0.1)), "extrapolation", "0 to 1e12"),
            (Box::new(|d| d["extrapolation"] = json!(2e12)), "extrapolation", "0 to 1e12"),
            (
                Box::new(|d| {
                    let t = d["tracks"][0].clone();
                    d["tracks"] = json!(vec![t; MAX_TRACKS + 1]);
                }),
                "tracks",
                "17 tracks, at most 16",
            ),
            (Box::new(|d| d["tracks"][0]["scale"] = json!(1e8)), "track 0", "scale must be positive and at most 1e7"),
            (Box::new(|d| d["tracks"][1]["segments"][0]["t_end"] = json!(1.5e12)), "track 1, segment 0", "within ±1e12"),
            (Box::new(|d| d["tracks"][0]["segments"][0]["t_start"] = json!(-1e300)), "track 0, segment 0", "within ±1e12"),
            (Box::new(|d| d["tracks"][0]["segments"][0]["windows"][0]["t0"] = json!(-2e12)), "track 0, segment 0, window 0", "t0 within"),
            (Box::new(|d| d["tracks"][0]["segments"][0]["windows"][0]["span"] = json!(1e-7)), "track 0, segment 0, window 0", "span 1e-6"),
            (Box::new(|d| d["tracks"][0]["segments"][0]["windows"][0]["span"] = json!(5e-324)), "track 0, segment 0, window 0", "span 1e-6"),
            (
                Box::new(|d| d["tracks"][0]["segments"][0]["windows"][1]["joints"][5] = json!(3.4e38)),
                "track 0, segment 0, window 1",
                "joints coefficient 5 is 340000000000000000000000000000000000000",
            ),
            (Box::new(|d| d["tracks"][1]["segments"][0]["windows"][0]["joints"][0] = json!(1.0001e7)), "track 1, segment 0, window 0", "within ±1e7"),
            (
                Box::new(|d| d["tracks"][0]["segments"][0]["windows"][0]["vertices"] = json!(vec![2e7; 39])),
                "track 0, segment 0, window 0",
                "vertices coefficient 0 is 20000000",
            ),
            // blend_at's binary searches need sorted windows and segments
            (
                Box::new(|d| {
                    let w = d["tracks"][0]["segments"][0]["windows"][0].clone();
                    d["tracks"][0]["segments"][0]["windows"][1]["t0"] = json!(w["t0"].as_f64().unwrap() - 0.01);
                }),
                "track 0, segment 0, window 1",
                "sorted by t0",
            ),
            (
                Box::new(|d| {
                    let sp = d["tracks"][0]["segments"][0]["windows"][0]["span"].as_f64().unwrap();
                    d["tracks"][0]["segments"][0]["windows"][1]["span"] = json!(sp / 100.0);
                }),
                "track 0, segment 0, window 1",
                "by t0 + span",
            ),
            (
                Box::new(|d| {
                    let s = d["tracks"][0]["segments"][0].clone();
                    d["tracks"][0]["segments"] = json!([s.clone(), s]);
                }),
                "track 0, segment 1",
                "segments must be sorted",
            ),
        ];
        for (edit, location, want) in cases {
            let e = edited(edit).unwrap_err();
            assert!(matches!(&e, Error::InvalidInput { location: l, reason } if l == location && reason.contains(want)), "{location} / {want}: {e}");
        }
        // past f32's range: serde refuses the number itself
        assert!(matches!(edited(|d| d["tracks"][0]["segments"][0]["windows"][1]["joints"][7] = json!(-1e39)), Err(Error::Json { .. })));
        // the limits themselves are accepted
        let ok = edited(|d| {
            d["fps"] = json!(MIN_FPS);
            d["frame_count"] = json!(MAX_FRAME_COUNT);
            d["stride"] = json!(MAX_WINDOW_FRAMES / 17);
            d["extrapolation"] = json!(MAX_TIME);
            d["tracks"][0]["scale"] = json!(MAX_SCALE);
            d["tracks"][0]["segments"][0]["windows"][0]["span"] = json!(MIN_SPAN);
            d["tracks"][0]["segments"][0]["windows"][0]["joints"][3] = json!(-MAX_COEFFICIENT);
        });
        assert!(ok.is_ok(), "{ok:?}");
        let two = edited(|d| d["tracks"] = json!(vec![d["tracks"][0].clone(); MAX_TRACKS]));
        assert_eq!(two.unwrap().tracks.len(), MAX_TRACKS);
        // counts too large to write in a test, through the same checks
        assert!(check_counts(MAX_TRACKS, MAX_SEGMENTS, MAX_WINDOWS).is_ok());
        assert!(check_counts(1, MAX_SEGMENTS + 1, MAX_SEGMENTS + 1).unwrap_err().to_string().contains("1048577 segments, at most 1048576"));
        assert!(check_counts(1, 1, MAX_WINDOWS + 1).unwrap_err().to_string().contains("4194305 windows, at most 4194304"));
        let b = Basis::new(6);
        assert!(check_points(MAX_POINTS * 39, b, "w").is_ok());
        assert!(check_points(MAX_POINTS * 39 + 39, b, "w").unwrap_err().to_string().contains("more than 1048576 points"));
    });

    // sampling every accepted flow gives finite joints and meshes: extreme but accepted documents
    // (N = 16, coefficients at ±MAX_COEFFICIENT, the largest scale, the shortest span and the widest
    // times); before the coefficient bound, 3.4e38 was accepted and sampled to inf
    crate::core_test!(sampling_any_accepted_flow_is_finite, {
        use serde_json::json;
        let template = crate::template::HandTemplate::builtin_ref(Handedness::Right);
        let per = 3 * 33;
        for (k, c) in [1.0f32, MAX_COEFFICIENT, -MAX_COEFFICIENT, 3.4e38].into_iter().enumerate() {
            // every coefficient at ±c, signs mixed per joint so that bones are not all zero length;
            // the first window is sampled down to τ = −10¹⁸ (t = −2·10¹² with k = 1), the last up to 2·10¹⁸
            let joints: Vec<f32> = (0..NUM_JOINTS * per).map(|i| if (i / per + i % 7) % 3 == 0 { -c } else { c }).collect();
            let vertices: Vec<f32> = vec![c; template.vertex_count() * per];
            let window = |t0: f64, span: f64| json!({"t0": t0, "span": span, "score": 1.0, "joints": joints, "vertices": vertices});
            let text = json!({
                "format": FORMAT, "version": FORMAT_VERSION, "method": "lpf", "fps": MAX_FPS, "frame_count": 2,
                "harmonics": 16, "window": 17, "stride": 3, "extrapolation": if k == 1 { MAX_TIME } else { 0.25 },
                "tracks": [{"handedness": "right", "scale": if k == 2 { MAX_SCALE } else { 1.0 }, "segments": [
                    {"t_start": -MAX_TIME, "t_end": MAX_TIME, "windows": [window(-MAX_TIME, MIN_SPAN), window(0.0, MIN_SPAN), window(0.0, MIN_SPAN)]},
                ]}],
            })
            .to_string();
            let flow = match HandFlow::from_json(&text) {
                Ok(f) => f,
                Err(e) => {
                    assert!(c.abs() > MAX_COEFFICIENT, "c = {c}: {e}");
                    continue;
                }
            };
            let mut positions = vec![0.0; 3 * template.vertex_count()];
            let (mut sampled, mut meshed) = (0, 0);
            for t in [-2.0 * MAX_TIME, -MAX_TIME - 0.2, -MAX_TIME, -1.0, -1e-6, 0.0, 3e-7, 1.0, 1e6, MAX_TIME, MAX_TIME + 0.2, 2.0 * MAX_TIME] {
                for hand in flow.sample(t) {
                    sampled += 1;
                    assert!(hand.observation.joints.iter().all(|j| j.is_finite()), "c = {c}, t = {t}: {:?}", hand.observation.joints[0]);
                    assert!(hand.observation.score.is_finite());
                    if let Ok(bones) = flow.bones(&hand) {
                        assert!(bones.iter().all(|b| b.to_mat4().is_finite()), "c = {c}, t = {t}");
                    }
                    if flow.mesh(template, &hand, &mut positions, None).is_ok() {
                        meshed += 1;
                        assert!(positions.iter().all(|x| x.is_finite()), "c = {c}, t = {t}");
                    }
                }
            }
            eprintln!("c = {c}: {sampled} samples, {meshed} meshes");
            assert!(sampled >= 6 && meshed >= 6, "c = {c}: {sampled} samples, {meshed} meshes");
        }
    });
}
