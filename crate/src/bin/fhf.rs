//! `fhf`: the native command line of FourierHandFlow.
//!
//! ```text
//! fhf fit    --joints in.json --out flow.json [--method lpf] [--stride 3] [--harmonics 6]
//! fhf sample --flow flow.json --t SECONDS [--what joints|mesh] [--format json|obj]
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

#[derive(Clone, Copy, ValueEnum)]
enum Method {
    /// Weighted least-squares Fourier fit per window (low-pass filter baseline).
    Lpf,
}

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

#[derive(Subcommand)]
enum Cmd {
    /// Fit a HandFlow to per-frame joints.
    Fit {
        #[arg(long)]
        joints: PathBuf,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, value_enum, default_value = "lpf")]
        method: Method,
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
        Cmd::Fit { joints, out, method: Method::Lpf, stride, harmonics } => {
            let seq = JointSequence::from_json(&read(&joints)?)?;
            let flow = HandFlow::fit_lpf(&seq, &FitOptions { stride, harmonics, ..FitOptions::default() })?;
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
