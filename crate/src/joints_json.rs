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
    #[serde(default)]
    score: Option<f64>,
    joints: Vec<Vec<f64>>,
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
        if !(raw.fps.is_finite() && raw.fps > 0.0 && raw.fps <= 10_000.0) {
            return Err(Error::input("fps", format!("must be a positive number of frames per second, got {}", raw.fps)));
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
        let score = hand.score.unwrap_or(1.0);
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
            if p.iter().any(|x| !x.is_finite() || x.abs() > 1e4) {
                return Err(Error::input(format!("{at}, joint {k}"), "coordinates must be finite metres"));
            }
            joints[k] = Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32);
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
}
