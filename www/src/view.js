// The 3D view: canvas sizing, the orbit view, the shown flow
// (useFlow / dropFlow), the clock's time (setTime, shownTime), draw, and the scrubber (its read-outs
// and whether it is being dragged).
import { glScale, isUploadVideo, state, ui } from './state.js';
import { compareDraw, paneView } from './compare.js';
import { plotRawDoc } from './plot.js';
import { drawUploadFrame, seekVideoTo } from './sources/upload.js';

/** Sizes a canvas's drawing buffer to its client size (device pixels, dpr ≤ 2, × glScale() for WebGL's); true if it changed. */
export function fitCanvasSize(canvas, scale = glScale()) {
  const dpr = Math.min(window.devicePixelRatio || 1, 2) * scale;
  const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
  const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
  if (canvas.width === w && canvas.height === h) return false;
  canvas.width = w;
  canvas.height = h;
  return true;
}

export function resizeCanvas() {
  if (fitCanvasSize(ui.canvas)) applyView();
}

/** The renderer's field of view is vertical: back off on tall (portrait) canvases. */
export function fitDistance(distance, canvas = ui.canvas) {
  const aspect = canvas.clientWidth / Math.max(1, canvas.clientHeight);
  return distance * Math.max(1, 1.4 / Math.max(aspect, 0.1));
}

export function applyView() {
  state.renderer?.setView(state.view.yaw, state.view.pitch, fitDistance(state.view.distance));
  for (const pane of state.compare.panes ?? []) paneView(pane);
  state.dirty = true;
}

/** Replaces the shown flow (frees the previous one). `range` is the scrubber's time range. */
export function useFlow(flow, name, range = { start: flow.startTime, end: flow.endTime }) {
  const old = state.flow;
  state.renderer.setFlow(flow);
  state.flow = flow;
  if (window.__fhf) window.__fhf.flow = flow;
  if (old && old !== flow) old.free();
  state.range = { ...range };
  ui.scrubber.min = String(range.start);
  ui.scrubber.max = String(range.end);
  ui.scrubber.step = String(Math.max(1e-4, (range.end - range.start) / 10000));
  ui.timeEnd.textContent = `/ ${range.end.toFixed(3)} s`;
  if (name !== undefined) ui.sourceName.textContent = name;
  ui.sourceName.title = `${flow.trackCount} track(s): ${flow.tracks.map((t) => t.handedness).join(', ')}`;
  setTime(range.start);
  state.dirty = true; // a new flow, maybe at the time drawn last
  ui.scrubber.value = String(state.t);
}

/** Frees the shown flow and clears the 3D view (and the mesh overlay). */
export function dropFlow() {
  if (state.flow) state.flow.free();
  state.flow = null;
  if (window.__fhf) window.__fhf.flow = null;
  clearCanvases();
}

/** The scrubber and time read-outs without a clip. */
export function resetScrubber() {
  state.t = 0;
  state.range = { start: 0, end: 0 };
  ui.scrubber.min = '0';
  ui.scrubber.max = '1';
  ui.scrubber.value = '0';
  ui.timeNow.textContent = '– s';
  ui.timeEnd.textContent = '/ – s';
  ui.hudT.textContent = '–';
}

/** Draws no hand: far outside any clip the renderers only clear. */
export function clearCanvases() {
  try {
    resizeCanvas();
    state.renderer?.draw(-1e9);
    state.overlay?.draw(-1e9);
    for (const pane of state.compare.panes ?? []) pane.renderer.draw(-1e9);
  } catch (e) {
    console.warn(e);
  }
  state.hands = 0;
}

export function setTime(t, { fromVideo = false } = {}) {
  if (!state.flow) return;
  if (state.source === 'webcam') {
    // live flows are on the capture clock and draw as their results come: no loop over the scrubber's range
    state.t = t;
    state.dirty = true;
    return;
  }
  const { start: a, end: b } = state.range;
  const span = b - a;
  if (!(span > 0)) t = a;
  else if (t > b || t < a) t = a + ((((t - a) % span) + span) % span); // loop
  state.t = t;
  if (shownTime(t) !== state.shownT) state.dirty = true; // held between output frames (state.rate)
  if (!fromVideo && isUploadVideo() && (!state.playing || isScrubbing())) seekVideoTo(t);
}

/** Frame rate of the clip shown (its per-frame joints; photos: one a second). */
function clipFps() {
  if (state.source === 'upload') return state.upload.result?.fps || 30;
  const fps = plotRawDoc()?.fps;
  return fps > 0 ? fps : 30;
}

/**
 * The time drawn for the clock's t: t itself at the display's rate, else t held on the output rate's
 * grid, from the start of the range: every speed / rate s of clip time (so `rate` draws a wall-clock
 * second at any speed), or every clip frame. The webcam is drawn as its results come (drawLive).
 */
export function shownTime(t = state.t) {
  const r = state.rate;
  if (r === 'display' || state.source === 'webcam' || !state.flow) return t;
  const step = r === 'clip' ? 1 / clipFps() : state.speed / Number(r);
  if (!(step > 0)) return t;
  const a = state.range.start;
  return a + Math.floor((t - a) / step + 1e-6) * step;
}

export function draw() {
  if (!state.renderer || !state.flow) return 0;
  resizeCanvas();
  const t0 = performance.now();
  const t = shownTime();
  state.shownT = t;
  if (state.playing) {
    state.frameTimes.push(t0); // the HUD's fps: frames drawn
    while (state.frameTimes.length > 60) state.frameTimes.shift();
  }
  state.hands = compareDraw(t) ?? state.renderer.draw(t);
  state.drawMs = performance.now() - t0;
  state.dirty = false;
  if (state.source === 'upload' && state.upload.result) drawUploadFrame();
  return state.hands;
}

let scrubbing = false;

/** Whether the scrubber is being dragged (playback leaves the time to it). */
export const isScrubbing = () => scrubbing;

export function setScrubbing(on) {
  scrubbing = on;
}
