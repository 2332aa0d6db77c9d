//! End-to-end tests of the `fhf` binary: fit → sample round trip and bad input.

use std::path::PathBuf;
use std::process::Command;

fn fhf(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fhf")).args(args).output().expect("fhf runs");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

/// One test's scratch directory: removed when the test passes, kept for a look when it fails (a
/// shared directory per process left ~14 MB behind on every run).
struct Scratch(PathBuf);

impl Scratch {
    fn new(test: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("fhf-cli-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    fn file(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

#[test]
fn synth_fit_sample_round_trip() {
    let scratch = Scratch::new("synth_fit_sample_round_trip");
    let (joints, flow) = (scratch.file("j.json"), scratch.file("f.json"));
    let (code, _, err) = fhf(&["synth", "--seconds", "3", "--two-hands", "--out", joints.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = fhf(&["fit", "--joints", joints.to_str().unwrap(), "--out", flow.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    // the default method is the one the measurements support (README: LPF beats the learned stages
    // out of their training distribution)
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&flow).unwrap()).unwrap();
    assert_eq!(doc["method"], "lpf", "fhf fit defaults to --method lpf");
    // --method raw: the frames themselves (one constant window per observation)
    let raw = scratch.file("raw.json");
    let (code, _, err) = fhf(&["fit", "--joints", joints.to_str().unwrap(), "--out", raw.to_str().unwrap(), "--method", "raw"]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&raw).unwrap()).unwrap();
    assert_eq!(doc["method"], "raw");
    let input: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&joints).unwrap()).unwrap();
    let (code, out, err) = fhf(&["sample", "--flow", raw.to_str().unwrap(), "--t", &format!("{}", 10.0 / 30.0)]);
    assert_eq!(code, 0, "{err}");
    let got: serde_json::Value = serde_json::from_str(&out).unwrap();
    let want = &input["frames"][10]["hands"];
    for h in got["hands"].as_array().unwrap() {
        let w = want.as_array().unwrap().iter().find(|w| w["handedness"] == h["handedness"]).expect("the frame's hand");
        let d = (h["joints"][8][0].as_f64().unwrap() - w["joints"][8][0].as_f64().unwrap()).abs();
        assert!(d < 1e-6, "raw at frame 10's time is frame 10's joints: {d}");
    }
    let (code, out, err) = fhf(&["sample", "--flow", flow.to_str().unwrap(), "--t", "1.2345"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["hands"].as_array().unwrap().len(), 2);
    assert_eq!(v["hands"][0]["joints"].as_array().unwrap().len(), 21);
    let (code, obj, _) = fhf(&["sample", "--flow", flow.to_str().unwrap(), "--t", "0.5", "--what", "mesh", "--format", "obj"]);
    assert_eq!(code, 0);
    assert_eq!(obj.lines().filter(|l| l.starts_with("v ")).count(), 2 * 1360);
    assert_eq!(obj.lines().filter(|l| l.starts_with("f ")).count(), 2 * 2314);
}

#[test]
fn a_learned_fit_chooses_its_stride_and_takes_auto_or_3() {
    let scratch = Scratch::new("a_learned_fit_chooses_its_stride_and_takes_auto_or_3");
    let (joints, flow) = (scratch.file("jl.json"), scratch.file("fl.json"));
    let (code, _, err) = fhf(&["synth", "--seconds", "4", "--out", joints.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let stride_of = |extra: &[&str]| {
        let mut args = vec!["fit", "--joints", joints.to_str().unwrap(), "--out", flow.to_str().unwrap()];
        args.extend_from_slice(extra);
        let (code, _, err) = fhf(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&flow).unwrap()).unwrap();
        (doc["method"].as_str().unwrap().to_string(), doc["stride"].as_u64().unwrap())
    };
    // auto by default: at 30 fps the stride nearest the network's 0.1 s sample spacing (3), or LPF's shorter choice
    let (_, lpf) = stride_of(&[]);
    let (method, learned) = stride_of(&["--method", "learned"]);
    assert_eq!(method, "learned");
    assert_eq!(learned, lpf.min(3), "learned auto against LPF's choice {lpf}");
    assert_eq!(stride_of(&["--method", "learned", "--stride", "3"]).1, 3);
    let (code, _, err) = fhf(&["fit", "--joints", joints.to_str().unwrap(), "--out", flow.to_str().unwrap(), "--method", "learned", "--stride", "6"]);
    assert_ne!(code, 0);
    assert!(err.contains("take --stride auto or 3"), "{err}");
}

#[test]
fn bad_input_is_a_clear_error_and_nonzero_exit() {
    let scratch = Scratch::new("bad_input_is_a_clear_error_and_nonzero_exit");
    let hand = |n: usize| {
        let j: Vec<String> = (0..n).map(|k| format!("[{},0.1,0.5]", k as f64 * 0.01)).collect();
        format!("{{\"handedness\":\"right\",\"joints\":[{}]}}", j.join(","))
    };
    let cases = [
        ("{\"fps\": 30, \"frames\": [", "malformed"),
        (&*format!("{{\"fps\":30,\"frames\":[{{\"hands\":[{}]}}]}}", hand(20)), "20 joints given"),
        ("{\"fps\":30,\"frames\":[{\"hands\":[{\"handedness\":\"right\",\"joints\":[[NaN,0,0]]}]}]}", "malformed"),
        ("{\"fps\":30,\"frames\":[]}", "too few frames"),
        (&*format!("{{\"fps\":30,\"frames\":[{{\"hands\":[{}]}}]}}", hand(21)), "too few frames: 1"),
    ];
    for (i, (doc, want)) in cases.iter().enumerate() {
        let p = scratch.file(&format!("bad{i}.json"));
        std::fs::write(&p, doc).unwrap();
        let (code, _, err) = fhf(&["fit", "--joints", p.to_str().unwrap(), "--out", scratch.file("o.json").to_str().unwrap()]);
        assert_eq!(code, 1, "case {i}");
        assert!(err.starts_with("error: ") && err.contains(want), "case {i}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let (code, _, err) = fhf(&["sample", "--flow", "/nonexistent.json", "--t", "0"]);
    assert_eq!(code, 1);
    assert!(err.contains("cannot read"), "{err}");
    // a data set's noise levels: refused before anything is written
    let noise = root().join("models/joint_flow/noise_model.json");
    let out = scratch.file("windows");
    for (args, want) in [(&["--min-level", "0.02"][..], "--min-level needs --wide"), (&["--wide", "--min-level", "0"][..], "--min-level must be in (0, 2]")] {
        let mut a = vec!["dataset", "--out", out.to_str().unwrap(), "--sequences", "1", "--noise", noise.to_str().unwrap()];
        a.extend_from_slice(args);
        let (code, _, err) = fhf(&a);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains(want) && !out.exists(), "{args:?}: {err}");
    }
}

#[test]
fn synth_fit_export_glb() {
    let scratch = Scratch::new("synth_fit_export_glb");
    let (joints, flow, glb) = (scratch.file("ej.json"), scratch.file("ef.json"), scratch.file("e.glb"));
    let (code, _, err) = fhf(&["synth", "--seconds", "4", "--fps", "60", "--two-hands", "--out", joints.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = fhf(&["fit", "--joints", joints.to_str().unwrap(), "--method", "lpf", "--out", flow.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = fhf(&["export", "--flow", flow.to_str().unwrap(), "--out", glb.to_str().unwrap(), "--fps", "60"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("exported 2 hand(s), 241 keys"), "{err}");
    let bytes = std::fs::read(&glb).unwrap();
    eprintln!("4 s two-hand clip at 60 fps, no shape flow: {} bytes", bytes.len());
    let g = gltf::Gltf::from_slice(&bytes).expect("a valid glb");
    assert_eq!((g.meshes().count(), g.skins().count(), g.animations().count()), (2, 2, 1));
    // per hand: translation, rotation and scale per bone, and the root's presence scale
    assert_eq!(g.animations().next().unwrap().channels().count(), 2 * (3 * 20 + 1));
    for m in g.meshes() {
        let p = m.primitives().next().unwrap();
        assert_eq!(p.get(&gltf::Semantic::Positions).unwrap().count(), 1360);
        assert_eq!(p.morph_targets().count(), 0, "LPF flows have no shape flow");
    }
    let (code, _, err) = fhf(&["export", "--flow", flow.to_str().unwrap(), "--out", glb.to_str().unwrap(), "--track", "1"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(gltf::Gltf::from_slice(&std::fs::read(&glb).unwrap()).unwrap().meshes().count(), 1);
    let out = glb.to_str().unwrap();
    let f = flow.to_str().unwrap();
    for (args, want) in [
        (vec!["--flow", f, "--out", out, "--track", "2"], "track 2 does not exist"),
        (vec!["--flow", f, "--out", out, "--track", "left"], "--track must be"),
        (vec!["--flow", f, "--out", out, "--fps", "0"], "fps must be"),
        (vec!["--flow", "/nonexistent.json", "--out", out], "cannot read"),
    ] {
        let (code, _, err) = fhf(&[&["export"][..], &args].concat());
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.starts_with("error: ") && err.contains(want) && !err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn outputs_are_atomic_and_never_an_input() {
    let scratch = Scratch::new("outputs_are_atomic_and_never_an_input");
    // an interrupted write leaves the old file or the whole new one: kill `fhf synth` the moment
    // its output changes (a plain write truncates first and would be caught half-written)
    let out = scratch.file("atomic.json");
    let big = ["synth", "--seconds", "60", "--fps", "120", "--two-hands", "--out", out.to_str().unwrap()];
    let mut caught = 0;
    for attempt in 0..4 {
        std::fs::write(&out, "old").unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_fhf")).args(big).stderr(std::process::Stdio::null()).spawn().unwrap();
        let t0 = std::time::Instant::now();
        loop {
            let changed = std::fs::metadata(&out).map(|m| m.len() != 3).unwrap_or(true);
            if changed || t0.elapsed().as_secs() > 120 {
                child.kill().ok();
                break;
            }
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        child.wait().unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        if text != "old" {
            caught += 1;
            let v: serde_json::Value =
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("attempt {attempt}: a half-written output ({} bytes): {e}", text.len()));
            assert_eq!(v["frames"].as_array().unwrap().len(), 7201);
        }
    }
    assert!(caught > 0, "the output never changed");
    // an output that is an input, or two outputs that are one file: refused before anything runs
    let joints = scratch.file("in.json");
    let (code, _, err) = fhf(&["synth", "--seconds", "2", "--out", joints.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let before = std::fs::read(&joints).unwrap();
    let same = joints.parent().unwrap().join(".").join("in.json");
    for args in [
        vec!["fit", "--joints", joints.to_str().unwrap(), "--out", same.to_str().unwrap()],
        vec!["synth", "--out", joints.to_str().unwrap(), "--truth", same.to_str().unwrap()],
    ] {
        let (code, _, err) = fhf(&args);
        assert_eq!(code, 1, "{args:?}");
        assert!(err.contains("refusing to overwrite") || err.contains("are the same file"), "{args:?}: {err}");
    }
    assert_eq!(std::fs::read(&joints).unwrap(), before, "the input is intact");
    // absurd numbers are errors, not overflow panics
    let (code, _, err) =
        fhf(&["fit", "--joints", joints.to_str().unwrap(), "--out", scratch.file("o2.json").to_str().unwrap(), "--stride", "18446744073709551615"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not usable") && !err.contains("panicked"), "{err}");
}

/// ffmpeg, which `scripts/ensure-tools.sh` installs for the test suite.
#[cfg(feature = "tract")]
fn ffmpeg(args: &[&str]) {
    let s = Command::new("ffmpeg").args(["-y", "-v", "error"]).args(args).status().expect("ffmpeg (apt-get install ffmpeg; scripts/ensure-tools.sh does)");
    assert!(s.success(), "ffmpeg {args:?}");
}

#[cfg(feature = "tract")]
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[cfg(feature = "tract")]
#[test]
fn track_video_reads_rotated_videos_and_refuses_truncated_ones() {
    let scratch = Scratch::new("track_video_reads_rotated_videos_and_refuses_truncated_ones");
    let photo = root().join("tests/data/photos/nocurl.jpg");
    let (up, stored, rotated) = (scratch.file("up.mp4"), scratch.file("stored.mp4"), scratch.file("rotated.mp4"));
    ffmpeg(&["-loop", "1", "-i", photo.to_str().unwrap(), "-t", "1", "-r", "10", "-vf", "scale=320:-2", "-pix_fmt", "yuv420p", up.to_str().unwrap()]);
    // a portrait phone video: pixels stored turned a quarter, a display rotation that turns them back
    ffmpeg(&[
        "-loop",
        "1",
        "-i",
        photo.to_str().unwrap(),
        "-t",
        "1",
        "-r",
        "10",
        "-vf",
        "scale=320:-2,transpose=1",
        "-pix_fmt",
        "yuv420p",
        stored.to_str().unwrap(),
    ]);
    ffmpeg(&["-i", stored.to_str().unwrap(), "-c", "copy", "-metadata:s:v:0", "rotate=90", rotated.to_str().unwrap()]);
    let track = |v: &PathBuf, name: &str| {
        let out = scratch.file(name);
        let (code, _, err) = fhf(&["track", "--video", v.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
        v
    };
    let (a, b) = (track(&up, "up.json"), track(&rotated, "rotated.json"));
    assert_eq!(a["fps"], 10.0);
    assert_eq!(a["frames"].as_array().unwrap().len(), 10);
    assert_eq!(b["frames"].as_array().unwrap().len(), 10);
    let wrist = |v: &serde_json::Value, f: usize| -> Vec<f64> {
        let h = &v["frames"][f]["hands"][0]["joints"][0];
        (0..3).map(|k| h[k].as_f64().unwrap_or_else(|| panic!("frame {f}: no hand in {v}"))).collect()
    };
    for f in [0, 5, 9] {
        let (p, q) = (wrist(&a, f), wrist(&b, f));
        let d = p.iter().zip(&q).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
        assert!(d < 0.01, "frame {f}: the rotated video's wrist is {d} m off the upright one's");
    }
    // a truncated file: ffmpeg decodes part and stops on an error; that is an error, not a short clip
    let whole = scratch.file("whole.mp4");
    ffmpeg(&["-f", "lavfi", "-i", "testsrc2=size=320x240:rate=30", "-t", "3", "-pix_fmt", "yuv420p", "-movflags", "+faststart", whole.to_str().unwrap()]);
    let bytes = std::fs::read(&whole).unwrap();
    let cut = scratch.file("cut.mp4");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let (code, _, err) = fhf(&["track", "--video", cut.to_str().unwrap(), "--out", scratch.file("cut.json").to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("could not be decoded to the end"), "{err}");
}

#[cfg(feature = "tract")]
#[test]
fn track_frames_in_natural_order_keeping_unreadable_frames_as_empty() {
    let scratch = Scratch::new("track_frames_in_natural_order_keeping_unreadable_frames_as_empty");
    let dir = scratch.file("frames");
    std::fs::create_dir_all(&dir).unwrap();
    let photo = root().join("tests/data/photos/nocurl.jpg");
    // frame2 has the hand; frame1 and frame10 are blank; frame3 is not an image
    std::fs::copy(&photo, dir.join("frame2.jpg")).unwrap();
    for n in ["frame1.png", "frame10.png"] {
        ffmpeg(&["-f", "lavfi", "-i", "color=c=gray:s=320x240", "-frames:v", "1", dir.join(n).to_str().unwrap()]);
    }
    std::fs::write(dir.join("frame3.png"), b"not a png").unwrap();
    let out = scratch.file("frames.json");
    let (code, _, err) = fhf(&["track", "--frames", dir.to_str().unwrap(), "--out", out.to_str().unwrap(), "--fps", "5"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("cannot decode") && err.contains("frame3.png"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let hands: Vec<usize> = v["frames"].as_array().unwrap().iter().map(|f| f["hands"].as_array().unwrap().len()).collect();
    assert_eq!(hands, [0, 1, 0, 0], "frame1, frame2 (the hand), frame3 (unreadable), frame10");
    for fps in ["0", "nan", "1e9"] {
        let (code, _, err) = fhf(&["track", "--frames", dir.to_str().unwrap(), "--out", out.to_str().unwrap(), "--fps", fps]);
        assert_eq!(code, 1, "--fps {fps}");
        assert!(err.contains("--fps must be"), "{err}");
    }
}

// issue #14: `fhf roi-eval` runs each ROI rule (MediaPipe's, the flow's, constant velocity) on a
// real photo and reports one row each
#[cfg(feature = "tract")]
#[test]
fn roi_eval_reports_each_roi_rule() {
    let photo = root().join("tests/data/photos/halfcurl.jpg");
    let (code, out, err) = fhf(&["roi-eval", "--photos", photo.to_str().unwrap(), "--clips", "1", "--frames", "12", "--speeds", "2"]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<&str> = out.lines().filter(|l| l.starts_with("| ×2 |")).collect();
    assert_eq!(rows.len(), 3, "{out}");
    assert!(rows[0].contains("last landmarks") && rows[1].contains("flow extrapolation") && rows[2].contains("constant velocity"), "{out}");
    for row in rows {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let with_hand: f64 = cells[3].trim_end_matches(" %").parse().unwrap();
        assert!(with_hand > 50.0, "a slow warp of a clear photo keeps the hand: {row}");
        for c in &cells[4..7] {
            assert!(c.parse::<f64>().unwrap().is_finite(), "{row}");
        }
    }
}

// issue #11: `fhf eval --ood --rows` runs the named rows of the out-of-distribution suite only,
// the two camera rows among them (the field of view moves Ψ's errors as depth does)
#[cfg(feature = "tract")]
#[test]
fn eval_ood_runs_only_the_rows_asked_for() {
    let noise = root().join("models/joint_flow/noise_model.json");
    let (code, out, err) =
        fhf(&["eval", "--ood", "--noise", noise.to_str().unwrap(), "--sequences", "2", "--frames", "60", "--shape-flow", "none", "--rows", "camera"]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<Vec<&str>> =
        out.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| scenario")).map(|l| l.split('|').map(str::trim).collect()).collect();
    assert_eq!(rows.len(), 8, "two scenarios × raw, LPF, learned, basis floor: {out}");
    assert!(rows.iter().all(|r| r[1].contains("camera")), "{out}");
    let lpf = |name: &str| -> f64 { rows.iter().find(|r| r[1].starts_with(name) && r[2] == "LPF (N = 6)").unwrap()[3].parse().unwrap() };
    assert!(lpf("wide camera") > lpf("narrow camera"), "a 90° camera sees the hand with fewer pixels than a 45° one: {out}");
    let (code, _, err) = fhf(&["eval", "--ood", "--noise", noise.to_str().unwrap(), "--sequences", "1", "--shape-flow", "none", "--rows", "no such row"]);
    assert_eq!(code, 0, "{err}");
}
