// Helpers shared by index.js (main thread or Node) and worker.js (the inference worker).
// No bare imports here: a module worker has no import map.

/** The tracker's JSON (`HandTracker.processRgba`) as the package's per-frame hands. */
export function handsFromTracker(json) {
  const { hands } = JSON.parse(json);
  return hands.map((h) => ({
    handedness: h.handedness,
    score: h.score,
    handednessScore: h.handedness_score,
    joints: h.joints,
    imageLandmarks: h.image_landmarks,
  }));
}

/**
 * createTracker's `redetectMax` when not given: 4 × redetectEvery (16 for the default 4: README
 * "Benchmarks", the live demo tracked 1.12–1.13× the frames with it), but 1 for redetectEvery 1,
 * MediaPipe's every frame, which a caller asks for to have exactly that.
 */
export const defaultRedetectMax = (every) => (every === 1 ? 1 : Math.min(120, 4 * every));

/** The tracker's options with defaults and checks (shared so both paths refuse the same input). */
export function trackerOptions({ model = 'full', mirrored = false, maxHands = 2, staticMode = false, maxSide = 1280, redetectEvery = 4, redetectMax, workers = 1, hfov, intrinsics, deferSearch = true } = {}) {
  if (model !== 'full' && model !== 'lite') throw new TypeError(`createTracker: model must be "lite" or "full", got ${JSON.stringify(model)}`);
  if (!Number.isInteger(maxHands) || maxHands < 1 || maxHands > 4) throw new RangeError(`createTracker: maxHands must be an integer in 1..4, got ${maxHands}`);
  if (!(Number.isFinite(maxSide) && maxSide >= 64)) throw new RangeError(`createTracker: maxSide must be ≥ 64 pixels, got ${maxSide}`);
  if (!Number.isInteger(redetectEvery) || redetectEvery < 1 || redetectEvery > 30) throw new RangeError(`createTracker: redetectEvery must be an integer in 1..30, got ${redetectEvery}`);
  if (redetectMax !== undefined && (!Number.isInteger(redetectMax) || redetectMax < 1 || redetectMax > 120)) throw new RangeError(`createTracker: redetectMax must be an integer in 1..120, got ${redetectMax}`);
  if (!Number.isInteger(workers) || workers < 1 || workers > 8) throw new RangeError(`createTracker: workers must be an integer in 1..8, got ${workers}`);
  if (typeof deferSearch !== 'boolean') throw new TypeError(`createTracker: deferSearch must be a boolean, got ${typeof deferSearch}`);
  // the camera: a horizontal field of view (degrees) or {fx, fy, cx, cy, width, height} (pixels of frames
  // of that size); the core checks the values (createTracker asks it before loading anything)
  if (hfov !== undefined && intrinsics !== undefined) throw new TypeError('createTracker: give hfov or intrinsics, not both');
  if (hfov !== undefined && typeof hfov !== 'number') throw new TypeError(`createTracker: hfov must be a number of degrees, got ${typeof hfov}`);
  let k;
  if (intrinsics !== undefined) {
    const keys = ['fx', 'fy', 'cx', 'cy', 'width', 'height'];
    if (!intrinsics || typeof intrinsics !== 'object' || keys.some((key) => typeof intrinsics[key] !== 'number')) throw new TypeError(`createTracker: intrinsics must be {${keys.join(', ')}} (numbers, pixels)`);
    k = Float32Array.from(keys, (key) => intrinsics[key]); // as the core takes it (and a worker message carries it)
  }
  return { model, mirrored: !!mirrored, maxHands, staticMode: !!staticMode, maxSide, redetectEvery, redetectMax: redetectMax ?? defaultRedetectMax(redetectEvery), workers, hfov, intrinsics: k, deferSearch };
}

/** Size of a frame scaled down (never up) so that its longest side is at most `maxSide`. */
export function scaledSize(width, height, maxSide) {
  const k = Math.min(1, maxSide / Math.max(width, height));
  return { width: Math.max(1, Math.round(width * k)), height: Math.max(1, Math.round(height * k)) };
}

/** RGBA pixels of an ImageBitmap (or anything drawImage takes), drawn at width × height. */
export function pixelsOf(image, width, height, cache = {}) {
  if (!cache.canvas || cache.canvas.width !== width || cache.canvas.height !== height) {
    if (typeof OffscreenCanvas === 'function') {
      cache.canvas = new OffscreenCanvas(width, height);
    } else {
      cache.canvas = document.createElement('canvas'); // browsers without OffscreenCanvas (main thread only)
      cache.canvas.width = width;
      cache.canvas.height = height;
    }
    cache.ctx = cache.canvas.getContext('2d', { willReadFrequently: true });
  }
  cache.ctx.drawImage(image, 0, 0, width, height);
  return cache.ctx.getImageData(0, 0, width, height).data;
}

/**
 * Whether `e` is a trap of the wasm code (WebAssembly.RuntimeError: a Rust panic is `unreachable`,
 * or an out-of-bounds access): the instance stopped in the middle of a call, so its objects (a
 * borrowed tracker, a half-written buffer) cannot be trusted again. A plain Error thrown by the
 * bindings (bad input) is not one: the object stays usable.
 */
export function isTrap(e) {
  return typeof WebAssembly !== 'undefined' && typeof WebAssembly.RuntimeError === 'function' && e instanceof WebAssembly.RuntimeError;
}

/** The message every call to a tracker whose wasm trapped gets (the trapping call and every later one). */
export function crashedMessage(trap) {
  return `the tracker crashed (${trap?.name ?? 'RuntimeError'}: ${trap?.message ?? trap}) and cannot be used again: close it and create a new one`;
}

/** Closes what a call meant to transfer but did not (an ImageBitmap or VideoFrame holds its pixels until closed). */
function closeUnsent(transfer) {
  for (const t of transfer) {
    if (t && typeof t.close === 'function' && !(t instanceof ArrayBuffer)) {
      try {
        t.close();
      } catch {
        // already closed or detached: nothing held
      }
    }
  }
}

/**
 * Requests to a worker and their answers: call() posts `{ ...msg, id }` and settles with the answer
 * of that id (`{ id, ok: true, result }`, or `{ id, ok: false, error }` as an Error). When the worker
 * fails (a script that does not load raises a plain Event, without a message), every pending call
 * and every later one rejects with `failure(message)`; so do they after an answer flagged
 * `crashed` (the worker's wasm trapped: nothing it holds can be used again), with that answer's
 * error. A message that cannot be deserialized on either side (`messageerror`; it has no id)
 * rejects the calls pending then. After close(reason) the worker is gone, pending calls reject with
 * `reason` and later ones with `afterClose`. What a refused call meant to transfer is closed.
 */
export class WorkerClient {
  #worker;
  #next = 1;
  #pending = new Map();
  #failed = null;
  #closed = null;
  #afterClose;

  constructor(worker, { failure, afterClose }) {
    this.#worker = worker;
    this.#afterClose = afterClose;
    // neither kind of messageerror says which request it was: every one waiting could be it, and
    // would otherwise wait for ever
    const unreadable = (where) => this.#rejectAll(failure(`${where} could not be deserialized (messageerror); the requests waiting for an answer were dropped`));
    worker.onmessage = ({ data }) => {
      if (data?.messageError) return unreadable('a request sent to the worker');
      if (data?.crashed && !this.#failed) this.#failed = new Error(data.error);
      const p = this.#pending.get(data?.id);
      if (p) {
        this.#pending.delete(data.id);
        if (data.ok) p.resolve(data.result);
        else p.reject(data.crashed ? this.#failed : new Error(data.error));
      }
      if (data?.crashed) this.#rejectAll(this.#failed);
    };
    worker.onmessageerror = () => unreadable("an answer from the worker");
    worker.onerror = (e) => {
      e.preventDefault?.();
      this.#failed = failure(e.message);
      this.#rejectAll(this.#failed);
    };
  }

  /** Calls sent and not answered yet. */
  get pending() {
    return this.#pending.size;
  }

  /** Why every call rejects now (the worker failed or its wasm crashed), else null. */
  get failed() {
    return this.#failed;
  }

  call(msg, transfer = []) {
    const refused = this.#closed ? this.#afterClose() : this.#failed;
    if (refused) {
      closeUnsent(transfer);
      return Promise.reject(refused);
    }
    const id = this.#next++;
    return new Promise((resolve, reject) => {
      this.#pending.set(id, { resolve, reject });
      try {
        this.#worker.postMessage({ ...msg, id }, transfer);
      } catch (e) {
        // e.g. a DataCloneError: nothing was sent
        this.#pending.delete(id);
        closeUnsent(transfer);
        reject(e);
      }
    });
  }

  /** Terminates the worker; pending calls reject with `reason`. */
  close(reason) {
    if (this.#closed) return;
    this.#closed = reason;
    this.#worker.terminate();
    this.#rejectAll(reason);
  }

  #rejectAll(err) {
    for (const p of this.#pending.values()) p.reject(err);
    this.#pending.clear();
  }
}
