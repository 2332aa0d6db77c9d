//! The Ψ subcommands' plumbing: model loading, JSON output, frame sources.
use crate::args::Model;
use crate::files::AnyResult;
use fourier_hand_flow::joints_json::{HandObservation, JointSequence};
use fourier_hand_flow::psi::{HandLandmarks, HandTracker, TrackerOptions};
use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};

/// The palm detection and hand landmark ONNX files of `model` in `dir`.
pub fn model_bytes(dir: &Path, model: Model) -> AnyResult<(Vec<u8>, Vec<u8>)> {
    let v = model.variant().name();
    let read = |name: String| std::fs::read(dir.join(&name)).map_err(|e| format!("cannot read {}: {e}", dir.join(&name).display()));
    Ok((read(format!("palm_detection_{v}.onnx"))?, read(format!("hand_landmark_{v}.onnx"))?))
}

pub fn tracker(dir: &Path, model: Model, static_mode: bool, mirrored: bool) -> AnyResult<HandTracker> {
    let (palm, lm) = model_bytes(dir, model)?;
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

/// The frame rate of a folder of frames, as the joints JSON accepts it.
pub fn check_fps(fps: f64) -> AnyResult<()> {
    use fourier_hand_flow::joints_json::{MAX_FPS, MIN_FPS};
    if fps.is_finite() && (MIN_FPS..=MAX_FPS).contains(&fps) {
        Ok(())
    } else {
        Err(format!("--fps must be {MIN_FPS} to {MAX_FPS} frames per second, got {fps}").into())
    }
}

/// Ψ over a folder of `.jpg`/`.png` frames in natural name order (`frame2` before `frame10`). A
/// frame that cannot be decoded counts as a frame without a hand (its time slot is kept) and is
/// reported on stderr; only a folder with no decodable frame is an error.
pub fn track_frames(t: &mut HandTracker, dir: &Path, fps: f64) -> AnyResult<JointSequence> {
    check_fps(fps)?;
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| matches!(p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref(), Some("jpg" | "jpeg" | "png")))
        .collect();
    alphanumeric_sort::sort_path_slice(&mut files);
    if files.is_empty() {
        return Err(format!("no .jpg or .png frames in {}", dir.display()).into());
    }
    let mut frames = Vec::with_capacity(files.len());
    let mut unreadable = Vec::new();
    for (i, f) in files.iter().enumerate() {
        match image::open(f) {
            Ok(img) => frames.push(observations(t.process(&img.to_rgb8())?)),
            Err(e) => {
                eprintln!("\rwarning: cannot decode {}: {e}; the frame counts as one without a hand", f.display());
                unreadable.push(i);
                // the next frame is not a continuation of the last one the tracker saw
                t.reset();
                frames.push(Vec::new());
            }
        }
        eprint!("\rframe {}/{}", i + 1, files.len());
    }
    eprintln!();
    if unreadable.len() == files.len() {
        return Err(format!("none of the {} frames in {} could be decoded", files.len(), dir.display()).into());
    }
    if !unreadable.is_empty() {
        eprintln!("warning: {} of {} frames could not be decoded (kept as frames without a hand)", unreadable.len(), files.len());
    }
    Ok(JointSequence { fps, frames })
}

/// A video stream's geometry and rate, as ffmpeg will decode it.
#[derive(Debug, PartialEq)]
pub struct VideoInfo {
    /// Decoded width and height, after the stream's display rotation (a portrait phone video).
    pub width: u32,
    pub height: u32,
    /// The frame rate the frames are decoded at (`num/den`, for ffmpeg's fps filter) and its value.
    pub rate: String,
    pub fps: f64,
}

fn rational(s: &str) -> Option<f64> {
    let (a, b) = s.split_once('/').unwrap_or((s, "1"));
    let v = a.trim().parse::<f64>().ok()? / b.trim().parse::<f64>().ok()?;
    v.is_finite().then_some(v)
}

/// Parses `ffprobe -of json -show_entries stream=width,height,r_frame_rate,avg_frame_rate:
/// stream_side_data=rotation:stream_tags=rotate`. The rate is the average frame rate (what a
/// variable-rate phone video really has; `r_frame_rate` is only the timebase's guess) when
/// usable, else `r_frame_rate`; the frames are resampled to it (ffmpeg's fps filter) so frame i is
/// at i / fps exactly. A rotation of ±90° or 270° swaps width and height, as ffmpeg's autorotation does.
pub fn video_info(probe_json: &str) -> Result<VideoInfo, String> {
    use fourier_hand_flow::joints_json::{MAX_FPS, MIN_FPS};
    use fourier_hand_flow::psi::tracker::MAX_FRAME_PIXELS;
    let doc: serde_json::Value = serde_json::from_str(probe_json).map_err(|e| format!("ffprobe's answer is not JSON: {e}"))?;
    let s = doc["streams"].get(0).ok_or("no video stream")?;
    let dim = |k: &str| s[k].as_u64().filter(|&v| v > 0 && v <= u64::from(u32::MAX)).map(|v| v as u32);
    let (Some(mut width), Some(mut height)) = (dim("width"), dim("height")) else {
        return Err("the video stream has no size".into());
    };
    if u64::from(width) * u64::from(height) > MAX_FRAME_PIXELS {
        return Err(format!("{width}×{height} frames are too large (at most {MAX_FRAME_PIXELS} pixels): scale the video down"));
    }
    let rotation = s["side_data_list"]
        .as_array()
        .and_then(|l| l.iter().find_map(|d| d["rotation"].as_f64()))
        .or_else(|| s["tags"]["rotate"].as_str().and_then(|r| r.parse::<f64>().ok()))
        .unwrap_or(0.0);
    if (rotation.round() as i64).rem_euclid(180) == 90 {
        std::mem::swap(&mut width, &mut height);
    }
    let usable = |k: &str| s[k].as_str().and_then(|r| rational(r).filter(|v| (MIN_FPS..=MAX_FPS).contains(v)).map(|v| (r.to_string(), v)));
    let (rate, fps) = usable("avg_frame_rate").or_else(|| usable("r_frame_rate")).ok_or("the video stream has no usable frame rate")?;
    Ok(VideoInfo { width, height, rate, fps })
}

/// Ψ over a video, decoded by ffmpeg to RGB at the stream's rate (see [`video_info`]). A decode
/// error (a truncated or damaged file) is an error naming the frame it stopped at, not a shorter clip.
pub fn track_video(t: &mut HandTracker, video: &Path) -> AnyResult<JointSequence> {
    let probe = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=width,height,r_frame_rate,avg_frame_rate:stream_side_data=rotation:stream_tags=rotate",
            "-of",
            "json",
        ])
        .arg(video)
        .output()
        .map_err(|e| format!("cannot run ffprobe (apt-get install ffmpeg): {e}"))?;
    if !probe.status.success() {
        return Err(format!("ffprobe cannot read {}: {}", video.display(), String::from_utf8_lossy(&probe.stderr).trim()).into());
    }
    let info = video_info(&String::from_utf8_lossy(&probe.stdout)).map_err(|e| format!("{}: {e}", video.display()))?;
    let (w, h) = (info.width, info.height);
    // -xerror: stop with a non-zero status on a decode error instead of skipping to the end;
    // fps: constant-rate frames at the rate we record; scale: the buffer size we read, whatever
    // ffmpeg's autorotation does
    let mut child = Command::new("ffmpeg")
        .args(["-v", "error", "-xerror", "-i"])
        .arg(video)
        .args(["-an", "-vf", &format!("fps={},scale={w}:{h}", info.rate), "-f", "rawvideo", "-pix_fmt", "rgb24", "pipe:1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot run ffmpeg: {e}"))?;
    let mut stderr = child.stderr.take().ok_or("ffmpeg has no stderr")?;
    let errors = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    });
    let mut out = child.stdout.take().ok_or("ffmpeg has no stdout")?;
    // checked in u64 before allocating (video_info bounds the pixels; usize may be 32 bits)
    let frame_bytes = usize::try_from(u64::from(w) * u64::from(h) * 3).map_err(|_| format!("{w}×{h} frames do not fit in memory"))?;
    let mut buf = vec![0u8; frame_bytes];
    let mut frames = Vec::new();
    let mut partial = 0usize;
    let result = loop {
        // fill one frame; a short read at the end is a truncated frame
        let mut filled = 0;
        while filled < frame_bytes {
            match out.read(&mut buf[filled..]) {
                Ok(0) => break,
                Ok(n) => filled += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(_) => break,
            }
        }
        if filled < frame_bytes {
            partial = filled;
            break Ok(());
        }
        let img = image::RgbImage::from_raw(w, h, buf.clone()).ok_or("frame buffer size")?;
        match t.process(&img) {
            Ok(hands) => frames.push(observations(hands)),
            Err(e) => break Err(e),
        }
        eprint!("\rframe {}", frames.len());
    };
    eprintln!();
    if result.is_err() {
        let _ = child.kill();
    }
    let status = child.wait()?;
    let errors = errors.join().unwrap_or_default();
    result?;
    if !status.success() || partial > 0 {
        let last = errors.lines().rfind(|l| !l.trim().is_empty()).unwrap_or("no message");
        return Err(format!(
            "{} could not be decoded to the end (ffmpeg {status} after {} frames: {last}); re-encode or trim it",
            video.display(),
            frames.len()
        )
        .into());
    }
    if frames.is_empty() {
        return Err(format!("{} has no decodable frames", video.display()).into());
    }
    Ok(JointSequence { fps: info.fps, frames })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn video_info_rotates_picks_the_average_rate_and_bounds_sizes() {
        let doc = |w: u64, h: u64, extra: &str| {
            format!("{{\"streams\":[{{\"width\":{w},\"height\":{h},\"r_frame_rate\":\"90000/1\",\"avg_frame_rate\":\"30000/1001\"{extra}}}]}}")
        };
        let i = video_info(&doc(1920, 1080, "")).unwrap();
        assert_eq!((i.width, i.height, i.rate.as_str()), (1920, 1080, "30000/1001"));
        assert!((i.fps - 29.97).abs() < 0.01);
        for rot in [",\"side_data_list\":[{\"rotation\":-90}]", ",\"side_data_list\":[{\"rotation\":270}]", ",\"tags\":{\"rotate\":\"90\"}"] {
            let i = video_info(&doc(1920, 1080, rot)).unwrap();
            assert_eq!((i.width, i.height), (1080, 1920), "{rot}");
        }
        assert_eq!(video_info(&doc(1920, 1080, ",\"side_data_list\":[{\"rotation\":180}]")).unwrap().width, 1920);
        // no usable average (0/0): r_frame_rate
        let i = video_info("{\"streams\":[{\"width\":64,\"height\":48,\"r_frame_rate\":\"25/1\",\"avg_frame_rate\":\"0/0\"}]}").unwrap();
        assert_eq!(i.fps, 25.0);
        // w × h × 3 overflows u32 (and a 32-bit usize): refused before any buffer exists
        assert!(video_info(&doc(4_294_967_295, 4_294_967_295, "")).unwrap_err().contains("too large"));
        assert!(video_info(&doc(65_536, 65_536, "")).unwrap_err().contains("too large"));
        assert!(video_info("{\"streams\":[]}").is_err());
        assert!(video_info("{\"streams\":[{\"width\":64,\"height\":48,\"r_frame_rate\":\"0/0\"}]}").unwrap_err().contains("frame rate"));
    }
}
