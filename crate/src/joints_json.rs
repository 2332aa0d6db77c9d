//! The "per-frame joints" JSON document: what the estimator Ψ produces and `fhf fit` reads.
//!
//! ```json
//! {"fps": 30, "frames": [
//!   {"hands": [{"handedness": "right", "score": 0.98, "joints": [[x, y, z], ... 21 ...]}]},
//!   {"hands": []}
//! ]}
//! ```
//!
//! Metres, camera frame (x right, y down, z forward), MediaPipe joint order, frame `i` at
//! `t = i / fps`; a frame with no hand has an empty list. `handedness` is `"left"` or `"right"`
//! (any case); `score` is optional (default 1) and must lie in [0, 1]. When a frame holds two
//! hands of the same handedness, the one with the higher score is kept.
//!
//! Non-finite joints are refused, with the frame, hand and joint: JSON has no NaN or Infinity and
//! `JSON.stringify` writes them as `null`, so a `null` coordinate (or score) is reported as such
//! rather than as a type error; a frame without a usable hand should list no hand. `fps` lies in
//! [0.001, 10 000], so every frame time (and a flow fitted to it) stays finite.

use crate::error::{Error, Result};
use crate::skeleton::{Joints, NUM_JOINTS};
use crate::template::Handedness;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// One hand seen in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct HandObservation {
    /// Which hand.
    pub handedness: Handedness,
    /// Confidence in [0, 1].
    pub score: f32,
    /// The 21 joints in metres.
    pub joints: Joints,
}

/// A clip of per-frame joints.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSequence {
    /// Frames per second (> 0).
    pub fps: f64,
    /// For each frame, the hands seen (at most one per handedness after parsing).
    pub frames: Vec<Vec<HandObservation>>,
}

#[derive(Deserialize)]
struct RawDoc {
    fps: f64,
    frames: Vec<RawFrame>,
}

#[derive(Deserialize)]
struct RawFrame {
    hands: Vec<RawHand>,
}

#[derive(Serialize)]
struct OutDoc {
    fps: f64,
    frames: Vec<OutFrame>,
}

/// The JSON shape of one frame (also what `fhf sample --what joints` prints).
#[derive(Serialize)]
pub struct OutFrame {
    hands: Vec<OutHand>,
}

#[derive(Serialize)]
struct OutHand {
    handedness: &'static str,
    score: f32,
    joints: Vec<[f32; 3]>,
}

#[derive(Deserialize)]
struct RawHand {
    handedness: String,
    /// Absent: `None`; `null`: `Some(None)` (a NaN written by `JSON.stringify`).
    #[serde(default, deserialize_with = "present")]
    score: Option<Option<f64>>,
    /// `null` coordinates are kept so they can be reported with their location.
    joints: Vec<Vec<Option<f64>>>,
}

/// Lowest frame rate accepted: slower clips would put frame times (and a fitted flow's windows)
/// past f64's range, or near it.
pub const MIN_FPS: f64 = 1e-3;
/// Highest frame rate accepted.
pub const MAX_FPS: f64 = 10_000.0;

/// Distinguishes a present `null` from an absent field (which `#[serde(default)]` makes `None`).
fn present<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Option<Option<f64>>, D::Error> {
    Option::<f64>::deserialize(d).map(Some)
}

fn parse_handedness(s: &str, at: &str) -> Result<Handedness> {
    match s.to_ascii_lowercase().as_str() {
        "left" => Ok(Handedness::Left),
        "right" => Ok(Handedness::Right),
        _ => Err(Error::input(at, format!("handedness must be \"left\" or \"right\", got {s:?}"))),
    }
}

impl JointSequence {
    /// Parses and validates a per-frame joints document.
    pub fn from_json(text: &str) -> Result<Self> {
        let raw: RawDoc = serde_json::from_str(text).map_err(|source| Error::Json { what: "per-frame joints", source })?;
        if !(raw.fps.is_finite() && (MIN_FPS..=MAX_FPS).contains(&raw.fps)) {
            return Err(Error::input("fps", format!("must be {MIN_FPS} to {MAX_FPS} frames per second, got {}", raw.fps)));
        }
        if raw.frames.is_empty() {
            return Err(Error::TooFewFrames { found: 0, needed: 2 });
        }
        let mut frames = Vec::with_capacity(raw.frames.len());
        for (f, frame) in raw.frames.into_iter().enumerate() {
            let mut hands: Vec<HandObservation> = Vec::with_capacity(frame.hands.len());
            for (h, hand) in frame.hands.into_iter().enumerate() {
                let at = format!("frame {f}, hand {h}");
                let obs = Self::parse_hand(hand, &at)?;
                match hands.iter_mut().find(|o| o.handedness == obs.handedness) {
                    Some(o) if o.score < obs.score => *o = obs,
                    Some(_) => {}
                    None => hands.push(obs),
                }
            }
            frames.push(hands);
        }
        Ok(JointSequence { fps: raw.fps, frames })
    }

    fn parse_hand(hand: RawHand, at: &str) -> Result<HandObservation> {
        let handedness = parse_handedness(&hand.handedness, at)?;
        let score = match hand.score {
            None => 1.0,
            Some(Some(s)) => s,
            Some(None) => return Err(Error::input(at, "score is null (NaN or Infinity in the writer?): give a number in [0, 1] or leave it out")),
        };
        if !(0.0..=1.0).contains(&score) {
            return Err(Error::input(at, format!("score must lie in [0, 1], got {score}")));
        }
        if hand.joints.len() != NUM_JOINTS {
            return Err(Error::input(at, format!("{} joints given, {NUM_JOINTS} expected", hand.joints.len())));
        }
        let mut joints = [Vec3::ZERO; NUM_JOINTS];
        for (k, p) in hand.joints.iter().enumerate() {
            if p.len() != 3 {
                return Err(Error::input(format!("{at}, joint {k}"), format!("{} coordinates given, 3 expected", p.len())));
            }
            let mut c = [0.0f32; 3];
            for (i, x) in p.iter().enumerate() {
                let Some(x) = *x else {
                    return Err(Error::input(
                        format!("{at}, joint {k}"),
                        "coordinate is null (NaN or Infinity in the writer?): joints must be finite metres; list no hand in a frame without one",
                    ));
                };
                if !x.is_finite() || x.abs() > 1e4 {
                    return Err(Error::input(format!("{at}, joint {k}"), format!("coordinates must be finite metres (|x| ≤ 10 km), got {x}")));
                }
                c[i] = x as f32;
            }
            joints[k] = Vec3::from(c);
        }
        Ok(HandObservation { handedness, score: score as f32, joints })
    }

    /// Serialises to the documented JSON.
    #[must_use]
    pub fn to_json(&self) -> String {
        let raw = OutDoc { fps: self.fps, frames: self.frames.iter().map(|h| frame_of(h)).collect() };
        serde_json::to_string(&raw).expect("plain data serialises")
    }

    /// Duration from the first to the last frame, in seconds.
    #[must_use]
    pub fn duration(&self) -> f64 {
        (self.frames.len().saturating_sub(1)) as f64 / self.fps
    }
}

/// The JSON frame object for a set of hands.
#[must_use]
pub fn frame_of(hands: &[HandObservation]) -> OutFrame {
    OutFrame {
        hands: hands
            .iter()
            .map(|h| OutHand { handedness: h.handedness.as_str(), score: h.score, joints: h.joints.iter().map(|j| j.to_array()).collect() })
            .collect(),
    }
}

/// One frame as a JSON string.
#[must_use]
pub fn frame_json(hands: &[HandObservation]) -> String {
    serde_json::to_string(&frame_of(hands)).expect("plain data serialises")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hand(n: usize) -> String {
        let j: Vec<String> = (0..n).map(|k| format!("[{},0.1,0.5]", k as f64 * 0.01)).collect();
        format!("{{\"handedness\":\"Right\",\"score\":0.9,\"joints\":[{}]}}", j.join(","))
    }

    crate::core_test!(parses_documented_shape, {
        let doc = format!("{{\"fps\":30,\"frames\":[{{\"hands\":[{}]}},{{\"hands\":[]}}]}}", hand(21));
        let s = JointSequence::from_json(&doc).unwrap();
        assert_eq!(s.frames.len(), 2);
        assert_eq!(s.frames[0][0].handedness, Handedness::Right);
        assert!(s.frames[1].is_empty());
        assert_eq!(JointSequence::from_json(&s.to_json()).unwrap().frames.len(), 2);
    });

    crate::core_test!(bad_input_is_a_clear_error, {
        let cases = [
            ("{", "malformed"),
            ("{\"fps\":30}", "malformed"),
            ("{\"fps\":0,\"frames\":[]}", "fps"),
            ("{\"fps\":30,\"frames\":[]}", "too few frames"),
            (&*format!("{{\"fps\":30,\"frames\":[{{\"hands\":[{}]}}]}}", hand(20)), "20 joints given"),
            ("{\"fps\":30,\"frames\":[{\"hands\":[{\"handedness\":\"up\",\"joints\":[]}]}]}", "handedness"),
            ("{\"fps\":30,\"frames\":[{\"hands\":[{\"handedness\":\"left\",\"joints\":[[NaN,0,0]]}]}]}", "malformed"),
        ];
        for (doc, want) in cases {
            let e = JointSequence::from_json(doc).unwrap_err().to_string();
            assert!(e.contains(want), "{doc}: {e}");
        }
    });

    fn doc(fps: &str, hands: &str) -> String {
        format!("{{\"fps\":{fps},\"frames\":[{{\"hands\":[{hands}]}},{{\"hands\":[{hands}]}},{{\"hands\":[{hands}]}}]}}")
    }

    // found by fuzz/fit_joints: fps 1e-308 parsed, and the fitted flow's frame times overflowed to
    // infinity, which its JSON writes as null and cannot read back
    crate::core_test!(tiny_and_huge_frame_rates_are_refused, {
        for fps in ["1e-308", "0.0009", "5e-324", "10000.5", "1e300"] {
            let e = JointSequence::from_json(&doc(fps, &hand(21))).unwrap_err();
            assert!(matches!(&e, Error::InvalidInput { location, .. } if location == "fps"), "{fps}: {e}");
        }
        let s = JointSequence::from_json(&doc("0.001", &hand(21))).unwrap();
        let flow = crate::flow::HandFlow::fit_lpf(&s, &crate::flow::FitOptions::default()).unwrap();
        assert!(crate::flow::HandFlow::from_json(&flow.to_json()).is_ok(), "a slow clip's flow round-trips");
    });

    // what JSON.stringify makes of NaN and Infinity: a clear error naming the joint
    crate::core_test!(null_coordinates_and_scores_name_their_place, {
        let nan_joint = hand(21).replacen("[0.01,0.1,0.5]", "[0.01,null,0.5]", 1);
        let e = JointSequence::from_json(&doc("30", &nan_joint)).unwrap_err().to_string();
        assert!(e.contains("frame 0, hand 0, joint 1") && e.contains("null"), "{e}");
        let nan_score = hand(21).replacen("\"score\":0.9", "\"score\":null", 1);
        let e = JointSequence::from_json(&doc("30", &nan_score)).unwrap_err().to_string();
        assert!(e.contains("frame 0, hand 0") && e.contains("score is null"), "{e}");
        let no_score = hand(21).replacen("\"score\":0.9,", "", 1);
        assert_eq!(JointSequence::from_json(&doc("30", &no_score)).unwrap().frames[0][0].score, 1.0);
    });
}
