//! `fhf`: the native command line of FourierHandFlow.
//!
//! ```text
//! fhf fit    --joints in.json --out flow.json [--method lpf] [--stride 3] [--harmonics 6]
//! fhf sample --flow flow.json --t SECONDS [--what joints|mesh] [--format json|obj]
//! fhf synth  --out joints.json [--seconds 8] [--fps 30] [--seed 1] [--two-hands] [--no-noise] [--truth t.json]
//! fhf convert-template --glb right.glb --out hand_template.fhft
//! ```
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
        Cmd::ConvertTemplate { glb, out } => {
            let bytes = std::fs::read(&glb).map_err(|e| format!("cannot read {}: {e}", glb.display()))?;
            let t = fourier_hand_flow::template_convert::convert_webxr_hand(&bytes)?;
            write(&out, &t.to_bytes()?)?;
            eprintln!("{} vertices, {} triangles → {}", t.vertex_count(), t.triangles().len(), out.display());
        }
    }
    Ok(())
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
