// Shared page state: the element table `ui`, the constants (field of view, frame sizes, the plot's
// settings, hand bones and colours), and the one mutable `state` object (with newLive / newUpload,
// the per-session records of the webcam and of an upload) that the other modules read and change.
import { DisplayClock, isSoftwareGl } from './core.js';

export const $ = (id) => document.getElementById(id);
export const ui = {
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
export const HFOV_DEG = 60;
/** Seconds of webcam frames refitted on every frame. */
export const LIVE_SECONDS = 2;
/** Frames are scaled down to this longest side before Ψ (the camera model is scale-free). */
export const MAX_SIDE = 1280;
/** Ψ runs in a worker (`?psi=main` keeps it on the main thread, for comparison). */
export const PSI_IN_WORKER = new URLSearchParams(location.search).get('psi') !== 'main';

/**
 * The page URL's number `name`, clamped to lo..hi; undefined when it is absent or not a number.
 * `integer`: parsed as an integer (a fraction is cut, as parseInt does).
 */
export function numParam(name, lo, hi, { integer = true } = {}) {
  const text = new URLSearchParams(location.search).get(name);
  if (text === null) return undefined;
  const value = integer ? Number.parseInt(text, 10) : Number.parseFloat(text);
  return Number.isFinite(value) ? Math.min(hi, Math.max(lo, value)) : undefined;
}

/**
 * Ψ's workers for the webcam (`?psiworkers=N`, 1..8; createTracker's `workers`): N frames in flight at
 * once. 2 where the browser reports 2+ cores: on this repository's 2-core VM, six live runs alternating
 * 1 and 2 workers (`node bench/live.mjs 5 10 --workers 2,1 --rounds 3` and the reverse order) tracked
 * 1.2–2.0× the frames per second with 2 (median 11.3 against 5.7 in one run, 8.9 against 6.6 in the
 * other) and drew 0.6–0.9× as many (the software WebGL draws compete for the cores); README "Benchmarks".
 */
export const PSI_WORKERS = numParam('psiworkers', 1, 8) ?? ((navigator.hardwareConcurrency ?? 1) >= 2 ? 2 : 1);
/**
 * Where the live stream refits (`?refit=worker|inline`; createStream's `refit`): "inline" (the
 * default) refits on this thread as each Ψ result arrives; "worker" in a worker of the stream's own,
 * this thread then only samples and draws (README "Streams": tracked fps and latency with each).
 */
export const LIVE_REFIT = new URLSearchParams(location.search).get('refit') === 'worker' ? 'worker' : 'inline';

/**
 * A live `full` stream's shapeInterval (`?shapeinterval=S`, 0..5 s; createStream's, the package's
 * 0.5 s of frames between the windows its shape worker fits) unless absent.
 */
export const LIVE_SHAPE_INTERVAL = numParam('shapeinterval', 0, 5, { integer: false });
const GL_SCALE_ASKED = numParam('glscale', 0.25, 1, { integer: false });
const LIVE_DRAW_ASKED = ['display', 'video'].find((v) => v === new URLSearchParams(location.search).get('livedraw'));
/**
 * The WebGL canvases' (the 3D view's, the mesh overlay's, the compare panes') drawing buffers at this
 * × their device-pixel size, the page scaling them up: 0.5 live (the webcam) on software WebGL, else 1;
 * `?glscale=S` (0.25..1) for every source. In software GL every drawn frame is rendered by SwiftShader
 * and read back on this thread (`bench/live_trace.mjs`: GLES2::ReadPixels), beside Ψ on the same
 * cores; README "Benchmarks" has the live A/B that chose this.
 */
export function glScale() {
  if (GL_SCALE_ASKED !== undefined) return GL_SCALE_ASKED;
  return state.source === 'webcam' && isSoftwareGl() ? 0.5 : 1;
}
/**
 * The least time between two live draws paced by the video (`?livedrawms=N`, 0..200 ms; 0, the
 * default: every new camera frame). On this repository's 2-core VM, drawing at most every 60 ms
 * (`node bench/live.mjs 3 8 --methods lpf,full --variants livedrawms=0,livedrawms=60 --rounds 3`,
 * 2026-12-25, a slow hour) drew 13–15 instead of 14–26 times a second and tracked no more frames:
 * LPF 16.7 / 23.7 / 21.4 against 15.8 / 18.1 / 23.1 fps, full 18.4 / 14.9 / 14.8 against 17.1 / 15.1
 * / 12.9 (README "Benchmarks").
 */
export const LIVE_DRAW_MIN_MS = numParam('livedrawms', 0, 200) ?? 0;
/**
 * When the live view draws (`?livedraw=display|video`): "display", on every animation frame (the
 * display clock moves the hand at the display's rate, the default on a GPU); "video", only in the
 * rendering steps that present a new camera frame, at least every 100 ms (the default on software
 * WebGL, where each drawn frame costs the cores Ψ runs on: a canvas drawn between two camera
 * frames is a second composited frame for the same camera frame).
 */
export const liveDraw = () => LIVE_DRAW_ASKED ?? (isSoftwareGl() ? 'video' : 'display');
/**
 * Whether Ψ's workers defer the palm search past a frame's answer (createTracker's `deferSearch`, the
 * package's default true; `?defersearch=0` turns it off, for `node bench/live.mjs --variants`).
 */
export const DEFER_SEARCH = new URLSearchParams(location.search).get('defersearch') !== '0';
/**
 * Live, the palm model's search for a second hand backs off from every 4th frame to every 16th while
 * it finds none: createTracker's `redetectMax`, left to the package's default (4 × redetectEvery)
 * unless `?redetectmax=N` (1..120; 4 is no back-off) asks. `node bench/live.mjs 3 8 --variants
 * redetectmax=4,redetectmax=16,redetectmax=32 --rounds 2`: palm runs per 100 frames 24.8 / 20.8,
 * 7.0 / 6.2, 4.5 / 5.0; tracked fps 20.4 / 21.1, 22.9 / 23.9, 23.4 / 23.3 (README "Benchmarks").
 */
export const LIVE_REDETECT_MAX = numParam('redetectmax', 1, 120);
/**
 * The live display clock's options (DisplayClock's; `?clockrank=N` (0..5), `?clockease=S` and
 * `?clockminease=S` (0..0.2 s: the margin's most and least; clockminease=0.05 is the fixed 50 ms
 * margin of before) to try others): the package's defaults unless asked.
 */
export const CLOCK_OPTIONS = Object.fromEntries(
  Object.entries({
    rank: numParam('clockrank', 0, 5),
    ease: numParam('clockease', 0, 0.2, { integer: false }),
    minEase: numParam('clockminease', 0, 0.2, { integer: false }),
  }).filter(([, v]) => v !== undefined),
);
/** `?trace`: the live path's sections become performance.measure spans (bench/live_trace.mjs reads them). */
export const TRACE = new URLSearchParams(location.search).has('trace');
/**
 * A set of photos is a clip of one photo per second: fitted as a 30 fps clip with each photo held
 * for 30 frames, so that the flow matches each photo's pose while it is shown (a single photo, or
 * photos of different hands, fit too) and moves smoothly from one photo to the next.
 */
export const IMAGE_FPS = 1;
export const IMAGE_HOLD = 30;
/** The default texture: a UV checker made by scripts/make-texture.mjs. */
export const DEFAULT_TEXTURE = 'textures/uv-checker.png';
/** Loaded textures are scaled down to this longest side (and the GPU's MAX_TEXTURE_SIZE). */
export const MAX_TEXTURE_SIDE = 4096;
/** Video frame rate when the browser cannot tell (no requestVideoFrameCallback). */
export const FALLBACK_FPS = 30;
/** MediaPipe's hand connections. */
export const BONES = [
  [0, 1], [1, 2], [2, 3], [3, 4], [0, 5], [5, 6], [6, 7], [7, 8], [5, 9], [9, 10], [10, 11], [11, 12],
  [9, 13], [13, 14], [14, 15], [15, 16], [13, 17], [17, 18], [18, 19], [19, 20], [0, 17],
];
export const HAND_COLOURS = { right: '#f0a35e', left: '#6fb7ff' };
/**
 * The trajectory plot (bottom right of the 3D view): the index fingertip (joint 8) of the first
 * track, its image-vertical coordinate y (camera space, pointing down as image rows do, drawn so),
 * raw per-frame joints vs the flow sampled every 1/120 s, 2.5 s before to 0.5 s after the current
 * time. Colours as in the legend (index.html, style.css).
 */
export const PLOT = { joint: 8, track: 0, axis: 1, axisName: 'y', before: 2.5, after: 0.5, rate: 120, maxSamples: 20000 };
export const PLOT_COLOURS = { raw: '#ff5c8a', flow: '#5ee0a0', cursor: 'rgba(230, 234, 242, 0.8)', grid: 'rgba(139, 149, 168, 0.25)' };

export const DEFAULT_VIEW = Object.freeze({ yaw: 0, pitch: 0, distance: 0.45 });
export const state = {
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

export function newLive() {
  return {
    status: 'idle', // idle | starting | running | denied | error | ended
    running: false,
    stream: null,
    tracker: null,
    variant: null,
    buffer: [], // { time (s), hands }
    frames: 0,
    framesWithHands: 0,
    palmRuns: 0, // palm model runs in the frames' results (not the pool's deferred searches: tracker.searches)
    maxHands: 0,
    last: null, // { width, height, hands, runs }
    lastWithHands: null,
    modelMs: 0,
    fps: 0,
    fitMs: 0,
    /** A full stream's last shape flow fit in its worker (ms), 0 before one or for other methods. */
    shapeMs: 0,
    fitError: null,
    flowOk: false,
    t: 0,
    error: null,
    hasRvfc: false,
    /** Per frame sent to Ψ, how long after its capture (ms; the newest 256–512). */
    sendDelays: [],
    framesSeen: 0, // video frame callbacks (requestVideoFrameCallback)
    framesDone: 0,
    framesPresented: 0, // the video's presented frames, as the last callback's metadata counted them
    frameCaptured: null, // the camera's capture time (performance.now() ms) of the frame the video shows, from its callback's metadata
    lastCaptured: -Infinity, // the capture time (ms) given to the frame sent last
    /** liveDraw() "video" (and video frame callbacks): the live view draws when a new camera frame is presented. */
    drawPaced: false,
    drawnFrame: -1, // while drawPaced: framesSeen at the last tick the live view took, and its time (performance.now() ms)
    drawnTick: -Infinity,
    framesSent: 0, // fresh camera frames sent to Ψ
    lastStep: 0,
    /** Frames in Ψ (its workers) now: at most the tracker's `workers`. */
    inFlight: 0,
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
    clock: new DisplayClock(CLOCK_OPTIONS),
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

export function newUpload() {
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

/** Whether an uploaded video (not photos) is the source shown. */
export const isUploadVideo = () => state.source === 'upload' && state.upload.result?.kind === 'video';
