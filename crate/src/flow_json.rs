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
//! additions stay readable; a different `version` is refused.

use crate::error::{Error, Result};
use crate::flow::{HandFlow, Segment, Track, Window, FORMAT_VERSION};
use crate::fourier::{Basis, FourierFlow, MAX_HARMONICS};
use crate::skeleton::NUM_JOINTS;
use crate::template::Handedness;
use serde::{Deserialize, Serialize};

const FORMAT: &str = "fourier-hand-flow";

#[derive(Serialize, Deserialize)]
struct Doc {
    format: String,
    version: u32,
    method: String,
    fps: f64,
    frame_count: usize,
    harmonics: usize,
    window: usize,
    stride: usize,
    extrapolation: f64,
    tracks: Vec<TrackDoc>,
}

#[derive(Serialize, Deserialize)]
struct TrackDoc {
    handedness: Handedness,
    scale: f32,
    segments: Vec<SegmentDoc>,
}

#[derive(Serialize, Deserialize)]
struct SegmentDoc {
    t_start: f64,
    t_end: f64,
    windows: Vec<WindowDoc>,
}

#[derive(Serialize, Deserialize)]
struct WindowDoc {
    t0: f64,
    span: f64,
    score: f32,
    joints: Vec<f32>,
    #[serde(default)]
    vertices: Option<Vec<f32>>,
}

impl HandFlow {
    /// Serialises to the documented JSON.
    #[must_use]
    pub fn to_json(&self) -> String {
        let doc = Doc {
            format: FORMAT.into(),
            version: FORMAT_VERSION,
            method: self.method.clone(),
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
                                    joints: w.joints.coeffs().to_vec(),
                                    vertices: w.vertices.as_ref().map(|v| v.coeffs().to_vec()),
                                })
                                .collect(),
                        })
                        .collect(),
                })
                .collect(),
        };
        serde_json::to_string(&doc).expect("plain data serialises")
    }

    /// Parses and validates a HandFlow document.
    pub fn from_json(text: &str) -> Result<Self> {
        let doc: Doc = serde_json::from_str(text).map_err(|source| Error::Json { what: "HandFlow", source })?;
        if doc.format != FORMAT {
            return Err(Error::input("format", format!("expected \"{FORMAT}\", got {:?}", doc.format)));
        }
        if doc.version != FORMAT_VERSION {
            return Err(Error::UnsupportedVersion { found: doc.version, supported: FORMAT_VERSION });
        }
        if !(doc.fps.is_finite() && doc.fps > 0.0) {
            return Err(Error::input("fps", "must be positive"));
        }
        if doc.harmonics == 0 || doc.harmonics > MAX_HARMONICS {
            return Err(Error::input("harmonics", format!("must be 1..={MAX_HARMONICS}")));
        }
        if !(doc.extrapolation.is_finite() && doc.extrapolation >= 0.0) {
            return Err(Error::input("extrapolation", "must be ≥ 0"));
        }
        let basis = Basis::new(doc.harmonics);
        let mut tracks = Vec::with_capacity(doc.tracks.len());
        for (ti, t) in doc.tracks.into_iter().enumerate() {
            if !(t.scale.is_finite() && t.scale > 0.0) {
                return Err(Error::input(format!("track {ti}"), "scale must be positive"));
            }
            let mut segments = Vec::with_capacity(t.segments.len());
            for (si, s) in t.segments.into_iter().enumerate() {
                let at = format!("track {ti}, segment {si}");
                if !(s.t_start.is_finite() && s.t_end.is_finite() && s.t_end >= s.t_start) || s.windows.is_empty() {
                    return Err(Error::input(at, "needs finite t_start ≤ t_end and at least one window"));
                }
                let mut windows = Vec::with_capacity(s.windows.len());
                for (wi, w) in s.windows.into_iter().enumerate() {
                    let at = format!("{at}, window {wi}");
                    if !(w.t0.is_finite() && w.span.is_finite() && w.span > 0.0 && w.score.is_finite()) {
                        return Err(Error::input(at, "needs finite t0, span > 0 and score"));
                    }
                    if windows.last().is_some_and(|p: &Window| p.t0 > w.t0) {
                        return Err(Error::input(at, "windows must be sorted by t0"));
                    }
                    if w.joints.len() != NUM_JOINTS * basis.per_point() {
                        return Err(Error::input(at, format!("joints needs {} coefficients, has {}", NUM_JOINTS * basis.per_point(), w.joints.len())));
                    }
                    let joints = FourierFlow::from_coeffs(basis, w.joints).map_err(|e| Error::input(at.clone(), e.to_string()))?;
                    let vertices = match w.vertices {
                        Some(v) if v.is_empty() => None,
                        Some(v) => Some(FourierFlow::from_coeffs(basis, v).map_err(|e| Error::input(at.clone(), e.to_string()))?),
                        None => None,
                    };
                    windows.push(Window { t0: w.t0, span: w.span, score: w.score, joints, vertices });
                }
                segments.push(Segment { t_start: s.t_start, t_end: s.t_end, windows });
            }
            tracks.push(Track { handedness: t.handedness, scale: t.scale, segments });
        }
        Ok(HandFlow {
            method: doc.method,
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
            flow.fps = 1.0 / x;
            flow.extrapolation = x;
            let back = HandFlow::from_json(&flow.to_json()).unwrap();
            assert_eq!(back, flow, "{x:e}");
        }
        let text = flow.to_json();
        assert!(text.contains("0.014285714285714284"), "written as is");
    });
}
