// Playback: play / pause, the controls' enabled state, the HUD read-outs, and the animation-frame
// loop `frame` (sample and uploads played back; the webcam ticked live).
import { isUploadVideo, state, ui } from './state.js';
import { showError, traced } from './status.js';
import { draw, isScrubbing, setTime, shownTime } from './view.js';
import { updatePlot } from './plot.js';
import { liveTick } from './sources/webcam.js';
import { frameIndex, seekVideoTo } from './sources/upload.js';

export function setPlaying(on) {
  state.playing = on && !!state.flow && state.source !== 'webcam' && !ui.play.disabled;
  ui.play.classList.toggle('playing', state.playing);
  ui.play.setAttribute('aria-label', state.playing ? 'Pause' : 'Play');
  ui.play.title = state.playing ? 'Pause (space)' : 'Play (space)';
  state.lastFrame = null;
  state.frameTimes.length = 0;
  if (isUploadVideo()) {
    const v = ui.video;
    if (state.playing) {
      v.playbackRate = state.speed;
      v.loop = true;
      if (v.currentTime >= state.range.end) v.currentTime = 0;
      v.play().catch(() => {});
    } else {
      v.pause();
      seekVideoTo(state.t);
    }
  }
}

export function setControlsEnabled(on) {
  ui.play.disabled = !on;
  ui.scrubber.disabled = !on;
  if (!on) setPlaying(false);
}

let hudUpdated = 0;
function updateHud(now) {
  if (now - hudUpdated < 100) return;
  hudUpdated = now;
  ui.hudT.textContent = state.flow ? (state.source === 'webcam' ? state.live.shownT : shownTime()).toFixed(3) : '–';
  ui.timeNow.textContent = state.flow && state.source !== 'webcam' ? `${state.t.toFixed(3)} s` : '– s';
  const ft = state.frameTimes;
  if (state.playing && ft.length >= 2) {
    const fps = (1000 * (ft.length - 1)) / (ft[ft.length - 1] - ft[0]);
    ui.hudFps.textContent = fps.toFixed(0);
  } else {
    ui.hudFps.textContent = '–';
  }
  ui.hudDraw.textContent = state.drawMs.toFixed(2);
  ui.hudHands.textContent = String(state.hands);
  if (state.source === 'webcam') {
    const l = state.live;
    ui.hudModelMs.textContent = l.frames ? l.modelMs.toFixed(0) : '–';
    ui.hudModelFps.textContent = l.fps ? l.fps.toFixed(1) : '–';
    ui.hudModelHands.textContent = l.last ? String(l.last.hands.length) : '–';
    // a full stream: the refit here + the shape flow's fit in its worker (beside the page)
    ui.hudFitMs.textContent = l.flowOk ? `${l.fitMs.toFixed(1)}${l.shapeMs ? ` + ${l.shapeMs.toFixed(0)} shape (worker)` : ''}` : '–';
    ui.hudLatency.textContent = l.frames ? `${l.latencyMs.toFixed(0)}${l.inWorker ? '' : ' (main)'}` : '–';
  } else if (state.source === 'upload') {
    const u = state.upload;
    const i = u.result ? frameIndex(state.t) : -1;
    ui.hudModelMs.textContent = u.modelMs ? u.modelMs.toFixed(0) : '–';
    ui.hudModelFps.textContent = u.fps ? String(u.fps) : '–';
    ui.hudModelHands.textContent = i >= 0 ? String(u.result.hands[i].length) : '–';
    ui.hudFitMs.textContent = u.fitMs ? u.fitMs.toFixed(1) : '–';
    ui.hudLatency.textContent = '–';
  }
}

/** Updates the read-outs now (during work that blocks the animation frames). */
export function refreshHud() {
  hudUpdated = 0;
  updateHud(performance.now());
}

/** The read-outs are updated at the next animation frame (not 100 ms later). */
export function invalidateHud() {
  hudUpdated = 0;
}

export function frame(now) {
  requestAnimationFrame(frame);
  if (state.source === 'webcam') {
    traced('live:frame', () => {
      liveTick(now);
      traced('live:plot', updatePlot);
      traced('live:hud', () => updateHud(now));
    });
    return;
  }
  if (!state.flow) {
    updatePlot();
    updateHud(now);
    return;
  }
  if (state.playing && !isScrubbing()) {
    if (isUploadVideo()) {
      // the video is the clock: the mesh is drawn at the frame on screen
      const v = ui.video;
      if (v.paused) {
        v.playbackRate = state.speed;
        v.play().catch(() => {});
      }
      setTime(Math.min(v.currentTime, state.range.end), { fromVideo: true });
    } else if (state.lastFrame !== null) {
      const dt = Math.min(0.25, (now - state.lastFrame) / 1000); // tab switches do not jump
      setTime(state.t + dt * state.speed);
    }
    state.lastFrame = now;
    ui.scrubber.value = String(state.t);
  } else if (isUploadVideo() && !ui.video.paused) {
    ui.video.pause();
  }
  if (state.dirty) {
    try {
      draw();
    } catch (e) {
      setPlaying(false);
      showError(e, { fatal: false });
    }
  }
  updatePlot();
  updateHud(now);
}
