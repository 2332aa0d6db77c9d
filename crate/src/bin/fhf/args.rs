//! The command line's arguments: every subcommand and option of `fhf` (clap derive).

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "fhf", version, about = "FourierHandFlow: continuous 4D hands from per-frame joints")]
pub struct Cli {
    #[command(subcommand)]
    pub cmd: Cmd,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum Method {
    /// The full model: learned joint flow plus the shape flow network's per-vertex displacement
    /// (models/shape_flow/shape_flow.onnx).
    Full,
    /// The joint flow network refines each window's fit (models/joint_flow/joint_flow.onnx).
    Learned,
    /// Weighted least-squares Fourier fit per window (low-pass filter baseline).
    Lpf,
    /// The per-frame joints themselves, no temporal model (what the flows are compared against).
    Raw,
}

pub const DEFAULT_JOINT_FLOW: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/joint_flow/joint_flow.onnx");
pub const DEFAULT_SHAPE_FLOW: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/shape_flow/shape_flow.onnx");

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum Model {
    Full,
    Lite,
}

impl Model {
    /// The estimator's name for the same pair of models.
    pub const fn variant(self) -> fourier_hand_flow::psi::ModelVariant {
        match self {
            Self::Full => fourier_hand_flow::psi::ModelVariant::Full,
            Self::Lite => fourier_hand_flow::psi::ModelVariant::Lite,
        }
    }
}

/// `--stride`: source frames between the 17 samples of a window, or `auto`: an LPF fit chooses
/// it per input among 2–6 from its own residuals, a learned fit takes the stride nearest its
/// trained 0.1 s sample spacing up to that choice (`fourier_hand_flow::window_choice`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stride {
    Fixed(usize),
    Auto,
}

impl std::str::FromStr for Stride {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "auto" {
            return Ok(Stride::Auto);
        }
        s.parse().map(Stride::Fixed).map_err(|_| format!("a stride is a whole number of frames or \"auto\", got {s:?}"))
    }
}

impl Stride {
    /// The fit options with this stride (`auto`: the options' `auto_stride`, `stride` left at 3).
    pub fn options(self) -> fourier_hand_flow::FitOptions {
        let d = fourier_hand_flow::FitOptions::default();
        match self {
            Stride::Fixed(stride) => fourier_hand_flow::FitOptions { stride, ..d },
            Stride::Auto => fourier_hand_flow::FitOptions { auto_stride: true, ..d },
        }
    }
}

pub const DEFAULT_MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/psi");

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum What {
    Joints,
    Mesh,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum Format {
    Json,
    Obj,
}

/// The model pair of the commands that run Ψ on rendered frames (`psi-noise`, `psi-rendered`,
/// `hint-probe`): the full models unless asked, those the noise model was fitted with.
#[cfg(feature = "tract")]
#[derive(clap::Args)]
pub struct RenderedPsi {
    #[arg(long, value_enum, default_value = "full")]
    pub model: Model,
    #[arg(long, default_value = DEFAULT_MODELS)]
    pub models: PathBuf,
}

/// The synthetic sequences a training data set is made of (`fhf dataset`, `fhf shape-dataset`).
#[cfg(feature = "tract")]
#[derive(clap::Args)]
pub struct WindowsArgs {
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 300)]
    pub sequences: u64,
    #[arg(long, default_value_t = 0)]
    pub seed_base: u64,
    #[arg(long, default_value_t = 180)]
    pub frames: usize,
    /// The noise model of Ψ (from `fhf psi-noise`).
    #[arg(long)]
    pub noise: PathBuf,
    /// Extra dropout rate (robustness).
    #[arg(long, default_value_t = 0.1)]
    pub dropout: f32,
    /// Draw each sequence from the wide distribution (`dataset::Scenario::wide`: 15–60 fps, 0.5–2×
    /// motion, 0.75–1.25 hand scale, 0.2–1.5 m, white or AR(1) noise, ×0.5–2 bias) instead of the
    /// narrow one the shipped networks were first trained on (30 fps, 0.35–0.6 m, white noise).
    #[arg(long)]
    pub wide: bool,
    /// With --wide: the lowest noise level drawn (log-uniform up to 2; `dataset::Scenario::wide_levels`).
    #[arg(long, default_value_t = fourier_hand_flow::dataset::WIDE_NOISE_LEVELS.0)]
    pub min_level: f32,
}

impl WindowsArgs {
    /// The lowest noise level of a wide data set, `None` for the narrow one; an error for a
    /// --min-level outside (0, 2] or given without --wide.
    pub fn wide_min_level(&self) -> Result<Option<f32>, String> {
        let (default, top) = fourier_hand_flow::dataset::WIDE_NOISE_LEVELS;
        if !(self.min_level > 0.0 && self.min_level <= top) {
            return Err(format!("--min-level must be in (0, {top}], got {}", self.min_level));
        }
        if !self.wide && self.min_level != default {
            return Err("--min-level needs --wide".into());
        }
        Ok(self.wide.then_some(self.min_level))
    }
}

#[derive(Subcommand)]
pub enum Cmd {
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
        /// Source frames between the 17 samples of a window, or `auto`: chosen per input among
        /// 2–6 from the fit's residuals, for learned and full the stride nearest the networks'
        /// trained 0.1 s sample spacing up to that choice (README, "Window length per input").
        /// Default `auto` (at or below stride 3 on every measured row, every method); learned
        /// and full take `auto` or 3.
        #[arg(long)]
        stride: Option<Stride>,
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
    #[cfg(feature = "tract")]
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
    #[cfg(feature = "tract")]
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
    #[cfg(feature = "tract")]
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
        /// Window stride of the LPF and learned fits (the fit's default 3; the network was trained at
        /// 3), or `auto`: chosen per clip (LPF from its residuals, the learned flow from that and
        /// the frame rate).
        #[arg(long, default_value = "3")]
        stride: Stride,
    },
    /// The tracker's next-frame ROI from the last landmarks against predictions (the flow's
    /// extrapolation, constant velocity of the last two frames), on real photos moved by fast
    /// warps: palm runs, lost tracks and 2D error (issue #14).
    #[cfg(feature = "tract")]
    RoiEval {
        /// Photos with one hand each.
        #[arg(long, num_args = 1.., default_values = [concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/photos/fullcurl.jpg"), concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/photos/halfcurl.jpg"), concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/photos/handSrc.jpg"), concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/photos/nocurl.jpg")])]
        photos: Vec<PathBuf>,
        /// Clips per photo and speed (each its own random warp).
        #[arg(long, default_value_t = 2)]
        clips: u64,
        #[arg(long, default_value_t = 120)]
        frames: usize,
        #[arg(long, default_value_t = 30.0)]
        fps: f64,
        /// Factors on the warps' frequencies (1: `Warp::random`, a hand moving in front of a webcam).
        #[arg(long, num_args = 1.., value_delimiter = ',', default_values_t = [1.0, 3.0, 6.0])]
        speeds: Vec<f32>,
        #[arg(long, value_enum, default_value = "lite")]
        model: Model,
        #[arg(long, default_value = DEFAULT_MODELS)]
        models: PathBuf,
    },
    /// Render synthetic sequences, run Ψ on them and fit the noise model of Ψ to its errors.
    #[cfg(feature = "tract")]
    PsiNoise {
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 24)]
        sequences: u64,
        #[arg(long, default_value_t = 90)]
        frames: usize,
        #[command(flatten)]
        psi: RenderedPsi,
        /// Also save every 15th rendered frame (PNG) with Ψ's landmarks here.
        #[arg(long)]
        save_frames: Option<PathBuf>,
    },
    /// Ψ itself (not its noise model) on held-out rendered sequences with exact 3D truth: raw Ψ, LPF
    /// and the learned flow, per scene row (issue #11).
    #[cfg(feature = "tract")]
    PsiRendered {
        #[arg(long, default_value_t = 60)]
        sequences: u64,
        #[arg(long, default_value_t = 180)]
        frames: usize,
        #[command(flatten)]
        psi: RenderedPsi,
        #[arg(long, default_value = DEFAULT_JOINT_FLOW)]
        joint_flow: PathBuf,
        /// Keep Ψ's observations here (a joints JSON per sequence, under a folder per model pair:
        /// `full/`, `lite/`) and read them back on later runs.
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Window stride of the LPF and learned fits, or `auto` (the defaults: chosen per input).
        #[arg(long, default_value = "auto")]
        stride: Stride,
        /// The scene rows of `fhf eval --ood` whose name contains this (its rows that move the
        /// sequences, not the noise model's draw; "" for all of them).
        #[arg(long, default_value = "narrow: 30 fps")]
        rows: String,
    },
    /// Image hints, first question: render synthetic sequences, run Ψ, and write per detected frame
    /// its error with the landmark model's own features (`models/joint_flow/hint_probe.py` probes them).
    #[cfg(feature = "tract")]
    HintProbe {
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 48)]
        sequences: u64,
        #[arg(long, default_value_t = 90)]
        frames: usize,
        #[command(flatten)]
        psi: RenderedPsi,
        /// The landmark model's feature map to sample (an ONNX tensor name; default: its last 14 × 14 residual sum).
        #[arg(long)]
        feature: Option<String>,
        /// Seed of the first sequence (2,000,000: `fhf psi-noise`'s sequences).
        #[arg(long, default_value_t = 2_000_000)]
        first_seed: u64,
        /// Also write joint flow training windows of Ψ's observations to OUT/windows, one starting
        /// every HOP frames (0: none).
        #[arg(long, default_value_t = 0)]
        windows: usize,
    },
    /// Write training windows of synthetic sequences (see models/joint_flow/README.md).
    #[cfg(feature = "tract")]
    Dataset {
        #[command(flatten)]
        windows: WindowsArgs,
    },
    /// Write shape flow training windows: fit with the frozen joint flow network, pose flow of
    /// every refined window, ground-truth vertices (see models/shape_flow/README.md).
    #[cfg(feature = "tract")]
    ShapeDataset {
        #[command(flatten)]
        windows: WindowsArgs,
        #[arg(long, default_value = DEFAULT_JOINT_FLOW)]
        joint_flow: PathBuf,
    },
    /// Evaluate raw Ψ, LPF and learned joint flow on held-out synthetic sequences; with the shape
    /// flow network also the meshes (L1-Corr, Chamfer-L1, IoU).
    #[cfg(feature = "tract")]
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
        /// Sequences per row of `--ood`'s mesh table (default: `--sequences`).
        #[arg(long)]
        mesh_sequences: Option<u64>,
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
        /// distribution (noise family, frame rate, depth, hand size, motion speed); with a shape
        /// flow network (not `none`) also its mesh rows.
        #[arg(long)]
        ood: bool,
        /// `--ood`'s joint rows with this window stride (source frames between the T window
        /// samples; the fit's default is 3, what the joint flow network was trained with). Only
        /// with `--ood`: the in-distribution tables keep the default. `auto`: chosen per sequence
        /// (LPF from its residuals, the learned flow and full from that and the frame rate), the
        /// mesh rows too.
        #[arg(long, default_value = "3", requires = "ood")]
        stride: Stride,
        /// Only `--ood`'s rows whose scenario name contains this text (e.g. `camera`); all by default.
        #[arg(long, requires = "ood")]
        rows: Option<String>,
        /// `--ood`'s learned and full fits keep this share of the joint flow network's correction
        /// (the LPF fit + gain × (network − LPF fit); `FitOptions::refine_gain`): an experiment,
        /// 1 is the product's fit.
        #[arg(long, default_value_t = 1.0, requires = "ood")]
        refine_gain: f32,
        /// Instead of the tables: per `--ood` row, the network's correction on the input and on
        /// the exact joints of the same sequences (a probe for a noise-following refine gain).
        #[arg(long, requires = "ood")]
        gain_probe: bool,
    },
    /// Convert the WebXR generic hand (right.glb) into the template asset.
    ConvertTemplate {
        #[arg(long)]
        glb: PathBuf,
        #[arg(long)]
        out: PathBuf,
    },
}
