// Compare: raw, LPF and learned side by side, on the same joints, at the same t and view (the panes,
// their fits and fingertip jitter).
import { state, ui } from './state.js';
import { messageOf, showError } from './status.js';
import { fitNow, netsFor } from './methods.js';
import { createRenderer } from './core.js';
import { applyView, draw, fitCanvasSize, fitDistance } from './view.js';
import { applyTexture, redrawAll } from './texture.js';
import { liveDoc } from './sources/webcam.js';

/** The compared methods, left to right (the shape flow is the "full" method of the main view). */
const COMPARE = [
  { method: 'raw', label: 'raw' },
  { method: 'lpf', label: 'LPF' },
  { method: 'learned', label: 'learned' },
];

/**
 * Jitter of a flow: the RMS acceleration (m/s²) of the index fingertip (joint 8) of each track,
 * sampled at the clip's own frame times (central second differences at 1/fps), over the frames
 * where the track and both neighbours are drawn. Raw joints score their frame-to-frame noise;
 * a temporal model removes it (and keeps the real motion's acceleration).
 */
export function fingertipJitter(flow, fps, start, end) {
  const dt = 1 / fps;
  const n = Math.floor((end - start) * fps + 1e-6) + 1;
  let sum = 0;
  let count = 0;
  for (let track = 0; track < flow.trackCount; track++) {
    const p = [];
    for (let i = 0; i < n; i++) {
      const j = flow.joints(start + i * dt, track);
      p.push(j ? [j[24], j[25], j[26]] : null);
    }
    for (let i = 1; i + 1 < n; i++) {
      const [a, b, c] = [p[i - 1], p[i], p[i + 1]];
      if (!a || !b || !c) continue;
      for (let d = 0; d < 3; d++) {
        const acc = (a[d] - 2 * b[d] + c[d]) / (dt * dt);
        sum += acc * acc;
      }
      count++;
    }
  }
  return count ? Math.sqrt(sum / count) : NaN;
}

function comparePanes() {
  const c = state.compare;
  if (c.panes) return c.panes;
  c.panes = COMPARE.map(({ method, label }) => {
    const fig = document.createElement('figure');
    fig.className = 'compare-pane';
    fig.dataset.method = method;
    const canvas = document.createElement('canvas');
    canvas.setAttribute('aria-label', `Hands fitted with ${label}`);
    const cap = document.createElement('figcaption');
    const name = document.createElement('b');
    name.textContent = label;
    const jitter = document.createElement('span');
    jitter.className = 'jitter';
    jitter.title = 'jitter: RMS acceleration of the index fingertip at the frame rate (m/s²)';
    jitter.textContent = '–';
    cap.append(name, ' ', jitter);
    fig.append(canvas, cap);
    ui.compare.append(fig);
    const renderer = createRenderer(canvas);
    renderer.showJoints = ui.showJoints.checked;
    applyTexture(renderer);
    return { method, label, canvas, renderer, jitterText: jitter, flow: null, jitter: NaN };
  });
  if (window.__fhf) window.__fhf.comparePanes = c.panes;
  return c.panes;
}

/** Turns the side-by-side view on or off (loads the joint flow network first). */
export async function setCompareOn(on) {
  if (on) {
    try {
      await netsFor('learned');
      comparePanes();
    } catch (e) {
      ui.compareToggle.checked = false;
      showError(new Error(`Compare: ${messageOf(e)}`), { fatal: false });
      return false;
    }
  }
  state.compare.on = on;
  ui.compareToggle.checked = on;
  ui.compare.hidden = !on;
  ui.canvas.style.visibility = on ? 'hidden' : '';
  document.body.dataset.compare = on ? 'on' : 'off';
  if (on) compareFit(currentDoc());
  else compareDrop();
  applyView();
  redrawAll();
  if (state.source !== 'webcam' && state.flow) draw();
  return true;
}

/** The joints document the shown flow was fitted from (null: none yet). */
function currentDoc() {
  if (state.source === 'sample') return state.joints?.text ?? null;
  if (state.source === 'upload') return state.upload.status === 'done' ? state.upload.fitDoc : null;
  return state.live.flowOk ? liveDoc() : null;
}

/** Fits the compared methods to `doc` and measures their jitter (the main view keeps its flow). */
export function compareFit(doc) {
  if (!state.compare.on || !doc) return;
  // the sample's JSON text, an upload's {fps, frames}, or the live window's timed frames
  const parsed = typeof doc === 'string' ? JSON.parse(doc) : doc;
  const fps = Array.isArray(parsed) ? state.live.fps : parsed.fps;
  for (const pane of comparePanes()) {
    let flow = null;
    try {
      flow = fitNow(parsed, pane.method);
    } catch (e) {
      pane.jitterText.textContent = messageOf(e);
    }
    pane.flow?.free();
    pane.flow = flow;
    if (!flow) continue;
    pane.renderer.setFlow(flow);
    const end = state.source === 'webcam' ? flow.endTime : state.range.end;
    const start = state.source === 'webcam' ? flow.startTime : state.range.start;
    pane.jitter = fingertipJitter(flow, fps, start, end);
    pane.jitterText.textContent = Number.isFinite(pane.jitter) ? `jitter ${pane.jitter.toFixed(1)} m/s²` : 'jitter –';
  }
  state.dirty = true;
}

/** Frees the compared flows and clears their panes. */
export function compareDrop() {
  for (const pane of state.compare.panes ?? []) {
    pane.flow?.free();
    pane.flow = null;
    pane.jitter = NaN;
    pane.jitterText.textContent = '–';
    try {
      pane.renderer.draw(-1e9);
    } catch (e) {
      console.warn(e);
    }
  }
}

/** Draws the compared panes at t; the number of hands drawn (undefined when compare is off). */
export function compareDraw(t) {
  if (!state.compare.on) return undefined;
  let hands = 0;
  for (const pane of comparePanes()) {
    if (fitCanvasSize(pane.canvas)) paneView(pane);
    if (pane.flow) hands = Math.max(hands, pane.renderer.draw(t));
    else pane.renderer.draw(-1e9);
  }
  return hands;
}

export function paneView(pane) {
  pane.renderer.setView(state.view.yaw, state.view.pitch, fitDistance(state.view.distance, pane.canvas));
}
