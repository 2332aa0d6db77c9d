//! The per-frame estimator Ψ with MediaPipe's tracking: palm detection → rotated ROI → 21
//! landmarks, and the next frame's ROI from this frame's landmarks.
//!
//! Palm detection runs only while fewer than `max_hands` hands are tracked (or on every frame in
//! static mode); while at least one hand is tracked it may run only on every `redetect_every`-th
//! frame (1, the default, is MediaPipe's: every frame; the palm model costs 2–3 landmark runs, so a
//! one-hand video with `max_hands` 2 pays for it on every frame otherwise), and with `redetect_max`
//! the interval doubles after each search that finds no new hand, up to that many frames, back to
//! `redetect_every` when a search adds a hand or a tracked hand is lost. New palms overlapping a
//! tracked ROI (bounding-box IoU > 0.5) are dropped. A hand
//! whose presence falls below `min_presence` is lost and its ROI forgotten.
//!
//! A caller with a motion model may say where the hands will be in the next frame
//! ([`HandTracker::predict`]: 21 joints per hand, e.g. the fitted flow's Fourier extrapolation at
//! the frame's capture time, projected through the frame's camera): each prediction's ROI replaces the
//! tracked ROI it overlaps (the last landmarks are one frame behind a moving hand), and one that
//! overlaps none stands for a hand lost in the frame before, found again without the palm model.
//! Experimental: with the LPF flow of the last second as the predictor, `fhf roi-eval` measured it
//! worse than the last landmarks (the landmark model is tuned to its own ROI; README).

use super::models::{onnx_io_counts, OnnxModel};
use super::palm::{anchors, decode, weighted_nms, PALM_INPUT, PALM_OUTPUT_SIZES};
use super::roi::{crop, letterbox_rect, project_landmarks, rect_from_landmarks, rect_from_palm, rotate_world, Border, RotatedRect, LANDMARK_VALUES};
use super::PsiError;
use crate::camera::{place_or_fallback, CameraModel, DEFAULT_HFOV_DEG};
use crate::template::Handedness;
use glam::Vec3;
use image::RgbImage;

/// Landmark model input side.
pub const LANDMARK_INPUT: usize = 224;
/// Values in each output of the landmark model: image landmarks `[1, 63]`, presence `[1, 1]`,
/// handedness `[1, 1]`, world landmarks `[1, 63]`.
pub const LANDMARK_OUTPUT_SIZES: [usize; 4] = [LANDMARK_VALUES, 1, 1, LANDMARK_VALUES];

/// The landmark model's outputs read as image hints (issue #11; `fhf hint-probe`), by ONNX tensor
/// name, for [`super::models::OnnxModel::with_named_outputs`]: its own four (landmarks, presence,
/// handedness, world landmarks), then the last 14 × 14 residual sum before the 7 × 7 stage (16 crop
/// pixels a cell; 112 channels in the full model, 64 in lite) and the pooled vector its heads read
/// (1152, lite 672), all in one run.
#[must_use]
pub const fn landmark_hint_outputs(variant: ModelVariant) -> [&'static str; 6] {
    let spatial = match variant {
        ModelVariant::Full => "model_1/model/add_5/add",
        ModelVariant::Lite => "model_1/model/add_6/add",
    };
    ["Identity", "Identity_1", "Identity_2", "Identity_3", spatial, "model_1/model/global_average_pooling2d/Mean"]
}

/// Which MediaPipe model pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelVariant {
    /// The full models (more accurate).
    Full,
    /// The lite models (faster).
    Lite,
}

impl ModelVariant {
    /// `"full"` or `"lite"`: the suffix of the variant's model files (`palm_detection_full.onnx`, …).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Full => "full",
            Self::Lite => "lite",
        }
    }
}

/// Options of the tracker.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackerOptions {
    /// Most hands tracked at once (2).
    pub max_hands: usize,
    /// Palm score threshold (0.5).
    pub min_detection: f32,
    /// Hand presence threshold to keep tracking (0.5).
    pub min_presence: f32,
    /// Detect palms on every frame (photos) instead of tracking (video).
    pub static_mode: bool,
    /// The input is mirrored (a selfie view). MediaPipe's handedness assumes mirrored input; for
    /// raw camera frames (the default) its label is swapped to give the real hand.
    pub mirrored: bool,
    /// The camera of the frames (a field of view or intrinsics relative to the frame size, see
    /// [`CameraModel`]): the metric joints are placed through it. Default: 60° horizontal field
    /// of view, centred principal point.
    pub camera: CameraModel,
    /// While some hand is tracked (and fewer than `max_hands`), look for new palms only on every
    /// n-th frame (1: every frame, MediaPipe's behaviour; 0 counts as 1). With no hand tracked the
    /// palm model runs on every frame.
    pub redetect_every: u32,
    /// Back-off of that search: each palm run that adds no hand doubles the interval, from
    /// `redetect_every` up to `redetect_max` frames; a run that adds a hand, a tracked hand lost, or
    /// [`HandTracker::reset`] starts it at `redetect_every` again. So a second hand that comes into
    /// view is found within `redetect_max` frames, and a one-hand video runs the palm model about
    /// once per `redetect_max` frames instead of once per `redetect_every`. At or below
    /// `redetect_every` (0, the default): no back-off.
    pub redetect_max: u32,
    /// Defer that search past the frame's answer (issue #14: the palm model off the landmark
    /// path): while some hand is tracked, a frame on which a search is due runs only the landmark
    /// model and keeps the frame, and [`HandTracker::search`] then runs the palm model on it (a
    /// worker does so after posting the frame's hands, so that frame's answer does not wait for
    /// the palm model's 2–3 landmark runs). A palm found there is tracked from the next frame on:
    /// a hand coming into view is found one frame later than without. With no hand tracked the
    /// palm model runs in the frame as before (there is no answer to give without it). A search
    /// left pending runs at the start of the next [`HandTracker::process`]. Off by default.
    pub defer_search: bool,
}

impl Default for TrackerOptions {
    fn default() -> Self {
        TrackerOptions {
            max_hands: 2,
            min_detection: 0.5,
            min_presence: 0.5,
            static_mode: false,
            mirrored: false,
            camera: CameraModel::Fov(DEFAULT_HFOV_DEG),
            redetect_every: 1,
            redetect_max: 0,
            defer_search: false,
        }
    }
}

/// One hand in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct HandLandmarks {
    /// 21 image landmarks: x, y in pixels, z relative depth in pixels (MediaPipe's scale).
    pub image_landmarks: [[f32; 3]; 21],
    /// 21 world landmarks in metres around the hand centre, image orientation.
    pub world: [[f32; 3]; 21],
    /// 21 joints in metres in the camera frame (x right, y down, z forward).
    pub joints: [Vec3; 21],
    /// The real hand (see [`TrackerOptions::mirrored`]).
    pub handedness: Handedness,
    /// Confidence of the handedness in [0.5, 1].
    pub handedness_score: f32,
    /// Hand presence score in [0, 1].
    pub score: f32,
    /// The ROI the landmarks were found in.
    pub roi: RotatedRect,
}

/// Time spent in the models during the last frame, milliseconds (for read-outs and benchmarks).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTiming {
    /// Palm model runs.
    pub palm_runs: u32,
    /// Landmark model runs.
    pub landmark_runs: u32,
}

/// Ψ: palm detection + landmarks with tracking across frames.
pub struct HandTracker {
    palm: OnnxModel,
    landmark: OnnxModel,
    anchors: Vec<[f32; 2]>,
    opts: TrackerOptions,
    tracked: Vec<RotatedRect>,
    /// Joints of the hands predicted for the next frame ([`HandTracker::predict`]), used once.
    predicted: Vec<[Vec3; 21]>,
    last: FrameTiming,
    /// Frames since the palm model last ran (for `redetect_every`).
    since_detect: u32,
    /// Frames between palm searches while a hand is tracked now: `redetect_every`, doubled after
    /// each search that found no new hand up to `redetect_max`.
    interval: u32,
    /// A deferred search ([`TrackerOptions::defer_search`]): the frame it runs on, and whether that
    /// frame lost a tracked hand (the next search is then soon whatever this one finds).
    pending: Option<(RgbImage, bool)>,
}

impl HandTracker {
    /// A tracker from the ONNX bytes of a palm and a landmark model. Each model's outputs are
    /// checked at load ([`PALM_OUTPUT_SIZES`], [`LANDMARK_OUTPUT_SIZES`]): another model, or the
    /// two files swapped, is a [`PsiError::Model`] naming the model it was loaded as.
    pub fn from_bytes(palm: &[u8], landmark: &[u8], opts: TrackerOptions) -> Result<Self, PsiError> {
        let palm = Self::load("palm detection", palm, PALM_INPUT, &PALM_OUTPUT_SIZES, ("hand landmark", LANDMARK_OUTPUT_SIZES.len()))?;
        let landmark = Self::load("hand landmark", landmark, LANDMARK_INPUT, &LANDMARK_OUTPUT_SIZES, ("palm detection", PALM_OUTPUT_SIZES.len()))?;
        Ok(HandTracker {
            palm,
            landmark,
            anchors: anchors(),
            opts,
            tracked: Vec::new(),
            predicted: Vec::new(),
            last: FrameTiming::default(),
            since_detect: 0,
            interval: 1,
            pending: None,
        })
    }

    /// One model with its output sizes; a refused file that has the other model's output count
    /// (`other`) is said to be that model (files swapped, or one given twice).
    fn load(name: &'static str, bytes: &[u8], side: usize, sizes: &[usize], other: (&str, usize)) -> Result<OnnxModel, PsiError> {
        OnnxModel::with_output_sizes(name, bytes, side, sizes).map_err(|e| match (e, onnx_io_counts(name, bytes)) {
            (PsiError::Model { name, reason }, Ok((1, n))) if n == other.1 => {
                let reason = reason.trim_end_matches(" (is it another model?)");
                PsiError::Model { name, reason: format!("{reason}: this file looks like the {} model (the two files swapped?)", other.0) }
            }
            (e, _) => e,
        })
    }

    /// Options in force.
    #[must_use]
    pub fn options(&self) -> &TrackerOptions {
        &self.opts
    }

    /// Changes options (tracking state is kept).
    pub fn set_options(&mut self, opts: TrackerOptions) {
        self.opts = opts;
    }

    /// Forgets tracked hands (e.g. after a seek).
    pub fn reset(&mut self) {
        self.tracked.clear();
        self.predicted.clear();
        self.pending = None;
        self.since_detect = 0;
        self.interval = self.opts.redetect_every.max(1);
    }

    /// Where the hands will be in the next frame: per hand its 21 joints (metres, camera frame, as
    /// [`HandLandmarks::joints`]) as a motion model predicts them at that frame's capture time, e.g.
    /// the fitted flow sampled there. Used by the next [`HandTracker::process`] only (in static mode
    /// not at all), projected through the camera at that frame's size: each prediction's ROI
    /// ([`rect_from_landmarks`] of the projected joints) takes the place of the tracked ROI it
    /// overlaps most (bounding-box IoU > 0), and one that overlaps none is added while fewer than
    /// `max_hands` hands are tracked (a hand lost in the last frame, looked for where the motion says
    /// it went before the palm model is asked). A hand with a joint that is not finite or not in
    /// front of the camera is ignored.
    pub fn predict(&mut self, hands: &[[Vec3; 21]]) {
        self.predicted = hands.iter().filter(|j| j.iter().all(|p| p.is_finite() && p.z > 1e-3)).copied().collect();
    }

    /// Model runs of the last frame.
    #[must_use]
    pub fn last_timing(&self) -> FrameTiming {
        self.last
    }

    /// Runs the palm model on the whole image; ROIs for the landmark model, best first.
    pub fn detect_palms(&self, image: &RgbImage) -> Result<Vec<RotatedRect>, PsiError> {
        let (w, h) = image.dimensions();
        let lb = letterbox_rect(w, h);
        let input = crop(image, &lb, PALM_INPUT as u32, Border::Zero);
        let out = self.palm.run(input)?;
        let [raw, logits] = &out[..] else { return Err(output_count("palm detection", out.len(), 2)) };
        let dets = weighted_nms(decode(raw, logits, &self.anchors, self.opts.min_detection)?, 0.3);
        // letterbox-normalised → image-normalised
        let side = lb.w;
        let (ox, oy) = ((side - w as f32) / 2.0, (side - h as f32) / 2.0);
        let to_img = |x: f32, y: f32| [(x * side - ox) / w as f32, (y * side - oy) / h as f32];
        Ok(dets
            .iter()
            .map(|d| {
                let c = to_img(d.cx, d.cy);
                let kp = d.keypoints.map(|k| to_img(k[0], k[1]));
                rect_from_palm(c[0], c[1], d.w * side / w as f32, d.h * side / h as f32, &kp, w, h)
            })
            .collect())
    }

    /// Runs the landmark model in one ROI.
    pub fn landmarks_in(&self, image: &RgbImage, roi: &RotatedRect) -> Result<HandLandmarks, PsiError> {
        let (w, h) = image.dimensions();
        let out = self.landmark.run(crop(image, roi, LANDMARK_INPUT as u32, Border::Replicate))?;
        // OnnxModel checks the sizes on every run; these are checked too, so that no output of
        // another model is indexed unchecked (a panic, in wasm a trap)
        let [image, presence, label, world] = &out[..] else { return Err(output_count("hand landmark", out.len(), 4)) };
        let image_landmarks = project_landmarks(image, roi, LANDMARK_INPUT as f32)?;
        let world = rotate_world(world, roi.rotation)?;
        let (Some(&p_left_label), Some(&score)) = (label.first(), presence.first()) else {
            return Err(PsiError::Inference { name: "hand landmark", reason: "no presence or handedness score".into() });
        };
        // MediaPipe's label is for mirrored input; raw camera frames swap it
        let label_left = p_left_label > 0.5;
        let handedness = if label_left != self.opts.mirrored { Handedness::Right } else { Handedness::Left };
        let k = self.opts.camera.intrinsics(w, h);
        let joints = place_or_fallback(&world, &image_landmarks, &k);
        Ok(HandLandmarks { image_landmarks, world, joints, handedness, handedness_score: p_left_label.max(1.0 - p_left_label), score, roi: *roi })
    }

    /// Processes one frame (tracking across calls unless in static mode).
    pub fn process(&mut self, image: &RgbImage) -> Result<Vec<HandLandmarks>, PsiError> {
        let (w, h) = image.dimensions();
        if w < 8 || h < 8 {
            return Err(PsiError::Input(format!("{w}×{h} is too small an image")));
        }
        if u64::from(w) * u64::from(h) > MAX_FRAME_PIXELS {
            return Err(PsiError::Input(format!("a {w}×{h} frame is too large (at most {MAX_FRAME_PIXELS} pixels): scale it down")));
        }
        let mut timing = FrameTiming::default();
        // a deferred search nobody ran: now, before this frame (its palms tracked from here on)
        if self.pending.is_some() {
            self.search()?;
            timing.palm_runs += 1;
        }
        let mut rois = if self.opts.static_mode { Vec::new() } else { std::mem::take(&mut self.tracked) };
        let predicted = std::mem::take(&mut self.predicted);
        if !self.opts.static_mode && !predicted.is_empty() {
            let k = self.opts.camera.intrinsics(w, h);
            let predicted: Vec<RotatedRect> = predicted
                .iter()
                .map(|j| {
                    rect_from_landmarks(&j.map(|p| {
                        let [x, y] = k.project(p);
                        [x, y, 0.0]
                    }))
                })
                .filter(|r| r.w.is_finite() && r.h.is_finite() && r.w > 1.0 && r.h > 1.0)
                .collect();
            apply_predictions(&mut rois, &predicted, self.opts.max_hands);
        }
        let every = self.opts.redetect_every.max(1);
        // (options changed since: the interval within the new bounds)
        self.interval = self.interval.clamp(every, self.opts.redetect_max.max(every));
        let due = rois.is_empty() || self.since_detect + 1 >= self.interval;
        let detect = rois.len() < self.opts.max_hands && due;
        self.since_detect = if detect { 0 } else { self.since_detect.saturating_add(1) };
        let tracked_before = rois.len();
        let defer = detect && self.opts.defer_search && !self.opts.static_mode && !rois.is_empty();
        if detect && !defer {
            timing.palm_runs += 1;
            let palms = self.detect_palms(image)?;
            self.add_palms(&mut rois, palms, tracked_before);
        }
        let mut hands: Vec<HandLandmarks> = Vec::new();
        for roi in &rois {
            timing.landmark_runs += 1;
            let hand = self.landmarks_in(image, roi)?;
            if hand.score < self.opts.min_presence {
                continue;
            }
            let next = rect_from_landmarks(&hand.image_landmarks);
            // two ROIs that converged on one hand (boxes overlapping, or palms within a fraction of a
            // hand of each other, as the fit's association judges): keep the more confident
            if let Some(i) =
                hands.iter().position(|o| rect_from_landmarks(&o.image_landmarks).bbox_iou(&next) > 0.5 || same_palm(&o.image_landmarks, &hand.image_landmarks))
            {
                if hands[i].score < hand.score {
                    hands[i] = hand;
                }
                continue;
            }
            hands.push(hand);
        }
        if hands.len() < tracked_before {
            self.interval = every; // a tracked hand lost: look for it again soon
        }
        self.tracked = hands.iter().map(|h| rect_from_landmarks(&h.image_landmarks)).collect();
        if defer {
            self.pending = Some((image.clone(), hands.len() < tracked_before));
        }
        self.last = timing;
        Ok(hands)
    }

    /// New palms into the ROIs (at most `max_hands`; one overlapping a ROI, bounding-box IoU > 0.5,
    /// is that hand), and the search's back-off: one that found no new hand waits twice as long for
    /// the next (up to `redetect_max`), one that did starts again at `redetect_every`.
    fn add_palms(&mut self, rois: &mut Vec<RotatedRect>, palms: Vec<RotatedRect>, before: usize) {
        for r in palms {
            if rois.len() >= self.opts.max_hands {
                break;
            }
            if rois.iter().all(|t| t.bbox_iou(&r) <= 0.5) {
                rois.push(r);
            }
        }
        // (process() holds `every` too; search() does not, so it is read here for both)
        let every = self.opts.redetect_every.max(1);
        self.interval = if rois.len() > before { every } else { self.interval.saturating_mul(2).min(self.opts.redetect_max.max(every)) };
    }

    /// Whether a deferred palm search waits for [`HandTracker::search`]
    /// ([`TrackerOptions::defer_search`]).
    #[must_use]
    pub fn search_due(&self) -> bool {
        self.pending.is_some()
    }

    /// Runs a deferred palm search on the frame it was deferred from: palms not overlapping the
    /// hands that frame tracked are tracked from the next frame on. `None` when none was due, else
    /// the number of hands it added.
    pub fn search(&mut self) -> Result<Option<usize>, PsiError> {
        let Some((image, lost)) = self.pending.take() else { return Ok(None) };
        let palms = self.detect_palms(&image)?;
        let mut rois = std::mem::take(&mut self.tracked);
        let before = rois.len();
        self.add_palms(&mut rois, palms, before);
        self.tracked = rois;
        if lost {
            self.interval = self.opts.redetect_every.max(1); // as process() does for a lost hand
        }
        Ok(Some(self.tracked.len() - before))
    }

    /// Processes an RGBA buffer (ImageData, a decoded video frame).
    pub fn process_rgba(&mut self, width: u32, height: u32, rgba: &[u8]) -> Result<Vec<HandLandmarks>, PsiError> {
        self.process(&rgba_to_rgb(width, height, rgba)?)
    }
}

/// The tracked ROIs with the predicted ones ([`HandTracker::predict`]): a prediction replaces the
/// tracked ROI it overlaps most; one overlapping none is added while there is room.
fn apply_predictions(rois: &mut Vec<RotatedRect>, predicted: &[RotatedRect], max_hands: usize) {
    let mut taken = vec![false; rois.len()];
    for p in predicted {
        let best = rois
            .iter()
            .enumerate()
            .filter(|(i, _)| !taken[*i])
            .map(|(i, r)| (i, r.bbox_iou(p)))
            .filter(|(_, iou)| *iou > 0.0)
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match best {
            Some((i, _)) => {
                rois[i] = *p;
                taken[i] = true;
            }
            None if rois.len() < max_hands => {
                rois.push(*p);
                taken.push(true);
            }
            None => {}
        }
    }
}

fn output_count(name: &'static str, got: usize, want: usize) -> PsiError {
    PsiError::Inference { name, reason: format!("{got} outputs, {want} expected") }
}

/// Whether two landmark sets are one hand seen twice: palm centres (wrist and finger bases) within
/// [`crate::association::DUPLICATE`] palm lengths (wrist to middle finger base) in the image. Two
/// ROIs on one small fist can land a third of a hand apart with boxes overlapping less than half.
#[must_use]
pub fn same_palm(a: &[[f32; 3]; 21], b: &[[f32; 3]; 21]) -> bool {
    let centre = |l: &[[f32; 3]; 21]| [0, 5, 9, 13, 17].iter().fold(glam::Vec2::ZERO, |c, &i| c + glam::Vec2::new(l[i][0], l[i][1])) / 5.0;
    let palm = |l: &[[f32; 3]; 21]| glam::Vec2::new(l[9][0] - l[0][0], l[9][1] - l[0][1]).length();
    let size = 0.5 * (palm(a) + palm(b));
    size > 0.0 && (centre(a) - centre(b)).length() < crate::association::DUPLICATE * size
}

/// Largest frame Ψ takes, in pixels (4096 × 4096; a 4K video frame is 8.3 M): the f32 copy of a
/// frame costs 12 bytes a pixel, and in wasm32 an allocation failure is an abort, not an error.
pub const MAX_FRAME_PIXELS: u64 = 4096 * 4096;

/// Validates an RGBA buffer and drops its alpha.
pub fn rgba_to_rgb(width: u32, height: u32, rgba: &[u8]) -> Result<RgbImage, PsiError> {
    // u64: on wasm32 `width × height × 4` in usize overflows for frames of 2³⁰ pixels and more
    let pixels = u64::from(width) * u64::from(height);
    if width == 0 || height == 0 {
        return Err(PsiError::Input(format!("a {width}×{height} frame is empty")));
    }
    if pixels > MAX_FRAME_PIXELS {
        return Err(PsiError::Input(format!("a {width}×{height} frame is too large ({pixels} pixels, at most {MAX_FRAME_PIXELS}): scale it down")));
    }
    let want = pixels * 4;
    if rgba.len() as u64 != want {
        return Err(PsiError::Input(format!("an RGBA buffer of {width}×{height} needs {want} bytes, got {}", rgba.len())));
    }
    let img = image::RgbaImage::from_raw(width, height, rgba.to_vec()).ok_or_else(|| PsiError::Input("bad RGBA buffer".into()))?;
    Ok(image::DynamicImage::ImageRgba8(img).to_rgb8())
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::core_test!(a_hand_seen_twice_is_one_palm_and_two_hands_are_two, {
        // a hand 100 px from wrist to middle finger base
        let hand: [[f32; 3]; 21] = std::array::from_fn(|i| [200.0 + 10.0 * (i % 5) as f32, 300.0 - 100.0 * (i as f32 / 20.0), 0.0]);
        let palm = (glam::Vec2::new(hand[9][0], hand[9][1]) - glam::Vec2::new(hand[0][0], hand[0][1])).length();
        let moved = |dx: f32| hand.map(|p| [p[0] + dx, p[1], p[2]]);
        assert!(same_palm(&hand, &moved(0.33 * palm)), "a third of a palm off: the same hand");
        assert!(!same_palm(&hand, &moved(1.5 * palm)), "a palm and a half off: two hands");
        assert!(!same_palm(&[[0.0; 3]; 21], &[[0.0; 3]; 21]), "degenerate landmarks are not a match");
    });

    // issue #14: a predicted ROI replaces the tracked one it overlaps, one overlapping none is
    // added while there is room, and each tracked ROI is replaced at most once
    crate::core_test!(predictions_replace_the_overlapping_roi_or_stand_for_a_lost_hand, {
        let rect = |cx: f32| RotatedRect { cx, cy: 100.0, w: 50.0, h: 50.0, rotation: 0.0 };
        let mut rois = vec![rect(100.0), rect(400.0)];
        apply_predictions(&mut rois, &[rect(120.0)], 2);
        assert_eq!(rois, vec![rect(120.0), rect(400.0)], "the nearer tracked ROI moved to the prediction");
        let mut rois = vec![rect(100.0)];
        apply_predictions(&mut rois, &[rect(700.0)], 2);
        assert_eq!(rois, vec![rect(100.0), rect(700.0)], "a lost hand's prediction is added");
        let mut rois = vec![rect(100.0)];
        apply_predictions(&mut rois, &[rect(700.0)], 1);
        assert_eq!(rois, vec![rect(100.0)], "no room: max_hands tracked already");
        let mut rois = vec![rect(100.0)];
        apply_predictions(&mut rois, &[rect(110.0), rect(105.0)], 2);
        assert_eq!(rois, vec![rect(110.0), rect(105.0)], "one tracked ROI is replaced once; the second prediction is another hand");
    });

    crate::core_test!(rgba_buffers_of_the_wrong_size_are_errors, {
        assert_eq!(rgba_to_rgb(2, 2, &[7; 16]).unwrap().dimensions(), (2, 2));
        for (w, h, n) in [(2, 2, 15), (2, 2, 12), (0, 4, 0), (4, 0, 0), (0, 0, 0)] {
            assert!(matches!(rgba_to_rgb(w, h, &vec![0; n]), Err(PsiError::Input(_))), "{w}×{h}, {n} bytes");
        }
        // 65536 × 16384 × 4 = 2³² wraps to 0 in wasm32's usize: an empty buffer must not pass
        for (w, h) in [(65_536, 16_384), (u32::MAX, u32::MAX), (4097, 4096)] {
            let e = rgba_to_rgb(w, h, &[]).unwrap_err().to_string();
            assert!(e.contains("too large"), "{w}×{h}: {e}");
        }
    });
}
