//! Palm detection post-processing: SSD anchors, box/keypoint decoding, weighted NMS.
//!
//! MediaPipe's palm model (192 × 192 input) predicts, for each of 2016 anchors (24 × 24 × 2 at
//! stride 8, then 12 × 12 × 6 at stride 16, all of unit size, centred in their cells), a box
//! `(dx, dy, w, h)` and 7 keypoints in input pixels relative to the anchor centre, plus a logit.
//! Scores are `sigmoid(clamp(logit, ±100))`; boxes above the threshold are merged by weighted
//! non-maximum suppression (IoU > 0.3: score-weighted average of boxes and keypoints).

use super::PsiError;

/// Input side of the palm model.
pub const PALM_INPUT: usize = 192;
/// Anchors of the palm model.
pub const NUM_ANCHORS: usize = 2016;
/// Regressors per anchor: 4 box values and 7 keypoints × 2.
pub const NUM_REGRESSORS: usize = 18;
/// Values in each output of the palm model: regressors `[1, 2016, 18]`, logits `[1, 2016, 1]`.
pub const PALM_OUTPUT_SIZES: [usize; 2] = [NUM_ANCHORS * NUM_REGRESSORS, NUM_ANCHORS];

/// A palm: box and keypoints in normalised coordinates of the model input (0..1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PalmDetection {
    /// Palm score in [0, 1].
    pub score: f32,
    /// Box centre x.
    pub cx: f32,
    /// Box centre y.
    pub cy: f32,
    /// Box width.
    pub w: f32,
    /// Box height.
    pub h: f32,
    /// Keypoints: 0 wrist centre, 1 index MCP, 2 middle MCP, 3 ring MCP, 4 pinky MCP, 5–6 thumb.
    pub keypoints: [[f32; 2]; 7],
}

impl PalmDetection {
    fn iou(&self, o: &PalmDetection) -> f32 {
        let ix = ((self.cx + self.w / 2.0).min(o.cx + o.w / 2.0) - (self.cx - self.w / 2.0).max(o.cx - o.w / 2.0)).max(0.0);
        let iy = ((self.cy + self.h / 2.0).min(o.cy + o.h / 2.0) - (self.cy - self.h / 2.0).max(o.cy - o.h / 2.0)).max(0.0);
        let inter = ix * iy;
        let union = self.w * self.h + o.w * o.h - inter;
        if union > 0.0 {
            inter / union
        } else {
            0.0
        }
    }
}

/// Anchor centres (x, y), normalised, in the model's output order.
#[must_use]
pub fn anchors() -> Vec<[f32; 2]> {
    let mut out = Vec::with_capacity(NUM_ANCHORS);
    for (grid, per_cell) in [(24usize, 2usize), (12, 6)] {
        for y in 0..grid {
            for x in 0..grid {
                for _ in 0..per_cell {
                    out.push([(x as f32 + 0.5) / grid as f32, (y as f32 + 0.5) / grid as f32]);
                }
            }
        }
    }
    out
}

/// Decodes raw outputs (`anchors.len() × 18` regressors, `anchors.len()` logits) into the
/// detections scoring at least `threshold`. Outputs of other sizes (another model's) are a
/// [`PsiError::Inference`], not a partial decode.
pub fn decode(raw: &[f32], logits: &[f32], anchors: &[[f32; 2]], threshold: f32) -> Result<Vec<PalmDetection>, PsiError> {
    if raw.len() != anchors.len() * NUM_REGRESSORS || logits.len() != anchors.len() {
        return Err(PsiError::Inference {
            name: "palm detection",
            reason: format!(
                "{} regressors and {} scores for {} anchors, {} and {} expected",
                raw.len(),
                logits.len(),
                anchors.len(),
                anchors.len() * NUM_REGRESSORS,
                anchors.len()
            ),
        });
    }
    let s = PALM_INPUT as f32;
    let mut out = Vec::new();
    for (i, a) in anchors.iter().enumerate() {
        let score = 1.0 / (1.0 + (-logits[i].clamp(-100.0, 100.0)).exp());
        if score < threshold || !score.is_finite() {
            continue;
        }
        let r = &raw[i * NUM_REGRESSORS..(i + 1) * NUM_REGRESSORS];
        let keypoints = std::array::from_fn(|k| [r[4 + 2 * k] / s + a[0], r[5 + 2 * k] / s + a[1]]);
        let d = PalmDetection { score, cx: r[0] / s + a[0], cy: r[1] / s + a[1], w: r[2] / s, h: r[3] / s, keypoints };
        if d.w > 0.0 && d.h > 0.0 && d.cx.is_finite() && d.cy.is_finite() {
            out.push(d);
        }
    }
    Ok(out)
}

/// Weighted non-maximum suppression at IoU `threshold`, best first.
#[must_use]
pub fn weighted_nms(mut dets: Vec<PalmDetection>, threshold: f32) -> Vec<PalmDetection> {
    dets.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut out = Vec::new();
    while !dets.is_empty() {
        let top = dets[0];
        let (cluster, rest): (Vec<_>, Vec<_>) = dets.into_iter().partition(|d| top.iou(d) > threshold);
        dets = rest;
        let total: f32 = cluster.iter().map(|d| d.score).sum();
        let mut m = PalmDetection { score: top.score, cx: 0.0, cy: 0.0, w: 0.0, h: 0.0, keypoints: [[0.0; 2]; 7] };
        for d in &cluster {
            let w = d.score / total;
            m.cx += w * d.cx;
            m.cy += w * d.cy;
            m.w += w * d.w;
            m.h += w * d.h;
            for k in 0..7 {
                m.keypoints[k][0] += w * d.keypoints[k][0];
                m.keypoints[k][1] += w * d.keypoints[k][1];
            }
        }
        out.push(if cluster.is_empty() { top } else { m });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::core_test!(anchor_layout_matches_the_model, {
        let a = anchors();
        assert_eq!(a.len(), NUM_ANCHORS);
        assert_eq!(a[0], [0.5 / 24.0, 0.5 / 24.0]);
        assert_eq!(a[1], a[0]);
        assert_eq!(a[1152], [0.5 / 12.0, 0.5 / 12.0]);
        assert_eq!(a[NUM_ANCHORS - 1], [11.5 / 12.0, 11.5 / 12.0]);
    });

    // issue #16: outputs of another size were decoded as far as they went (a wrong model found
    // no palm, silently); now they are an error naming the sizes
    crate::core_test!(outputs_of_the_wrong_size_are_an_error, {
        let a = anchors();
        let (raw, logits) = (vec![0.0; NUM_ANCHORS * NUM_REGRESSORS], vec![10.0; NUM_ANCHORS]);
        assert_eq!(decode(&raw, &logits, &a, 0.5).unwrap().len(), 0, "zero-size boxes are dropped");
        for (r, l) in [(18, NUM_ANCHORS), (raw.len(), NUM_ANCHORS - 1), (raw.len() + 18, NUM_ANCHORS + 1), (0, 0)] {
            let e = decode(&raw.iter().copied().cycle().take(r).collect::<Vec<_>>(), &logits.iter().copied().cycle().take(l).collect::<Vec<_>>(), &a, 0.5);
            assert!(matches!(&e, Err(PsiError::Inference { name: "palm detection", .. })), "{r}, {l}: {e:?}");
        }
    });

    crate::core_test!(nms_merges_overlaps_by_score, {
        let mk = |score, cx| PalmDetection { score, cx, cy: 0.5, w: 0.2, h: 0.2, keypoints: [[cx, 0.5]; 7] };
        let out = weighted_nms(vec![mk(0.6, 0.52), mk(0.9, 0.5), mk(0.7, 0.1)], 0.3);
        assert_eq!(out.len(), 2);
        assert_eq!(out[0].score, 0.9);
        assert!((out[0].cx - (0.9 * 0.5 + 0.6 * 0.52) / 1.5).abs() < 1e-6);
        assert_eq!(out[1].cx, 0.1);
    });
}
