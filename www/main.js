// Fourier Hand Flow demo: loads the wasm core, fits per-frame joints into a HandFlow and plays it
// with the WebGL2 renderer. Sources: the bundled synthetic clip (or a joints JSON you open), the
// webcam (the hand estimator Ψ on every frame, the last ~2 s refitted live and drawn over the
// video) and uploads (a video decoded frame by frame, or a set of photos, tracked, fitted, played
// back over the video and in the free 3D view). Texture transfer: a texture on the template's UVs
// (the bundled UV checker, or an image you load) paints both hands in every view and source.
// Exposes window.__fhf for tests and debugging.
import init, * as wasm from './pkg/fourier_hand_flow.js';
import { DisplayClock } from './pkg/clock.js';
import { crashedMessage, handsFromTracker, isTrap, scaledSize, WorkerClient } from './pkg/shared.js';

const { HandFlow, Renderer, HandTracker } = wasm;
const $ = (id) => document.getElementById(id);
const ui = {
  canvas: $('view'),
  loading: $('loading'),
  loadingText: $('loading-text'),
  loadingBar: $('loading-bar'),
  error: $('error'),
  errorText: $('error-text'),
  errorDismiss: $('error-dismiss'),
  notice: $('notice'),
  noticeText: $('notice-text'),
  noticeDismiss: $('notice-dismiss'),
  play: $('play'),
  scrubber: $('scrubber'),
  timeNow: $('time-now'),
  timeEnd: $('time-end'),
  speed: $('speed'),
  speedValue: $('speed-value'),
  rate: $('rate'),
  resetView: $('reset-view'),
  showJoints: $('show-joints'),
  texture: $('texture'),
  textureFile: $('texture-file'),
  file: $('file'),
  sourceName: $('source-name'),
  sources: [...document.querySelectorAll('input[name="source"]')],
  model: $('model'),
  method: $('method'),
  lead: $('lead'),
  compare: $('compare'),
  compareToggle: $('compare-toggle'),
  viewPane: $('view-pane'),
  hudT: $('hud-t'),
  hudFps: $('hud-fps'),
  hudDraw: $('hud-draw'),
  hudHands: $('hud-hands'),
  plotBox: $('plot-box'),
  plot: $('plot'),
  showPlot: $('show-plot'),
  // the video pane
  media: $('media'),
  mediaFrame: $('media-frame'),
  mediaStatus: $('media-status'),
  mediaEmpty: $('media-empty'),
  mediaFile: $('media-file'),
  video: $('video'),
  still: $('still'),
  overlayMesh: $('overlay-mesh'),
  overlay2d: $('overlay-2d'),
  showLandmarks: $('show-landmarks'),
  showMesh: $('show-mesh'),
  hudModelMs: $('hud-model-ms'),
  hudModelFps: $('hud-model-fps'),
  hudModelHands: $('hud-model-hands'),
  hudFitMs: $('hud-fit-ms'),
  hudLatency: $('hud-latency'),
  task: $('task'),
  taskText: $('task-text'),
  taskProgress: $('task-progress'),
  taskBar: $('task-bar'),
  taskCancel: $('task-cancel'),
};

/** Horizontal field of view the estimator assumes (psi::camera) and the overlay draws with. */
const HFOV_DEG = 60;
/** Seconds of webcam frames refitted on every frame. */
const LIVE_SECONDS = 2;
/** Frames are scaled down to this longest side before Ψ (the camera model is scale-free). */
const MAX_SIDE = 1280;
/** Ψ runs in a worker (`?psi=main` keeps it on the main thread, for comparison). */
const PSI_IN_WORKER = new URLSearchParams(location.search).get('psi') !== 'main';
/** `?trace`: the live path's sections become performance.measure spans (bench/live_trace.mjs reads them). */
const TRACE = new URLSearchParams(location.search).has('trace');
/**
 * A set of photos is a clip of one photo per second: fitted as a 30 fps clip with each photo held
 * for 30 frames, so that the flow matches each photo's pose while it is shown (a single photo, or
 * photos of different hands, fit too) and moves smoothly from one photo to the next.
 */
const IMAGE_FPS = 1;
const IMAGE_HOLD = 30;
/** The default texture: a UV checker made by scripts/make-texture.mjs. */
const DEFAULT_TEXTURE = 'textures/uv-checker.png';
/** Loaded textures are scaled down to this longest side (and the GPU's MAX_TEXTURE_SIZE). */
const MAX_TEXTURE_SIDE = 4096;
/** Video frame rate when the browser cannot tell (no requestVideoFrameCallback). */
const FALLBACK_FPS = 30;
/** MediaPipe's hand connections. */
const BONES = [
  [0, 1], [1, 2], [2, 3], [3, 4], [0, 5], [5, 6], [6, 7], [7, 8], [5, 9], [9, 10], [10, 11], [11, 12],
  [9, 13], [13, 14], [14, 15], [15, 16], [13, 17], [17, 18], [18, 19], [19, 20], [0, 17],
];
const HAND_COLOURS = { right: '#f0a35e', left: '#6fb7ff' };
/**
 * The trajectory plot (bottom right of the 3D view): the index fingertip (joint 8) of the first
 * track, its image-vertical coordinate y (camera space, pointing down as image rows do, drawn so),
 * raw per-frame joints vs the flow sampled every 1/120 s, 2.5 s before to 0.5 s after the current
 * time. Colours as in the legend (index.html, style.css).
 */
const PLOT = { joint: 8, track: 0, axis: 1, axisName: 'y', before: 2.5, after: 0.5, rate: 120, maxSamples: 20000 };
const PLOT_COLOURS = { raw: '#ff5c8a', flow: '#5ee0a0', cursor: 'rgba(230, 234, 242, 0.8)', grid: 'rgba(139, 149, 168, 0.25)' };

const DEFAULT_VIEW = Object.freeze({ yaw: 0, pitch: 0, distance: 0.45 });
const state = {
  flow: null,
  renderer: null,
  /** Renderer of the mesh over the video (camera overlay mode). */
  overlay: null,
  t: 0,
  /** The time last drawn: t, or t held on the output rate's grid (shownTime). */
  shownT: 0,
  /** Time range of the scrubber and the playback loop. */
  range: { start: 0, end: 0 },
  playing: false,
  speed: 1,
  /**
   * Output frame rate of playback (the rate select): 'display' (sampled at every animation frame),
   * frames per second as a string ('60', '30', '15': held between), or 'clip' (the clip's frame times).
   */
  rate: 'display',
  view: { ...DEFAULT_VIEW },
  dirty: true,
  lastFrame: null,
  frameTimes: [],
  drawMs: 0,
  hands: 0,
  /** 'sample' | 'webcam' | 'upload' */
  source: 'sample',
  /** Bumped on every source change: async work of an older session stops. */
  session: 0,
  /** The joints document shown as "Sample": the bundled clip or the last opened file. */
  joints: null,
  /** Size (px) of the frames in the video pane. */
  mediaSize: { w: 0, h: 0 },
  notice: '',
  live: newLive(),
  upload: newUpload(),
  models: {},
  /** The albedo texture both renderers use: { name, width, height, rgba, decodeMs, uploadMs }. */
  texture: null,
  /** How joints become the flow of the sample and uploads: 'raw' | 'lpf' | 'learned' | 'full'. */
  method: 'lpf',
  /** The side-by-side view (raw | LPF | learned): { on, panes: [{ method, renderer, flow, jitter }] }. */
  compare: { on: false, panes: null },
  /** Webcam: the most the hand is drawn past the newest tracked frame (s; the `lead` select). */
  lead: 1 / 30,
};

function newLive() {
  return {
    status: 'idle', // idle | starting | running | denied | error | ended
    running: false,
    stream: null,
    tracker: null,
    variant: null,
    buffer: [], // { time (s), hands }
    frames: 0,
    framesWithHands: 0,
    maxHands: 0,
    last: null, // { width, height, hands, runs }
    lastWithHands: null,
    modelMs: 0,
    fps: 0,
    fitMs: 0,
    fitError: null,
    flowOk: false,
    t: 0,
    error: null,
    hasRvfc: false,
    framesSeen: 0,
    framesDone: 0,
    lastStep: 0,
    /** A frame is in Ψ (the worker) now. */
    pending: false,
    /** performance.now() at the newest tracked frame's capture, and capture → result (ms). */
    capturedAt: 0,
    latencyMs: 0,
    /** The time last drawn (flow time), how many live draws, a redraw is due. */
    shownT: 0,
    draws: 0,
    dirty: false,
    /**
     * The live display clock (package/clock.js): the capture time drawn at each animation frame,
     * moving between Ψ results, at most `lead` past the newest frame (`clock.delay`: how far, in s,
     * it ran behind real time at the last draw).
     */
    clock: new DisplayClock(),
    /**
     * Counted in the page (the browser tests read these, never a wall-clock rate): animation frames
     * with a live flow (`ticks`); of those, the frames whose shown time moved at ≥ ¼ real time
     * (`moving`), and those held back by a late Ψ result (`late`: the clock eased into newest +
     * lead; any other frame is a fault); and per Ψ result the animation frames and live draws
     * since the previous one (`intervals`: { ticks, draws }, the newest 256).
     */
    ticks: 0,
    moving: 0,
    late: 0,
    interval: { ticks: 0, draws: 0 },
    intervals: [],
    /** Per live draw: [newest frame's age at the draw (ms), the same less the lead applied (ms)]. */
    lag: [],
  };
}

function newUpload() {
  return {
    status: 'idle', // idle | models | reading | tracking | fitting | done | no-hands | cancelled | error
    kind: null, // 'video' | 'images'
    name: '',
    files: null,
    done: 0,
    total: 0,
    fps: 0,
    handFrames: 0,
    modelMs: 0,
    variant: null,
    result: null,
    /** The per-frame joints document of the last fit ({ fps, frames }). */
    fitDoc: null,
    url: null,
    cancel: false,
    error: null,
    shownStill: -1,
  };
}

// ---------------------------------------------------------------------------------------------
// status: loading / ready / error

function setState(s) {
  document.body.dataset.state = s;
}

function progress(text, fraction) {
  ui.loadingText.textContent = text;
  ui.loadingBar.style.width = `${Math.round(clamp01(fraction) * 100)}%`;
}

const clamp01 = (x) => Math.max(0, Math.min(1, x));
const messageOf = (e) => (e instanceof Error ? e.message : String(e));

/** Shows an error in the page. `fatal` errors leave the page in state "error". */
function showError(err, { fatal = true } = {}) {
  console.error(err);
  ui.errorText.textContent = messageOf(err);
  ui.error.hidden = false;
  ui.errorDismiss.hidden = fatal;
  ui.loading.hidden = true;
  if (fatal) setState('error');
}

ui.errorDismiss.addEventListener('click', () => {
  ui.error.hidden = true;
});

/** A message over the stage that does not block it (camera denied, no hands found...). */
function notify(message) {
  state.notice = message;
  ui.noticeText.textContent = message;
  ui.notice.hidden = false;
}

function clearNotice() {
  state.notice = '';
  ui.notice.hidden = true;
}
ui.noticeDismiss.addEventListener('click', clearNotice);

window.addEventListener('error', (e) => {
  if (document.body.dataset.state === 'loading') showError(e.error ?? e.message);
});
window.addEventListener('unhandledrejection', (e) => {
  if (document.body.dataset.state === 'loading') showError(e.reason);
});

/** Starts a fetch; throws with the URL and status on HTTP errors. */
async function fetchOk(url) {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`could not load ${url}: HTTP ${res.status} ${res.statusText}`);
  return res;
}

/** Reads a response body, reporting `onBytes(received, total)` (total 0 when unknown). */
async function readBody(res, onBytes = () => {}) {
  const total = Number(res.headers.get('Content-Length')) || 0;
  if (!res.body) {
    const all = new Uint8Array(await res.arrayBuffer());
    onBytes(all.length, all.length);
    return all;
  }
  const reader = res.body.getReader();
  let out = new Uint8Array(total || 1 << 20);
  let got = 0;
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    if (got + value.length > out.length) {
      // no or a wrong Content-Length: grow
      const bigger = new Uint8Array(Math.max(2 * out.length, got + value.length));
      bigger.set(out.subarray(0, got));
      out = bigger;
    }
    out.set(value, got);
    got += value.length;
    onBytes(got, total);
  }
  return got === out.length ? out : out.slice(0, got);
}

/** fetch() that reports download progress (a fraction); resolves to an ArrayBuffer. */
async function fetchWithProgress(url, onProgress) {
  const bytes = await readBody(await fetchOk(url), (got, total) => total && onProgress(Math.min(1, got / total)));
  return bytes.buffer;
}

/** Runs `fn`; under ?trace, as a performance.measure span called `name`. */
function traced(name, fn) {
  if (!TRACE) return fn();
  const t0 = performance.now();
  try {
    return fn();
  } finally {
    performance.measure(name, { start: t0 });
  }
}

const nextFrame = () => new Promise((r) => requestAnimationFrame(() => r()));
const mb = (bytes) => (bytes / 1e6).toFixed(1);

// ---------------------------------------------------------------------------------------------
// fitting methods: raw (per-frame joints), LPF, learned (joint flow network), full (+ shape flow)

const nets = new Map(); // 'joint_flow' | 'shape_flow' → JointFlow | ShapeFlow
const NET_FILES = { joint_flow: 'joint flow network', shape_flow: 'shape flow network' };

/** Loads a learned network from pkg/models/ (once), with the loading overlay's progress bar. */
async function loadNet(name) {
  if (nets.has(name)) return nets.get(name);
  const Net = name === 'joint_flow' ? wasm.JointFlow : wasm.ShapeFlow;
  if (!Net) throw new Error('this build of the wasm core has no learned networks: rebuild it with scripts/build-wasm.sh');
  const what = NET_FILES[name];
  ui.loading.hidden = false;
  try {
    progress(`Loading the ${what}…`, 0);
    let bytes;
    try {
      bytes = await fetchWithProgress(new URL(`./pkg/models/${name}.onnx`, import.meta.url), (f) => progress(`Loading the ${what}… ${Math.round(f * 100)}%`, f));
    } catch (e) {
      throw new Error(`the ${what} (pkg/models/${name}.onnx) is not available: ${messageOf(e)}`);
    }
    progress(`Preparing the ${what}…`, 1);
    await nextFrame();
    const net = new Net(new Uint8Array(bytes));
    nets.set(name, net);
    return net;
  } finally {
    ui.loading.hidden = true;
  }
}

/** The networks a method needs, loaded. */
async function netsFor(method) {
  if (method === 'learned') return [await loadNet('joint_flow')];
  if (method === 'full') return [await loadNet('joint_flow'), await loadNet('shape_flow')];
  return [];
}

/** Fits a joints document ({fps, frames} or its JSON text) with a method (default: the switch's). */
async function fitJointsDoc(doc, method = state.method) {
  await netsFor(method);
  return fitNow(doc, method);
}

/** fitJointsDoc once the method's networks are loaded (setMethod loads them before switching). */
function fitNow(doc, method) {
  const text = typeof doc === 'string' ? doc : JSON.stringify(doc);
  // "raw": the per-frame joints themselves (HandFlow::fit_raw in the core: one constant window per
  // observation, on the fit's hands)
  if (method === 'raw') return HandFlow.fitRaw(text);
  const net = (name) => {
    if (!nets.has(name)) throw new Error(`the ${NET_FILES[name]} is not loaded`);
    return nets.get(name);
  };
  if (method === 'learned') return HandFlow.fitLearned(text, net('joint_flow'));
  if (method === 'full') return HandFlow.fitFull(text, net('joint_flow'), net('shape_flow'));
  return HandFlow.fitJoints(text);
}

/** The method switch: loads what it needs (a failure keeps the previous method) and refits. */
async function setMethod(method) {
  const previous = state.method;
  if (ui.method.value !== method) ui.method.value = method;
  try {
    await netsFor(method);
  } catch (e) {
    ui.method.value = previous;
    showError(new Error(`Method ${method}: ${messageOf(e)}`), { fatal: false });
    return false;
  }
  state.method = method;
  document.body.dataset.method = method;
  try {
    if (state.source === 'sample') await showJointsDoc();
    else if (state.source === 'upload' && state.upload.result && ['done', 'error'].includes(state.upload.status)) await showUploadResult(state.session);
  } catch (e) {
    showError(new Error(`Method ${method}: ${messageOf(e)}`), { fatal: false });
    return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// flow and renderer

/** Sizes a canvas's drawing buffer to its client size (device pixels, dpr ≤ 2); true if it changed. */
function fitCanvasSize(canvas) {
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
  const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
  if (canvas.width === w && canvas.height === h) return false;
  canvas.width = w;
  canvas.height = h;
  return true;
}

function resizeCanvas() {
  if (fitCanvasSize(ui.canvas)) applyView();
}

/**
 * Whether WebGL renders in software here (SwiftShader, llvmpipe: headless Chromium, machines
 * without a usable GPU): no context without a "major performance caveat", or a software renderer
 * named by WEBGL_debug_renderer_info (Chromium's --disable-gpu SwiftShader passes the first test).
 */
const SOFTWARE_GL = (() => {
  const gl = document.createElement('canvas').getContext('webgl2', { failIfMajorPerformanceCaveat: true });
  if (!gl) return true;
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = info ? `${gl.getParameter(info.UNMASKED_VENDOR_WEBGL)} ${gl.getParameter(info.UNMASKED_RENDERER_WEBGL)}` : '';
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return /swiftshader|llvmpipe|softpipe|software/i.test(name);
})();

/**
 * A Renderer on `canvas`, its WebGL2 context made here first (the Renderer takes the canvas's
 * context as it is): multisampled on a GPU, not in software, where 4× MSAA more than doubles the
 * time of a frame (SwiftShader: 21 → 9.5 ms for the sample's two hands at 1100 × 602).
 */
function newRenderer(canvas) {
  canvas.getContext('webgl2', { antialias: !SOFTWARE_GL });
  return new Renderer(canvas);
}

/** The renderer's field of view is vertical: back off on tall (portrait) canvases. */
function fitDistance(distance, canvas = ui.canvas) {
  const aspect = canvas.clientWidth / Math.max(1, canvas.clientHeight);
  return distance * Math.max(1, 1.4 / Math.max(aspect, 0.1));
}

function applyView() {
  state.renderer?.setView(state.view.yaw, state.view.pitch, fitDistance(state.view.distance));
  for (const pane of state.compare.panes ?? []) paneView(pane);
  state.dirty = true;
}

/** Replaces the shown flow (frees the previous one). `range` is the scrubber's time range. */
function useFlow(flow, name, range = { start: flow.startTime, end: flow.endTime }) {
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
  ui.sourceName.title = `${flow.trackCount} track(s): ${Array.from({ length: flow.trackCount }, (_, i) => flow.trackHandedness(i)).join(', ')}`;
  setTime(range.start);
  state.dirty = true; // a new flow, maybe at the time drawn last
  ui.scrubber.value = String(state.t);
}

/** Frees the shown flow and clears the 3D view (and the mesh overlay). */
function dropFlow() {
  if (state.flow) state.flow.free();
  state.flow = null;
  if (window.__fhf) window.__fhf.flow = null;
  clearCanvases();
}

/** The scrubber and time read-outs without a clip. */
function resetScrubber() {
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
function clearCanvases() {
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

function setTime(t, { fromVideo = false } = {}) {
  if (!state.flow) return;
  const { start: a, end: b } = state.range;
  const span = b - a;
  if (!(span > 0)) t = a;
  else if (t > b || t < a) t = a + ((((t - a) % span) + span) % span); // loop
  state.t = t;
  if (shownTime(t) !== state.shownT) state.dirty = true; // held between output frames (state.rate)
  if (!fromVideo && isUploadVideo() && (!state.playing || scrubbing)) seekVideoTo(t);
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
function shownTime(t = state.t) {
  const r = state.rate;
  if (r === 'display' || state.source === 'webcam' || !state.flow) return t;
  const step = r === 'clip' ? 1 / clipFps() : state.speed / Number(r);
  if (!(step > 0)) return t;
  const a = state.range.start;
  return a + Math.floor((t - a) / step + 1e-6) * step;
}

function draw() {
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

// ---------------------------------------------------------------------------------------------
// compare: raw, LPF and learned side by side, on the same joints, at the same t and view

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
function fingertipJitter(flow, fps, start, end) {
  const dt = 1 / fps;
  const n = Math.floor((end - start) * fps + 1e-6) + 1;
  let sum = 0;
  let count = 0;
  for (let track = 0; track < flow.trackCount; track++) {
    const p = [];
    for (let i = 0; i < n; i++) {
      const j = flow.jointPositions(start + i * dt, track);
      p.push(j.length ? [j[24], j[25], j[26]] : null);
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
    const renderer = newRenderer(canvas);
    renderer.showJoints = ui.showJoints.checked;
    applyTexture(renderer);
    return { method, label, canvas, renderer, jitterText: jitter, flow: null, jitter: NaN };
  });
  if (window.__fhf) window.__fhf.comparePanes = c.panes;
  return c.panes;
}

/** Turns the side-by-side view on or off (loads the joint flow network first). */
async function setCompareOn(on) {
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

/** The live buffer as a joints document at its measured rate. */
const liveDoc = () => ({ fps: state.live.fps, frames: state.live.buffer.map((f) => jointsFrame(f.hands)) });

/** Fits the compared methods to `doc` and measures their jitter (the main view keeps its flow). */
function compareFit(doc) {
  if (!state.compare.on || !doc) return;
  const parsed = typeof doc === 'string' ? JSON.parse(doc) : doc;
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
    pane.jitter = fingertipJitter(flow, parsed.fps, start, end);
    pane.jitterText.textContent = Number.isFinite(pane.jitter) ? `jitter ${pane.jitter.toFixed(1)} m/s²` : 'jitter –';
  }
  state.dirty = true;
}

/** Frees the compared flows and clears their panes. */
function compareDrop() {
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
function compareDraw(t) {
  if (!state.compare.on) return undefined;
  let hands = 0;
  for (const pane of comparePanes()) {
    if (fitCanvasSize(pane.canvas)) paneView(pane);
    if (pane.flow) hands = Math.max(hands, pane.renderer.draw(t));
    else pane.renderer.draw(-1e9);
  }
  return hands;
}

function paneView(pane) {
  pane.renderer.setView(state.view.yaw, state.view.pitch, fitDistance(state.view.distance, pane.canvas));
}

// ---------------------------------------------------------------------------------------------
// playback loop

function setPlaying(on) {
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

function setControlsEnabled(on) {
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
    ui.hudFitMs.textContent = l.flowOk ? l.fitMs.toFixed(1) : '–';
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
function refreshHud() {
  hudUpdated = 0;
  updateHud(performance.now());
}

let scrubbing = false;
function frame(now) {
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
  if (state.playing && !scrubbing) {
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

// ---------------------------------------------------------------------------------------------
// trajectory plot: one fingertip coordinate, the raw per-frame joints vs the sampled flow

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

/** The per-frame joints document the shown flow was fitted to ({ fps, frames: [{ hands }] }). */
function plotRawDoc() {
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
  const side = flow.trackHandedness(PLOT.track);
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
    plot.rawT[i] = i / fps;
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
    const j = flow.jointPositions(a + i * dt, PLOT.track);
    plot.flowV[i] = j.length > k ? j[k] : NaN;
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
function updatePlot() {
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
function setPlotOn(on) {
  ui.showPlot.checked = on;
  ui.plotBox.hidden = !on;
  plot.drawnFlow = null;
  plot.drawnT = NaN;
  if (on) updatePlot();
}

/** Test hook: the series in the window drawn last, and the plot's settings. */
function plotSeries() {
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
function plotStats() {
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

// ---------------------------------------------------------------------------------------------
// sources

/** Switches the source; `files` (upload) are tracked right away. */
async function selectSource(source, { files = null } = {}) {
  for (const r of ui.sources) r.checked = r.value === source;
  const session = ++state.session;
  stopWebcam();
  if (['models', 'reading', 'tracking', 'fitting'].includes(state.upload.status)) {
    // an upload still in progress is abandoned (its loop sees the new session and stops, and closes
    // the photos it decoded; a result already made, while fitting, is let go here)
    state.upload.status = 'idle';
    closeStills(state.upload.result);
    state.upload.result = null;
  }
  setPlaying(false);
  ui.video.pause();
  clearNotice();
  taskHide();
  state.source = source;
  document.body.dataset.source = source;
  ui.media.hidden = source === 'sample';
  ui.mediaStatus.hidden = true;
  ui.mediaEmpty.hidden = true;
  ui.mediaFrame.hidden = true;
  ui.mediaFrame.classList.remove('mirrored');
  clear2d();
  if (source === 'sample') {
    try {
      await showJointsDoc();
    } catch (e) {
      showError(new Error(`${state.joints.name}: ${messageOf(e)}`), { fatal: false });
    }
    return;
  }
  dropFlow();
  ensureOverlay();
  setControlsEnabled(false);
  resetScrubber();
  if (source === 'webcam') {
    await startWebcam(session);
  } else if (files) {
    await trackFiles(files, session);
  } else if (state.upload.result) {
    ui.sourceName.textContent = state.upload.name;
    await showUploadResult(session);
  } else {
    ui.sourceName.textContent = 'no file yet';
    ui.mediaEmpty.hidden = false;
  }
}

/** "Sample": the bundled clip, or the joints file opened last, fitted with the chosen method. */
async function showJointsDoc() {
  const session = state.session;
  const { text, name } = state.joints;
  const flow = await fitJointsDoc(text);
  if (session !== state.session || state.source !== 'sample') {
    flow.free();
    return;
  }
  useFlow(flow, name);
  compareFit(text);
  setControlsEnabled(true);
  applyView();
  draw();
}

/** Which model pair a source uses: auto = lite live, full for uploads. */
function modelVariant(source) {
  const v = ui.model.value;
  return v === 'full' || v === 'lite' ? v : source === 'webcam' ? 'lite' : 'full';
}

function ensureOverlay() {
  if (state.overlay) return state.overlay;
  try {
    state.overlay = newRenderer(ui.overlayMesh);
    state.overlay.showJoints = false;
    state.overlay.setCameraOverlay(HFOV_DEG);
    applyTexture(state.overlay);
    if (window.__fhf) window.__fhf.overlay = state.overlay;
  } catch (e) {
    notify(`The mesh overlay is unavailable: ${messageOf(e)}`);
  }
  return state.overlay;
}

/** Sizes the video pane's frame (and its overlay canvases) to the frames' aspect ratio. */
function layoutMedia() {
  const { w, h } = state.mediaSize;
  if (!w || !h) return;
  const cw = ui.media.clientWidth;
  const ch = ui.media.clientHeight;
  if (!cw || !ch) return;
  const s = Math.min(cw / w, ch / h);
  const fw = Math.max(1, Math.floor(w * s));
  const fh = Math.max(1, Math.floor(h * s));
  ui.mediaFrame.style.width = `${fw}px`;
  ui.mediaFrame.style.height = `${fh}px`;
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  const bw = Math.max(1, Math.round(fw * dpr));
  const bh = Math.max(1, Math.round(fh * dpr));
  for (const c of [ui.overlayMesh, ui.overlay2d, ui.still]) {
    if (c.width !== bw || c.height !== bh) {
      c.width = bw;
      c.height = bh;
    }
  }
  state.upload.shownStill = -1;
  state.dirty = true;
  if (state.source === 'webcam') redrawLive();
}

function setMediaSize(w, h) {
  if (state.mediaSize.w !== w || state.mediaSize.h !== h) {
    state.mediaSize = { w, h };
    layoutMedia();
  }
}

function clear2d() {
  const c = ui.overlay2d;
  c.getContext('2d').clearRect(0, 0, c.width, c.height);
}

/** The 21 image landmarks and bones of each hand (pixel coordinates of a w × h frame). */
function drawLandmarks(hands, w, h) {
  const c = ui.overlay2d;
  const g = c.getContext('2d');
  g.clearRect(0, 0, c.width, c.height);
  if (!ui.showLandmarks.checked || !hands?.length || !w || !h) return;
  const sx = c.width / w;
  const sy = c.height / h;
  const lw = Math.max(1.5, c.width / 300);
  g.lineCap = 'round';
  for (const hand of hands) {
    const p = hand.imageLandmarks;
    const colour = HAND_COLOURS[hand.handedness] ?? '#fff';
    g.lineWidth = lw;
    g.strokeStyle = colour;
    g.beginPath();
    for (const [a, b] of BONES) {
      g.moveTo(p[a][0] * sx, p[a][1] * sy);
      g.lineTo(p[b][0] * sx, p[b][1] * sy);
    }
    g.stroke();
    g.fillStyle = '#ffffff';
    for (const q of p) {
      g.beginPath();
      g.arc(q[0] * sx, q[1] * sy, lw * 1.4, 0, 2 * Math.PI);
      g.fill();
      g.stroke();
    }
  }
}

const grabCanvas = document.createElement('canvas');
const grabCtx = grabCanvas.getContext('2d', { willReadFrequently: true });

/** RGBA pixels of a video / image drawn at w × h (frameSize: scaled down to MAX_SIDE). */
function grabFrame(source, w, h) {
  if (grabCanvas.width !== w || grabCanvas.height !== h) {
    grabCanvas.width = w;
    grabCanvas.height = h;
  }
  grabCtx.drawImage(source, 0, 0, w, h);
  return { w, h, data: grabCtx.getImageData(0, 0, w, h).data };
}

/** The frames' hands in per-frame joints JSON form. */
const jointsFrame = (hands) => ({ hands: hands.map((h) => ({ handedness: h.handedness, score: h.score, joints: h.joints })) });

// ---------------------------------------------------------------------------------------------
// Ψ models and trackers

const modelBytes = new Map(); // file name → Uint8Array
const trackers = new Map(); // `${variant}:${static}` → HandTracker

function taskShow(text, fraction, { cancel = false } = {}) {
  const pct = Math.round(clamp01(fraction) * 100);
  ui.task.hidden = false;
  ui.taskText.textContent = text;
  ui.taskBar.style.width = `${pct}%`;
  ui.taskProgress.setAttribute('aria-valuenow', String(pct));
  ui.taskCancel.hidden = !cancel;
}

function taskHide() {
  ui.task.hidden = true;
}

class Cancelled extends Error {}

/** Downloads a model pair (cached), streaming both files and counting their bytes. */
async function loadModels(variant, report) {
  const files = [`palm_detection_${variant}.onnx`, `hand_landmark_${variant}.onnx`];
  const missing = files.filter((f) => !modelBytes.has(f));
  if (missing.length) {
    const info = (state.models[variant] = { received: 0, total: 0, done: false });
    report(`Downloading the ${variant} hand models…`, 0);
    const responses = await Promise.all(missing.map((f) => fetchOk(new URL(`./pkg/models/${f}`, import.meta.url))));
    const totals = responses.map((r) => Number(r.headers.get('Content-Length')) || 0);
    const got = missing.map(() => 0);
    info.total = totals.reduce((a, b) => a + b, 0);
    const counted = () => {
      info.received = got.reduce((a, b) => a + b, 0);
      const of = info.total ? ` / ${mb(info.total)}` : '';
      report(`Downloading the ${variant} hand models… ${mb(info.received)}${of} MB`, info.total ? info.received / info.total : 0);
    };
    const bodies = await Promise.all(responses.map((r, i) => readBody(r, (n) => ((got[i] = n), counted()))));
    missing.forEach((f, i) => modelBytes.set(f, bodies[i]));
    info.done = true;
  }
  return files.map((f) => modelBytes.get(f));
}

/**
 * Ψ in a module worker: the npm package's worker (pkg/worker.js, copied there from package/ by
 * scripts/build-wasm.sh) with a HandTracker of its own, so the main thread only grabs frames,
 * fits, samples and draws. Frames go in as ImageBitmaps (transferred), hands come back.
 */
class WorkerPsi {
  #rpc;

  constructor(worker) {
    this.#rpc = new WorkerClient(worker, {
      failure: (message) => new Error(`the hand estimator's worker failed: ${message || 'it could not be started'}`),
      afterClose: () => new Cancelled(),
    });
  }

  get inWorker() {
    return true;
  }

  /** Its wasm crashed (or the worker failed): every call rejects, a new one is needed. */
  get broken() {
    return this.#rpc.failed !== null;
  }

  static async create(palm, landmark, staticMode, redetectEvery) {
    const worker = new Worker(new URL('./pkg/worker.js', import.meta.url), { type: 'module', name: 'Ψ (hand estimator)' });
    const psi = new WorkerPsi(worker);
    try {
      // the worker fetches and compiles the wasm itself (the HTTP cache has it); models are copied
      const module = new URL('./pkg/fourier_hand_flow_bg.wasm', import.meta.url).href;
      await psi.#rpc.call({ type: 'init', module, palm, landmark, options: { staticMode, mirrored: false, maxHands: 2, redetectEvery } });
    } catch (e) {
      psi.free();
      throw e;
    }
    return psi;
  }

  /** Hands in `source` (video, image, bitmap) drawn at w × h pixels. */
  async track(source, w, h) {
    const bitmap = await createImageBitmap(source, { resizeWidth: w, resizeHeight: h, resizeQuality: 'high' });
    return this.#rpc.call({ type: 'frame', time: 0, bitmap }, [bitmap]);
  }

  reset() {
    this.#rpc.call({ type: 'reset' }).catch(() => {});
  }

  free() {
    this.#rpc.close(new Cancelled());
  }
}

/**
 * Ψ on the main thread (browsers without module workers or OffscreenCanvas), same interface. A
 * trap in the wasm (a RuntimeError) leaves the tracker stopped mid-frame: it is never used again,
 * every later call rejects with the crash, like the worker's (pkg/worker.js).
 */
class InlinePsi {
  #crashed = null;

  constructor(tracker) {
    this.tracker = tracker;
  }

  get inWorker() {
    return false;
  }

  get broken() {
    return this.#crashed !== null;
  }

  async track(source, w, h) {
    if (this.#crashed) throw this.#crashed;
    const { data } = grabFrame(source, w, h);
    try {
      const t0 = performance.now();
      const hands = handsFromTracker(this.tracker.processRgba(w, h, data));
      const ms = performance.now() - t0;
      const runs = this.tracker.lastRuns();
      return { width: w, height: h, hands, ms, runs: [runs[0], runs[1]] };
    } catch (e) {
      if (isTrap(e)) this.#crashed = new Error(crashedMessage(e), { cause: e });
      throw this.#crashed ?? e;
    }
  }

  reset() {
    if (!this.#crashed) this.tracker.reset();
  }

  free() {
    if (!this.#crashed) this.tracker.free(); // a crashed one is not touched (its wasm stopped mid-call)
  }
}

/** Size of a frame scaled down (never up) to MAX_SIDE, at least 8 px a side (Ψ's minimum). */
function frameSize(sw, sh) {
  const { width, height } = scaledSize(sw, sh, MAX_SIDE);
  return { w: Math.max(8, width), h: Math.max(8, height) };
}

/**
 * A tracker (WorkerPsi, or InlinePsi where workers cannot run Ψ) for this model pair and mode
 * (cached; one model pair is kept in memory). `report(text, fraction)` shows the download progress
 * while the caller still wants it.
 */
async function getTracker(variant, staticMode, session, report, { live = false } = {}) {
  // live: look for a second hand every 4th frame while one is tracked (the palm model is 2–3
  // landmark runs); uploads are offline and keep MediaPipe's every frame
  const redetectEvery = live ? 4 : 1;
  const key = `${variant}:${staticMode}:${redetectEvery}`;
  const cached = trackers.get(key);
  if (cached && !cached.broken) return cached;
  if (cached) {
    // it crashed: the next upload or webcam start gets a new one rather than the same error again
    cached.free();
    trackers.delete(key);
  }
  if (!HandTracker) throw new Error('this build of the wasm core has no hand estimator (HandTracker): rebuild it with scripts/build-wasm.sh');
  const [palm, landmark] = await loadModels(variant, report);
  if (session !== state.session) throw new Cancelled();
  report(`Preparing the ${variant} hand models…`, 1);
  await nextFrame();
  await nextFrame();
  if (session !== state.session) throw new Cancelled();
  const t0 = performance.now();
  let tracker = null;
  if (PSI_IN_WORKER && typeof Worker === 'function' && typeof OffscreenCanvas === 'function') {
    try {
      tracker = await WorkerPsi.create(palm, landmark, staticMode, redetectEvery);
    } catch (e) {
      if (e instanceof Cancelled) throw e;
      console.warn(`Ψ runs on the main thread: ${messageOf(e)}`);
      state.models.workerError = messageOf(e);
    }
  }
  tracker ??= new InlinePsi(new HandTracker(palm, landmark, staticMode, false, 2, redetectEvery));
  state.models[`${key}:loadMs`] = performance.now() - t0;
  if (session !== state.session) {
    tracker.free();
    throw new Cancelled();
  }
  for (const [k, tr] of trackers) {
    if (!k.startsWith(`${variant}:`)) {
      tr.free();
      trackers.delete(k);
    }
  }
  trackers.set(key, tracker);
  return tracker;
}

// ---------------------------------------------------------------------------------------------
// webcam

function cameraMessage(e) {
  const name = e?.name ?? '';
  if (name === 'NotAllowedError' || name === 'SecurityError' || name === 'PermissionDeniedError') {
    return 'Camera access was denied. Allow the camera for this page (the camera icon in the address bar), then choose Webcam again — or use Sample or Upload.';
  }
  if (name === 'NotFoundError' || name === 'DevicesNotFoundError' || name === 'OverconstrainedError') {
    return 'No camera was found. Connect one and choose Webcam again — or use Sample or Upload.';
  }
  if (name === 'NotReadableError' || name === 'TrackStartError' || name === 'AbortError') {
    return 'The camera could not be started: another application may be using it. Close it and choose Webcam again — or use Sample or Upload.';
  }
  return `The webcam could not be started: ${messageOf(e)}`;
}

async function startWebcam(session) {
  const live = (state.live = newLive());
  live.status = 'starting';
  ui.sourceName.textContent = 'webcam';
  ui.still.hidden = true;
  ui.video.hidden = false;
  ui.mediaFrame.classList.add('mirrored'); // a selfie view; the frames given to Ψ stay raw
  if (!navigator.mediaDevices?.getUserMedia) {
    failWebcam('This browser gives the page no camera (getUserMedia needs https or localhost) — use Sample or Upload.', 'error');
    return;
  }
  const variant = modelVariant('webcam');
  live.variant = variant;
  const trackerP = getTracker(variant, false, session, (text, f) => {
    if (session === state.session && live.status === 'starting') taskShow(text, f);
  }, { live: true });
  trackerP.catch(() => {}); // awaited below
  try {
    taskShow('Asking for the camera…', 0);
    const stream = await navigator.mediaDevices.getUserMedia({
      video: { width: { ideal: 640 }, height: { ideal: 480 }, facingMode: 'user' },
      audio: false,
    });
    if (session !== state.session) {
      stream.getTracks().forEach((t) => t.stop());
      return;
    }
    live.stream = stream;
    live.onEnded = () => cameraLost(session);
    for (const track of stream.getVideoTracks()) track.addEventListener('ended', live.onEnded);
    const v = ui.video;
    v.removeAttribute('src');
    v.srcObject = stream;
    v.muted = true;
    await v.play();
    if (!v.videoWidth) await once(v, 'resize', 3000);
    if (session !== state.session) return;
    setMediaSize(v.videoWidth, v.videoHeight);
    ui.mediaFrame.hidden = false;
    layoutMedia();
    const tracker = await trackerP;
    if (session !== state.session) return;
    taskHide();
    tracker.reset();
    live.tracker = tracker;
    live.inWorker = tracker.inWorker;
    live.running = true;
    live.status = 'running';
    live.hasRvfc = 'requestVideoFrameCallback' in v;
    if (live.hasRvfc) {
      const onFrame = () => {
        if (session !== state.session || !live.running) return;
        live.framesSeen++;
        v.requestVideoFrameCallback(onFrame);
      };
      v.requestVideoFrameCallback(onFrame);
    }
  } catch (e) {
    if (session !== state.session || e instanceof Cancelled) return;
    const isCamera = e instanceof DOMException || e?.name === 'OverconstrainedError';
    failWebcam(isCamera ? cameraMessage(e) : `The webcam could not be started: ${messageOf(e)}`, e?.name === 'NotAllowedError' ? 'denied' : 'error');
  }
}

/** Resolves on `event` (or after `ms`). */
function once(target, event, ms) {
  return new Promise((resolve) => {
    const done = () => {
      clearTimeout(timer);
      target.removeEventListener(event, done);
      resolve();
    };
    const timer = setTimeout(done, ms);
    target.addEventListener(event, done);
  });
}

function failWebcam(message, status) {
  stopWebcam();
  state.live.status = status;
  state.live.error = message;
  taskHide();
  ui.mediaFrame.hidden = true;
  ui.mediaStatus.textContent = 'No camera.';
  ui.mediaStatus.hidden = false;
  clearCanvases();
  notify(message);
}

function cameraLost(session) {
  if (session !== state.session || state.source !== 'webcam') return;
  failWebcam('The camera stopped: it was disconnected, or the system or another application took it. Choose Webcam to try again — or use Sample or Upload.', 'ended');
}

function stopWebcam() {
  const live = state.live;
  live.running = false;
  if (live.stream) {
    for (const track of live.stream.getTracks()) {
      if (live.onEnded) track.removeEventListener('ended', live.onEnded);
      track.stop();
    }
    live.stream = null;
  }
  if (ui.video.srcObject) {
    ui.video.pause();
    ui.video.srcObject = null;
  }
}

/**
 * Called every animation frame in webcam mode: sends a new camera frame to Ψ when it is free (one
 * frame in flight: the worker never queues stale frames) and draws the live flow at the display's
 * rate, `lead` past the newest tracked frame at most (Fourier extrapolation hides Ψ's latency).
 */
function liveTick(now) {
  const live = state.live;
  if (!live.running) return;
  const track = live.stream?.getVideoTracks()[0];
  if (!track || track.readyState === 'ended') {
    cameraLost(state.session);
    return;
  }
  const v = ui.video;
  const fresh = !live.hasRvfc || live.framesSeen !== live.framesDone;
  if (!live.pending && (fresh || now - live.lastStep >= 250) && v.readyState >= 2 && v.videoWidth) {
    live.framesDone = live.framesSeen;
    live.lastStep = now;
    traced('live:step', () => liveStep(v, state.session));
  }
  const drawn = live.draws;
  const counted = live.flowOk && !!state.flow;
  drawLive(now);
  if (counted) {
    live.ticks++;
    live.interval.ticks++;
    if (live.clock.step >= 0.25) live.moving++;
    else if (live.clock.late) live.late++;
  }
  if (live.draws !== drawn) live.interval.draws++;
}

/** Tracks one camera frame (in the worker); its result is fitted and drawn when it arrives. */
function liveStep(v, session) {
  const live = state.live;
  const { w, h } = frameSize(v.videoWidth, v.videoHeight);
  const captured = performance.now();
  live.pending = true;
  live.tracker
    .track(v, w, h)
    .then((r) => {
      if (session !== state.session || !live.running) return;
      traced('live:result', () => liveResult(live, r, captured));
    })
    .catch((e) => {
      if (session !== state.session || !live.running || e instanceof Cancelled) return;
      live.pending = false;
      failWebcam(`The hand estimator failed: ${messageOf(e)}`, 'error');
    });
}

/** A Ψ result: counted, buffered, fitted; drawn from the next animation frame on. */
function liveResult(live, r, captured) {
  live.pending = false;
  const arrived = performance.now();
  live.intervals.push(live.interval);
  if (live.intervals.length > 256) live.intervals.shift();
  live.interval = { ticks: 0, draws: 0 };
  live.modelMs = r.ms;
  live.latencyMs = arrived - captured;
  live.last = { width: r.width, height: r.height, hands: r.hands, runs: r.runs, modelMs: r.ms };
  live.frames++;
  live.maxHands = Math.max(live.maxHands, r.hands.length);
  if (r.hands.length) {
    live.framesWithHands++;
    live.lastWithHands = live.last;
  }
  setMediaSize(r.width, r.height);
  const time = captured / 1000;
  live.buffer.push({ time, hands: r.hands });
  while (live.buffer.length > 2 && time - live.buffer[0].time > LIVE_SECONDS) live.buffer.shift();
  live.clock.arrived(captured / 1000, arrived / 1000);
  live.capturedAt = captured;
  traced('live:refit', refitLive);
  traced('live:landmarks', () => drawLandmarks(live.last.hands, live.last.width, live.last.height));
  live.dirty = true;
}

/** The fitting method live: as the switch, except that the shape flow is left to the sample and uploads. */
const liveMethod = () => (state.method === 'full' ? 'learned' : state.method);

/** Fits the last ~2 s of frames (at their measured rate); the newest frame is at `live.t`. */
function refitLive() {
  const live = state.live;
  const buf = live.buffer;
  const n = buf.length;
  const span = n >= 2 ? buf[n - 1].time - buf[0].time : 0;
  live.fps = span > 0 ? (n - 1) / span : 0;
  live.flowOk = false;
  if (!(live.fps > 0) || !buf.some((f) => f.hands.length)) {
    if (state.flow) dropFlow();
    compareDrop();
    return;
  }
  const doc = liveDoc();
  const t0 = performance.now();
  let flow;
  const method = liveMethod();
  try {
    flow = fitNow(doc, method);
  } catch (e) {
    live.fitError = messageOf(e); // e.g. a hand seen in one frame only
    if (state.flow) dropFlow();
    return;
  }
  live.fitMs = performance.now() - t0;
  live.fitError = null;
  const old = state.flow;
  state.renderer.setFlow(flow);
  state.overlay?.setFlow(flow);
  state.flow = flow;
  if (window.__fhf) window.__fhf.flow = flow;
  if (old) old.free();
  live.t = (n - 1) / live.fps; // == flow.endTime while the hand is in view
  state.t = live.t;
  live.flowOk = true;
  if (state.compare.on) compareFit(doc);
}

/** Draws the live flow at the display clock's time (every animation frame while it moves). */
function drawLive(now = performance.now()) {
  const live = state.live;
  if (!live.flowOk || !state.flow) return;
  // the flow's time axis puts the newest frame (captured at live.capturedAt) at live.t
  const at = live.clock.shown(now / 1000, state.lead);
  const t = Math.max(state.flow.startTime, live.t + at - live.capturedAt / 1000);
  if (t === live.shownT && !live.dirty && !state.dirty) return;
  resizeCanvas();
  const t0 = performance.now();
  state.hands = traced('live:draw', () => compareDraw(t) ?? state.renderer.draw(t));
  state.drawMs = performance.now() - t0;
  traced('live:overlay', () => state.overlay?.draw(t));
  live.shownT = t;
  live.draws++;
  // end-to-end latency of this draw: the newest frame's age (capture → drawn), and how far the
  // drawn time is behind now once the lead is taken off (bench/browser_bench.mjs reads these)
  const age = now - live.capturedAt;
  live.lag.push([age, age - 1000 * (t - live.t)]);
  if (live.lag.length > 4000) live.lag.splice(0, 2000);
  live.dirty = false;
  state.dirty = false;
  state.t = t;
}

function redrawLive() {
  const live = state.live;
  if (live.last) drawLandmarks(live.last.hands, live.last.width, live.last.height);
  if (!live.flowOk || !state.flow) {
    clearCanvases();
    return;
  }
  live.dirty = true;
  drawLive();
}

// ---------------------------------------------------------------------------------------------
// uploads: a video, or a set of images

const isVideo = (f) => f.type.startsWith('video/') || /\.(mp4|m4v|webm|mkv|mov|ogv|avi)$/i.test(f.name);
const isImage = (f) => f.type.startsWith('image/') || /\.(jpe?g|png|webp|gif|bmp|avif)$/i.test(f.name);
const isJson = (f) => /json/.test(f.type) || /\.json$/i.test(f.name);
const isUploadVideo = () => state.source === 'upload' && state.upload.result?.kind === 'video';

async function trackFiles(fileList, session) {
  const files = [...fileList];
  const videos = files.filter(isVideo);
  const images = files.filter((f) => !isVideo(f) && isImage(f));
  const old = state.upload;
  if (old.url) URL.revokeObjectURL(old.url);
  closeStills(old.result);
  const up = (state.upload = newUpload());
  up.files = files;
  if (videos.length > 1 || (videos.length && images.length)) {
    up.status = 'error';
    ui.mediaEmpty.hidden = false;
    notify('Choose one video, or any number of images (not both at once).');
    return;
  }
  if (!videos.length && !images.length) {
    up.status = 'error';
    ui.mediaEmpty.hidden = false;
    notify(`${files.map((f) => f.name).join(', ') || 'That'}: not a video or an image.`);
    return;
  }
  up.kind = videos.length ? 'video' : 'images';
  up.name = videos.length ? videos[0].name : images.length === 1 ? images[0].name : `${images.length} images`;
  up.variant = modelVariant('upload');
  ui.sourceName.textContent = up.name;
  try {
    up.status = 'models';
    const tracker = await getTracker(up.variant, up.kind === 'images', session, (text, f) => session === state.session && taskShow(text, f));
    if (session !== state.session) return;
    up.result = up.kind === 'video' ? await trackVideo(videos[0], tracker, session) : await trackImages(images, tracker, session);
    if (session !== state.session) return;
    await showUploadResult(session);
  } catch (e) {
    if (session !== state.session || e instanceof Cancelled) return;
    up.status = 'error';
    up.error = messageOf(e);
    taskHide();
    if (!up.result) ui.mediaEmpty.hidden = false;
    notify(`${up.name}: ${up.error}`);
  }
}

function seekVideoTo(t) {
  const v = ui.video;
  if (v.readyState >= 1 && Math.abs(v.currentTime - t) > 1e-3) v.currentTime = t;
}

/** Seeks and waits until the frame is there. */
function seekAndWait(v, t) {
  return new Promise((resolve, reject) => {
    const done = () => {
      cleanup();
      resolve();
    };
    const fail = () => {
      cleanup();
      reject(new Error(`the video cannot be decoded at ${t.toFixed(3)} s`));
    };
    const timer = setTimeout(fail, 15000);
    const cleanup = () => {
      clearTimeout(timer);
      v.removeEventListener('seeked', done);
      v.removeEventListener('error', fail);
    };
    v.addEventListener('seeked', done);
    v.addEventListener('error', fail);
    v.currentTime = t;
  });
}

/** The video's frame rate: the shortest gap between presented frames while it plays muted. */
async function estimateFps(v) {
  if (!('requestVideoFrameCallback' in v)) return null;
  const times = [];
  await new Promise((resolve) => {
    let handle = 0;
    let finished = false;
    const finish = () => {
      if (finished) return;
      finished = true;
      clearTimeout(timer);
      v.cancelVideoFrameCallback(handle);
      v.removeEventListener('ended', finish);
      v.pause();
      resolve();
    };
    const onFrame = (_now, md) => {
      times.push(md.mediaTime);
      if (times.length >= 13) finish();
      else handle = v.requestVideoFrameCallback(onFrame);
    };
    const timer = setTimeout(finish, 2000);
    v.addEventListener('ended', finish);
    handle = v.requestVideoFrameCallback(onFrame);
    v.playbackRate = 1;
    v.play().catch(finish);
  });
  let gap = Infinity;
  for (let i = 1; i < times.length; i++) {
    const d = times[i] - times[i - 1];
    if (d > 1e-3) gap = Math.min(gap, d);
  }
  const fps = 1 / gap;
  if (!(fps >= 1 && fps <= 240)) return null;
  return Math.abs(fps - Math.round(fps)) < 0.02 ? Math.round(fps) : Math.round(fps * 1000) / 1000;
}

async function trackVideo(file, tracker, session) {
  const up = state.upload;
  const v = ui.video;
  up.status = 'reading';
  taskShow(`Reading ${file.name}…`, 0);
  ui.still.hidden = true;
  ui.video.hidden = false;
  up.url = URL.createObjectURL(file);
  v.pause();
  v.srcObject = null;
  v.muted = true;
  v.loop = false;
  await new Promise((resolve, reject) => {
    const ok = () => {
      v.removeEventListener('error', bad);
      resolve();
    };
    const bad = () => {
      v.removeEventListener('loadeddata', ok);
      reject(new Error(`the browser cannot play this video (${v.error?.message || 'unsupported format or codec'})`));
    };
    const timer = setTimeout(() => {
      v.removeEventListener('loadeddata', ok);
      v.removeEventListener('error', bad);
      reject(new Error('the video did not load within 30 s'));
    }, 30_000);
    v.addEventListener('loadeddata', () => clearTimeout(timer), { once: true });
    v.addEventListener('error', () => clearTimeout(timer), { once: true });
    v.addEventListener('loadeddata', ok, { once: true });
    v.addEventListener('error', bad, { once: true });
    v.src = up.url;
  });
  if (session !== state.session) return null;
  if (!v.videoWidth) throw new Error('the file has no video track');
  let duration = v.duration;
  if (!Number.isFinite(duration)) {
    // e.g. MediaRecorder WebM without a duration: seek to the end to learn it
    await seekAndWait(v, 1e9);
    duration = v.duration;
    if (!Number.isFinite(duration)) duration = v.currentTime;
  }
  setMediaSize(v.videoWidth, v.videoHeight);
  ui.mediaFrame.hidden = false;
  layoutMedia();
  const measured = await estimateFps(v);
  if (session !== state.session) return null;
  const fps = Math.min(60, measured ?? FALLBACK_FPS);
  const total = Math.max(1, Math.floor(duration * fps + 1e-3));
  up.fps = fps;
  up.fpsMeasured = measured;
  up.total = total;
  up.status = 'tracking';
  tracker.reset();
  const hands = [];
  let size = null;
  let error = null;
  for (let i = 0; i < total; i++) {
    if (session !== state.session) return null;
    if (up.cancel) break;
    let r;
    try {
      // the middle of frame i: the frame whose timestamp is i / fps
      await seekAndWait(v, Math.min((i + 0.5) / fps, Math.max(0, duration - 1e-3)));
      if (session !== state.session) return null;
      size = frameSize(v.videoWidth, v.videoHeight);
      r = await tracker.track(v, size.w, size.h);
    } catch (e) {
      // a frame that cannot be decoded (or a crashed tracker) ends the tracking, as Cancel does:
      // the frames tracked so far are kept, fitted and shown, with the error
      if (session !== state.session || e instanceof Cancelled || !hands.length) throw e;
      error = messageOf(e);
      break;
    }
    if (session !== state.session) return null;
    const found = r.hands;
    up.modelMs = r.ms;
    hands.push(found);
    if (found.length) up.handFrames++;
    up.done = i + 1;
    drawLandmarks(found, size.w, size.h);
    taskShow(`Tracking hands: frame ${i + 1} / ${total} · ${up.variant} model · ${up.modelMs.toFixed(0)} ms/frame`, (i + 1) / total, { cancel: true });
    refreshHud();
  }
  return { kind: 'video', fps, hold: 1, hands, width: size?.w ?? v.videoWidth, height: size?.h ?? v.videoHeight, duration, cancelled: up.cancel, error };
}

/** The photos of an upload that the page holds (their bitmaps) let go. */
function closeStills(result) {
  for (const still of result?.stills ?? []) still.bitmap.close();
}

/**
 * A photo decoded for the page: its bitmap at the size Ψ sees (frameSize: at most MAX_SIDE a side),
 * the full-resolution decode closed at once (a 12 MP photo holds 48 MB until it is).
 */
async function decodeStill(file) {
  const full = await createImageBitmap(file, { imageOrientation: 'from-image' });
  const { w, h } = frameSize(full.width, full.height);
  if (w === full.width && h === full.height) return { bitmap: full, width: w, height: h, name: file.name };
  try {
    const bitmap = await createImageBitmap(full, { resizeWidth: w, resizeHeight: h, resizeQuality: 'high' });
    return { bitmap, width: w, height: h, name: file.name };
  } finally {
    full.close();
  }
}

async function trackImages(files, tracker, session) {
  const up = state.upload;
  up.status = 'tracking';
  up.total = files.length;
  up.fps = IMAGE_FPS;
  ui.video.hidden = true;
  ui.still.hidden = false;
  ui.mediaFrame.hidden = false;
  const stills = [];
  const hands = [];
  const skipped = [];
  let error = null;
  let kept = false; // the stills went into the result; else (abandoned, or an error) they are closed below
  try {
    for (let i = 0; i < files.length; i++) {
      if (session !== state.session) return null;
      if (up.cancel) break;
      taskShow(`Tracking hands: image ${i + 1} / ${files.length} · ${up.variant} model`, i / files.length, { cancel: true });
      let still;
      try {
        still = await decodeStill(files[i]);
      } catch {
        skipped.push(files[i].name);
        up.done = i + 1;
        continue;
      }
      if (session !== state.session) {
        still.bitmap.close();
        return null;
      }
      let r;
      try {
        r = await tracker.track(still.bitmap, still.width, still.height);
      } catch (e) {
        still.bitmap.close();
        // a crashed tracker ends the tracking, as Cancel does: the photos tracked so far are kept
        if (session !== state.session || e instanceof Cancelled || !hands.length) throw e;
        error = messageOf(e);
        break;
      }
      stills.push(still);
      if (session !== state.session) return null;
      const found = r.hands;
      up.modelMs = r.ms;
      hands.push(found);
      if (found.length) up.handFrames++;
      up.done = i + 1;
      setMediaSize(still.width, still.height);
      paintStill(still);
      drawLandmarks(found, still.width, still.height);
      taskShow(`Tracking hands: image ${i + 1} / ${files.length} · ${up.variant} model · ${up.modelMs.toFixed(0)} ms`, (i + 1) / files.length, { cancel: true });
      refreshHud();
      await nextFrame();
    }
    if (skipped.length) notify(`Not decodable as images, skipped: ${skipped.join(', ')}`);
    if (!stills.length && !up.cancel) throw new Error('none of the files could be decoded as an image');
    kept = true;
    return { kind: 'images', fps: IMAGE_FPS, hold: IMAGE_HOLD, hands, stills, skipped, cancelled: up.cancel, error };
  } finally {
    if (!kept) closeStills({ stills });
  }
}

function paintStill(still) {
  const c = ui.still;
  const g = c.getContext('2d');
  g.drawImage(still.bitmap, 0, 0, c.width, c.height);
}

/**
 * Why fewer frames were tracked than the upload has, or '': Cancel, or an error (a frame that cannot
 * be decoded, a crashed tracker) that ended the tracking but kept the frames before it.
 */
function stoppedNote(r, up) {
  const of = `${r.hands.length} of ${up.total} ${r.kind === 'video' ? 'frames' : 'images'}`;
  if (r.error) return `Tracking stopped after ${of} (${r.error})`;
  if (r.cancelled) return `Stopped after ${of}`;
  return '';
}

/** Fits the tracked upload and shows it (also when coming back to Upload). */
async function showUploadResult(session) {
  const up = state.upload;
  const r = up.result;
  if (!r.hands.length) {
    // cancelled before the first frame
    up.status = 'cancelled';
    up.result = null;
    taskHide();
    ui.mediaFrame.hidden = true;
    ui.mediaEmpty.hidden = false;
    notify(`Stopped before any ${r.kind === 'video' ? 'frame' : 'image'} of ${up.name} was tracked.`);
    return;
  }
  ui.mediaEmpty.hidden = true;
  ui.mediaFrame.hidden = false;
  ui.video.hidden = r.kind !== 'video';
  ui.still.hidden = r.kind === 'video';
  if (r.kind === 'video') {
    if (!ui.video.src && up.url) ui.video.src = up.url;
    setMediaSize(r.width, r.height);
  } else {
    setMediaSize(r.stills[0].width, r.stills[0].height);
  }
  layoutMedia();
  const what = r.kind === 'video' ? `${r.hands.length} frames` : `${r.hands.length} image${r.hands.length === 1 ? '' : 's'}`;
  const stopped = stoppedNote(r, up);
  up.error = r.error ?? null;
  if (!up.handFrames) {
    up.status = 'no-hands';
    taskHide();
    clearCanvases();
    if (r.kind === 'video') seekVideoTo(0);
    else paintStill(r.stills[0]);
    clear2d();
    notify(`${stopped ? `${stopped}. ` : ''}No hands found in ${up.name} (${what}, ${up.variant} model). Try a brighter, closer, less occluded hand, or the other model.`);
    return;
  }
  up.status = 'fitting';
  taskShow(`Fitting Fourier windows to ${what}…`, 1);
  await nextFrame();
  if (session !== state.session) return;
  // the joints clip: each tracked frame (photo) held for r.hold frames at r.fps · r.hold
  const fitFps = r.fps * r.hold;
  let frames = r.hands.flatMap((hands) => Array(r.hold).fill(jointsFrame(hands)));
  if (frames.length === 1) frames = [frames[0], frames[0]]; // a one-frame video
  up.fitDoc = { fps: fitFps, frames }; // what the plot shows as raw
  const t0 = performance.now();
  let flow;
  try {
    flow = await fitJointsDoc({ fps: fitFps, frames });
    if (session !== state.session) {
      flow.free();
      return;
    }
  } catch (e) {
    // e.g. each hand in one frame only: show the tracked frames without a flow
    up.status = 'error';
    up.error = messageOf(e);
    taskHide();
    clearCanvases();
    if (r.kind === 'video') seekVideoTo(0);
    else paintStill(r.stills[0]);
    drawLandmarks(r.hands[0], r.kind === 'video' ? r.width : r.stills[0].width, r.kind === 'video' ? r.height : r.stills[0].height);
    notify(`${up.name}: hands were found (${up.handFrames} of ${what}) but no flow could be fitted: ${up.error}`);
    return;
  }
  up.fitMs = performance.now() - t0;
  state.overlay?.setFlow(flow);
  useFlow(flow, up.name, { start: 0, end: (frames.length - 1) / fitFps });
  up.status = 'done';
  compareFit(up.fitDoc);
  taskHide();
  setControlsEnabled(true);
  if (stopped) notify(`${stopped}: showing those.`);
  applyView();
  draw();
}

/** Index of the tracked frame shown at t. */
function frameIndex(t) {
  const r = state.upload.result;
  if (!r) return -1;
  return Math.max(0, Math.min(r.hands.length - 1, Math.floor(t * r.fps + 1e-6)));
}

/** The upload at state.t: the photo (for images), the detected landmarks and the mesh overlay. */
function drawUploadFrame() {
  const up = state.upload;
  const r = up.result;
  const i = frameIndex(state.shownT);
  if (r.kind === 'images') {
    const still = r.stills[i];
    setMediaSize(still.width, still.height);
    if (up.shownStill !== i) {
      paintStill(still);
      up.shownStill = i;
    }
    drawLandmarks(r.hands[i], still.width, still.height);
  } else {
    drawLandmarks(r.hands[i], r.width, r.height);
  }
  state.overlay?.draw(state.shownT);
}

// ---------------------------------------------------------------------------------------------
// texture transfer: one texture on the template's UVs for both hands, in both renderers

/**
 * Decodes an image (a Blob or File the browser can decode) to RGBA, rows top first (what
 * Renderer.setTexture takes: UV (u, v) is pixel (u·width, v·height) from the top-left), scaled
 * down to fit `maxSide`. Throws a readable error for files that are not images.
 */
async function decodeImage(blob, maxSide = MAX_TEXTURE_SIDE) {
  let bitmap;
  try {
    bitmap = await createImageBitmap(blob, { premultiplyAlpha: 'none', colorSpaceConversion: 'none' });
  } catch (e) {
    throw new Error(`not an image this browser can decode (${messageOf(e)})`);
  }
  try {
    if (!bitmap.width || !bitmap.height) throw new Error('the image is empty');
    const k = Math.min(1, maxSide / Math.max(bitmap.width, bitmap.height));
    const width = Math.max(1, Math.round(bitmap.width * k));
    const height = Math.max(1, Math.round(bitmap.height * k));
    let canvas;
    if (typeof OffscreenCanvas === 'function') {
      canvas = new OffscreenCanvas(width, height);
    } else {
      canvas = document.createElement('canvas');
      canvas.width = width;
      canvas.height = height;
    }
    const g = canvas.getContext('2d', { willReadFrequently: true });
    g.drawImage(bitmap, 0, 0, width, height);
    return { width, height, rgba: g.getImageData(0, 0, width, height).data };
  } finally {
    bitmap.close();
  }
}

/** Gives a renderer the current texture and the toggle's state. */
function applyTexture(renderer) {
  if (!renderer) return;
  const tex = state.texture;
  if (tex) renderer.setTexture(tex.width, tex.height, tex.rgba);
  renderer.setTextureEnabled(ui.texture.checked);
}

/** Makes a decoded image the texture of both renderers; throws (keeping the old one) if refused. */
function useTexture(tex) {
  const t0 = performance.now();
  state.renderer.setTexture(tex.width, tex.height, tex.rgba); // validates: throws first
  for (const r of [state.overlay, ...(state.compare.panes ?? []).map((p) => p.renderer)]) {
    try {
      r?.setTexture(tex.width, tex.height, tex.rgba);
    } catch (e) {
      console.warn(e);
    }
  }
  state.texture = { ...tex, uploadMs: performance.now() - t0 };
  ui.texture.title = `${tex.name}: ${tex.width}×${tex.height}`;
  redrawAll();
}

/** Redraws what shows the hands now (after a texture change). */
function redrawAll() {
  state.dirty = true;
  if (state.source === 'webcam') redrawLive();
}

/** Switches the texture on or off for both hands in both views (persists across sources). */
function setTextureOn(on) {
  ui.texture.checked = on;
  state.renderer?.setTextureEnabled(on);
  state.overlay?.setTextureEnabled(on);
  for (const pane of state.compare.panes ?? []) pane.renderer.setTextureEnabled(on);
  redrawAll();
}

/** Loads an image (URL fetch, or a file the user picked) as the texture; `name` for messages. */
async function loadTexture(blob, name) {
  const t0 = performance.now();
  const maxSide = Math.min(MAX_TEXTURE_SIDE, state.renderer?.maxTextureSize ?? MAX_TEXTURE_SIDE);
  const img = await decodeImage(blob, maxSide);
  useTexture({ name, ...img, decodeMs: performance.now() - t0 });
  return state.texture;
}

// ---------------------------------------------------------------------------------------------
// controls

function bindControls() {
  ui.play.addEventListener('click', () => setPlaying(!state.playing));

  ui.scrubber.addEventListener('pointerdown', () => (scrubbing = true));
  window.addEventListener('pointerup', () => {
    if (scrubbing) {
      scrubbing = false;
      state.lastFrame = null;
    }
  });
  ui.scrubber.addEventListener('input', () => {
    setTime(Number(ui.scrubber.value));
    hudUpdated = 0;
  });

  const showSpeed = () => {
    state.speed = Number(ui.speed.value);
    ui.speedValue.textContent = `${state.speed.toFixed(2)}×`;
    if (isUploadVideo()) ui.video.playbackRate = state.speed;
    state.dirty = true; // a held output rate's grid is speed / rate
  };
  ui.speed.addEventListener('input', showSpeed);
  showSpeed();
  ui.rate.addEventListener('change', () => {
    state.rate = ui.rate.value;
    state.frameTimes.length = 0;
    state.dirty = true;
  });
  state.rate = ui.rate.value;

  // orbit: drag; zoom: wheel; reset: double-click
  // (on the pane: the main canvas and the side-by-side panes)
  const orbit = ui.viewPane;
  let drag = null;
  orbit.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY, yaw: state.view.yaw, pitch: state.view.pitch };
    orbit.setPointerCapture(e.pointerId);
    orbit.classList.add('dragging');
  });
  orbit.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const k = 4 / Math.max(200, orbit.clientHeight); // ~4 rad per canvas height
    state.view.yaw = drag.yaw + (e.clientX - drag.x) * k;
    state.view.pitch = Math.max(-1.5, Math.min(1.5, drag.pitch + (e.clientY - drag.y) * k));
    applyView();
    if (state.source === 'webcam') redrawLive();
  });
  const endDrag = (e) => {
    if (!drag) return;
    drag = null;
    orbit.classList.remove('dragging');
    if (orbit.hasPointerCapture(e.pointerId)) orbit.releasePointerCapture(e.pointerId);
  };
  orbit.addEventListener('pointerup', endDrag);
  orbit.addEventListener('pointercancel', endDrag);
  orbit.addEventListener(
    'wheel',
    (e) => {
      e.preventDefault();
      const scale = e.deltaMode === 1 ? 33 : e.deltaMode === 2 ? 400 : 1;
      state.view.distance = Math.max(0.12, Math.min(3, state.view.distance * Math.exp(e.deltaY * scale * 0.0015)));
      applyView();
    },
    { passive: false },
  );
  const resetView = () => {
    state.view = { ...DEFAULT_VIEW };
    applyView();
    if (state.source === 'webcam') redrawLive();
  };
  orbit.addEventListener('dblclick', resetView);
  ui.showJoints.addEventListener('change', () => {
    if (state.renderer) state.renderer.showJoints = ui.showJoints.checked;
    for (const pane of state.compare.panes ?? []) pane.renderer.showJoints = ui.showJoints.checked;
    state.dirty = true;
    if (state.source === 'webcam') redrawLive();
  });
  ui.resetView.addEventListener('click', resetView);
  ui.showPlot.addEventListener('change', () => setPlotOn(ui.showPlot.checked));
  ui.texture.addEventListener('change', () => setTextureOn(ui.texture.checked));
  ui.textureFile.addEventListener('change', async () => {
    const f = ui.textureFile.files?.[0];
    ui.textureFile.value = '';
    if (!f) return;
    try {
      await loadTexture(f, f.name);
    } catch (e) {
      showError(new Error(`${f.name}: could not use it as a texture: ${messageOf(e)}`), { fatal: false });
      return;
    }
    ui.error.hidden = true;
    setTextureOn(true);
  });

  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLButtonElement || e.target instanceof HTMLSelectElement) return;
    if (e.target instanceof HTMLInputElement && e.target.type !== 'range') return;
    if (e.code === 'Space') {
      e.preventDefault();
      setPlaying(!state.playing);
    } else if ((e.code === 'ArrowLeft' || e.code === 'ArrowRight') && e.target !== ui.scrubber && state.flow && !ui.scrubber.disabled) {
      e.preventDefault();
      setPlaying(false);
      const fps = state.source === 'upload' && state.upload.result ? state.upload.result.fps : 30; // a frame, or a photo
      setTime(state.t + (e.code === 'ArrowRight' ? 1 : -1) / fps);
      ui.scrubber.value = String(state.t);
      hudUpdated = 0;
    }
  });

  // sources: click (not change) so that choosing Webcam again retries a failed camera
  for (const radio of ui.sources) {
    radio.addEventListener('click', () => {
      const again = radio.value === state.source;
      if (!again || (radio.value === 'webcam' && !state.live.running)) selectSource(radio.value);
    });
  }
  ui.method.addEventListener('change', () => setMethod(ui.method.value));
  ui.compareToggle.addEventListener('change', () => setCompareOn(ui.compareToggle.checked));
  const showLead = () => {
    state.lead = Number(ui.lead.value) / 1000;
    state.live.dirty = true;
  };
  ui.lead.addEventListener('change', showLead);
  showLead();
  ui.model.addEventListener('change', () => {
    if (state.source === 'webcam') selectSource('webcam');
    else if (state.source === 'upload' && state.upload.files) selectSource('upload', { files: state.upload.files });
  });
  ui.mediaFile.addEventListener('change', () => {
    const files = [...(ui.mediaFile.files ?? [])];
    ui.mediaFile.value = '';
    if (files.length) selectSource('upload', { files });
  });
  ui.taskCancel.addEventListener('click', () => {
    state.upload.cancel = true;
  });
  ui.showLandmarks.addEventListener('change', () => {
    state.dirty = true;
    if (state.source === 'webcam') redrawLive();
    if (!ui.showLandmarks.checked) clear2d();
  });
  ui.showMesh.addEventListener('change', () => {
    ui.overlayMesh.style.visibility = ui.showMesh.checked ? '' : 'hidden';
  });

  // your own clip: file picker or drop
  const openText = async (text, name) => {
    let flow;
    try {
      flow = await fitJointsDoc(text);
    } catch (e) {
      showError(new Error(`${name}: ${messageOf(e)}`), { fatal: false });
      return;
    }
    state.joints = { text, name };
    ui.error.hidden = true;
    if (state.source === 'sample') {
      useFlow(flow, name);
    } else {
      flow.free();
      selectSource('sample');
    }
  };
  ui.file.addEventListener('change', async () => {
    const f = ui.file.files?.[0];
    if (f) openText(await f.text(), f.name);
    ui.file.value = '';
  });
  const stage = $('stage');
  stage.addEventListener('dragover', (e) => {
    e.preventDefault();
    stage.classList.add('drop');
  });
  stage.addEventListener('dragleave', () => stage.classList.remove('drop'));
  stage.addEventListener('drop', async (e) => {
    e.preventDefault();
    stage.classList.remove('drop');
    const files = [...(e.dataTransfer?.files ?? [])];
    if (!files.length) return;
    if (files.length === 1 && isJson(files[0])) openText(await files[0].text(), files[0].name);
    else selectSource('upload', { files });
  });

  new ResizeObserver(() => (state.dirty = true)).observe(ui.canvas);
  new ResizeObserver(([e]) => {
    plot.cssW = e.contentRect.width;
    plot.cssH = e.contentRect.height;
  }).observe(ui.plot);
  new ResizeObserver(() => layoutMedia()).observe(ui.media);
}

// ---------------------------------------------------------------------------------------------
// debug hook for tests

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

// ---------------------------------------------------------------------------------------------
// start

async function main() {
  setState('loading');
  bindControls();
  window.__fhf = {
    wasm,
    HandFlow,
    Renderer,
    HandTracker,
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
    softwareGl: SOFTWARE_GL,
    fingertipJitter,
    setLead: (ms) => {
      ui.lead.value = String(ms);
      ui.lead.dispatchEvent(new Event('change'));
    },
  };

  progress('Loading the wasm core…', 0);
  const wasmBytes = await fetchWithProgress(new URL('./pkg/fourier_hand_flow_bg.wasm', import.meta.url), (f) =>
    progress(`Loading the wasm core… ${Math.round(f * 100)}%`, 0.6 * f),
  );
  await init({ module_or_path: wasmBytes });

  progress('Loading the sample clip…', 0.6);
  const jointsBytes = await fetchWithProgress('sample/joints.json', (f) =>
    progress(`Loading the sample clip… ${Math.round(f * 100)}%`, 0.6 + 0.25 * f),
  );
  const jointsText = new TextDecoder().decode(jointsBytes);
  state.joints = { text: jointsText, name: 'sample/joints.json' };

  progress('Fitting Fourier windows…', 0.85);
  await nextFrame();
  state.method = ui.method.value;
  document.body.dataset.method = state.method;
  const flow = await fitJointsDoc(jointsText);

  progress('Uploading to the GPU…', 0.95);
  await nextFrame();
  resizeCanvas();
  let renderer;
  try {
    renderer = newRenderer(ui.canvas);
  } catch (e) {
    throw new Error(`WebGL2 renderer unavailable: ${messageOf(e)}`);
  }
  state.renderer = renderer;
  renderer.showJoints = ui.showJoints.checked;
  window.__fhf.renderer = renderer;
  progress('Loading the texture…', 0.97);
  try {
    await loadTexture(await (await fetchOk(DEFAULT_TEXTURE)).blob(), DEFAULT_TEXTURE);
  } catch (e) {
    notify(`The default texture could not be loaded (${messageOf(e)}); "Load texture…" still works.`);
  }
  renderer.setTextureEnabled(ui.texture.checked); // a browser may restore the checkbox on reload
  applyView();
  useFlow(flow, 'sample/joints.json');
  draw();
  setPlotOn(ui.showPlot.checked);
  // the first frame of the sample is drawn, and (the next animation frame) on screen: bench/browser_bench.mjs
  performance.mark('fhf:first-draw');
  requestAnimationFrame(() => performance.mark('fhf:first-frame'));

  progress('Ready', 1);
  ui.loading.hidden = true;
  ui.play.disabled = false;
  ui.scrubber.disabled = false;
  setState('ready');
  requestAnimationFrame(frame);
}

main().catch((e) => showError(e));
