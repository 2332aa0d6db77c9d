// Ψ, the hand estimator: the model pairs (downloaded once, cached), the trackers (WorkerPsi in a
// module worker, InlinePsi on the main thread; cached by model pair and mode), getTracker, the
// frame size Ψ sees, and which model pair a source uses.
import { crashedMessage, handsFromTracker, HandTracker, isTrap, pkgUrl, scaledSize, WorkerClient } from './core.js';
import { MAX_SIDE, PSI_IN_WORKER, state, ui } from './state.js';
import { fetchOk, mb, messageOf, nextFrame, readBody } from './status.js';
import { grabFrame } from './media.js';

const modelBytes = new Map(); // file name → Uint8Array
export const trackers = new Map(); // `${variant}:${static}` → HandTracker

export class Cancelled extends Error {}

/** Downloads a model pair (cached), streaming both files and counting their bytes. */
async function loadModels(variant, report) {
  const files = [`palm_detection_${variant}.onnx`, `hand_landmark_${variant}.onnx`];
  const missing = files.filter((f) => !modelBytes.has(f));
  if (missing.length) {
    const info = (state.models[variant] = { received: 0, total: 0, done: false });
    report(`Downloading the ${variant} hand models…`, 0);
    const responses = await Promise.all(missing.map((f) => fetchOk(pkgUrl(`models/${f}`))));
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
    const worker = new Worker(pkgUrl('worker.js'), { type: 'module', name: 'Ψ (hand estimator)' });
    const psi = new WorkerPsi(worker);
    try {
      // the worker fetches and compiles the wasm itself (the HTTP cache has it); models are copied
      const module = pkgUrl('fourier_hand_flow_bg.wasm').href;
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
export function frameSize(sw, sh) {
  const { width, height } = scaledSize(sw, sh, MAX_SIDE);
  return { w: Math.max(8, width), h: Math.max(8, height) };
}

/**
 * A tracker (WorkerPsi, or InlinePsi where workers cannot run Ψ) for this model pair and mode
 * (cached; one model pair is kept in memory). `report(text, fraction)` shows the download progress
 * while the caller still wants it.
 */
export async function getTracker(variant, staticMode, session, report, { live = false } = {}) {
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

/** Which model pair a source uses: auto = lite live, full for uploads. */
export function modelVariant(source) {
  const v = ui.model.value;
  return v === 'full' || v === 'lite' ? v : source === 'webcam' ? 'lite' : 'full';
}
