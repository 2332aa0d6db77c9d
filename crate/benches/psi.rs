//! Ψ benchmark (tract, native): median per-model time and per-frame time of detection frames
//! (palm + landmarks) and tracking frames (landmarks on a tracked ROI), on a real photo.
//! Prints one JSON object; `bash bench/run.sh` puts it beside the wasm, onnxruntime and
//! onnxruntime-web numbers in BENCHMARKS.md. Run: `cargo bench --bench psi`.

use fourier_hand_flow::psi::models::OnnxModel;
use fourier_hand_flow::psi::{HandTracker, TrackerOptions};
use std::path::Path;

mod common;
use common::{median_ms, runs};

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let runs = runs();
    let read = |n: &str| std::fs::read(root.join("models/psi").join(n)).unwrap();
    let mut out = serde_json::Map::new();
    for (name, side, outputs) in
        [("palm_detection_full", 192, 2), ("palm_detection_lite", 192, 2), ("hand_landmark_full", 224, 4), ("hand_landmark_lite", 224, 4)]
    {
        let m = OnnxModel::from_bytes("bench", &read(&format!("{name}.onnx")), side, outputs).unwrap();
        let input = vec![0.5f32; side * side * 3];
        out.insert(format!("model/{name}"), median_ms(runs, || drop(m.run(input.clone()).unwrap())).into());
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
    }
    println!("{}", serde_json::Value::Object(out));
}
