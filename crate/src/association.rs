//! Which per-frame observations are one hand: association by spatial continuity, not by label.
//!
//! Ψ's handedness label is not stable on real pixels (the full landmark model labels the same
//! hand the other side on up to a third of a clip's frames) and a tracker may report one hand
//! twice (a second ROI a fraction of a hand off the first). Grouping observations by label turns
//! both into a second, ghost track. Instead, frame by frame, each observation joins the live
//! tracklet whose last observation is nearest ([`separation`], in hand sizes in the image, with a
//! small penalty for a different label), within a gate that grows with the time since it was
//! last seen (an observation labelled the other side only within a fixed, smaller gate); an
//! observation within [`DUPLICATE`] hand sizes of one already taken in the same frame is the same
//! hand seen twice and is dropped; the rest start tracklets. A tracklet ends after a gap longer
//! than the fit's `max_gap`.
//!
//! Each tracklet's side is the score-weighted vote of its labels; tracklets are then merged into
//! as few tracks as possible: one joins an earlier track of its side that has ended before it
//! begins, so a second track exists only where two hands are seen at once. Two hands seen at once
//! that both vote for one side: the later one takes the other side.

use crate::joints_json::{HandObservation, JointSequence};
use crate::template::Handedness;
use glam::{Vec2, Vec3};

/// An observation this close to one already taken in its frame (in hand sizes) is a duplicate.
pub const DUPLICATE: f32 = 0.6;
/// A live tracklet takes an observation up to this many hand sizes from its last one…
const GATE: f32 = 1.5;
/// …plus this many hand sizes per second since it was last seen (a fast hand, 2 m/s at 0.5 m,
/// moves about 22 palm lengths a second in the image).
const GATE_PER_SECOND: f32 = 25.0;
/// Extra cost (hand sizes) of joining a tracklet whose side differs from the label.
const LABEL_PENALTY: f32 = 0.3;
/// A tracklet takes an observation labelled the other side only this close to its last one
/// (hand sizes; no growth with the time since): a flipped label is the same hand where it was,
/// while the other hand reappearing after a gap can be anywhere inside the growing gate (the
/// synthetic test set had a hand swap this way: after both hands' dropouts, the live left
/// tracklet took the right hand two hand sizes away, the left hand then became "right").
const FLIP_GATE: f32 = GATE;
/// …and only this close when the tracklet's labels agree (at least [`CONFIDENT_AFTER`] of them,
/// at most [`CONFIDENT_MINORITY`] of the vote for the other side): such a tracker rarely flips,
/// so a differently labelled hand nearby is more likely the other hand.
const CONFIDENT_FLIP_GATE: f32 = DUPLICATE;
const CONFIDENT_AFTER: usize = 5;
const CONFIDENT_MINORITY: f32 = 0.1;

/// One hand over the clip: its side and its runs of frames (each run one tracklet, in time order,
/// frames increasing within and across runs).
pub struct AssociatedHand<'a> {
    /// The side the observations voted for.
    pub handedness: Handedness,
    /// Runs of (frame index, observation).
    pub runs: Vec<Vec<(usize, &'a HandObservation)>>,
}

fn palm_centre(j: &[Vec3; 21]) -> Vec3 {
    (j[0] + j[5] + j[9] + j[13] + j[17]) / 5.0
}

fn palm_size(j: &[Vec3; 21]) -> f32 {
    (j[9] - j[0]).length()
}

/// How far apart two observations are, in hand sizes: in the image (angles from the camera;
/// Ψ's depth is its noisiest axis) when both lie in front of the camera, else in 3D.
#[must_use]
pub fn separation(a: &HandObservation, b: &HandObservation) -> f32 {
    let (ca, cb) = (palm_centre(&a.joints), palm_centre(&b.joints));
    let (sa, sb) = (palm_size(&a.joints).max(1e-4), palm_size(&b.joints).max(1e-4));
    let d = if ca.z > 1e-2 && cb.z > 1e-2 {
        let (pa, pb) = (Vec2::new(ca.x, ca.y) / ca.z, Vec2::new(cb.x, cb.y) / cb.z);
        (pa - pb).length() / (0.5 * (sa / ca.z + sb / cb.z))
    } else {
        (ca - cb).length() / (0.5 * (sa + sb))
    };
    if d.is_finite() {
        d
    } else {
        f32::INFINITY
    }
}

struct Tracklet<'a> {
    obs: Vec<(usize, &'a HandObservation)>,
    votes: [f32; 2],
}

impl Tracklet<'_> {
    fn side(&self) -> Handedness {
        if self.votes[0] > self.votes[1] {
            Handedness::Left
        } else {
            Handedness::Right
        }
    }
    /// How far from its last observation this tracklet takes one labelled the other side.
    fn flip_gate(&self) -> f32 {
        let total = self.votes[0] + self.votes[1];
        if self.obs.len() >= CONFIDENT_AFTER && self.votes[0].min(self.votes[1]) <= CONFIDENT_MINORITY * total {
            CONFIDENT_FLIP_GATE
        } else {
            FLIP_GATE
        }
    }
    fn last(&self) -> (usize, &HandObservation) {
        *self.obs.last().expect("a tracklet has an observation")
    }
}

fn side_index(h: Handedness) -> usize {
    usize::from(h == Handedness::Right)
}

/// Associates the observations of `seq` with a score of at least `min_score` to hands. Returns
/// the hands and the most observations any tracklet has (for the fit's too-few-frames error).
#[must_use]
pub fn associate(seq: &JointSequence, min_score: f32, max_gap_frames: f64) -> (Vec<AssociatedHand<'_>>, usize) {
    let mut done: Vec<Tracklet<'_>> = Vec::new();
    let mut live: Vec<Tracklet<'_>> = Vec::new();
    for (f, hands) in seq.frames.iter().enumerate() {
        // tracklets past the gap end
        let (keep, ended): (Vec<_>, Vec<_>) = live.into_iter().partition(|t| (f - t.last().0) as f64 <= max_gap_frames);
        live = keep;
        done.extend(ended);
        let obs: Vec<&HandObservation> = hands.iter().filter(|h| h.score >= min_score && h.joints.iter().all(|j| j.is_finite())).collect();
        // every (tracklet, observation) pair inside the gate, cheapest first
        let mut pairs: Vec<(f32, usize, usize)> = Vec::new();
        for (ti, t) in live.iter().enumerate() {
            let (lf, last) = t.last();
            let gate = GATE + GATE_PER_SECOND * ((f - lf) as f64 / seq.fps) as f32;
            for (oi, o) in obs.iter().enumerate() {
                let d = separation(last, o);
                let flipped = o.handedness != t.side();
                if d <= gate && (!flipped || d <= t.flip_gate()) {
                    let penalty = if flipped { LABEL_PENALTY } else { 0.0 };
                    pairs.push((d + penalty, ti, oi));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut taken_t = vec![false; live.len()];
        let mut taken: Vec<Option<usize>> = vec![None; obs.len()];
        for &(_, ti, oi) in &pairs {
            if !taken_t[ti] && taken[oi].is_none() {
                taken_t[ti] = true;
                taken[oi] = Some(ti);
            }
        }
        // the rest, most confident first: a duplicate of a taken observation, or a new tracklet
        let mut accepted: Vec<&HandObservation> = taken.iter().zip(&obs).filter(|(t, _)| t.is_some()).map(|(_, o)| *o).collect();
        let mut rest: Vec<usize> = (0..obs.len()).filter(|&i| taken[i].is_none()).collect();
        rest.sort_by(|&a, &b| obs[b].score.total_cmp(&obs[a].score));
        let mut new = Vec::new();
        for oi in rest {
            if accepted.iter().any(|a| separation(a, obs[oi]) < DUPLICATE) {
                continue;
            }
            accepted.push(obs[oi]);
            new.push(oi);
        }
        for (oi, t) in taken.iter().enumerate() {
            if let Some(ti) = *t {
                let o = obs[oi];
                live[ti].obs.push((f, o));
                live[ti].votes[side_index(o.handedness)] += o.score.max(1e-3);
            }
        }
        for oi in new {
            let o = obs[oi];
            let mut votes = [0.0; 2];
            votes[side_index(o.handedness)] = o.score.max(1e-3);
            live.push(Tracklet { obs: vec![(f, o)], votes });
        }
    }
    done.extend(live);
    let most = done.iter().map(|t| t.obs.len()).max().unwrap_or(0);
    // merge: in order of first frame, into the earliest-ended track of the voted side that has
    // ended before the tracklet begins
    done.retain(|t| t.obs.len() >= 2);
    done.sort_by_key(|t| t.obs[0].0);
    let mut hands: Vec<AssociatedHand<'_>> = Vec::new();
    for t in done {
        let first = t.obs[0].0;
        let free = |h: &AssociatedHand<'_>| h.runs.last().and_then(|r| r.last()).is_none_or(|&(lf, _)| lf < first);
        let mut side = t.side();
        let same_busy = hands.iter().any(|h| h.handedness == side && !free(h));
        let other = if side == Handedness::Left { Handedness::Right } else { Handedness::Left };
        if same_busy && !hands.iter().any(|h| h.handedness == other && !free(h)) {
            // two hands at once that both voted `side`: the later one is the other hand
            side = other;
        }
        match hands.iter_mut().find(|h| h.handedness == side && free(h)) {
            Some(h) => h.runs.push(t.obs),
            None => hands.push(AssociatedHand { handedness: side, runs: vec![t.obs] }),
        }
    }
    hands.sort_by_key(|h| (side_index(h.handedness), h.runs[0][0].0));
    (hands, most)
}
