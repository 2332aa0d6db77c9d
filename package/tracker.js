// fourier-hand-flow: createTracker() — Ψ (MediaPipe's palm + landmark models in tract/wasm) on
// frames from videos, images, canvases, VideoFrames or RGBA bytes; in a module worker (worker.js)
// in browsers, on the calling thread in Node; `workers: n` makes a pool of n (pool.js).
import { cachingModels, isNode, loadModelBytes, modelUrl, needsFull, progressParts, toUrl, wasm, wasmModule, wasmSource, workerAssetUrl } from './core.js';
import { PoolTracker } from './pool.js';
import { crashedMessage, handsFromTracker, isTrap, trackerOptions, scaledSize, pixelsOf, WorkerClient } from './shared.js';

/** The intrinsics {fx, fy, cx, cy} (pixels) the tracker places a width × height frame's joints through (the core's camera model). */
function cameraOf(opts, width, height) {
  let k;
  try {
    k = wasm.cameraIntrinsics(width, height, opts.hfov, opts.intrinsics);
  } catch (e) {
    throw new RangeError(`createTracker: ${e?.message ?? e}`);
  }
  return { fx: k[0], fy: k[1], cx: k[2], cy: k[3] };
}

function checkSize(width, height) {
  if (!(Number.isInteger(width) && width > 0 && Number.isInteger(height) && height > 0)) throw new RangeError(`intrinsics: width and height must be positive whole pixels, got ${width}×${height}`);
}

function sourceSize(src) {
  if (typeof HTMLVideoElement !== 'undefined' && src instanceof HTMLVideoElement) return [src.videoWidth, src.videoHeight];
  if (typeof HTMLImageElement !== 'undefined' && src instanceof HTMLImageElement) return [src.naturalWidth, src.naturalHeight];
  if (typeof VideoFrame !== 'undefined' && src instanceof VideoFrame) return [src.displayWidth, src.displayHeight];
  return [src.width, src.height];
}

function isRgba(src) {
  return src && typeof src === 'object' && Number.isInteger(src.width) && Number.isInteger(src.height) && src.data && ArrayBuffer.isView(src.data) && !(typeof HTMLCanvasElement !== 'undefined' && src instanceof HTMLCanvasElement);
}

function frameTime(src, time) {
  if (time !== undefined) {
    if (!Number.isFinite(time)) throw new TypeError(`process: time must be a finite number of seconds, got ${time}`);
    return time;
  }
  if (typeof VideoFrame !== 'undefined' && src instanceof VideoFrame && Number.isFinite(src.timestamp)) return src.timestamp / 1e6;
  return performance.now() / 1000;
}

function checkRgba(src) {
  const { width, height, data } = src;
  if (!(width > 0 && height > 0)) throw new TypeError(`process: the frame has no size (${width}×${height})`);
  if (data.length !== 4 * width * height) throw new TypeError(`process: ${width}×${height} RGBA needs ${4 * width * height} bytes, got ${data.length}`);
  return data instanceof Uint8Array || data instanceof Uint8ClampedArray ? data : new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
}

/**
 * process()'s `predict` as the core takes it: null, or a Float32Array of 63 floats per hand (21
 * joints × x, y, z in metres, camera frame), from a Float32Array / number array of that length or
 * an array of hands of 21 [x, y, z] (HandStream.predict gives the first).
 */
function predictionOf(predict) {
  if (predict === undefined || predict === null) return null;
  let flat;
  if (predict instanceof Float32Array) flat = predict;
  else if (Array.isArray(predict) && predict.every((h) => Array.isArray(h) && h.length === 21)) flat = Float32Array.from(predict.flat(2));
  else if (Array.isArray(predict) || ArrayBuffer.isView(predict)) flat = Float32Array.from(predict);
  else throw new TypeError(`process: predict must be hands of 21 [x, y, z] joints or 63 floats per hand, got ${typeof predict}`);
  if (flat.length % 63 !== 0 || flat.length > 4 * 63) throw new TypeError(`process: predict holds 63 floats per hand (at most 4 hands), got ${flat.length}`);
  if (!flat.every(Number.isFinite)) throw new TypeError('process: predict has a joint that is not a finite number');
  return flat;
}

function sizeFor(width, height, opts) {
  if (!(Number.isFinite(width) && width > 0 && Number.isFinite(height) && height > 0)) throw new RangeError(`tracker.sizeFor: a frame size must be positive, got ${width} × ${height}`);
  return scaledSize(width, height, opts.maxSide);
}

class Tracker {
  #tracker;
  #opts;
  #canvas = {};
  #crashed = null; // the Error every call gets once the wasm trapped in one
  constructor(tracker, opts) {
    this.#tracker = tracker;
    this.#opts = opts;
  }
  get inWorker() { return false; }
  get options() { return this.#opts; }
  /** The size (px) Ψ sees a width × height frame at: scaled down (never up) to options.maxSide. */
  sizeFor(width, height) { return sizeFor(width, height, this.#opts); }
  /** The camera's intrinsics {fx, fy, cx, cy} in pixels of a width × height frame: what its joints were placed through (e.g. for trackerCamera). */
  intrinsics(width, height) {
    checkSize(width, height);
    return cameraOf(this.#opts, width, height);
  }
  /** null, or the Error every call now rejects with (the wasm trapped in a call): close it, create another. */
  get crashed() { return this.#crashed; }

  /** Frames dropped by `latest` (always 0 here: a frame runs on the calling thread as it is given). */
  get dropped() { return 0; }
  /** Palm searches deferred past a frame's answer (always 0: without a worker the search stays in its frame). */
  get searches() { return 0; }

  async process(source, { time, predict } = {}) {
    return this.processSync(source, { time, predict });
  }

  /**
   * `fn(tracker)` on the wasm tracker. A trap in it (WebAssembly.RuntimeError) stopped the wasm in
   * the middle of the call: the tracker may be left borrowed or half-updated, so this one is never
   * used again and every call, that one included, throws the same Error (close it, create another).
   */
  #use(fn) {
    if (this.#crashed) throw this.#crashed;
    if (!this.#tracker) throw new Error('tracker: used after close()');
    try {
      return fn(this.#tracker);
    } catch (e) {
      if (!isTrap(e)) throw e;
      this.#crashed = new Error(crashedMessage(e), { cause: e });
      throw this.#crashed;
    }
  }

  /** The same, synchronously (main thread / Node only). */
  processSync(source, { time, predict } = {}) {
    this.#use(() => {}); // crashed or closed: say so before looking at the frame
    return this.#run(this.#frameOf(source, time, predict, false));
  }

  /** Frames given and not answered (always 0: a frame runs as it is given). */
  get pending() { return 0; }
  /** How many frames run at once (1: this thread). */
  get workers() { return 1; }

  /** @internal (pool.js) the frame taken now — its pixels copied — as a message for send(). */
  async capture(source, time, predict) {
    this.#use(() => {});
    return [this.#frameOf(source, time, predict, true), []];
  }

  /** @internal (pool.js) Ψ on a captured frame. */
  async send(msg) {
    return this.#run(msg);
  }

  /** {time, width, height, data, predict} of a frame: RGBA at Ψ's size (`copy`: never the caller's buffer). */
  #frameOf(source, time, predict, copy) {
    const t = frameTime(source, time);
    const predicted = predictionOf(predict);
    let width;
    let height;
    let data;
    if (isRgba(source)) {
      ({ width, height } = source);
      data = checkRgba(source);
      if (copy) data = new Uint8Array(data);
    } else {
      if (typeof OffscreenCanvas === 'undefined' && typeof document === 'undefined') throw new TypeError('process: in Node pass ImageData-like {width, height, data} (RGBA bytes)');
      const [w, h] = sourceSize(source);
      if (!(w > 0 && h > 0)) throw new TypeError('process: the source has no pixels yet (a video before its first frame?)');
      ({ width, height } = scaledSize(w, h, this.#opts.maxSide));
      data = pixelsOf(source, width, height, this.#canvas); // a fresh ImageData's bytes
    }
    return { type: 'frame', time: t, width, height, data, predict: predicted };
  }

  #run({ time: t, width, height, data, predict }) {
    return this.#use((tracker) => {
      if (predict) tracker.predict(predict);
      const t0 = performance.now();
      const hands = handsFromTracker(tracker.processRgba(width, height, data));
      const ms = performance.now() - t0;
      const runs = tracker.lastRuns();
      return { time: t, width, height, hands, ms, runs: [runs[0], runs[1]] };
    });
  }

  async reset() {
    if (this.#tracker) this.#use((tracker) => tracker.reset());
  }

  close() {
    const tracker = this.#tracker;
    this.#tracker = null;
    if (this.#crashed) return; // never touched again: free() would run on the stopped instance
    tracker?.free();
  }

  /** `using x = …` frees it at the end of the block (explicit resource management). */
  [Symbol.dispose]() {
    this.close();
  }
}

/**
 * Ψ in one module worker: a member of a PoolTracker (pool.js), which gives it frames — `latest`,
 * the order of answers and the hand-off between workers are the pool's, for one worker as for n.
 */
class WorkerTracker {
  #rpc;
  #opts;
  constructor(worker, opts) {
    this.#rpc = new WorkerClient(worker, {
      failure: (message) => new Error(`the tracker worker failed: ${message || 'its script (worker.js, next to index.js) could not be loaded or run'}`),
      afterClose: () => new Error('tracker: used after close()'),
    });
    this.#opts = opts;
  }
  get inWorker() { return true; }
  get options() { return this.#opts; }
  /** The size (px) Ψ sees a width × height frame at: scaled down (never up) to options.maxSide. */
  sizeFor(width, height) { return sizeFor(width, height, this.#opts); }
  /** The camera's intrinsics {fx, fy, cx, cy} in pixels of a width × height frame: what its joints were placed through (e.g. for trackerCamera). */
  intrinsics(width, height) {
    checkSize(width, height);
    return cameraOf(this.#opts, width, height);
  }
  /** Frames sent and not answered yet. */
  get pending() { return this.#rpc.pending; }
  /** How many frames run at once (1: one worker). */
  get workers() { return 1; }
  /** null, or the Error every call now rejects with (the worker's wasm trapped, or the worker failed). */
  get crashed() { return this.#rpc.failed; }

  call(msg, transfer = []) {
    return this.#rpc.call(msg, transfer);
  }

  /** @internal (pool.js) Ψ on a captured frame, in the worker. */
  send(msg, transfer) {
    return this.call(msg, transfer);
  }

  /** @internal (pool.js) the palm search the last frame deferred (its answer said searchDue): {added, ms}. */
  search() {
    return this.call({ type: 'search' });
  }

  /** @internal (pool.js) the frame taken now (its pixels, time and prediction) as the worker's message and its transfer list. */
  async capture(source, time, predict) {
    const predicted = predictionOf(predict);
    const [msg, transfer] = await this.#frame(source, time);
    if (predicted) msg.predict = predicted;
    return [msg, transfer];
  }

  async #frame(source, time) {
    const t = frameTime(source, time);
    if (isRgba(source)) {
      const data = new Uint8Array(checkRgba(source)); // a copy: the caller's buffer stays usable
      return [{ type: 'frame', time: t, width: source.width, height: source.height, data }, [data.buffer]];
    }
    const [w, h] = sourceSize(source);
    if (!(w > 0 && h > 0)) throw new TypeError('process: the source has no pixels yet (a video before its first frame?)');
    const { width, height } = scaledSize(w, h, this.#opts.maxSide);
    if (typeof VideoFrame !== 'undefined' && source instanceof VideoFrame) {
      // a VideoFrame goes to the worker as it is (a clone: the same pixels, no copy, and the
      // caller's frame stays the caller's to close, even at once), and is converted and scaled
      // there: this thread does no pixel work for it. Cloned before any await, so the frame may
      // be closed as soon as process() has returned its promise.
      const frame = source.clone();
      return [{ type: 'frame', time: t, bitmap: frame, width, height }, [frame]];
    }
    const opts = width === w && height === h ? {} : { resizeWidth: width, resizeHeight: height, resizeQuality: 'medium' };
    const bitmap = await createImageBitmap(source, opts);
    return [{ type: 'frame', time: t, bitmap }, [bitmap]];
  }

  async reset() {
    await this.call({ type: 'reset' });
  }

  close() {
    this.#rpc.close(new Error('tracker: closed'));
  }

  /** `using x = …` frees it at the end of the block (explicit resource management). */
  [Symbol.dispose]() {
    this.close();
  }
}

/**
 * The per-frame hand estimator Ψ (MediaPipe's palm + landmark models in wasm). `model`: "full"
 * (default) or "lite"; `mirrored`: the frames are a selfie view; `maxHands` (2); `staticMode`:
 * detect palms on every frame (photos); `redetectEvery`: while tracking, look for more palms on
 * every n-th frame only (1..30, 4); `redetectMax`: and after each look that found no new hand twice
 * as long, up to this many frames (1..120; default 4 × redetectEvery, 16, or 1 with redetectEvery 1:
 * MediaPipe's every frame); `maxSide`: frames are scaled down to this longest side
 * (1280); `worker`: run in a module worker (default in browsers; Node has none); `models`:
 * {palm, landmark} sources instead of the package's; `onProgress({loaded, total, fraction,
 * what})`: called as the two models download, the bytes of both together (total 0 when a size
 * is not known; the last call has loaded === total when it is) — with a worker the models are
 * then downloaded here and their bytes posted to it (without, the worker fetches them from their
 * URLs); `workers`: Ψ in a pool of n module workers (1..8, default 1; pool.js), n frames at once on n
 * cores, results in the order given (without workers the n trackers take turns). Resolves once the
 * models are loaded.
 */
export async function createTracker(options = {}) {
  needsFull('createTracker');
  const opts = trackerOptions(options);
  cameraOf(opts, 1, 1); // the core checks the camera now, before any model loads
  const progress = progressParts(options.onProgress, ['palm model', 'landmark model'], 'createTracker');
  const useWorker = (options.worker ?? true) && !isNode && typeof Worker !== 'undefined' && typeof OffscreenCanvas !== 'undefined';
  const palmSrc = options.models?.palm ?? modelUrl(`palm_detection_${opts.model}`);
  const landmarkSrc = options.models?.landmark ?? modelUrl(`hand_landmark_${opts.model}`);
  const n = opts.workers;
  if (!useWorker) {
    const [palm, landmark] = await Promise.all([loadModelBytes(palmSrc, 'palm model', progress[0]), loadModelBytes(landmarkSrc, 'landmark model', progress[1])]);
    const members = [];
    try {
      for (let i = 0; i < n; i++) members.push(new Tracker(new wasm.HandTracker(palm, landmark, opts.staticMode, opts.mirrored, opts.maxHands, opts.redetectEvery, opts.hfov, opts.intrinsics, opts.redetectMax), opts));
    } catch (e) {
      for (const m of members) m.close();
      throw e;
    }
    // n inline trackers take turns in a pool; one is the tracker itself (it has processSync)
    return n > 1 ? new PoolTracker(members) : members[0];
  }
  // URLs go to the worker (it fetches the models itself) unless progress is wanted; bytes and
  // Responses are read here. What was downloaded here is transferred (the caller's bytes are copied).
  const transfer = [];
  const isUrl = (src) => src instanceof URL || typeof src === 'string';
  const asMessage = async (src, what, onProgress) => {
    if (isUrl(src) && !onProgress && !cachingModels()) return toUrl(src).href;
    const bytes = await loadModelBytes(src, what, onProgress);
    if ((isUrl(src) || (typeof Response !== 'undefined' && src instanceof Response)) && !transfer.includes(bytes.buffer)) transfer.push(bytes.buffer);
    return bytes;
  };
  const [palm, landmark] = await Promise.all([asMessage(palmSrc, 'palm model', progress[0]), asMessage(landmarkSrc, 'landmark model', progress[1])]);
  const base = { type: 'init', palm, landmark, options: opts };
  // a pool's workers get copies of the models' bytes (structured clone: a transfer to one would
  // detach them before a retry without the module could clone them for another)
  const started = [];
  for (let i = 0; i < n; i++) started.push(startWorker(base, n === 1 ? transfer : [], n > 1 ? ` ${i + 1}/${n}` : ''));
  const results = await Promise.allSettled(started);
  const failed = results.find((r) => r.status === 'rejected');
  if (failed) {
    for (const r of results) if (r.status === 'fulfilled') r.value.close();
    throw failed.reason;
  }
  // workers always go in a pool: it keeps `latest`'s waiting frame and the answers' order, for one worker as for n
  return new PoolTracker(results.map((r) => r.value));
}

/** One module worker with its tracker, initialised with `base` ({type: 'init', palm, landmark, options}). */
async function startWorker(base, transfer, label) {
  const opts = base.options;
  // the literal new Worker(new URL('./worker.js', import.meta.url), {type: 'module'}) is what bundlers
  // (Vite, webpack) recognise and bundle as a worker: kept as it is, assetsBase takes the other branch
  const fromBase = workerAssetUrl();
  const name = `fourier-hand-flow tracker${label}`;
  const worker = fromBase ? new Worker(fromBase, { type: 'module', name }) : new Worker(new URL('./worker.js', import.meta.url), { type: 'module', name });
  const tracker = new WorkerTracker(worker, opts);
  try {
    try {
      await tracker.call({ ...base, module: wasmModule }, transfer);
    } catch (e) {
      // a browser that cannot post a WebAssembly.Module compiles the build itself (nothing was
      // sent, so nothing was transferred)
      if (!(e instanceof DOMException) || !wasmSource) throw e;
      await tracker.call({ ...base, wasm: wasmSource }, transfer);
    }
  } catch (e) {
    tracker.close();
    throw e;
  }
  return tracker;
}
