// The trajectory plot: one fingertip coordinate, the raw per-frame joints vs the sampled flow
// (series built per flow, drawn when the time, the flow or the size changes), and its test hooks.
import { PLOT, PLOT_COLOURS, state, ui } from './state.js';
import { shownTime } from './view.js';

const plot = {
  /** The flow the series below were built for (rebuilt when the shown flow changes). */
  flow: null,
  handedness: '',
  /** Raw per-frame values: frame times (s) and the coordinate (NaN: no hand in that frame). */
  rawT: new Float64Array(0),
  rawV: new Float32Array(0),
  rawFps: 30,
  /** The flow sampled every `flowDt` s from `flowT0` (NaN: the hand is absent then). */
  flowT0: 0,
  flowDt: 1 / PLOT.rate,
  flowV: new Float32Array(0),
  /** What is drawn now: redrawn only when one of these changes. */
  drawnT: NaN,
  drawnFlow: null,
  drawnWidth: 0,
  /** The window drawn last: { t, t0, t1, lo, hi, raw: [from, to), flow: [from, to) }. */
  last: null,
  /** The joints document of the sample, parsed once per text. */
  jointsText: null,
  jointsDoc: null,
  /** The canvas' 2D context, and its CSS size. */
  g: null,
  cssW: 0,
  cssH: 0,
};

/** The per-frame joints document the shown flow was fitted to ({ fps, frames: [{ hands }] }; live frames have times). */
export function plotRawDoc() {
  if (state.source === 'webcam') return { fps: state.live.fps, frames: state.live.buffer };
  if (state.source === 'upload') return state.upload.fitDoc ?? null;
  const j = state.joints;
  if (!j) return null;
  if (plot.jointsText !== j.text) {
    try {
      plot.jointsDoc = JSON.parse(j.text);
    } catch {
      plot.jointsDoc = null;
    }
    plot.jointsText = j.text;
  }
  return plot.jointsDoc;
}

/** Rebuilds the raw and flow series for the shown flow (on a new flow, not per frame). */
function buildPlotSeries(flow) {
  plot.flow = flow;
  plot.last = null;
  if (!flow || flow.trackCount <= PLOT.track) {
    plot.rawT = new Float64Array(0);
    plot.rawV = new Float32Array(0);
    plot.flowV = new Float32Array(0);
    plot.handedness = '';
    return;
  }
  const side = flow.handedness(PLOT.track);
  plot.handedness = side;
  const k = 3 * PLOT.joint + PLOT.axis;
  // raw: the hand of this side in each frame (the highest score, as the fit takes it)
  const doc = plotRawDoc();
  const frames = doc?.frames ?? [];
  const fps = doc?.fps > 0 ? doc.fps : 30;
  plot.rawFps = fps;
  plot.rawT = new Float64Array(frames.length);
  plot.rawV = new Float32Array(frames.length);
  frames.forEach((f, i) => {
    let best = null;
    for (const h of f.hands ?? []) {
      if (String(h.handedness).toLowerCase() === side && (!best || (h.score ?? 1) > (best.score ?? 1))) best = h;
    }
    plot.rawT[i] = Number.isFinite(f.time) ? f.time : i / fps; // live frames carry their capture times
    const v = best?.joints?.[PLOT.joint]?.[PLOT.axis];
    plot.rawV[i] = Number.isFinite(v) ? v : NaN;
  });
  // flow: sampled densely over the flow's time range
  const a = flow.startTime;
  const span = Math.max(0, flow.endTime - a);
  const dt = Math.max(1 / PLOT.rate, span / (PLOT.maxSamples - 1));
  const n = Math.floor(span / dt + 1e-9) + 1;
  plot.flowT0 = a;
  plot.flowDt = dt;
  plot.flowV = new Float32Array(n);
  for (let i = 0; i < n; i++) {
    const j = flow.joints(a + i * dt, PLOT.track);
    plot.flowV[i] = j && j.length > k ? j[k] : NaN;
  }
}

/** First index with rawT[i] >= t (binary search). */
function rawIndex(t) {
  let lo = 0;
  let hi = plot.rawT.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (plot.rawT[mid] < t) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

/** Called every animation frame: redraws the plot when the time, the flow or the size changed. */
export function updatePlot() {
  if (!ui.showPlot.checked) return;
  const flow = state.source === 'webcam' ? (state.live.flowOk ? state.flow : null) : state.flow;
  const t = state.source === 'webcam' ? state.live.t : shownTime();
  const c = ui.plot;
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  if (!plot.cssW) plot.cssW = c.clientWidth; // then kept by a ResizeObserver: no layout read per frame
  if (!plot.cssH) plot.cssH = c.clientHeight;
  const w = Math.max(1, Math.round(plot.cssW * dpr));
  const h = Math.max(1, Math.round(plot.cssH * dpr));
  if (c.width !== w || c.height !== h) {
    c.width = w;
    c.height = h;
    plot.drawnWidth = 0;
  }
  if (flow === plot.drawnFlow && t === plot.drawnT && plot.drawnWidth === w) return;
  if (flow !== plot.flow) buildPlotSeries(flow);
  plot.drawnFlow = flow;
  plot.drawnT = t;
  plot.drawnWidth = w;
  drawPlot(t, w, h, dpr);
}

function drawPlot(t, w, h, dpr) {
  // a small canvas: software-backed (the tests read it back) costs nothing
  const g = (plot.g ??= ui.plot.getContext('2d', { willReadFrequently: true }));
  g.clearRect(0, 0, w, h);
  plot.last = null;
  if (!plot.flow || (!plot.flowV.length && !plot.rawV.length)) return;
  const t0 = t - PLOT.before;
  const t1 = t + PLOT.after;
  const r0 = rawIndex(t0);
  const r1 = rawIndex(t1 + 1e-9);
  const dt = plot.flowDt;
  const f0 = Math.max(0, Math.ceil((t0 - plot.flowT0) / dt - 1e-9));
  const f1 = Math.min(plot.flowV.length, Math.floor((t1 - plot.flowT0) / dt + 1e-9) + 1);
  // the value range in the window (at least 1 cm), a little padding
  let lo = Infinity;
  let hi = -Infinity;
  for (let i = r0; i < r1; i++) {
    const v = plot.rawV[i];
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  for (let i = f0; i < f1; i++) {
    const v = plot.flowV[i];
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  const pad = 3 * dpr;
  const xOf = (tt) => ((tt - t0) / (t1 - t0)) * w;
  // grid: a line at each whole second
  g.lineWidth = dpr;
  g.strokeStyle = PLOT_COLOURS.grid;
  g.beginPath();
  for (let s = Math.ceil(t0); s <= t1; s++) {
    const x = Math.round(xOf(s)) + 0.5;
    g.moveTo(x, 0);
    g.lineTo(x, h);
  }
  g.stroke();
  if (lo <= hi) {
    const mid = (lo + hi) / 2;
    const half = Math.max(hi - lo, 0.01) / 2;
    lo = mid - half;
    hi = mid + half;
    // y is the image's down: larger values lower in the plot, as in the video
    const yOf = (v) => pad + ((v - lo) / (hi - lo)) * (h - 2 * pad);
    // raw: a thin line through the frames (dots below)
    g.lineWidth = dpr;
    g.strokeStyle = PLOT_COLOURS.raw;
    g.globalAlpha = 0.45;
    g.beginPath();
    let pen = false;
    for (let i = r0; i < r1; i++) {
      const v = plot.rawV[i];
      if (v !== v) {
        pen = false;
        continue;
      }
      if (pen) g.lineTo(xOf(plot.rawT[i]), yOf(v));
      else g.moveTo(xOf(plot.rawT[i]), yOf(v));
      pen = true;
    }
    g.stroke();
    g.globalAlpha = 1;
    // flow: the smooth line
    g.lineWidth = 2 * dpr;
    g.lineJoin = 'round';
    g.strokeStyle = PLOT_COLOURS.flow;
    g.beginPath();
    pen = false;
    for (let i = f0; i < f1; i++) {
      const v = plot.flowV[i];
      if (v !== v) {
        pen = false;
        continue;
      }
      const x = xOf(plot.flowT0 + i * dt);
      if (pen) g.lineTo(x, yOf(v));
      else g.moveTo(x, yOf(v));
      pen = true;
    }
    g.stroke();
    // raw frames: a dot on each, on top
    g.fillStyle = PLOT_COLOURS.raw;
    // whole pixels (crisp), up to 3 px a CSS pixel but no wider than 3/4 of the frames' spacing
    const spacing = w / ((t1 - t0) * plot.rawFps);
    const d = Math.max(2, Math.min(2 * Math.round(dpr) + 1, Math.round(0.75 * spacing)));
    for (let i = r0; i < r1; i++) {
      const v = plot.rawV[i];
      if (v !== v) continue;
      g.fillRect(Math.round(xOf(plot.rawT[i])) - (d >> 1), Math.round(yOf(v)) - (d >> 1), d, d);
    }
  }
  // the current time
  const x = Math.round(xOf(t)) + 0.5;
  g.lineWidth = dpr;
  g.strokeStyle = PLOT_COLOURS.cursor;
  g.beginPath();
  g.moveTo(x, 0);
  g.lineTo(x, h);
  g.stroke();
  plot.last = { t, t0, t1, lo, hi, raw: [r0, r1], flow: [f0, f1] };
}

/** Shows or hides the plot (the "plot" toggle). */
export function setPlotOn(on) {
  ui.showPlot.checked = on;
  ui.plotBox.hidden = !on;
  plot.drawnFlow = null;
  plot.drawnT = NaN;
  if (on) updatePlot();
}

/** Test hook: the series in the window drawn last, and the plot's settings. */
export function plotSeries() {
  const l = plot.last;
  const out = { joint: PLOT.joint, track: PLOT.track, axis: PLOT.axisName, handedness: plot.handedness, shown: ui.showPlot.checked, rate: 1 / plot.flowDt };
  if (!l) return { ...out, t: null, raw: { t: [], v: [] }, flow: { t: [], v: [] } };
  const rawT = Array.from(plot.rawT.subarray(l.raw[0], l.raw[1]));
  const rawV = Array.from(plot.rawV.subarray(l.raw[0], l.raw[1]));
  const flowV = Array.from(plot.flowV.subarray(l.flow[0], l.flow[1]));
  const flowT = flowV.map((_, i) => plot.flowT0 + (l.flow[0] + i) * plot.flowDt);
  return { ...out, t: l.t, window: [l.t0, l.t1], range: [l.lo, l.hi], raw: { t: rawT, v: rawV }, flow: { t: flowT, v: flowV } };
}

/** Test hook: pixels of the plot canvas near each series' colour, and all drawn pixels. */
export function plotStats() {
  const c = ui.plot;
  const d = (plot.g ??= c.getContext('2d', { willReadFrequently: true })).getImageData(0, 0, c.width, c.height).data;
  const rgb = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
  const raw = rgb(PLOT_COLOURS.raw);
  const flow = rgb(PLOT_COLOURS.flow);
  const near = (i, q) => Math.abs(d[i] - q[0]) + Math.abs(d[i + 1] - q[1]) + Math.abs(d[i + 2] - q[2]) < 48;
  let drawn = 0;
  let rawPx = 0;
  let flowPx = 0;
  for (let i = 0; i < d.length; i += 4) {
    if (d[i + 3] < 200) {
      if (d[i + 3] > 0) drawn++;
      continue;
    }
    drawn++;
    if (near(i, raw)) rawPx++;
    else if (near(i, flow)) flowPx++;
  }
  return { width: c.width, height: c.height, drawn, raw: rawPx, flow: flowPx, colours: { ...PLOT_COLOURS } };
}

/** The plot canvas's CSS size (kept by a ResizeObserver: no layout read per frame). */
export function setPlotSize(w, h) {
  plot.cssW = w;
  plot.cssH = h;
}
