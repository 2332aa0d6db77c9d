//! Ψ against its references: ROI crops against OpenCV's `warpPerspective`, model outputs against
//! onnxruntime (1e-3), the full image path against mediapipe 0.10.21's legacy hands solution
//! (2 px), and typed errors. References are made by tests/golden/make_crops.sh and make_goldens.sh.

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
    v.as_array()
        .unwrap()
        .iter()
        .flat_map(|x| match x.as_array() {
            Some(a) => a.iter().map(|y| y.as_f64().unwrap() as f32).collect::<Vec<_>>(),
            None => vec![x.as_f64().unwrap() as f32],
        })
        .collect()
}

fn worst(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs() / 1f32.max(y.abs())).fold(0.0, f32::max)
}

#[test]
fn crops_match_opencv() {
    use fourier_hand_flow::psi::roi::{crop, Border, RotatedRect};
    let cases: Value = serde_json::from_str(&std::fs::read_to_string(root().join("tests/data/crops/crops.json")).unwrap()).unwrap();
    let cases = cases["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 6);
    for case in cases {
        let f = |k: &str| case[k].as_f64().unwrap() as f32;
        let rect = RotatedRect { cx: f("cx"), cy: f("cy"), w: f("w"), h: f("h"), rotation: f("rotation") };
        let border = if case["border"] == "zero" { Border::Zero } else { Border::Replicate };
        let source = image::open(root().join("tests/data").join(case["source"].as_str().unwrap())).unwrap().to_rgb8();
        let got = crop(&source, &rect, case["size"].as_u64().unwrap() as u32, border);
        let want = png_tensor(case["crop"].as_str().unwrap());
        assert_eq!(got.len(), want.len());
        let levels = |a: f32, b: f32| ((a - b).abs() * 255.0).round() as u32;
        let worst = got.iter().zip(&want).map(|(&a, &b)| levels(a, b)).max().unwrap();
        let off = got.iter().zip(&want).filter(|(&a, &b)| levels(a, b) > 0).count() as f64 / got.len() as f64;
        println!("{}: {:.4} % of values off OpenCV's, at most {worst} level(s)", case["crop"], 100.0 * off);
        assert!(worst <= 1 && off <= 1e-4, "{}: {off} off, worst {worst}", case["crop"]);
    }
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
                [
                    worst(&out[0], &floats(&case["landmarks"])),
                    (out[1][0] - case["presence"].as_f64().unwrap() as f32).abs(),
                    (out[2][0] - case["handedness"].as_f64().unwrap() as f32).abs(),
                    worst(&out[3], &floats(&case["world"])),
                ]
                .into_iter()
                .fold(0.0, f32::max)
            };
            println!("{name} {}: max relative difference to onnxruntime {err:.2e}", case["input"]);
            assert!(err <= 1e-3, "{name} {}: {err}", case["input"]);
        }
    }
}

#[test]
fn named_outputs_read_a_feature_map_in_the_same_run_and_leave_the_heads_as_they_were() {
    // `fhf hint-probe` (issue #11's image hints): the model's four outputs by ONNX tensor name, then
    // the last 14 × 14 residual sum and the pooled vector its heads read
    let g = golden();
    for (name, spatial, channels, pooled) in
        [("hand_landmark_full", "model_1/model/add_5/add", 112, 1152), ("hand_landmark_lite", "model_1/model/add_6/add", 64, 672)]
    {
        let bytes = model(name);
        let own = OnnxModel::from_bytes("test", &bytes, 224, 4).unwrap();
        let names = ["Identity", "Identity_1", "Identity_2", "Identity_3", spatial, "model_1/model/global_average_pooling2d/Mean"];
        let probe = OnnxModel::with_named_outputs("probe", &bytes, 224, &names).unwrap();
        assert_eq!(probe.output_shapes()[4..], [vec![1, channels, 14, 14], vec![1, pooled, 1, 1]], "{name}");
        let input = png_tensor(g["models"][name][0]["input"].as_str().unwrap());
        let (a, b) = (own.run(input.clone()).unwrap(), probe.run(input).unwrap());
        for i in 0..4 {
            assert!(worst(&b[i], &a[i]) <= 1e-5, "{name} output {i}: {}", worst(&b[i], &a[i]));
        }
        // a Relu6'd feature map is not all zeros on a hand; the pooled vector is the mean of the last map (≥ 0)
        assert!(b[4].iter().any(|&x| x.abs() > 1e-3) && b[5].iter().all(|&x| x >= 0.0), "{name}");
        let e = OnnxModel::with_named_outputs("probe", &bytes, 224, &["Identity", "no_such_tensor"]).unwrap_err();
        assert!(matches!(&e, PsiError::Model { name: "probe", reason } if reason.contains("no_such_tensor")), "{e}");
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
            let h = got
                .iter()
                .min_by(|a, b| {
                    let d = |h: &fourier_hand_flow::psi::HandLandmarks| (h.image_landmarks[0][0] - wl[0]).hypot(h.image_landmarks[0][1] - wl[1]);
                    d(a).total_cmp(&d(b))
                })
                .unwrap();
            let err = (0..21).map(|i| (h.image_landmarks[i][0] - wl[3 * i]).hypot(h.image_landmarks[i][1] - wl[3 * i + 1])).fold(0.0, f32::max);
            // MediaPipe labels for mirrored input; the tracker reports the real hand of a raw photo
            let label_right = w["label"] == "Right";
            let ours_right = h.handedness == fourier_hand_flow::Handedness::Right;
            let mean = (0..21).map(|i| (h.image_landmarks[i][0] - wl[3 * i]).hypot(h.image_landmarks[i][1] - wl[3 * i + 1])).sum::<f32>() / 21.0;
            println!(
                "{key}: landmark distance to mediapipe max {err:.2} px, mean {mean:.2} px; handedness {} (mediapipe label {})",
                h.handedness.as_str(),
                w["label"]
            );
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

#[test]
fn redetect_max_backs_the_palm_search_off_while_it_finds_no_new_hand() {
    let photo = image::open(root().join("tests/data/photos/halfcurl.jpg")).unwrap().to_rgb8();
    let blank = image::RgbImage::from_pixel(photo.width(), photo.height(), image::Rgb([40, 40, 40]));
    let opts = TrackerOptions { redetect_every: 2, redetect_max: 8, ..TrackerOptions::default() }; // max_hands 2, one hand in view
    let mut t = HandTracker::from_bytes(&model("palm_detection_lite"), &model("hand_landmark_lite"), opts).unwrap();
    // the frames (indices) on which the palm model ran
    let palm_runs = |t: &mut HandTracker, frames: &[&image::RgbImage]| {
        frames
            .iter()
            .enumerate()
            .filter_map(|(i, f)| {
                t.process(f).unwrap();
                (t.last_timing().palm_runs > 0).then_some(i)
            })
            .collect::<Vec<_>>()
    };
    // found on frame 0; then the search for a second hand after 2, 4, 8, 8, … frames
    assert_eq!(palm_runs(&mut t, &[&photo; 32]), vec![0, 2, 6, 14, 22, 30]);
    // the hand lost (blank frames: it goes without a palm run, then the search runs on every frame
    // while none is tracked), found again: the interval starts at redetect_every again
    assert_eq!(palm_runs(&mut t, &[&blank, &blank, &photo, &photo, &photo, &photo, &photo, &photo, &photo]), vec![1, 2, 4, 8]);
    // without back-off (redetect_max at or below redetect_every) it is every 2nd frame, as before
    t.set_options(TrackerOptions { redetect_every: 2, redetect_max: 2, ..TrackerOptions::default() });
    t.reset();
    assert_eq!(palm_runs(&mut t, &[&photo; 7]), vec![0, 2, 4, 6]);
}

/// issue #14 (the palm model off the landmark path): with `defer_search` a frame on which the search
/// for a second hand is due is answered from the landmark model alone, and `search()` afterwards
/// runs the palm model on that frame; the hand it finds is tracked from the next frame on. Left
/// pending, the search runs at the start of the next frame instead.
#[test]
fn a_deferred_palm_search_answers_first_and_tracks_its_hand_from_the_next_frame() {
    let open = |f: &str| image::open(root().join("tests/data/photos").join(f)).unwrap().to_rgb8();
    let (a, b) = (open("halfcurl.jpg"), open("nocurl.jpg")); // 480 × 640 each
    let mut one = image::RgbImage::from_pixel(960, 640, image::Rgb([40, 40, 40]));
    image::imageops::overlay(&mut one, &a, 0, 0);
    let mut two = one.clone();
    image::imageops::overlay(&mut two, &b, 480, 0);
    let frames = [&one, &one, &two, &two, &two];
    // per frame: (hands, palm runs in the frame, a search due after it, hands the search added)
    let run = |defer: bool, call_search: bool| {
        let opts = TrackerOptions { redetect_every: 1, defer_search: defer, ..TrackerOptions::default() }; // max_hands 2
        let mut t = HandTracker::from_bytes(&model("palm_detection_lite"), &model("hand_landmark_lite"), opts).unwrap();
        frames
            .iter()
            .map(|f| {
                let hands = t.process(f).unwrap().len();
                let (runs, due) = (t.last_timing().palm_runs, t.search_due());
                let added = if call_search { t.search().unwrap() } else { None };
                (hands, runs, due, added)
            })
            .collect::<Vec<_>>()
    };
    // inline (MediaPipe's order): the palm model in every frame until two hands are tracked
    assert_eq!(run(false, true), vec![(1, 1, false, None), (1, 1, false, None), (2, 1, false, None), (2, 0, false, None), (2, 0, false, None)]);
    // deferred: frame 0 tracks nothing yet (palm inline); then each frame is answered without the
    // palm model, the search after it finds the second hand in frame 2, tracked from frame 3
    assert_eq!(run(true, true), vec![(1, 1, false, None), (1, 0, true, Some(0)), (1, 0, true, Some(1)), (2, 0, false, None), (2, 0, false, None)]);
    // deferred and never searched: each pending search runs as the next frame starts
    assert_eq!(run(true, false), vec![(1, 1, false, None), (1, 0, true, None), (1, 1, true, None), (2, 1, false, None), (2, 0, false, None)]);
}

/// Tiny ONNX models written by hand (protobuf wire format; no Python `onnx` here): one
/// `[1, side, side, 3]` f32 input `x`, and per requested output `n` an output of shape
/// `[1, 1, 1, n]` (the input's mean tiled n times), cast to int64 where `ints` says so.
mod fake_onnx {
    fn varint(out: &mut Vec<u8>, mut v: u64) {
        while v >= 0x80 {
            out.push((v as u8) | 0x80);
            v >>= 7;
        }
        out.push(v as u8);
    }
    fn int(out: &mut Vec<u8>, field: u64, v: u64) {
        varint(out, field << 3);
        varint(out, v);
    }
    fn bytes(out: &mut Vec<u8>, field: u64, b: &[u8]) {
        varint(out, (field << 3) | 2);
        varint(out, b.len() as u64);
        out.extend_from_slice(b);
    }
    fn ints_attr(name: &str, values: &[i64]) -> Vec<u8> {
        let mut a = Vec::new();
        bytes(&mut a, 1, name.as_bytes());
        for &v in values {
            int(&mut a, 8, v as u64);
        }
        int(&mut a, 20, 7); // AttributeProto.type = INTS
        a
    }
    fn int_attr(name: &str, v: i64) -> Vec<u8> {
        let mut a = Vec::new();
        bytes(&mut a, 1, name.as_bytes());
        int(&mut a, 3, v as u64);
        int(&mut a, 20, 2); // INT
        a
    }
    fn node(op: &str, inputs: &[&str], output: &str, attrs: &[Vec<u8>]) -> Vec<u8> {
        let mut n = Vec::new();
        for i in inputs {
            bytes(&mut n, 1, i.as_bytes());
        }
        bytes(&mut n, 2, output.as_bytes());
        bytes(&mut n, 4, op.as_bytes());
        for a in attrs {
            bytes(&mut n, 5, a);
        }
        n
    }
    /// ValueInfoProto of a tensor of `elem` type (1 f32, 7 i64) and, if given, a fixed shape.
    fn value_info(name: &str, elem: u64, shape: Option<&[u64]>) -> Vec<u8> {
        let mut tensor = Vec::new();
        int(&mut tensor, 1, elem);
        if let Some(dims) = shape {
            let mut s = Vec::new();
            for &d in dims {
                let mut dim = Vec::new();
                int(&mut dim, 1, d);
                bytes(&mut s, 1, &dim);
            }
            bytes(&mut tensor, 2, &s);
        }
        let mut ty = Vec::new();
        bytes(&mut ty, 1, &tensor);
        let mut v = Vec::new();
        bytes(&mut v, 1, name.as_bytes());
        bytes(&mut v, 2, &ty);
        v
    }
    fn int64_initializer(name: &str, values: &[i64]) -> Vec<u8> {
        let mut t = Vec::new();
        int(&mut t, 1, values.len() as u64); // dims
        int(&mut t, 2, 7); // INT64
        let mut packed = Vec::new();
        for &v in values {
            varint(&mut packed, v as u64);
        }
        bytes(&mut t, 7, &packed);
        bytes(&mut t, 8, name.as_bytes());
        t
    }

    /// The model's bytes: outputs `(values, as int64)`.
    pub fn model(side: u64, outputs: &[(i64, bool)]) -> Vec<u8> {
        let mut g = Vec::new();
        bytes(&mut g, 1, &node("ReduceMean", &["x"], "m", &[ints_attr("axes", &[1, 2, 3]), int_attr("keepdims", 1)]));
        for (i, &(n, as_int)) in outputs.iter().enumerate() {
            let reps = format!("reps{i}");
            let tiled = if as_int { format!("t{i}") } else { format!("y{i}") };
            bytes(&mut g, 1, &node("Tile", &["m", &reps], &tiled, &[]));
            if as_int {
                bytes(&mut g, 1, &node("Cast", &[&tiled], &format!("y{i}"), &[int_attr("to", 7)]));
            }
            bytes(&mut g, 5, &int64_initializer(&reps, &[1, 1, 1, n]));
        }
        bytes(&mut g, 2, b"fake");
        bytes(&mut g, 11, &value_info("x", 1, Some(&[1, side, side, 3])));
        for (i, &(_, as_int)) in outputs.iter().enumerate() {
            bytes(&mut g, 12, &value_info(&format!("y{i}"), if as_int { 7 } else { 1 }, None));
        }
        let mut m = Vec::new();
        int(&mut m, 1, 7); // ir_version
        let mut opset = Vec::new();
        bytes(&mut opset, 1, b"");
        int(&mut opset, 2, 13);
        bytes(&mut m, 8, &opset);
        bytes(&mut m, 7, &g);
        m
    }
}

#[test]
fn fake_models_with_the_right_outputs_load_and_run() {
    // the builder itself: the shapes the tracker wants load, and run with them
    let m = OnnxModel::with_output_sizes("hand landmark", &fake_onnx::model(224, &[(63, false), (1, false), (1, false), (63, false)]), 224, &[63, 1, 1, 63])
        .unwrap();
    let out = m.run(vec![0.25; 224 * 224 * 3]).unwrap();
    assert_eq!(out.iter().map(Vec::len).collect::<Vec<_>>(), [63, 1, 1, 63]);
    assert!((out[0][5] - 0.25).abs() < 1e-6);
    let palm = fake_onnx::model(192, &[(2016 * 18, false), (2016, false)]);
    assert!(OnnxModel::with_output_sizes("palm detection", &palm, 192, &[2016 * 18, 2016]).is_ok());
}

// issue #16: a landmark model whose outputs are smaller than MediaPipe's loaded, and the first
// frame with a hand indexed past them (project_landmarks, rotate_world, out[2][0]): a panic, in
// wasm a trap. Now the tracker refuses it at load.
#[test]
fn models_with_outputs_of_the_wrong_size_are_refused_at_load() {
    let palm = model("palm_detection_lite");
    let landmark = model("hand_landmark_lite");
    let photo = image::open(root().join("tests/data/photos/halfcurl.jpg")).unwrap().to_rgb8();
    let opts = || TrackerOptions { static_mode: true, ..TrackerOptions::default() };
    for outs in [
        vec![(60, false), (1, false), (1, false), (63, false)],             // too few image landmarks
        vec![(63, false), (0, false), (1, false), (63, false)],             // no presence value
        vec![(63, false), (1, false), (1, false), (3, false)],              // one world landmark
        vec![(63, false), (1, false), (1, true), (63, false)],              // int64 handedness
        vec![(63, false), (1, false), (1, false), (63, false), (1, false)], // a fifth output
    ] {
        let bad = fake_onnx::model(224, &outs);
        match HandTracker::from_bytes(&palm, &bad, opts()) {
            Err(e) => {
                assert!(matches!(e, PsiError::Model { name: "hand landmark", .. }), "{outs:?}: {e}");
                assert!(e.to_string().contains("expected"), "{outs:?}: {e}");
            }
            Ok(mut t) => panic!("{outs:?} loaded; the first hand gives {:?}", t.process(&photo).map(|h| h.len())),
        }
    }
    for outs in [vec![(2016 * 18, false), (2015, false)], vec![(18, false), (2016, false)], vec![(2016 * 18, false), (2016, true)]] {
        let bad = fake_onnx::model(192, &outs);
        match HandTracker::from_bytes(&bad, &landmark, opts()) {
            Err(e) => assert!(matches!(e, PsiError::Model { name: "palm detection", .. }), "{outs:?}: {e}"),
            Ok(mut t) => panic!("{outs:?} loaded; a frame gives {:?}", t.process(&photo).map(|h| h.len())),
        }
    }
    // the same models through OnnxModel: the output and the sizes are named
    let bad = fake_onnx::model(224, &[(63, false), (1, false), (1, false), (3, false)]);
    let e = OnnxModel::with_output_sizes("hand landmark", &bad, 224, &[63, 1, 1, 63]).unwrap_err().to_string();
    assert!(e.contains("output 3") && e.contains("3 values") && e.contains("63 values expected"), "{e}");
    // without sizes (benchmarks) it loads, and runs with the outputs as they are
    let m = OnnxModel::from_bytes("bench", &bad, 224, 4).unwrap();
    assert_eq!(m.run(vec![0.0; 224 * 224 * 3]).unwrap()[3].len(), 3);
}

// the realistic mistake: the two model files swapped (or one given twice)
#[test]
fn a_palm_model_given_as_the_landmark_model_and_vice_versa_is_an_error() {
    for v in ["lite", "full"] {
        let palm = model(&format!("palm_detection_{v}"));
        let landmark = model(&format!("hand_landmark_{v}"));
        for (p, l, which) in [(&landmark, &palm, "palm detection"), (&palm, &palm, "hand landmark"), (&landmark, &landmark, "palm detection")] {
            let Err(e) = HandTracker::from_bytes(p, l, TrackerOptions::default()) else { panic!("{v}: swapped models loaded") };
            assert!(matches!(&e, PsiError::Model { name, .. } if *name == which), "{v}: {e}");
            assert!(e.to_string().contains("the two files swapped?"), "{v}: {e}");
        }
    }
}
