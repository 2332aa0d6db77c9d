//! Ψ benchmark (tract, native): median per-model time and per-frame time of detection frames
//! (palm + landmarks) and tracking frames (landmarks on a tracked ROI), on a real photo, a
//! tracking frame's crop alone (`frame/crop`), and each landmark model with its image-hint outputs
//! read in the same run against its plain plan, interleaved run by run (`hints/…`).
//! Prints one JSON object; `bash bench/run.sh` puts it beside the wasm, onnxruntime and
//! onnxruntime-web numbers in BENCHMARKS.md. Run: `cargo bench --bench psi`.
//! With `FHF_PROFILE=LABEL=DIR,…` it prints instead, per labelled model directory (default
//! shipped = models/psi), the per-node profile (`OnnxModel::profile`, `FHF_BENCH_RUNS` runs) and a
//! plain median run of each model, the directories interleaved run by run:
//! `bash bench/profile.sh` puts it beside the wasm profile in bench/PROFILE.md.

use fourier_hand_flow::psi::models::OnnxModel;
use fourier_hand_flow::psi::roi::{crop, rect_from_landmarks, Border};
use fourier_hand_flow::psi::tracker::landmark_hint_outputs;
use fourier_hand_flow::psi::{HandTracker, ModelVariant, TrackerOptions};
use std::path::Path;
use std::time::Instant;

mod common;
use common::{median_ms, runs};

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let runs = runs();
    let read = |n: &str| std::fs::read(root.join("models/psi").join(n)).unwrap();
    let mut out = serde_json::Map::new();
    let models = [("palm_detection_full", 192, 2), ("palm_detection_lite", 192, 2), ("hand_landmark_full", 224, 4), ("hand_landmark_lite", 224, 4)];
    if let Some(dirs) = std::env::var_os("FHF_PROFILE") {
        // LABEL=DIR,LABEL=DIR…: the directories run interleaved, run by run, so that a machine
        // whose speed drifts biases none of them
        let dirs: Vec<(String, std::path::PathBuf)> = dirs
            .to_string_lossy()
            .split(',')
            .filter(|d| !d.is_empty())
            .map(|d| d.split_once('=').map_or(("shipped".to_string(), d.into()), |(l, p)| (l.to_string(), p.into())))
            .collect();
        let dirs = if dirs.is_empty() { vec![("shipped".to_string(), root.join("models/psi"))] } else { dirs };
        let start = Instant::now();
        let now = || start.elapsed().as_secs_f64() * 1e3;
        let mut by_dir: Vec<serde_json::Map<String, serde_json::Value>> = vec![serde_json::Map::new(); dirs.len()];
        for (name, side, outputs) in models {
            let ms: Vec<OnnxModel> = dirs
                .iter()
                .map(|(_, d)| OnnxModel::from_bytes("bench", &std::fs::read(d.join(format!("{name}.onnx"))).unwrap(), side, outputs).unwrap())
                .collect();
            let mut nodes: Vec<_> = ms.iter().map(|m| m.profile(1, now).unwrap()).collect();
            for _ in 1..runs {
                for (m, acc) in ms.iter().zip(&mut nodes) {
                    for (a, n) in acc.iter_mut().zip(m.profile(1, now).unwrap()) {
                        a.ms += n.ms;
                    }
                }
            }
            let input = vec![0.5f32; side * side * 3];
            let mut times = vec![Vec::new(); ms.len()];
            for _ in 0..runs.max(1) {
                for (m, t) in ms.iter().zip(&mut times) {
                    let t0 = Instant::now();
                    drop(m.run(input.clone()).unwrap());
                    t.push(t0.elapsed().as_secs_f64() * 1e3);
                }
            }
            for (k, (mut list, mut t)) in nodes.into_iter().zip(times).enumerate() {
                list.iter_mut().for_each(|n| n.ms /= runs as f64);
                t.sort_by(f64::total_cmp);
                by_dir[k].insert(name.to_string(), serde_json::json!({ "nodes": list, "tract_ms": t[t.len() / 2] }));
            }
        }
        for ((label, _), m) in dirs.iter().zip(by_dir) {
            out.insert(label.clone(), m.into());
        }
        println!("{}", serde_json::Value::Object(out));
        return;
    }
    for (name, side, outputs) in models {
        let m = OnnxModel::from_bytes("bench", &read(&format!("{name}.onnx")), side, outputs).unwrap();
        let input = vec![0.5f32; side * side * 3];
        out.insert(format!("model/{name}"), median_ms(runs, || drop(m.run(input.clone()).unwrap())).into());
    }
    // issue #11's image hints: the landmark model with its feature map and pooled vector read in the
    // same run (`landmark_hint_outputs`), interleaved run by run with the plain plan
    for (v, variant) in [("full", ModelVariant::Full), ("lite", ModelVariant::Lite)] {
        let bytes = read(&format!("hand_landmark_{v}.onnx"));
        let plain = OnnxModel::from_bytes("bench", &bytes, 224, 4).unwrap();
        let hints = OnnxModel::with_named_outputs("bench", &bytes, 224, &landmark_hint_outputs(variant)).unwrap();
        let input = vec![0.5f32; 224 * 224 * 3];
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for k in 0..=runs {
            for (m, t) in [(&plain, &mut a), (&hints, &mut b)] {
                let t0 = Instant::now();
                drop(m.run(input.clone()).unwrap());
                if k > 0 {
                    t.push(t0.elapsed().as_secs_f64() * 1e3); // the first run of each is a warm-up
                }
            }
        }
        let median = |t: &mut Vec<f64>| {
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        };
        let (pa, pb) = (median(&mut a), median(&mut b));
        out.insert(format!("hints/hand_landmark_{v}"), serde_json::json!({ "plain_ms": pa, "with_hints_ms": pb, "ratio": pb / pa }));
    }
    let img = image::open(root.join("tests/data/photos/halfcurl.jpg")).unwrap().to_rgb8();
    for v in ["full", "lite"] {
        let palm = read(&format!("palm_detection_{v}.onnx"));
        let lm = read(&format!("hand_landmark_{v}.onnx"));
        let mut det = HandTracker::from_bytes(&palm, &lm, TrackerOptions { static_mode: true, ..TrackerOptions::default() }).unwrap();
        out.insert(format!("frame/detect_{v}"), median_ms(runs, || drop(det.process(&img).unwrap())).into());
        // one hand tracked with max_hands = 1: no palm detection once it is found
        let mut tr = HandTracker::from_bytes(&palm, &lm, TrackerOptions { max_hands: 1, ..TrackerOptions::default() }).unwrap();
        assert_eq!(tr.process(&img).unwrap().len(), 1);
        out.insert(format!("frame/track_{v}"), median_ms(runs, || assert_eq!(tr.process(&img).unwrap().len(), 1)).into());
        if v == "lite" {
            // the tracking frame's crop alone (the rotated 224² warp of the 8-bit frame into the f32
            // tensor), on the ROI the next frame would use: most of what a tracking frame spends
            // besides the landmark model
            let rect = rect_from_landmarks(&tr.process(&img).unwrap()[0].image_landmarks);
            out.insert("frame/crop".into(), median_ms(runs, || drop(crop(&img, &rect, 224, Border::Replicate))).into());
        }
    }
    println!("{}", serde_json::Value::Object(out));
}
