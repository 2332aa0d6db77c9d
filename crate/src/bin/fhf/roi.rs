//! `fhf roi-eval`: where the tracker looks for a hand in the next frame, the last landmarks' ROI
//! (MediaPipe's rule) against two predictions given to the tracker (`HandTracker::predict`): the
//! fitted flow's Fourier extrapolation at the frame's capture time, and a short-memory one, the last
//! two frames' joints extrapolated at constant velocity; on real photos moved by fast similarity
//! warps (the exact 2D track is known: `dataset::real_pixels`). Counts palm-model runs per 100
//! frames, lost-track events (a frame without the hand after one with it) and the 2D error of Ψ's
//! landmarks against the track.

use crate::files::AnyResult;
use fourier_hand_flow::dataset::real_pixels::{apply, warp_photo, Warp};
use fourier_hand_flow::flow::FitOptions;
use fourier_hand_flow::joints_json::{HandObservation, JointSequence};
use fourier_hand_flow::psi::HandTracker;
use fourier_hand_flow::HandFlow;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Frames of history the predicting flow is fitted to (1 s at 30 fps), and the fewest it needs.
const HISTORY: usize = 30;
const MIN_HISTORY: usize = 4;
/// The longest time since the flow last saw the hand that it still predicts it (s; within the
/// flow's extrapolation bound, `FitOptions::extrapolation`, 0.25 s).
const MAX_GAP_S: f64 = 0.2;

/// Where the next frame's ROI comes from.
#[derive(Clone, Copy, PartialEq)]
enum Predictor {
    /// MediaPipe's rule: the ROI of this frame's landmarks (no prediction).
    LastLandmarks,
    /// The LPF flow of the last second, extrapolated to the frame's time.
    Flow,
    /// The last two frames' joints at constant velocity: 2 · j(t−1) − j(t−2), when both had the hand.
    Velocity,
}

impl Predictor {
    const ALL: [Predictor; 3] = [Predictor::LastLandmarks, Predictor::Flow, Predictor::Velocity];

    fn label(self) -> &'static str {
        match self {
            Predictor::LastLandmarks => "last landmarks",
            Predictor::Flow => "flow extrapolation (LPF of the last 1 s)",
            Predictor::Velocity => "constant velocity (last 2 frames)",
        }
    }
}

#[derive(Default, Clone, Copy)]
struct Counts {
    frames: usize,
    with_hand: usize,
    palm_runs: usize,
    lost: usize,
    err_px: f64,
    err_n: usize,
}

/// Runs one clip with or without the flow's predictions; adds to `c`.
fn run_clip(
    photo: &image::RgbImage,
    l0: &[[f32; 2]; 21],
    tracker: &mut HandTracker,
    warp: &Warp,
    frames: usize,
    fps: f64,
    predictor: Predictor,
    c: &mut Counts,
) -> AnyResult<()> {
    let (w, h) = photo.dimensions();
    let opts = FitOptions::default();
    tracker.reset();
    let mut history: Vec<Vec<HandObservation>> = Vec::new();
    let mut had = false;
    for f in 0..frames {
        let t = f as f64 / fps;
        // the flow of the last second, when it saw the hand at least MIN_HISTORY times and lately
        // (its extrapolation reaches 0.25 s past its last frame): sampled at this frame's time
        let start = history.len().saturating_sub(HISTORY);
        let seen = history[start..].iter().filter(|o| !o.is_empty()).count();
        let since = history.iter().rev().position(|o| !o.is_empty()).map(|n| (n + 1) as f64 / fps);
        if predictor == Predictor::Velocity {
            if let [.., a, b] = history.as_slice() {
                if let (Some(a), Some(b)) = (a.first(), b.first()) {
                    let next: [glam::Vec3; 21] = std::array::from_fn(|j| 2.0 * b.joints[j] - a.joints[j]);
                    tracker.predict(&[next]);
                }
            }
        }
        if predictor == Predictor::Flow && seen >= MIN_HISTORY && since.is_some_and(|s| s <= MAX_GAP_S) {
            let seq = JointSequence { fps, frames: history[start..].to_vec() };
            if let Ok(flow) = HandFlow::fit_lpf(&seq, &opts) {
                let at = (history.len() - start) as f64 / fps; // this frame, one past the window
                let predicted: Vec<_> = flow.sample(at).iter().map(|s| s.observation.joints).collect();
                tracker.predict(&predicted);
            }
        }
        let m = warp.at(t as f32, w, h);
        let frame = warp_photo(photo, &m);
        let hands = tracker.process(&frame)?;
        c.frames += 1;
        c.palm_runs += tracker.last_timing().palm_runs as usize;
        let hand = hands.into_iter().next();
        if let Some(hand) = &hand {
            c.with_hand += 1;
            for (j, p) in l0.iter().enumerate() {
                let q = apply(&m, *p);
                c.err_px += f64::from(((hand.image_landmarks[j][0] - q[0]).powi(2) + (hand.image_landmarks[j][1] - q[1]).powi(2)).sqrt());
                c.err_n += 1;
            }
        } else if had {
            c.lost += 1;
        }
        had = hand.is_some();
        history.push(hand.into_iter().map(|h| HandObservation { handedness: h.handedness, score: h.score, joints: h.joints }).collect());
    }
    Ok(())
}

/// The table of `fhf roi-eval`.
pub fn roi_eval(
    photos: &[PathBuf],
    reference: &mut HandTracker,
    tracker: &mut HandTracker,
    clips: u64,
    frames: usize,
    fps: f64,
    speeds: &[f32],
) -> AnyResult<String> {
    let mut loaded = Vec::new();
    for path in photos {
        let photo = image::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?.to_rgb8();
        match reference.process(&photo)?.into_iter().next() {
            Some(r) => loaded.push((photo, r.image_landmarks.map(|p| [p[0], p[1]]))),
            None => eprintln!("[roi-eval] {}: no hand in the photo, skipped", path.display()),
        }
    }
    if loaded.is_empty() {
        return Err("Ψ found no hand in any photo".into());
    }
    let mut s = String::new();
    writeln!(
        s,
        "{} real photos × {clips} clips × {frames} frames at {fps} fps, each a random smooth similarity warp (`Warp::random`) with its frequencies × speed; one hand, max_hands 1, redetect_every 1.\n",
        loaded.len()
    )?;
    writeln!(s, "| speed | next frame's ROI | frames with the hand | palm runs / 100 frames | lost-track events / 100 frames | 2D error (px) |")?;
    writeln!(s, "|---:|---|---:|---:|---:|---:|")?;
    for &speed in speeds {
        for predictor in Predictor::ALL {
            let mut c = Counts::default();
            for (i, (photo, l0)) in loaded.iter().enumerate() {
                for clip in 0..clips {
                    let mut rng = fastrand::Rng::with_seed(1000 * i as u64 + clip);
                    let mut warp = Warp::random(&mut rng);
                    warp.frequency = warp.frequency.map(|f| f * speed);
                    run_clip(photo, l0, tracker, &warp, frames, fps, predictor, &mut c)?;
                }
            }
            let per100 = |n: usize| 100.0 * n as f64 / c.frames as f64;
            writeln!(
                s,
                "| ×{speed} | {} | {:.1} % | {:.1} | {:.2} | {:.2} |",
                predictor.label(),
                per100(c.with_hand),
                per100(c.palm_runs),
                per100(c.lost),
                c.err_px / c.err_n.max(1) as f64
            )?;
            eprintln!("[roi-eval] speed ×{speed}, {}: done", predictor.label());
        }
    }
    Ok(s)
}
