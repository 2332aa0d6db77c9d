//! `fhf`: the native command line of FourierHandFlow.
//!
//! ```text
//! fhf fit    --joints in.json --out flow.json [--method lpf|learned|full] [--stride 3|auto] [--harmonics 6]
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

mod args;
mod files;
#[cfg(feature = "tract")]
mod hints;
#[cfg(feature = "tract")]
mod learn;
#[cfg(feature = "tract")]
mod rendered;
#[cfg(feature = "tract")]
mod roi;
#[cfg(feature = "tract")]
mod track;

use args::{Cli, Cmd, Format, Method, What};
use clap::Parser;
use files::{distinct, read, read_bytes, write, AnyResult};
use fourier_hand_flow::joints_json::frame_json;
use fourier_hand_flow::synth::{synthesize, SynthOptions};
use fourier_hand_flow::{FitOptions, HandFlow, HandTemplate, JointSequence};
use std::fmt::Write as _;
use std::process::ExitCode;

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
            distinct(&[&joints, &joint_flow, &shape_flow], &[&out])?;
            let seq = JointSequence::from_json(&read(&joints)?)?;
            // auto for every method: LPF's window from its residuals, a learned fit's from that
            // choice and the frame rate (window_choice::learned_stride)
            let stride = stride.unwrap_or(args::Stride::Auto);
            let opts = FitOptions { harmonics, ..stride.options() };
            // input errors first, whatever the method (and the LPF method's result)
            let lpf = HandFlow::fit_lpf(&seq, &opts)?;
            let flow = if method == Method::Lpf {
                lpf
            } else if method == Method::Raw {
                HandFlow::fit_raw(&seq, &opts)?
            } else {
                if !matches!(stride, args::Stride::Auto | args::Stride::Fixed(3)) || harmonics != 6 || opts.window != 17 {
                    return Err(
                        "--method learned/full take --stride auto or 3 and --harmonics 6 (what the networks are trained for); use --method lpf for others"
                            .into(),
                    );
                }
                let bytes = read_bytes(&joint_flow)?;
                let net = fourier_hand_flow::joint_flow::JointFlowNet::from_bytes(&bytes, opts.window, harmonics)?;
                if method == Method::Full {
                    let bytes = read_bytes(&shape_flow)?;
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
            distinct(&[&flow], &[&out])?;
            let flow = HandFlow::from_json(&read(&flow)?)?;
            let tracks = match track.as_str() {
                "all" => None,
                n => Some(vec![n.parse::<usize>().map_err(|_| format!("--track must be a track index or \"all\", got {n:?}"))?]),
            };
            let e = export_glb(&flow, &ExportOptions { fps, morph_fps, tracks })?;
            write(&out, &e.glb)?;
            eprintln!(
                "exported {} hand(s), {} keys over {:.2} s, morph targets {:?}, {} bytes → {}",
                e.morph_targets.len(),
                e.frames,
                flow.end_time() - flow.start_time(),
                e.morph_targets,
                e.glb.len(),
                out.display()
            );
        }
        Cmd::Synth { out, seconds, fps, seed, two_hands, no_noise, truth } => {
            if !(seconds.is_finite() && seconds > 0.0 && seconds <= 3600.0 && fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
                return Err("--seconds must be in (0, 3600] and --fps in (0, 1000]".into());
            }
            distinct(&[], &[Some(&out), truth.as_ref()].into_iter().flatten().map(|p| p.as_path()).collect::<Vec<_>>())?;
            let s = synthesize(&SynthOptions { seconds, fps, seed, two_hands, noise: !no_noise, ..SynthOptions::default() });
            write(&out, s.observed.to_json().as_bytes())?;
            if let Some(path) = truth {
                write(&path, s.truth.to_json().as_bytes())?;
            }
            eprintln!("wrote {} frames → {}", s.observed.frames.len(), out.display());
        }
        #[cfg(feature = "tract")]
        Cmd::Landmarks { image, model, models, mirrored } => {
            let mut tracker = track::tracker(&models, model, true, mirrored)?;
            let img = image::open(&image).map_err(|e| format!("cannot decode {}: {e}", image.display()))?.to_rgb8();
            let hands = tracker.process(&img)?;
            println!("{}", track::landmarks_json(img.width(), img.height(), &hands));
        }
        #[cfg(feature = "tract")]
        Cmd::Track { frames, video, out, model, models, fps, mirrored } => {
            distinct(&[frames.as_deref(), video.as_deref()].into_iter().flatten().collect::<Vec<_>>(), &[&out])?;
            if frames.is_some() {
                track::check_fps(fps)?;
            }
            let mut tracker = track::tracker(&models, model, false, mirrored)?;
            let seq = match (frames, video) {
                (Some(dir), _) => track::track_frames(&mut tracker, &dir, fps)?,
                (None, Some(v)) => track::track_video(&mut tracker, &v)?,
                (None, None) => return Err("give --frames DIR or --video FILE".into()),
            };
            let with_hand = seq.frames.iter().filter(|f| !f.is_empty()).count();
            write(&out, seq.to_json().as_bytes())?;
            eprintln!("tracked {} frames ({with_hand} with a hand) → {}", seq.frames.len(), out.display());
        }
        #[cfg(feature = "tract")]
        Cmd::RealPixels { photos, clips, frames, fps, model, models, joint_flow, stride } => {
            let mut reference = track::tracker(&models, model, true, false)?;
            let mut tracker = track::tracker(&models, model, false, false)?;
            for t in [&mut reference, &mut tracker] {
                t.set_options(fourier_hand_flow::psi::TrackerOptions { max_hands: 1, ..t.options().clone() });
            }
            let net = learn::joint_flow_net(&joint_flow)?;
            let opts = stride.options();
            print!("{}", learn::real_pixels(&photos, &mut reference, &mut tracker, &net, clips, frames, fps, &opts)?);
        }
        #[cfg(feature = "tract")]
        Cmd::RoiEval { photos, clips, frames, fps, speeds, model, models } => {
            track::check_fps(fps)?;
            let mut reference = track::tracker(&models, model, true, false)?;
            let mut tracker = track::tracker(&models, model, false, false)?;
            for t in [&mut reference, &mut tracker] {
                t.set_options(fourier_hand_flow::psi::TrackerOptions { max_hands: 1, ..t.options().clone() });
            }
            print!("{}", roi::roi_eval(&photos, &mut reference, &mut tracker, clips, frames, fps, &speeds)?);
        }
        #[cfg(feature = "tract")]
        Cmd::PsiNoise { out, sequences, frames, psi, save_frames } => {
            let mut tracker = track::tracker(&psi.models, psi.model, false, false)?;
            let noise = learn::psi_noise(&mut tracker, sequences, frames, save_frames.as_deref())?;
            write(&out, (serde_json::to_string_pretty(&noise)? + "\n").as_bytes())?;
            eprintln!("Ψ detected the hand in {:.1} % of frames; noise model → {}", 100.0 * noise.detection_rate, out.display());
        }
        #[cfg(feature = "tract")]
        Cmd::PsiRendered { sequences, frames, psi, joint_flow, cache, stride, rows } => {
            let mut tracker = track::tracker(&psi.models, psi.model, false, false)?;
            tracker.set_options(fourier_hand_flow::psi::TrackerOptions { max_hands: 1, ..tracker.options().clone() });
            let net = learn::joint_flow_net(&joint_flow)?;
            // one folder per model pair: the two pairs' observations differ
            let cache = cache.map(|c| c.join(psi.model.variant().name()));
            print!("{}", rendered::psi_rendered(&mut tracker, &net, sequences, frames, &stride.options(), &rows, cache.as_deref())?);
        }
        #[cfg(feature = "tract")]
        Cmd::HintProbe { out, sequences, frames, psi, feature, first_seed, windows } => {
            let o = hints::ProbeOptions { sequences, frames, first_seed, hop: windows };
            hints::hint_probe(&psi.models, psi.model, feature.as_deref(), &o, &out)?
        }
        #[cfg(feature = "tract")]
        Cmd::Dataset { windows: w } => {
            let noise: fourier_hand_flow::dataset::noise::NoiseModel = serde_json::from_str(&read(&w.noise)?)?;
            let n = learn::dataset(&w.out, w.seed_base, w.sequences, w.frames, &noise, w.dropout, w.wide_min_level()?)?;
            eprintln!("{n} windows from {} sequences → {}", w.sequences, w.out.display());
        }
        #[cfg(feature = "tract")]
        Cmd::ShapeDataset { windows: w, joint_flow } => {
            let noise: fourier_hand_flow::dataset::noise::NoiseModel = serde_json::from_str(&read(&w.noise)?)?;
            let net = learn::joint_flow_net(&joint_flow)?;
            let n = learn::shape_dataset(&w.out, w.seed_base, w.sequences, w.frames, &noise, &net, w.dropout, w.wide_min_level()?)?;
            eprintln!("{n} windows from {} sequences → {}", w.sequences, w.out.display());
        }
        #[cfg(feature = "tract")]
        Cmd::Eval {
            noise,
            joint_flow,
            shape_flow,
            mesh_every,
            mesh_sequences,
            shape_flow_without_pose,
            sequences,
            frames,
            dropout,
            ablations,
            ood,
            stride,
            rows,
            refine_gain,
            gain_probe,
        } => {
            let noise: fourier_hand_flow::dataset::noise::NoiseModel = serde_json::from_str(&read(&noise)?)?;
            let net = learn::joint_flow_net(&joint_flow)?;
            if ood {
                let rows = rows.as_deref().unwrap_or("");
                // the tables drop a sequence whose fit fails: bad options are rejected here, once
                let opts = fourier_hand_flow::FitOptions { refine_gain, ..stride.options() };
                opts.validate()?;
                if gain_probe {
                    print!("{}", learn::gain_probe(&noise, &net, sequences, frames, &opts, rows)?);
                    return Ok(());
                }
                print!("{}", learn::ood_table(&noise, &net, sequences, frames, &opts, rows)?);
                if shape_flow.as_os_str() != "none" {
                    let shaper = learn::shape_flow_net(&shape_flow)?;
                    let mesh = learn::ood_mesh_table(&noise, &net, &shaper, mesh_sequences.unwrap_or(sequences), frames, mesh_every, &opts, rows)?;
                    print!("\n{mesh}");
                }
                return Ok(());
            }
            let rates: Vec<f32> = dropout.split(',').map(|r| r.trim().parse()).collect::<Result<_, _>>()?;
            print!("{}", learn::eval_table(&noise, &net, sequences, frames, &rates, ablations)?);
            if shape_flow.as_os_str() != "none" {
                let shaper = learn::shape_flow_net(&shape_flow)?;
                let ablation = shape_flow_without_pose.as_deref().map(learn::shape_flow_net).transpose()?;
                let ablation = ablation.as_ref().map(|a| a as &dyn fourier_hand_flow::shape_flow::WindowShaper);
                print!("\n{}", learn::mesh_table(&noise, &net, &shaper, ablation, sequences, frames, mesh_every, &rates)?);
            }
        }
        Cmd::ConvertTemplate { glb, out } => {
            distinct(&[&glb], &[&out])?;
            let bytes = read_bytes(&glb)?;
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
