// Test and debugging hooks: installHooks makes window.__fhf; canvas read-backs for tests
// (snapshot, pixelStats, imageDifference, overlayStats, landmarkCanvasStats).
import { fhf, HandFlow, wasm } from './core.js';
import { state, ui } from './state.js';
import { setMethod } from './methods.js';
import { applyView, draw, setTime, shownTime, useFlow } from './view.js';
import { fingertipJitter, setCompareOn } from './compare.js';
import { setPlaying } from './playback.js';
import { plotSeries, plotStats, setPlotOn } from './plot.js';
import { trackers } from './psi.js';
import { decodeImage, loadTexture, setTextureOn } from './texture.js';
import { selectSource } from './sources/sample.js';
import { frameIndex } from './sources/upload.js';
import { setDrawPaced } from './sources/webcam.js';

/** Reads the canvas right after drawing at t: counts pixels that differ from the corner pixel. */
function snapshot(t = state.t) {
  setTime(t);
  const hands = draw();
  const gl = ui.canvas.getContext('webgl2');
  const w = gl.drawingBufferWidth;
  const h = gl.drawingBufferHeight;
  const px = new Uint8Array(w * h * 4);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
  const bg = [px[0], px[1], px[2]];
  let foreground = 0;
  let hash = 2166136261;
  for (let i = 0; i < px.length; i += 4) {
    const d = Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]);
    if (d > 24) foreground++;
    hash = Math.imul(hash ^ (px[i] ^ (px[i + 1] << 8) ^ (px[i + 2] << 16)), 16777619) >>> 0;
  }
  return { t: state.t, hands, width: w, height: h, background: bg, foreground, hash, pixels: px };
}

/** Like snapshot, but without the pixel array (cheap to send out of page.evaluate). */
function pixelStats(t) {
  const { pixels, ...rest } = snapshot(t);
  return rest;
}

/** Fraction of pixels that differ between two snapshots. */
function imageDifference(a, b) {
  let diff = 0;
  for (let i = 0; i < a.pixels.length; i += 4) {
    const d = Math.abs(a.pixels[i] - b.pixels[i]) + Math.abs(a.pixels[i + 1] - b.pixels[i + 1]) + Math.abs(a.pixels[i + 2] - b.pixels[i + 2]);
    if (d > 24) diff++;
  }
  return diff / (a.pixels.length / 4);
}

/**
 * The mesh overlay over the video, drawn now at `t` (default: the time to show now, shownTime(),
 * whether or not an animation frame has drawn it yet; live the newest frame + lead): opaque pixels
 * and their bounding box in frame pixels (the landmarks' coordinates; the CSS mirror of the webcam
 * view is not applied).
 */
function overlayStats(t = state.source === 'webcam' ? state.live.shownT : shownTime()) {
  const c = ui.overlayMesh;
  let hands = 0;
  if (state.overlay && state.flow) hands = state.overlay.draw(t);
  const gl = c.getContext('webgl2');
  if (!gl) return { hands, drawn: 0, width: 0, height: 0, bbox: null };
  const w = gl.drawingBufferWidth;
  const h = gl.drawingBufferHeight;
  const px = new Uint8Array(w * h * 4);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
  let drawn = 0;
  let x0 = Infinity;
  let y0 = Infinity;
  let x1 = -Infinity;
  let y1 = -Infinity;
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      if (px[4 * (y * w + x) + 3] > 16) {
        drawn++;
        const yy = h - 1 - y; // readPixels rows go bottom-up
        if (x < x0) x0 = x;
        if (x > x1) x1 = x;
        if (yy < y0) y0 = yy;
        if (yy > y1) y1 = yy;
      }
    }
  }
  const sx = state.mediaSize.w / w;
  const sy = state.mediaSize.h / h;
  const bbox = drawn ? { x0: x0 * sx, y0: y0 * sy, x1: (x1 + 1) * sx, y1: (y1 + 1) * sy } : null;
  return { hands, drawn, width: w, height: h, fraction: drawn / (w * h), bbox };
}

/** Pixels drawn on the 2D landmark canvas. */
function landmarkCanvasStats() {
  const c = ui.overlay2d;
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let drawn = 0;
  for (let i = 3; i < d.length; i += 4) if (d[i] > 16) drawn++;
  return { width: c.width, height: c.height, drawn };
}

/** Exposes window.__fhf for tests and debugging. */
export function installHooks() {
  window.__fhf = {
    /** The package's wasm bindings (after init), its HandFlow (fromJSON), the package itself. */
    get wasm() {
      return wasm;
    },
    HandFlow,
    fhf,
    flow: null,
    renderer: null,
    overlay: null,
    state,
    get source() {
      return state.source;
    },
    get live() {
      return state.live;
    },
    get upload() {
      return state.upload;
    },
    trackers,
    selectSource: (s, files) => selectSource(s, { files }),
    setMethod,
    get method() {
      return state.method;
    },
    setTime: (t) => {
      setTime(t);
      ui.scrubber.value = String(state.t);
    },
    setPlaying,
    setSpeed: (s) => {
      ui.speed.value = String(s);
      ui.speed.dispatchEvent(new Event('input'));
    },
    setRate: (r) => {
      ui.rate.value = String(r);
      ui.rate.dispatchEvent(new Event('change'));
    },
    shownTime,
    setView: (yaw, pitch, distance) => {
      Object.assign(state.view, { yaw, pitch, distance });
      applyView();
    },
    useFlow: (flow, name = 'flow') => useFlow(flow, name),
    setTextureOn,
    loadTexture,
    decodeImage,
    get texture() {
      return state.texture;
    },
    draw,
    snapshot,
    pixelStats,
    imageDifference,
    overlayStats,
    landmarkCanvasStats,
    frameIndex,
    setPlotOn,
    plotSeries,
    plotStats,
    setCompareOn,
    get compare() {
      return state.compare;
    },
    /** The renderer's context is not multisampled: createRenderer found software WebGL. */
    get softwareGl() {
      return state.renderer ? !state.renderer.antialias : null;
    },
    fingertipJitter,
    setLead: (ms) => {
      ui.lead.value = String(ms);
      ui.lead.dispatchEvent(new Event('change'));
    },
    /** While live: the live view draws on every animation frame ("display") or with the camera's frames ("video"; liveDraw() in state.js). */
    setLiveDraw: (mode) => setDrawPaced(state.live, mode),
  };
}
