//! `fhf`: the native command line of FourierHandFlow.
//!
//! ```text
//! fhf fit    --joints in.json --out flow.json [--method lpf|learned|full] [--stride 3] [--harmonics 6]
//! fhf sample --flow flow.json --t SECONDS [--what joints|mesh] [--format json|obj]
//! fhf export --flow flow.json --out hand.glb [--fps 60] [--morph-fps 30] [--track N|all]
//! fhf synth  --out joints.json [--seconds 8] [--fps 30] [--seed 1] [--two-hands] [--no-noise] [--truth t.json]
//! fhf convert-template --glb right.glb --out hand_template.fhft
//! fhf landmarks --image FILE [--model full|lite]
//! fhf track (--frames DIR | --video FILE) --out joints.json [--model full|lite] [--fps 30]
//! ```
//!
//! `landmarks` and `track` run Ψ (MediaPipe's hand models in tract); the ONNX files are read from
//! `--models DIR` (default: the repository's `models/psi`). Video is decoded by Debian's `ffmpeg`
//! (`ffprobe` for size and frame rate, raw RGB frames through a pipe).
//!
//! Every failure prints `error: …` on stderr and exits with status 1 (2 for usage errors).

use clap::{Parser, Subcommand, ValueEnum};
use fourier_hand_flow::joints_json::frame_json;
use fourier_hand_flow::synth::{synthesize, SynthOptions};
use fourier_hand_flow::{FitOptions, HandFlow, HandTemplate, JointSequence};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "fhf", version, about = "FourierHandFlow: continuous 4D hands from per-frame joints")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum Method {
    /// The full model: learned joint flow plus the shape flow network's per-vertex displacement
    /// (models/shape_flow/shape_flow.onnx).
    Full,
    /// The joint flow network refines each window's fit (models/joint_flow/joint_flow.onnx).
    Learned,
    /// Weighted least-squares Fourier fit per window (low-pass filter baseline).
    Lpf,
}

const DEFAULT_JOINT_FLOW: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/joint_flow/joint_flow.onnx");
const DEFAULT_SHAPE_FLOW: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/shape_flow/shape_flow.onnx");

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum Model {
    Full,
    Lite,
}

const DEFAULT_MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/psi");

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum What {
    Joints,
    Mesh,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum Format {
    Json,
    Obj,
}

/// The synthetic sequences a training data set is made of (`fhf dataset`, `fhf shape-dataset`).
#[cfg(feature = "psi")]
#[derive(clap::Args)]
struct WindowsArgs {
    #[arg(long)]
    out: PathBuf,
    #[arg(long, default_value_t = 300)]
    sequences: u64,
    #[arg(long, default_value_t = 0)]
    seed_base: u64,
    #[arg(long, default_value_t = 180)]
    frames: usize,
    /// The noise model of Ψ (from `fhf psi-noise`).
    #[arg(long)]
    noise: PathBuf,
    /// Extra dropout rate (robustness).
    #[arg(long, default_value_t = 0.1)]
    dropout: f32,
    /// Draw each sequence from the wide distribution (`dataset::Scenario::wide`: 15–60 fps, 0.5–2×
    /// motion, 0.75–1.25 hand scale, 0.2–1.5 m, white or AR(1) noise, ×0.5–2 bias) instead of the
    /// narrow one the shipped networks were first trained on (30 fps, 0.35–0.6 m, white noise).
    #[arg(long)]
    wide: bool,
}

#[derive(Subcommand)]
enum Cmd {
    /// Fit a HandFlow to per-frame joints.
    Fit {
        #[arg(long)]
        joints: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// How the windows are fitted. LPF is the default because it is what the measurements
        /// support: the learned stages lose to it out of their training distribution (README,
        /// "Learned joint flow": `fhf eval --ood`, `fhf real-pixels`).
        #[arg(long, value_enum, default_value = "lpf")]
        method: Method,
        /// The joint flow network (ONNX) for --method learned and full.
        #[arg(long, default_value = DEFAULT_JOINT_FLOW)]
        joint_flow: PathBuf,
        /// The shape flow network (ONNX) for --method full.
        #[arg(long, default_value = DEFAULT_SHAPE_FLOW)]
        shape_flow: PathBuf,
        /// Source frames between the 17 samples of a window.
        #[arg(long, default_value_t = 3)]
        stride: usize,
        /// Fourier harmonics N.
        #[arg(long, default_value_t = 6)]
        harmonics: usize,
    },
    /// Print the joints or the skinned mesh at time t (seconds).
    Sample {
        #[arg(long)]
        flow: PathBuf,
        #[arg(long = "t", allow_negative_numbers = true)]
        t: f64,
        #[arg(long, value_enum, default_value = "joints")]
        what: What,
        #[arg(long, value_enum, default_value = "json")]
        format: Format,
    },
    /// Write the animated, skinned hand mesh(es) as glTF binary (.glb); glTF time 0 = the flow's start time.
    Export {
        #[arg(long)]
        flow: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Animation keys per second.
        #[arg(long, default_value_t = 60.0)]
        fps: f64,
        /// Morph frames per second for shape flow [default: min(fps, 30)].
        #[arg(long)]
        morph_fps: Option<f64>,
        /// The track index to export, or "all".
        #[arg(long, default_value = "all")]
        track: String,
    },
    /// Write a synthetic per-frame joints clip of the template (the demo's sample).
    Synth {
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 8.0)]
        seconds: f64,
        #[arg(long, default_value_t = 30.0)]
        fps: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        two_hands: bool,
        #[arg(long)]
        no_noise: bool,
        /// Also write the noise-free ground truth here.
        #[arg(long)]
        truth: Option<PathBuf>,
    },
    /// Ψ on one image: JSON with, per hand, image landmarks (px), joints (m), handedness, score.
    #[cfg(feature = "psi")]
    Landmarks {
        #[arg(long)]
        image: PathBuf,
        #[arg(long, value_enum, default_value = "full")]
        model: Model,
        #[arg(long, default_value = DEFAULT_MODELS)]
        models: PathBuf,
        /// The image is mirrored (selfie view).
        #[arg(long)]
        mirrored: bool,
    },
    /// Ψ with tracking over a folder of frames or a video: writes the per-frame joints JSON.
    #[cfg(feature = "psi")]
    Track {
        /// Folder of images, taken in name order.
        #[arg(long, conflicts_with = "video", required_unless_present = "video")]
        frames: Option<PathBuf>,
        /// A video file (decoded by ffmpeg).
        #[arg(long)]
        video: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, value_enum, default_value = "full")]
        model: Model,
        #[arg(long, default_value = DEFAULT_MODELS)]
        models: PathBuf,
        /// Frame rate of a folder of frames (a video's own rate is used otherwise).
        #[arg(long, default_value_t = 30.0)]
        fps: f64,
        #[arg(long)]
        mirrored: bool,
    },
    /// Real-pixel clips: real photos moved by smooth similarity warps (so the true 2D track is
    /// exact), Ψ on every frame; Ψ's error spectrum over time and the 2D error of raw Ψ, LPF and
    /// learned against the exact track (Markdown on stdout).
    #[cfg(feature = "psi")]
    RealPixels {
        /// Photos with one hand each.
        #[arg(long, num_args = 1.., default_values = [concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/photos/fullcurl.jpg"), concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/photos/halfcurl.jpg"), concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/photos/handSrc.jpg"), concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/photos/nocurl.jpg")])]
        photos: Vec<PathBuf>,
        /// Clips per photo (each its own random warp).
        #[arg(long, default_value_t = 2)]
        clips: u64,
        #[arg(long, default_value_t = 150)]
        frames: usize,
        #[arg(long, default_value_t = 30.0)]
        fps: f64,
        #[arg(long, value_enum, default_value = "lite")]
        model: Model,
        #[arg(long, default_value = DEFAULT_MODELS)]
        models: PathBuf,
        #[arg(long, default_value = DEFAULT_JOINT_FLOW)]
        joint_flow: PathBuf,
    },
    /// Render synthetic sequences, run Ψ on them and fit the noise model of Ψ to its errors.
    #[cfg(feature = "psi")]
    PsiNoise {
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 24)]
        sequences: u64,
        #[arg(long, default_value_t = 90)]
        frames: usize,
        #[arg(long, value_enum, default_value = "full")]
        model: Model,
        #[arg(long, default_value = DEFAULT_MODELS)]
        models: PathBuf,
        /// Also save every 15th rendered frame (PNG) with Ψ's landmarks here.
        #[arg(long)]
        save_frames: Option<PathBuf>,
    },
    /// Write training windows of synthetic sequences (see models/joint_flow/README.md).
    #[cfg(feature = "psi")]
    Dataset {
        #[command(flatten)]
        windows: WindowsArgs,
    },
    /// Write shape flow training windows: fit with the frozen joint flow network, pose flow of
    /// every refined window, ground-truth vertices (see models/shape_flow/README.md).
    #[cfg(feature = "psi")]
    ShapeDataset {
        #[command(flatten)]
        windows: WindowsArgs,
        #[arg(long, default_value = DEFAULT_JOINT_FLOW)]
        joint_flow: PathBuf,
    },
    /// Evaluate raw Ψ, LPF and learned joint flow on held-out synthetic sequences; with the shape
    /// flow network also the meshes (L1-Corr, Chamfer-L1, IoU).
    #[cfg(feature = "psi")]
    Eval {
        #[arg(long)]
        noise: PathBuf,
        #[arg(long, default_value = DEFAULT_JOINT_FLOW)]
        joint_flow: PathBuf,
        /// The shape flow network (ONNX); `none` skips the mesh table.
        #[arg(long, default_value = DEFAULT_SHAPE_FLOW)]
        shape_flow: PathBuf,
        /// Mesh metrics on every k-th frame.
        #[arg(long, default_value_t = 6)]
        mesh_every: usize,
        /// The w/o-pose-flow ablation network (`train.py --no-pose-flow`), if trained.
        #[arg(long)]
        shape_flow_without_pose: Option<PathBuf>,
        #[arg(long, default_value_t = 40)]
        sequences: u64,
        #[arg(long, default_value_t = 180)]
        frames: usize,
        /// Comma-separated extra dropout rates.
        #[arg(long, default_value = "0,0.1,0.3")]
        dropout: String,
        /// Also evaluate LPF with N = 4 and 8 harmonics.
        #[arg(long)]
        ablations: bool,
        /// Only the out-of-distribution suite: each row moves one range out of the training
        /// distribution (noise family, frame rate, depth, hand size, motion speed).
        #[arg(long)]
        ood: bool,
    },
    /// Convert the WebXR generic hand (right.glb) into the template asset.
    ConvertTemplate {
        #[arg(long)]
        glb: PathBuf,
        #[arg(long)]
        out: PathBuf,
    },
}

type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

fn read(path: &PathBuf) -> AnyResult<String> {
    std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()).into())
}

fn write(path: &PathBuf, bytes: &[u8]) -> AnyResult<()> {
    std::fs::write(path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()).into())
}

fn mesh_output(flow: &HandFlow, t: f64, format: Format) -> AnyResult<String> {
    let hands = flow.sample(t);
    let mut json_hands = Vec::new();
    let mut obj = String::from("# fhf sample\n");
    let mut base = 1usize;
    for h in &hands {
        let tmpl = HandTemplate::builtin(h.observation.handedness);
        let v = tmpl.vertex_count();
        let (mut p, mut n) = (vec![0.0f32; 3 * v], vec![0.0f32; 3 * v]);
        flow.mesh(&tmpl, h, &mut p, Some(&mut n))?;
        if format == Format::Obj {
            writeln!(obj, "o {}", h.observation.handedness.as_str())?;
            for c in p.chunks_exact(3) {
                writeln!(obj, "v {} {} {}", c[0], c[1], c[2])?;
            }
            for c in n.chunks_exact(3) {
                writeln!(obj, "vn {} {} {}", c[0], c[1], c[2])?;
            }
            for uv in tmpl.uvs() {
                writeln!(obj, "vt {} {}", uv[0], 1.0 - uv[1])?;
            }
            for tri in tmpl.triangles() {
                let [a, b, c] = tri.map(|i| i as usize + base);
                writeln!(obj, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}")?;
            }
            base += v;
        } else {
            json_hands.push(serde_json::json!({
                "handedness": h.observation.handedness.as_str(),
                "score": h.observation.score,
                "positions": p,
                "normals": n,
                "triangles": tmpl.triangles(),
            }));
        }
    }
    Ok(if format == Format::Obj { obj } else { serde_json::json!({ "t": t, "hands": json_hands }).to_string() + "\n" })
}

fn run(cli: Cli) -> AnyResult<()> {
    match cli.cmd {
        Cmd::Fit { joints, out, method, joint_flow, shape_flow, stride, harmonics } => {
            let seq = JointSequence::from_json(&read(&joints)?)?;
            let opts = FitOptions { stride, harmonics, ..FitOptions::default() };
            // input errors first, whatever the method
            HandFlow::fit_lpf(&seq, &opts)?;
            let flow = if method == Method::Lpf {
                HandFlow::fit_lpf(&seq, &opts)?
            } else {
                if stride != 3 || harmonics != 6 || opts.window != 17 {
                    return Err("--method learned/full is trained for --stride 3 --harmonics 6; use --method lpf for others".into());
                }
                let bytes = std::fs::read(&joint_flow).map_err(|e| format!("cannot read {}: {e}", joint_flow.display()))?;
                let net = fourier_hand_flow::joint_flow::JointFlowNet::from_bytes(&bytes, opts.window, harmonics)?;
                if method == Method::Full {
                    let bytes = std::fs::read(&shape_flow).map_err(|e| format!("cannot read {}: {e}", shape_flow.display()))?;
                    let shaper = fourier_hand_flow::shape_flow::ShapeFlowNet::from_bytes(&bytes, opts.window, harmonics)?;
                    HandFlow::fit_full(&seq, &opts, Some(&net), Some(&shaper))?
                } else {
                    HandFlow::fit(&seq, &opts, Some(&net))?
                }
            };
            write(&out, flow.to_json().as_bytes())?;
            let windows: usize = flow.tracks.iter().flat_map(|t| &t.segments).map(|s| s.windows.len()).sum();
            eprintln!("fitted {} track(s), {windows} window(s) over {:.2} s → {}", flow.tracks.len(), flow.duration(), out.display());
        }
        Cmd::Sample { flow, t, what, format } => {
            if !t.is_finite() {
                return Err("--t must be a finite number of seconds".into());
            }
            let flow = HandFlow::from_json(&read(&flow)?)?;
            let text = match what {
                What::Joints if format == Format::Obj => return Err("--format obj needs --what mesh".into()),
                What::Joints => {
                    let hands: Vec<_> = flow.sample(t).into_iter().map(|h| h.observation).collect();
                    frame_json(&hands) + "\n"
                }
                What::Mesh => mesh_output(&flow, t, format)?,
            };
            print!("{text}");
        }
        Cmd::Export { flow, out, fps, morph_fps, track } => {
            use fourier_hand_flow::gltf_export::{export_glb, ExportOptions};
            let flow = HandFlow::from_json(&read(&flow)?)?;
            let tracks = match track.as_str() {
                "all" => None,
                n => Some(vec![n.parse::<usize>().map_err(|_| format!("--track must be a track index or \"all\", got {n:?}"))?]),
            };
            let e = export_glb(&flow, &ExportOptions { fps, morph_fps, tracks })?;
            write(&out, &e.glb)?;
            eprintln!(
                "exported {} hand(s), {} keys over {:.2} s, morph targets {:?}, {} bytes → {}",
                e.morph_targets.len(), e.frames, flow.end_time() - flow.start_time(), e.morph_targets, e.glb.len(), out.display()
            );
        }
        Cmd::Synth { out, seconds, fps, seed, two_hands, no_noise, truth } => {
            if !(seconds.is_finite() && seconds > 0.0 && seconds <= 3600.0 && fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
                return Err("--seconds must be in (0, 3600] and --fps in (0, 1000]".into());
            }
            let s = synthesize(&SynthOptions { seconds, fps, seed, two_hands, noise: !no_noise, ..SynthOptions::default() });
            write(&out, s.observed.to_json().as_bytes())?;
            if let Some(path) = truth {
                write(&path, s.truth.to_json().as_bytes())?;
            }
            eprintln!("wrote {} frames → {}", s.observed.frames.len(), out.display());
        }
        #[cfg(feature = "psi")]
        Cmd::Landmarks { image, model, models, mirrored } => {
            let mut tracker = psi_cli::tracker(&models, model, true, mirrored)?;
            let img = image::open(&image).map_err(|e| format!("cannot decode {}: {e}", image.display()))?.to_rgb8();
            let hands = tracker.process(&img)?;
            println!("{}", psi_cli::landmarks_json(img.width(), img.height(), &hands));
        }
        #[cfg(feature = "psi")]
        Cmd::Track { frames, video, out, model, models, fps, mirrored } => {
            let mut tracker = psi_cli::tracker(&models, model, false, mirrored)?;
            let seq = match (frames, video) {
                (Some(dir), _) => psi_cli::track_frames(&mut tracker, &dir, fps)?,
                (None, Some(v)) => psi_cli::track_video(&mut tracker, &v)?,
                (None, None) => return Err("give --frames DIR or --video FILE".into()),
            };
            let with_hand = seq.frames.iter().filter(|f| !f.is_empty()).count();
            write(&out, seq.to_json().as_bytes())?;
            eprintln!("tracked {} frames ({with_hand} with a hand) → {}", seq.frames.len(), out.display());
        }
        #[cfg(feature = "psi")]
        Cmd::RealPixels { photos, clips, frames, fps, model, models, joint_flow } => {
            let mut reference = psi_cli::tracker(&models, model, true, false)?;
            let mut tracker = psi_cli::tracker(&models, model, false, false)?;
            for t in [&mut reference, &mut tracker] {
                t.set_options(fourier_hand_flow::psi::TrackerOptions { max_hands: 1, ..t.options().clone() });
            }
            let net = learn_cli::joint_flow_net(&joint_flow)?;
            let own = learn_cli::joint_flow_net(&joint_flow)?.with_translation(fourier_hand_flow::joint_flow::Translation::Network);
            print!("{}", learn_cli::real_pixels(&photos, &mut reference, &mut tracker, &net, &own, clips, frames, fps)?);
        }
        #[cfg(feature = "psi")]
        Cmd::PsiNoise { out, sequences, frames, model, models, save_frames } => {
            let mut tracker = psi_cli::tracker(&models, model, false, false)?;
            let noise = learn_cli::psi_noise(&mut tracker, sequences, frames, save_frames.as_deref())?;
            write(&out, (serde_json::to_string_pretty(&noise)? + "\n").as_bytes())?;
            eprintln!("Ψ detected the hand in {:.1} % of frames; noise model → {}", 100.0 * noise.detection_rate, out.display());
        }
        #[cfg(feature = "psi")]
        Cmd::Dataset { windows: w } => {
            let noise: fourier_hand_flow::dataset::noise::NoiseModel = serde_json::from_str(&read(&w.noise)?)?;
            let n = learn_cli::dataset(&w.out, w.seed_base, w.sequences, w.frames, &noise, w.dropout, w.wide)?;
            eprintln!("{n} windows from {} sequences → {}", w.sequences, w.out.display());
        }
        #[cfg(feature = "psi")]
        Cmd::ShapeDataset { windows: w, joint_flow } => {
            let noise: fourier_hand_flow::dataset::noise::NoiseModel = serde_json::from_str(&read(&w.noise)?)?;
            let net = learn_cli::joint_flow_net(&joint_flow)?;
            let n = learn_cli::shape_dataset(&w.out, w.seed_base, w.sequences, w.frames, &noise, &net, w.dropout, w.wide)?;
            eprintln!("{n} windows from {} sequences → {}", w.sequences, w.out.display());
        }
        #[cfg(feature = "psi")]
        Cmd::Eval { noise, joint_flow, shape_flow, mesh_every, shape_flow_without_pose, sequences, frames, dropout, ablations, ood } => {
            let noise: fourier_hand_flow::dataset::noise::NoiseModel = serde_json::from_str(&read(&noise)?)?;
            let net = learn_cli::joint_flow_net(&joint_flow)?;
            if ood {
                let own = learn_cli::joint_flow_net(&joint_flow)?.with_translation(fourier_hand_flow::joint_flow::Translation::Network);
                print!("{}", learn_cli::ood_table(&noise, &net, &own, sequences, frames)?);
                return Ok(());
            }
            let rates: Vec<f32> = dropout.split(',').map(|r| r.trim().parse()).collect::<Result<_, _>>()?;
            print!("{}", learn_cli::eval_table(&noise, &net, sequences, frames, &rates, ablations)?);
            if shape_flow.as_os_str() != "none" {
                let shaper = learn_cli::shape_flow_net(&shape_flow)?;
                let ablation = shape_flow_without_pose.as_deref().map(learn_cli::shape_flow_net).transpose()?;
                let ablation = ablation.as_ref().map(|a| a as &dyn fourier_hand_flow::flow::WindowShaper);
                print!("\n{}", learn_cli::mesh_table(&noise, &net, &shaper, ablation, sequences, frames, mesh_every, &rates)?);
            }
        }
        Cmd::ConvertTemplate { glb, out } => {
            let bytes = std::fs::read(&glb).map_err(|e| format!("cannot read {}: {e}", glb.display()))?;
            let t = fourier_hand_flow::template_convert::convert_webxr_hand(&bytes)?;
            write(&out, &t.to_bytes()?)?;
            eprintln!("{} vertices, {} triangles → {}", t.vertex_count(), t.triangles().len(), out.display());
        }
    }
    Ok(())
}

#[cfg(feature = "psi")]
mod psi_cli {
    //! The Ψ subcommands' plumbing: model loading, JSON output, frame sources.
    use super::{AnyResult, Model};
    use fourier_hand_flow::joints_json::{HandObservation, JointSequence};
    use fourier_hand_flow::psi::{HandLandmarks, HandTracker, TrackerOptions};
    use std::io::Read;
    use std::path::Path;
    use std::process::{Command, Stdio};

    pub fn tracker(dir: &Path, model: Model, static_mode: bool, mirrored: bool) -> AnyResult<HandTracker> {
        let v = if model == Model::Full { "full" } else { "lite" };
        let read = |name: String| std::fs::read(dir.join(&name)).map_err(|e| format!("cannot read {}: {e}", dir.join(&name).display()));
        let palm = read(format!("palm_detection_{v}.onnx"))?;
        let lm = read(format!("hand_landmark_{v}.onnx"))?;
        Ok(HandTracker::from_bytes(&palm, &lm, TrackerOptions { static_mode, mirrored, ..TrackerOptions::default() })?)
    }

    pub fn landmarks_json(w: u32, h: u32, hands: &[HandLandmarks]) -> String {
        let hands: Vec<_> = hands
            .iter()
            .map(|h| {
                serde_json::json!({
                    "handedness": h.handedness.as_str(),
                    "handedness_score": h.handedness_score,
                    "score": h.score,
                    "image_landmarks": h.image_landmarks,
                    "joints": h.joints.iter().map(|j| j.to_array()).collect::<Vec<_>>(),
                    "world": h.world,
                })
            })
            .collect();
        serde_json::json!({ "width": w, "height": h, "hands": hands }).to_string()
    }

    fn observations(hands: Vec<HandLandmarks>) -> Vec<HandObservation> {
        hands.into_iter().map(|h| HandObservation { handedness: h.handedness, score: h.score.clamp(0.0, 1.0), joints: h.joints }).collect()
    }

    pub fn track_frames(t: &mut HandTracker, dir: &Path, fps: f64) -> AnyResult<JointSequence> {
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| matches!(p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref(), Some("jpg" | "jpeg" | "png")))
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(format!("no .jpg or .png frames in {}", dir.display()).into());
        }
        let mut frames = Vec::with_capacity(files.len());
        for (i, f) in files.iter().enumerate() {
            let img = image::open(f).map_err(|e| format!("cannot decode {}: {e}", f.display()))?.to_rgb8();
            frames.push(observations(t.process(&img)?));
            eprint!("\rframe {}/{}", i + 1, files.len());
        }
        eprintln!();
        Ok(JointSequence { fps, frames })
    }

    pub fn track_video(t: &mut HandTracker, video: &Path) -> AnyResult<JointSequence> {
        let probe = Command::new("ffprobe")
            .args(["-v", "error", "-select_streams", "v:0", "-show_entries", "stream=width,height,r_frame_rate", "-of", "csv=p=0"])
            .arg(video)
            .output()
            .map_err(|e| format!("cannot run ffprobe (apt-get install ffmpeg): {e}"))?;
        let text = String::from_utf8_lossy(&probe.stdout);
        let parts: Vec<&str> = text.trim().split(',').collect();
        if !probe.status.success() || parts.len() < 3 {
            return Err(format!("ffprobe cannot read {}: {}", video.display(), String::from_utf8_lossy(&probe.stderr).trim()).into());
        }
        let (w, h): (u32, u32) = (parts[0].parse()?, parts[1].parse()?);
        let fps = match parts[2].split_once('/') {
            Some((a, b)) => a.parse::<f64>()? / b.parse::<f64>()?.max(1e-9),
            None => parts[2].parse()?,
        };
        if w == 0 || h == 0 || !(fps.is_finite() && fps > 0.0) {
            return Err(format!("{} has no usable video stream ({w}×{h} at {fps} fps)", video.display()).into());
        }
        let mut child = Command::new("ffmpeg")
            .args(["-v", "error", "-i"])
            .arg(video)
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "pipe:1"])
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| format!("cannot run ffmpeg: {e}"))?;
        let mut out = child.stdout.take().expect("piped");
        let mut buf = vec![0u8; (w * h * 3) as usize];
        let mut frames = Vec::new();
        while out.read_exact(&mut buf).is_ok() {
            let img = image::RgbImage::from_raw(w, h, buf.clone()).expect("sized");
            frames.push(observations(t.process(&img)?));
            eprint!("\rframe {}", frames.len());
        }
        eprintln!();
        child.wait()?;
        if frames.is_empty() {
            return Err(format!("{} has no decodable frames", video.display()).into());
        }
        Ok(JointSequence { fps, frames })
    }
}

#[cfg(feature = "psi")]
mod learn_cli {
    //! Data set, noise model and evaluation plumbing for the joint flow network.
    use super::AnyResult;
    use fourier_hand_flow::dataset::noise::NoiseModel;
    use fourier_hand_flow::dataset::noise::NoiseVariant;
    use fourier_hand_flow::dataset::{evaluate, evaluate_in, make_sequence, make_sequence_in, observe, observe_variant, Scenario, Scene, Sequence, WindowWriter, TEST_SEED_BASE};
    use fourier_hand_flow::joints_json::JointSequence;
    use fourier_hand_flow::flow::WindowRefiner;
    use fourier_hand_flow::psi::HandTracker;
    use fourier_hand_flow::skeleton::Joints;
    use fourier_hand_flow::FitOptions;
    use std::fmt::Write as _;
    use std::path::Path;

    pub fn psi_noise(t: &mut HandTracker, sequences: u64, frames: usize, save: Option<&Path>) -> AnyResult<NoiseModel> {
        if let Some(dir) = save {
            std::fs::create_dir_all(dir)?;
        }
        let mut pairs: Vec<Vec<(Joints, Option<Joints>)>> = Vec::new();
        for s in 0..sequences {
            // seeds of their own, apart from training and test
            let seq = make_sequence(2_000_000 + s, frames, 30.0, 0.0);
            t.reset();
            let (side, truth) = &seq.truth()[0];
            let mut run = Vec::new();
            for f in 0..frames {
                let img = seq.render(f);
                let hands = t.process(&img)?;
                // Ψ's handedness can be wrong on renders: take the detection nearest the hand
                let best = hands.iter().min_by(|a, b| {
                    let d = |h: &fourier_hand_flow::psi::HandLandmarks| (h.joints[9] - truth[f][9]).length();
                    d(a).total_cmp(&d(b))
                });
                run.push((truth[f], best.filter(|h| (h.joints[9] - truth[f][9]).length() < 0.25).map(|h| h.joints)));
                if let (Some(dir), true) = (save, f % 15 == 0) {
                    let mut img = img.clone();
                    for h in &hands {
                        for p in &h.image_landmarks {
                            let (x, y) = (p[0].round() as i64, p[1].round() as i64);
                            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (-1, 0), (0, -1)] {
                                if let Some(px) = img.get_pixel_mut_checked((x + dx).max(0) as u32, (y + dy).max(0) as u32) {
                                    *px = image::Rgb([0, 255, 0]);
                                }
                            }
                        }
                    }
                    img.save(dir.join(format!("seq{s:03}_f{f:03}_{}.png", side.as_str())))?;
                }
            }
            pairs.push(run);
            eprint!("\rsequence {}/{sequences}", s + 1);
        }
        eprintln!();
        let n: usize = pairs.iter().map(Vec::len).sum();
        NoiseModel::fit(&pairs, format!("fitted by `fhf psi-noise` to Ψ (MediaPipe models in tract) on {n} rendered frames of {sequences} synthetic sequences"))
            .ok_or_else(|| "Ψ detected no hand in any rendered frame; no noise model can be fitted".into())
    }

    /// Training sequence `s` and its Ψ-like observations: the narrow distribution (30 fps, the
    /// fitted noise) or, `wide`, a draw of `Scenario::wide`. Extra dropout 0, ½ or 1 × `dropout`.
    fn training_sequence(s: u64, frames: usize, noise: &NoiseModel, dropout: f32, wide: bool) -> (Sequence, JointSequence) {
        let rate = dropout * (s % 3) as f32 / 2.0;
        if wide {
            let sc = Scenario::wide(&mut fastrand::Rng::with_seed(s ^ 0x00D1_57), rate);
            let seq = make_sequence_in(s, frames, &sc.scene, 0.3);
            let obs = observe_variant(&seq, noise, &sc.variant, s, rate);
            (seq, obs)
        } else {
            let seq = make_sequence(s, frames, 30.0, 0.3);
            let obs = observe(&seq, noise, s, rate);
            (seq, obs)
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub fn dataset(out: &Path, seed_base: u64, sequences: u64, frames: usize, noise: &NoiseModel, dropout: f32, wide: bool) -> AnyResult<usize> {
        if seed_base + sequences > TEST_SEED_BASE {
            return Err(format!("training seeds must stay below {TEST_SEED_BASE} (the test set)").into());
        }
        let opts = FitOptions::default();
        let mut w = WindowWriter::create(out)?;
        for s in seed_base..seed_base + sequences {
            let (seq, obs) = training_sequence(s, frames, noise, dropout, wide);
            w.add(&obs, &seq.truth(), &opts, 8)?;
            eprint!("\rsequence {}/{sequences}: {} windows", s - seed_base + 1, w.count());
        }
        eprintln!();
        let n = w.finish()?;
        let meta = serde_json::json!({
            "count": n, "T": opts.window, "J": 21, "harmonics": opts.harmonics, "stride": opts.stride,
            "seed_base": seed_base, "sequences": sequences, "frames": frames, "fps": if wide { serde_json::json!("15-60") } else { serde_json::json!(30) },
            "dropout": dropout, "wide": wide, "noise_model": noise.source, "made_by": "fhf dataset",
        });
        std::fs::write(out.join("meta.json"), serde_json::to_string_pretty(&meta)? + "\n")?;
        Ok(n)
    }

    pub fn joint_flow_net(path: &Path) -> AnyResult<fourier_hand_flow::joint_flow::JointFlowNet> {
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Ok(fourier_hand_flow::joint_flow::JointFlowNet::from_bytes(&bytes, 17, 6)?)
    }

    pub fn shape_flow_net(path: &Path) -> AnyResult<fourier_hand_flow::shape_flow::ShapeFlowNet> {
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Ok(fourier_hand_flow::shape_flow::ShapeFlowNet::from_bytes(&bytes, 17, 6)?)
    }

    #[allow(clippy::too_many_arguments)]
    pub fn shape_dataset(out: &Path, seed_base: u64, sequences: u64, frames: usize, noise: &NoiseModel, net: &dyn WindowRefiner, dropout: f32, wide: bool) -> AnyResult<usize> {
        use fourier_hand_flow::dataset::shape::{ShapeWindowWriter, QUERIES_PER_WINDOW};
        if seed_base + sequences > TEST_SEED_BASE {
            return Err(format!("training seeds must stay below {TEST_SEED_BASE} (the test set)").into());
        }
        let opts = FitOptions::default();
        let mut w = ShapeWindowWriter::create(out, seed_base)?;
        for s in seed_base..seed_base + sequences {
            let (seq, obs) = training_sequence(s, frames, noise, dropout, wide);
            if let Ok(flow) = fourier_hand_flow::HandFlow::fit(&obs, &opts, Some(net)) {
                w.add(&seq, &flow)?;
            }
            eprint!("\rsequence {}/{sequences}: {} windows", s - seed_base + 1, w.count());
        }
        eprintln!();
        let n = w.finish()?;
        let meta = serde_json::json!({
            "count": n, "T": opts.window, "S": QUERIES_PER_WINDOW, "J": 21, "Q": fourier_hand_flow::flow::QUERY_FEATURES,
            "harmonics": opts.harmonics, "stride": opts.stride, "seed_base": seed_base, "sequences": sequences,
            "frames": frames, "fps": if wide { serde_json::json!("15-60") } else { serde_json::json!(30) }, "dropout": dropout, "wide": wide,
            "noise_model": noise.source, "made_by": "fhf shape-dataset",
            "vertices": fourier_hand_flow::HandTemplate::builtin_ref(fourier_hand_flow::Handedness::Right).vertex_count(),
        });
        std::fs::write(out.join("meta.json"), serde_json::to_string_pretty(&meta)? + "\n")?;
        Ok(n)
    }

    #[allow(clippy::too_many_arguments)]
    pub fn mesh_table(
        noise: &NoiseModel,
        net: &dyn WindowRefiner,
        shaper: &dyn fourier_hand_flow::flow::WindowShaper,
        ablation: Option<&dyn fourier_hand_flow::flow::WindowShaper>,
        sequences: u64,
        frames: usize,
        every: usize,
        rates: &[f32],
    ) -> AnyResult<String> {
        use fourier_hand_flow::dataset::shape::{evaluate_meshes, MESH_METHODS};
        let mut s = String::new();
        writeln!(s, "| dropout | method | L1-Corr (mm) | CD (mm) | IoU (%) | L1-Corr abs. (mm) | frames |")?;
        writeln!(s, "|---:|---|---:|---:|---:|---:|---:|")?;
        for &r in rates {
            let errs = evaluate_meshes(TEST_SEED_BASE..TEST_SEED_BASE + sequences, frames, every, noise, r, net, shaper, ablation)?;
            for (name, e) in MESH_METHODS.iter().zip(&errs).filter(|(_, e)| e.frames() > 0) {
                writeln!(s, "| {:.0} % | {name} | {:.2} | {:.2} | {:.1} | {:.2} | {} |", 100.0 * r, e.corr_mm(), e.chamfer_mm(), e.iou_percent(), e.corr_abs_mm(), e.frames())?;
            }
        }
        Ok(s)
    }

    /// The out-of-distribution scenarios of `fhf eval --ood`: one range moved at a time (against the
    /// wide training distribution of `dataset::Scenario::wide`), the same clip duration (`frames` at
    /// 30 fps) at every frame rate. Errors are drawn from the Ψ noise model (simulated).
    pub fn ood_scenarios() -> Vec<(&'static str, Scenario)> {
        let base = Scenario { scene: Scene::training(30.0), variant: NoiseVariant::FITTED, extra_dropout: 0.0 };
        let scene = |f: &dyn Fn(&mut Scene)| {
            let mut s = base;
            f(&mut s.scene);
            s
        };
        vec![
            // the narrow distribution the first network was trained on; inside the wide one
            ("narrow: 30 fps, 0.35–0.6 m, scale 0.85–1.15, fitted white noise", base),
            // noise families held out of the wide training distribution (AR(1) ρ ≤ 0.8, bias ×0.5–2)
            ("AR(1) noise, ρ = 0.9 per frame (held out)", Scenario { variant: NoiseVariant { ar1: 0.9, ..NoiseVariant::FITTED }, ..base }),
            ("depth bias ×3 (held out)", Scenario { variant: NoiseVariant { bias_scale: 3.0, ..NoiseVariant::FITTED }, ..base }),
            // the edges of the wide ranges
            ("15 fps", scene(&|s| s.fps = 15.0)),
            ("60 fps", scene(&|s| s.fps = 60.0)),
            ("far: 0.8–1.5 m", scene(&|s| s.depth = (0.8, 1.5))),
            // outside every training range
            ("10 fps (below the trained 15–60)", scene(&|s| s.fps = 10.0)),
            ("90 fps (above the trained 15–60)", scene(&|s| s.fps = 90.0)),
            ("very near: 0.1–0.18 m (below the trained 0.2)", scene(&|s| s.depth = (0.1, 0.18))),
            ("very far: 1.6–2.5 m (beyond the trained 1.5)", scene(&|s| s.depth = (1.6, 2.5))),
            ("small hands: scale 0.6–0.72 (below the trained 0.75)", scene(&|s| s.scale = (0.6, 0.72))),
            ("large hands: scale 1.28–1.45 (above the trained 1.25)", scene(&|s| s.scale = (1.28, 1.45))),
            ("fast motion: 3× (above the trained 2×)", scene(&|s| s.speed = 3.0)),
            ("slow motion: 0.3× (below the trained 0.5×)", scene(&|s| s.speed = 0.3)),
        ]
    }

    /// `net`: the shipped network (translation from the WLS fit); `own`: the same network keeping its
    /// own translation, for the comparison row.
    pub fn ood_table(noise: &NoiseModel, net: &dyn WindowRefiner, own: &dyn WindowRefiner, sequences: u64, frames: usize) -> AnyResult<String> {
        let mut s = String::new();
        writeln!(s, "| scenario | method | MPJPE rel. (mm) | MPJPE abs. (mm) | accel. error (mm/frame²) | rel. / LPF | abs. / LPF |")?;
        writeln!(s, "|---|---|---:|---:|---:|---:|---:|")?;
        for (name, sc) in ood_scenarios() {
            let n = ((frames as f64) * sc.scene.fps / 30.0).round() as usize;
            let [raw, lpf, lrn] = evaluate_in(TEST_SEED_BASE..TEST_SEED_BASE + sequences, n, noise, &sc, &FitOptions::default(), Some(net))?;
            let [_, _, lrn_own] = evaluate_in(TEST_SEED_BASE..TEST_SEED_BASE + sequences, n, noise, &sc, &FitOptions::default(), Some(own))?;
            for (method, e) in [("Ψ noise model (simulated)", &raw), ("LPF (N = 6)", &lpf), ("learned (N = 6)", &lrn), ("learned, the network's own translation", &lrn_own)] {
                let (r, a) = (e.mpjpe_rel_mm() / lpf.mpjpe_rel_mm(), e.mpjpe_abs_mm() / lpf.mpjpe_abs_mm());
                writeln!(s, "| {name} | {method} | {:.2} | {:.2} | {:.3} | {r:.2}× | {a:.2}× |", e.mpjpe_rel_mm(), e.mpjpe_abs_mm(), e.accel_mm())?;
            }
            eprintln!(
                "[ood] {name}: LPF {:.2} / {:.2} mm, learned {:.2} / {:.2} mm (own translation {:.2} / {:.2})",
                lpf.mpjpe_rel_mm(),
                lpf.mpjpe_abs_mm(),
                lrn.mpjpe_rel_mm(),
                lrn.mpjpe_abs_mm(),
                lrn_own.mpjpe_rel_mm(),
                lrn_own.mpjpe_abs_mm()
            );
        }
        Ok(s)
    }

    /// `fhf real-pixels`: Ψ's error spectrum on real-pixel clips and the 2D errors of the methods.
    pub fn real_pixels(photos: &[std::path::PathBuf], reference: &mut HandTracker, tracker: &mut HandTracker, net: &dyn WindowRefiner, own: &dyn WindowRefiner, clips: u64, frames: usize, fps: f64) -> AnyResult<String> {
        use fourier_hand_flow::dataset::real_pixels::{error_spectrum, intrinsics, make_clip, project, Errors2d, Warp};
        use fourier_hand_flow::dataset::{flow_predictions, raw_predictions};
        use fourier_hand_flow::joints_json::{HandObservation, JointSequence};
        use fourier_hand_flow::HandFlow;
        let mut made = Vec::new();
        let mut errs: [Errors2d; 4] = Default::default();
        let mut depths: Vec<(f32, f32, f32, f32)> = Vec::new(); // per clip: median wrist depth of Ψ, LPF, learned, learned (own translation)
        let median = |mut v: Vec<f32>| {
            v.sort_by(f32::total_cmp);
            v.get(v.len() / 2).copied().unwrap_or(f32::NAN)
        };
        for (i, path) in photos.iter().enumerate() {
            let photo = image::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?.to_rgb8();
            for c in 0..clips {
                let mut rng = fastrand::Rng::with_seed(1000 * i as u64 + c);
                let warp = Warp::random(&mut rng);
                let Some(clip) = make_clip(&photo, reference, tracker, &warp, frames, fps)? else {
                    eprintln!("[real-pixels] {}: no hand in the photo, skipped", path.display());
                    break;
                };
                let seq = JointSequence {
                    fps,
                    frames: clip.psi.iter().map(|p| p.iter().map(|(_, j)| HandObservation { handedness: clip.side, score: 1.0, joints: *j }).collect()).collect(),
                };
                let detected = clip.psi.iter().filter(|p| p.is_some()).count();
                let k = intrinsics(clip.size);
                let raw = raw_predictions(&seq, clip.side);
                let opts = FitOptions::default();
                let lpf = flow_predictions(&HandFlow::fit_lpf(&seq, &opts)?, clip.side, frames);
                let lrn = flow_predictions(&HandFlow::fit(&seq, &opts, Some(net))?, clip.side, frames);
                let lrn_own = flow_predictions(&HandFlow::fit(&seq, &opts, Some(own))?, clip.side, frames);
                for (e, pred) in errs.iter_mut().zip([&raw, &lpf, &lrn, &lrn_own]) {
                    e.add(&project(&k, pred), &clip.truth);
                }
                let wrist = |p: &[Option<Joints>]| median(p.iter().flatten().map(|j| j[0].z).collect());
                depths.push((wrist(&raw), wrist(&lpf), wrist(&lrn), wrist(&lrn_own)));
                let d = depths.last().unwrap();
                eprintln!(
                    "[real-pixels] {} clip {c}: Ψ found the hand in {detected}/{frames} frames, wrist at {:.2} m (LPF {:.2}, learned {:.2}, own translation {:.2})",
                    path.file_name().unwrap_or_default().to_string_lossy(),
                    d.0,
                    d.1,
                    d.2,
                    d.3
                );
                made.push(clip);
            }
        }
        if made.is_empty() {
            return Err("Ψ found no hand in any photo".into());
        }
        let edges = [0.0, 0.5, 1.0, 2.0, 4.0, 8.0, fps / 2.0 + 1e-9];
        let sp = error_spectrum(&made, &edges);
        let total: f64 = sp.bands.iter().map(|b| b.2).sum();
        let mut s = String::new();
        writeln!(s, "Real-pixel clips: {} clips of {frames} frames at {fps} fps from {} photos (smooth similarity warps; the exact 2D track is the photo's static-mode landmarks moved by the warp).\n", made.len(), photos.len())?;
        writeln!(s, "Ψ's 2D error about its per-clip mean, power per frequency band (px², mean over joints and axes; lag-1 autocorrelation {:.2}; the fixed per-clip offset is {:.1} px² more):\n", sp.lag1, sp.offset_power)?;
        writeln!(s, "| band (Hz) | power (px²) | share |")?;
        writeln!(s, "|---|---:|---:|")?;
        for (a, b, p) in &sp.bands {
            writeln!(s, "| {a:.1}–{b:.1} | {p:.3} | {:.1} % |", 100.0 * p / total.max(1e-12))?;
        }
        writeln!(s, "\n| method | 2D error (px) | 2D accel. error (px/frame²) | error / raw | accel. / raw |")?;
        writeln!(s, "|---|---:|---:|---:|---:|")?;
        for (name, e) in ["raw Ψ (tracking, real pixels)", "LPF (N = 6)", "learned (N = 6; full has the same joints)", "learned, the network's own translation"].iter().zip(&errs) {
            writeln!(s, "| {name} | {:.2} | {:.3} | {:.2}× | {:.2}× |", e.px(), e.accel(), e.px() / errs[0].px(), e.accel() / errs[0].accel())?;
        }
        let mean = |f: fn(&(f32, f32, f32, f32)) -> f32| depths.iter().map(f).sum::<f32>() / depths.len() as f32;
        writeln!(
            s,
            "\nMedian wrist depth per clip, mean over clips: Ψ {:.3} m, LPF {:.3} m, learned {:.3} m, learned with its own translation {:.3} m.",
            mean(|d| d.0),
            mean(|d| d.1),
            mean(|d| d.2),
            mean(|d| d.3)
        )?;
        Ok(s)
    }

    pub fn eval_table(noise: &NoiseModel, net: &dyn WindowRefiner, sequences: u64, frames: usize, rates: &[f32], ablations: bool) -> AnyResult<String> {
        let mut s = String::new();
        writeln!(s, "| dropout | method | MPJPE rel. (mm) | MPJPE abs. (mm) | accel. error (mm/frame²) | coverage |")?;
        writeln!(s, "|---:|---|---:|---:|---:|---:|")?;
        let seeds = || TEST_SEED_BASE..TEST_SEED_BASE + sequences;
        for &r in rates {
            let [raw, lpf, lrn] = evaluate(seeds(), frames, noise, r, &FitOptions::default(), Some(net))?;
            for (name, e) in [("Ψ noise model (simulated)", &raw), ("LPF (N = 6)", &lpf), ("learned (N = 6)", &lrn)] {
                writeln!(s, "| {:.0} % | {name} | {:.2} | {:.2} | {:.3} | {:.1} % |", 100.0 * r, e.mpjpe_rel_mm(), e.mpjpe_abs_mm(), e.accel_mm(), 100.0 * e.coverage())?;
            }
            if ablations {
                for n in [4usize, 8] {
                    let o = FitOptions { harmonics: n, ..FitOptions::default() };
                    let [_, lpf, _] = evaluate(seeds(), frames, noise, r, &o, None)?;
                    writeln!(s, "| {:.0} % | LPF (N = {n}) | {:.2} | {:.2} | {:.3} | {:.1} % |", 100.0 * r, lpf.mpjpe_rel_mm(), lpf.mpjpe_abs_mm(), lpf.accel_mm(), 100.0 * lpf.coverage())?;
                }
            }
        }
        Ok(s)
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
