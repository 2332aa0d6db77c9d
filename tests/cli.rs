//! End-to-end tests of the `fhf` binary: fit → sample round trip and bad input.

use std::path::PathBuf;
use std::process::Command;

fn fhf(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fhf")).args(args).output().expect("fhf runs");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fhf-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn synth_fit_sample_round_trip() {
    let (joints, flow) = (tmp("j.json"), tmp("f.json"));
    let (code, _, err) = fhf(&["synth", "--seconds", "3", "--two-hands", "--out", joints.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = fhf(&["fit", "--joints", joints.to_str().unwrap(), "--out", flow.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    // the default method is the one the measurements support (README: LPF beats the learned stages
    // out of their training distribution)
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&flow).unwrap()).unwrap();
    assert_eq!(doc["method"], "lpf", "fhf fit defaults to --method lpf");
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
fn bad_input_is_a_clear_error_and_nonzero_exit() {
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
        let p = tmp(&format!("bad{i}.json"));
        std::fs::write(&p, doc).unwrap();
        let (code, _, err) = fhf(&["fit", "--joints", p.to_str().unwrap(), "--out", tmp("o.json").to_str().unwrap()]);
        assert_eq!(code, 1, "case {i}");
        assert!(err.starts_with("error: ") && err.contains(want), "case {i}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let (code, _, err) = fhf(&["sample", "--flow", "/nonexistent.json", "--t", "0"]);
    assert_eq!(code, 1);
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn synth_fit_export_glb() {
    let (joints, flow, glb) = (tmp("ej.json"), tmp("ef.json"), tmp("e.glb"));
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
