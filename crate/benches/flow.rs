//! Flow benchmark (native): the learned stages per window (joint flow network, pose-flow inputs of
//! the shape flow, shape flow network, all in tract), whole fits of the demo clip (LPF, LPF with the stride chosen per input, learned,
//! full), and CPU sampling of the skinned mesh with shape flow (vertex-samples per second) against
//! the memory-bandwidth bound (a 64 MiB copy), and the joints sampled at every frame of a 10-second
//! and a 10-minute clip (the cost per sample must not grow with the clip).
//! Prints one JSON object for `bash bench/run.sh`. Run: `cargo bench --bench flow`.

use fourier_hand_flow::joint_flow::{JointFlowNet, WindowRefiner};
use fourier_hand_flow::shape_flow::{ShapeFlowNet, ShapeInputs, WindowShaper};
use fourier_hand_flow::{FitOptions, HandFlow, HandTemplate, JointSequence};
use std::path::Path;

mod common;
use common::{median_ms, runs};

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let runs = runs();
    let opts = FitOptions::default();
    let jf = JointFlowNet::from_bytes(&std::fs::read(root.join("models/joint_flow/joint_flow.onnx")).unwrap(), 17, 6).unwrap();
    let sf = ShapeFlowNet::from_bytes(&std::fs::read(root.join("models/shape_flow/shape_flow.onnx")).unwrap(), 17, 6).unwrap();
    let seq = JointSequence::from_json(&std::fs::read_to_string(root.join("www/sample/joints.json")).unwrap()).unwrap();
    let mut out = serde_json::Map::new();
    let lpf = HandFlow::fit_lpf(&seq, &opts).unwrap();
    let full = HandFlow::fit_full(&seq, &opts, Some(&jf), Some(&sf)).unwrap();
    let windows: usize = full.tracks.iter().flat_map(|t| &t.segments).map(|s| s.windows.len()).sum();
    out.insert("clip/seconds".into(), full.duration().into());
    out.insert("clip/windows".into(), windows.into());
    out.insert("clip/window_hop_s".into(), (full.duration() / windows.max(1) as f64).into());
    // one window's learned stages
    let tr = &full.tracks[0];
    let w = &lpf.tracks[0].segments[0].windows[0];
    let samples = vec![0.0f32; 17 * 21 * 3];
    let weights = vec![1.0f32; 17];
    // FHF_PROFILE_FLOW=1: the joint and shape flow networks node by node instead (issue #14), on
    // the window above (their work does not depend on the values), each with its plain run beside it
    if std::env::var_os("FHF_PROFILE_FLOW").is_some() {
        let start = std::time::Instant::now();
        let now = || start.elapsed().as_secs_f64() * 1e3;
        let inputs = ShapeInputs::of_window(HandTemplate::builtin_ref(tr.handedness), &w.joints, tr.scale, 17).unwrap();
        let plain = median_ms(runs, || drop(jf.refine(&samples, &weights, &w.joints).unwrap()));
        print_profile("joint flow network", jf.profile(&samples, &weights, &w.joints, runs, now).unwrap(), plain, runs);
        let plain = median_ms(runs.clamp(1, 10), || drop(sf.shape(&inputs).unwrap()));
        print_profile("shape flow network", sf.profile(&inputs, runs.clamp(1, 10), now).unwrap(), plain, runs.clamp(1, 10));
        return;
    }
    out.insert("window/joint_flow_ms".into(), median_ms(runs, || drop(jf.refine(&samples, &weights, &w.joints).unwrap())).into());
    let template = HandTemplate::builtin_ref(tr.handedness);
    out.insert("window/shape_inputs_ms".into(), median_ms(runs, || drop(ShapeInputs::of_window(template, &w.joints, tr.scale, 17).unwrap())).into());
    let inputs = ShapeInputs::of_window(template, &w.joints, tr.scale, 17).unwrap();
    out.insert("window/shape_flow_ms".into(), median_ms(runs, || drop(sf.shape(&inputs).unwrap())).into());
    out.insert("fit/lpf_ms".into(), median_ms(runs, || drop(HandFlow::fit_lpf(&seq, &opts).unwrap())).into());
    // the window length chosen per input (window_choice): the choice itself, and the whole auto fit
    out.insert(
        "fit/lpf_auto_choice_ms".into(),
        median_ms(runs, || drop(fourier_hand_flow::window_choice::choose_stride(&seq, &opts, &fourier_hand_flow::window_choice::AUTO_STRIDES).unwrap())).into(),
    );
    // with the noise each candidate passes (what a learned auto fit chooses by: learned_cap)
    out.insert(
        "fit/lpf_auto_choice_passing_ms".into(),
        median_ms(runs, || {
            drop(fourier_hand_flow::window_choice::choose_stride_passing(&seq, &opts, &fourier_hand_flow::window_choice::AUTO_STRIDES).unwrap())
        })
        .into(),
    );
    out.insert("fit/lpf_auto_ms".into(), median_ms(runs, || drop(HandFlow::fit_lpf(&seq, &FitOptions { auto_stride: true, ..opts.clone() }).unwrap())).into());
    out.insert("fit/learned_ms".into(), median_ms(runs, || drop(HandFlow::fit(&seq, &opts, Some(&jf)).unwrap())).into());
    out.insert(
        "fit/learned_auto_ms".into(),
        median_ms(runs, || drop(HandFlow::fit(&seq, &FitOptions { auto_stride: true, ..opts.clone() }, Some(&jf)).unwrap())).into(),
    );
    out.insert("fit/full_ms".into(), median_ms(runs.clamp(1, 5), || drop(HandFlow::fit_full(&seq, &opts, Some(&jf), Some(&sf)).unwrap())).into());
    // CPU sampling: one skinned mesh with shape flow at a time between frames
    let v = template.vertex_count();
    let mut pos = vec![0.0f32; 3 * v];
    let mut k = 0u32;
    let per_mesh = median_ms(runs * 20, || {
        k += 1;
        let t = 0.5 + f64::from(k % 97) * 0.0371;
        let hand = full.sample_track(0, t).unwrap();
        full.mesh(template, &hand, &mut pos, None).unwrap();
    });
    out.insert("sample/mesh_cpu_ms".into(), per_mesh.into());
    out.insert("sample/vertex_samples_per_s".into(), (v as f64 / (per_mesh * 1e-3)).into());
    out.insert("sample/vertices".into(), v.into());
    // sampling cost against clip length: every frame time of a 10-minute and a 10-second clip
    // (one hand, 30 fps, LPF); with binary searches the per-sample cost barely grows with length
    for (name, seconds) in [("10s", 10.0), ("10min", 600.0)] {
        let o = fourier_hand_flow::synth::SynthOptions { seconds, fps: 30.0, seed: 2, two_hands: false, noise: true, ..Default::default() };
        let clip = HandFlow::fit_lpf(&fourier_hand_flow::synth::synthesize(&o).observed, &opts).unwrap();
        let n = clip.frame_count;
        let ms = median_ms(runs.clamp(3, 10), || {
            for f in 0..n {
                std::hint::black_box(clip.sample(f as f64 / 30.0));
            }
        });
        let windows: usize = clip.tracks.iter().flat_map(|t| &t.segments).map(|s| s.windows.len()).sum();
        out.insert(format!("sample_clip/{name}_windows"), windows.into());
        // the window lookup alone: HandFlow::blend_at (binary search) against the linear scan it was
        let search = median_ms(runs.clamp(3, 10), || {
            for f in 0..n {
                std::hint::black_box(clip.blend_at(0, f as f64 / 30.0));
            }
        });
        let scan = median_ms(runs.clamp(3, 10), || {
            for f in 0..n {
                std::hint::black_box(scan_weights(&clip, f as f64 / 30.0));
            }
        });
        out.insert(format!("sample_clip/{name}_blend_search_ns"), (1e6 * search / n as f64).into());
        out.insert(format!("sample_clip/{name}_blend_scan_ns"), (1e6 * scan / n as f64).into());
        out.insert(format!("sample_clip/{name}_us_per_sample"), (1e3 * ms / n as f64).into());
    }
    // the memory-bandwidth bound of that sampling: a sample has to read at least one window's
    // shape-flow coefficients of its vertex (3 × (2N + 1) f32) and write its position (3 f32);
    // the bandwidth is a 64 MiB copy (read + write counted), well past the caches
    let min_bytes = (3 * (2 * opts.harmonics + 1) + 3) * 4;
    let n = 16 << 20;
    let src = vec![1.0f32; n];
    let mut dst = vec![0.0f32; n];
    let copy_ms = median_ms(runs.clamp(3, 10), || {
        dst.copy_from_slice(&src);
        std::hint::black_box(&mut dst);
    });
    let gb_s = 2.0 * 4.0 * n as f64 / (copy_ms * 1e-3) / 1e9;
    out.insert("memory/copy_gb_s".into(), gb_s.into());
    out.insert("sample/min_bytes_per_vertex".into(), min_bytes.into());
    out.insert("sample/bandwidth_bound_vertex_samples_per_s".into(), (gb_s * 1e9 / min_bytes as f64).into());
    println!("{}", serde_json::Value::Object(out));
}

/// A network's profile (FHF_PROFILE_FLOW), its nodes by time, the slowest first, with the plain
/// run's median (`plain` ms over `runs`) beside their sum.
fn print_profile(what: &str, mut nodes: Vec<fourier_hand_flow::psi::models::NodeTime>, plain: f64, runs: usize) {
    nodes.sort_by(|a, b| b.ms.total_cmp(&a.ms));
    let total: f64 = nodes.iter().map(|n| n.ms).sum();
    println!("{what}: {} nodes, their sum {total:.3} ms a run, the plain run {plain:.3} ms (median of {runs})", nodes.len());
    for n in &nodes {
        println!("{:8.4} ms {:5.1} %  {:<28} {:?} -> {:?}  {}", n.ms, 100.0 * n.ms / total, n.op, n.input_shape, n.output_shape, n.name);
    }
}

/// The linear scan `HandFlow::blend_at` replaced: the weight of every window of track 0's
/// segment at t (the lookup's cost, for comparison).
fn scan_weights(flow: &HandFlow, t: f64) -> f64 {
    let tr = &flow.tracks[0];
    let Some(seg) = tr.segments.iter().find(|s| t >= s.t_start - flow.extrapolation && t <= s.t_end + flow.extrapolation) else { return 0.0 };
    let n = seg.windows.len();
    seg.windows
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let tau = w.tau(t);
            let inside = if tau > 0.0 && tau < 1.0 { (std::f64::consts::PI * tau).sin().powi(2) } else { 0.0 };
            if (i == 0 && tau <= 0.5) || (i + 1 == n && tau >= 0.5) {
                1.0
            } else {
                inside
            }
        })
        .filter(|&w| w > 0.0)
        .sum()
}
