//! `fhf hint-probe`: do the landmark model's own features say where Ψ is wrong? The first question
//! of issue #11's image hints, asked before any network is given them.
//!
//! Synthetic sequences (the seeds of `fhf psi-noise`) are rendered and Ψ tracks them (palm and
//! landmark models, as `psi-noise` runs them). For every frame where it found the hand, the landmark
//! model runs once more on the same ROI crop, its plan built with two more outputs read in the same
//! run ([`OnnxModel::with_named_outputs`], no second model and no change to the ONNX file): the last
//! 14 × 14 residual feature map (sampled bilinearly at each landmark's position in the crop, one
//! vector per joint: a pixel-aligned feature) and the globally pooled vector its heads read. One
//! record per detected frame goes to `OUT/probe.f32` (little-endian f32, layout in
//! `OUT/probe.json`): Ψ's root-relative joints (joint 9, as `fhf eval`), its error against the truth,
//! its presence and handedness scores, the model's own landmark outputs in the crop's frame, the
//! per-joint features and the pooled vector.
//! `models/joint_flow/hint_probe.py` fits linear probes on them (held-out sequences) and says how
//! much of Ψ's error each input predicts. With `--windows HOP` the same run also writes joint flow
//! training windows of Ψ's observations (`OUT/windows`, the `fhf dataset` format and an index of
//! each window's sequence and first frame), so that `models/joint_flow/hint_train.py` can train
//! the network with and without the features on Ψ's own errors.
use crate::args::Model;
use crate::files::AnyResult;
use fourier_hand_flow::dataset::{make_sequence, WindowWriter};
use fourier_hand_flow::joints_json::{HandObservation, JointSequence};
use fourier_hand_flow::psi::models::OnnxModel;
use fourier_hand_flow::psi::roi::{crop, Border};
use fourier_hand_flow::psi::tracker::{landmark_hint_outputs, LANDMARK_INPUT};
use fourier_hand_flow::psi::{HandTracker, TrackerOptions};
use fourier_hand_flow::FitOptions;
use std::io::Write as _;
use std::path::Path;

/// The outputs the probe reads (`landmark_hint_outputs`), the feature map replaced by `feature`.
fn output_names(model: Model, feature: Option<&str>) -> Vec<String> {
    let mut names: Vec<String> = landmark_hint_outputs(model.variant()).map(str::to_string).into();
    if let Some(f) = feature {
        names[4] = f.to_string();
    }
    names
}

/// Bilinear sample of an NCHW `[1, c, h, w]` map at crop pixel (`x`, `y`) of a `side`-pixel crop
/// (cell centres at (i + 0.5) · side / w; outside the map the edge is held).
fn sample(map: &[f32], (c, h, w): (usize, usize, usize), side: f32, x: f32, y: f32) -> Vec<f32> {
    let u = (x * w as f32 / side - 0.5).clamp(0.0, (w - 1) as f32);
    let v = (y * h as f32 / side - 0.5).clamp(0.0, (h - 1) as f32);
    let (u0, v0) = (u.floor() as usize, v.floor() as usize);
    let (u1, v1) = ((u0 + 1).min(w - 1), (v0 + 1).min(h - 1));
    let (fu, fv) = (u - u0 as f32, v - v0 as f32);
    (0..c)
        .map(|k| {
            let at = |yy: usize, xx: usize| map[(k * h + yy) * w + xx];
            (1.0 - fv) * ((1.0 - fu) * at(v0, u0) + fu * at(v0, u1)) + fv * ((1.0 - fu) * at(v1, u0) + fu * at(v1, u1))
        })
        .collect()
}

/// What `fhf hint-probe` renders and writes besides the probe records.
pub struct ProbeOptions {
    /// Sequences rendered, seeds `first_seed..first_seed + sequences`.
    pub sequences: u64,
    /// Frames per sequence (30 fps).
    pub frames: usize,
    /// Seed of the first sequence.
    pub first_seed: u64,
    /// Also write joint flow training windows of Ψ's observations to `OUT/windows` (the
    /// `fhf dataset` format, and `index.f32`: per window its sequence and first frame), starting
    /// every `hop` frames; 0: none.
    pub hop: usize,
}

/// Runs the probe (`o.sequences` of `o.frames` at 30 fps); writes `out/probe.f32` and `out/probe.json`.
pub fn hint_probe(models: &Path, model: Model, feature: Option<&str>, o: &ProbeOptions, out: &Path) -> AnyResult<()> {
    let (palm, lm) = crate::track::model_bytes(models, model)?;
    let mut tracker = HandTracker::from_bytes(&palm, &lm, TrackerOptions::default())?;
    let names = output_names(model, feature);
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let probe = OnnxModel::with_named_outputs("hand landmark (probe)", &lm, LANDMARK_INPUT, &refs)?;
    let shapes = probe.output_shapes();
    let (fc, fh, fw) = match shapes[4][..] {
        [1, c, h, w] => (c, h, w),
        ref s => return Err(format!("the feature output {} has shape {s:?}, [1, C, H, W] expected", names[4]).into()),
    };
    let pooled: usize = shapes[5].iter().product();
    if pooled == 0 {
        return Err(format!("the pooled output {} has no concrete shape", names[5]).into());
    }
    std::fs::create_dir_all(out)?;
    let mut file = std::io::BufWriter::new(std::fs::File::create(out.join("probe.f32"))?);
    let fit = FitOptions::default();
    let mut windows = (o.hop > 0).then(|| WindowWriter::create(&out.join("windows"))).transpose()?;
    let mut index: Vec<f32> = Vec::new();
    let side = LANDMARK_INPUT as f32;
    let (mut records, mut rendered, mut max_dev) = (0usize, 0usize, 0f32);
    let t0 = std::time::Instant::now();
    for s in 0..o.sequences {
        let seq = make_sequence(o.first_seed + s, o.frames, 30.0, 0.0);
        tracker.reset();
        let (hand, truth) = &seq.truth()[0];
        let mut observed = Vec::with_capacity(o.frames);
        for (f, t) in truth.iter().enumerate() {
            let img = seq.render(f);
            rendered += 1;
            let hands = tracker.process(&img)?;
            let Some(h) = fourier_hand_flow::dataset::nearest_hand(&hands, t) else {
                observed.push(Vec::new());
                continue;
            };
            observed.push(vec![HandObservation { handedness: *hand, score: h.score.clamp(0.0, 1.0), joints: h.joints }]);
            let outs = probe.run(crop(&img, &h.roi, LANDMARK_INPUT as u32, Border::Replicate))?;
            // the probe's plan is the tracker's with two more outputs: its heads must agree
            max_dev = max_dev.max((outs[1][0] - h.score).abs());
            let mut rec: Vec<f32> = vec![s as f32, f as f32, h.score, h.handedness_score];
            for j in 0..21 {
                rec.extend((h.joints[j] - h.joints[9]).to_array());
            }
            for j in 0..21 {
                rec.extend(((h.joints[j] - h.joints[9]) - (t[j] - t[9])).to_array());
            }
            // the model's own outputs in its crop's frame (the ROI's rotation and scale taken out):
            // what a probe of the joints alone may also use
            rec.extend(&outs[0]);
            rec.extend(&outs[3]);
            for j in 0..21 {
                rec.extend(sample(&outs[4], (fc, fh, fw), side, outs[0][3 * j], outs[0][3 * j + 1]));
            }
            rec.extend(&outs[5]);
            for x in rec {
                file.write_all(&x.to_le_bytes())?;
            }
            records += 1;
        }
        if let Some(w) = windows.as_mut() {
            let obs = JointSequence { fps: seq.fps, frames: observed };
            for (_, start) in w.add(&obs, &seq.truth(), &fit, o.hop)? {
                index.extend([s as f32, start as f32]);
            }
        }
        eprint!("\rsequence {}/{}: {records} records", s + 1, o.sequences);
    }
    eprintln!();
    file.flush()?;
    if let Some(w) = windows {
        let dir = out.join("windows");
        let n = w.finish()?;
        crate::files::write(&dir.join("index.f32"), &index.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>())?;
        let meta = serde_json::json!({
            "count": n, "T": fit.window, "J": 21, "harmonics": fit.harmonics, "stride": fit.stride, "hop": o.hop,
            "seed_base": o.first_seed, "sequences": o.sequences, "frames": o.frames, "fps": 30,
            "observations": "Ψ itself (palm and landmark models in tract) on the rendered frames, the detection nearest the hand, its presence score as weight",
            "index": "index.f32: N × 2 (sequence index from seed_base, first frame); sample k is frame first + k · stride",
            "made_by": "fhf hint-probe --windows",
        });
        crate::files::write(&dir.join(fourier_hand_flow::dataset::META_FILE), (serde_json::to_string_pretty(&meta)? + "\n").as_bytes())?;
        eprintln!("{n} windows → {}", dir.display());
    }
    let meta = serde_json::json!({
        "what": "fhf hint-probe: one record per frame where Ψ found the rendered hand",
        "model": model.variant().name(),
        "first_seed": o.first_seed,
        "sequences": o.sequences,
        "frames_per_sequence": o.frames,
        "rendered_frames": rendered,
        "records": records,
        "feature_output": names[4],
        "feature_shape": [fc, fh, fw],
        "pooled_output": names[5],
        "pooled": pooled,
        "max_presence_deviation_from_tracker": max_dev,
        "seconds": t0.elapsed().as_secs_f64(),
        "layout": [
            ["sequence", 1], ["frame", 1], ["presence", 1], ["handedness_score", 1],
            ["joints_rel_m", 63], ["error_rel_m", 63], ["landmarks_crop_px", 63], ["world_crop_m", 63],
            ["feature_at_joint", 21 * fc], ["pooled", pooled]
        ],
    });
    std::fs::write(out.join("probe.json"), serde_json::to_string_pretty(&meta)? + "\n")?;
    eprintln!("{records} records of {rendered} rendered frames → {}", out.display());
    Ok(())
}
