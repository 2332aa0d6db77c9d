//! Ψ against its references: model outputs against onnxruntime (1e-3), the full image path
//! against mediapipe 0.10.21's legacy hands solution (2 px), and typed errors.
//! References are made by tests/golden/make_goldens.sh.

use fourier_hand_flow::psi::models::OnnxModel;
use fourier_hand_flow::psi::{HandTracker, PsiError, TrackerOptions};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn model(name: &str) -> Vec<u8> {
    std::fs::read(root().join("models/psi").join(format!("{name}.onnx"))).unwrap()
}

fn golden() -> Value {
    serde_json::from_str(&std::fs::read_to_string(root().join("tests/data/psi_golden.json")).unwrap()).unwrap()
}

fn png_tensor(rel: &str) -> Vec<f32> {
    let img = image::open(root().join("tests/data").join(rel)).unwrap().to_rgb8();
    img.as_raw().iter().map(|&b| f32::from(b) / 255.0).collect()
}

fn floats(v: &Value) -> Vec<f32> {
    v.as_array().unwrap().iter().flat_map(|x| match x.as_array() {
        Some(a) => a.iter().map(|y| y.as_f64().unwrap() as f32).collect::<Vec<_>>(),
        None => vec![x.as_f64().unwrap() as f32],
    }).collect()
}

fn worst(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs() / 1f32.max(y.abs())).fold(0.0, f32::max)
}

#[test]
fn model_outputs_match_onnxruntime() {
    let g = golden();
    for name in ["palm_detection_full", "palm_detection_lite", "hand_landmark_full", "hand_landmark_lite"] {
        let palm = name.starts_with("palm");
        let m = OnnxModel::from_bytes("test", &model(name), if palm { 192 } else { 224 }, if palm { 2 } else { 4 }).unwrap();
        for case in g["models"][name].as_array().unwrap() {
            let out = m.run(png_tensor(case["input"].as_str().unwrap())).unwrap();
            let err = if palm {
                let e_scores = worst(&out[1], &floats(&case["scores"]));
                let top: Vec<usize> = case["top"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as usize).collect();
                let boxes: Vec<f32> = top.iter().flat_map(|&i| out[0][i * 18..(i + 1) * 18].to_vec()).collect();
                e_scores.max(worst(&boxes, &floats(&case["top_boxes"])))
            } else {
                [worst(&out[0], &floats(&case["landmarks"])), (out[1][0] - case["presence"].as_f64().unwrap() as f32).abs(),
                 (out[2][0] - case["handedness"].as_f64().unwrap() as f32).abs(), worst(&out[3], &floats(&case["world"]))]
                    .into_iter().fold(0.0, f32::max)
            };
            println!("{name} {}: max relative difference to onnxruntime {err:.2e}", case["input"]);
            assert!(err <= 1e-3, "{name} {}: {err}", case["input"]);
        }
    }
}

#[test]
fn photos_match_mediapipe_within_2px() {
    let g = golden();
    let mut failures = Vec::new();
    for (key, want) in g["pipeline"].as_object().unwrap() {
        let (photo, variant) = key.split_once('/').unwrap();
        let mut t = HandTracker::from_bytes(
            &model(&format!("palm_detection_{variant}")),
            &model(&format!("hand_landmark_{variant}")),
            TrackerOptions { static_mode: true, ..TrackerOptions::default() },
        )
        .unwrap();
        let img = image::open(root().join("tests/data/photos").join(format!("{photo}.jpg"))).unwrap().to_rgb8();
        let got = t.process(&img).unwrap();
        let want = want["hands"].as_array().unwrap();
        assert_eq!(got.len(), want.len(), "{key}: hand count");
        for w in want {
            let wl = floats(&w["image_landmarks"]);
            let h = got.iter().min_by(|a, b| {
                let d = |h: &fourier_hand_flow::psi::HandLandmarks| (h.image_landmarks[0][0] - wl[0]).hypot(h.image_landmarks[0][1] - wl[1]);
                d(a).total_cmp(&d(b))
            }).unwrap();
            let err = (0..21).map(|i| (h.image_landmarks[i][0] - wl[3 * i]).hypot(h.image_landmarks[i][1] - wl[3 * i + 1])).fold(0.0, f32::max);
            // MediaPipe labels for mirrored input; the tracker reports the real hand of a raw photo
            let label_right = w["label"] == "Right";
            let ours_right = h.handedness == fourier_hand_flow::Handedness::Right;
            let mean = (0..21).map(|i| (h.image_landmarks[i][0] - wl[3 * i]).hypot(h.image_landmarks[i][1] - wl[3 * i + 1])).sum::<f32>() / 21.0;
            println!("{key}: landmark distance to mediapipe max {err:.2} px, mean {mean:.2} px; handedness {} (mediapipe label {})", h.handedness.as_str(), w["label"]);
            if err > 2.0 {
                failures.push(format!("{key}: {err:.2} px"));
            }
            assert_ne!(label_right, ours_right, "{key}: handedness convention");
            assert!(h.joints.iter().all(|p| p.z > 0.05 && p.z < 3.0), "{key}: joints in front of the camera");
        }
    }
    assert!(failures.is_empty(), "beyond 2 px: {failures:?}");
}

#[test]
fn no_hand_is_empty_and_bad_input_is_typed() {
    let mut t = HandTracker::from_bytes(&model("palm_detection_lite"), &model("hand_landmark_lite"), TrackerOptions::default()).unwrap();
    let blank = image::RgbImage::from_fn(320, 240, |x, y| image::Rgb([(x % 256) as u8, (y % 256) as u8, 128]));
    assert!(t.process(&blank).unwrap().is_empty());
    assert!(matches!(t.process_rgba(10, 10, &[0u8; 399]), Err(PsiError::Input(_))));
    let bytes = model("hand_landmark_lite");
    for bad in [&bytes[..1000], &b"not a model"[..], &[][..]] {
        let Err(e) = HandTracker::from_bytes(bad, &bytes, TrackerOptions::default()) else { panic!("corrupt bytes loaded") };
        assert!(matches!(e, PsiError::Model { .. }), "{e}");
    }
}

#[test]
fn redetect_every_spaces_out_the_palm_model_while_a_hand_is_tracked() {
    let photo = image::open(root().join("tests/data/photos/halfcurl.jpg")).unwrap().to_rgb8();
    let runs = |every: u32| {
        let opts = TrackerOptions { redetect_every: every, ..TrackerOptions::default() }; // max_hands 2, one hand in view
        let mut t = HandTracker::from_bytes(&model("palm_detection_lite"), &model("hand_landmark_lite"), opts).unwrap();
        (0..7)
            .map(|_| {
                assert_eq!(t.process(&photo).unwrap().len(), 1);
                t.last_timing().palm_runs
            })
            .collect::<Vec<_>>()
    };
    // MediaPipe's default: one hand of two is tracked, so the palm model looks for the other every frame
    assert_eq!(runs(1), vec![1; 7]);
    // every 3rd frame once a hand is tracked; the hand itself is tracked on every frame
    assert_eq!(runs(3), vec![1, 0, 0, 1, 0, 0, 1]);
}
