// Ψ, the hand estimator, through the package's createTracker: one tracker per model pair and mode
// (cached; a crashed one is replaced), in the package's module worker unless ?psi=main or the
// browser cannot run it there, the download progress shown by the caller; and which model pair a
// source uses.
import { createTracker } from './core.js';
import { DEFER_SEARCH, LIVE_REDETECT_MAX, MAX_SIDE, PSI_IN_WORKER, PSI_WORKERS, state, ui } from './state.js';
import { mb, messageOf, nextFrame } from './status.js';

/** `${variant}:${staticMode}:${redetectEvery}:${redetectMax}:${workers}` → the package's tracker. */
export const trackers = new Map();

/** The session changed while a tracker was being made: the caller stops quietly. */
export class Cancelled extends Error {}

/**
 * A tracker for this model pair and mode (cached; one model pair is kept in memory).
 * `report(text, fraction)` shows the download progress while the caller still wants it.
 */
export async function getTracker(variant, staticMode, session, report, { live = false } = {}) {
  // live: look for a second hand every 4th frame while one is tracked (the palm model is 2–3
  // landmark runs); uploads are offline and keep MediaPipe's every frame
  const redetectEvery = live ? 4 : 1;
  // live: and back off while those looks find none (the package's default unless ?redetectmax);
  // uploads: undefined is the package's 1 for redetectEvery 1
  const redetectMax = live ? LIVE_REDETECT_MAX : undefined;
  // live: PSI_WORKERS frames in flight (a pool when > 1); uploads run one frame at a time
  const workers = live ? PSI_WORKERS : 1;
  const key = `${variant}:${staticMode}:${redetectEvery}:${redetectMax ?? 'default'}:${workers}`;
  const cached = trackers.get(key);
  if (cached && !cached.crashed) return cached;
  if (cached) {
    // it crashed: the next upload or webcam start gets a new one rather than the same error again
    cached.close();
    trackers.delete(key);
  }
  const info = (state.models[variant] = { received: 0, total: 0, done: false });
  report(`Downloading the ${variant} hand models…`, 0);
  const onProgress = ({ loaded, total }) => {
    Object.assign(info, { received: loaded, total });
    if (total && loaded >= total) {
      info.done = true;
      report(`Preparing the ${variant} hand models…`, 1);
      return;
    }
    const of = total ? ` / ${mb(total)}` : '';
    report(`Downloading the ${variant} hand models… ${mb(loaded)}${of} MB`, total ? loaded / total : 0);
  };
  const options = { model: variant, staticMode, maxHands: 2, redetectEvery, redetectMax, workers, maxSide: MAX_SIDE, onProgress, deferSearch: DEFER_SEARCH };
  const t0 = performance.now();
  let tracker = null;
  if (PSI_IN_WORKER) {
    try {
      tracker = await createTracker({ ...options, worker: true });
      if (!tracker.inWorker) state.models.workerError = 'this browser cannot run Ψ in a module worker (no OffscreenCanvas)';
    } catch (e) {
      if (session !== state.session) throw new Cancelled();
      console.warn(`Ψ runs on the main thread: ${messageOf(e)}`);
      state.models.workerError = messageOf(e);
    }
  }
  if (!tracker) {
    await nextFrame();
    tracker = await createTracker({ ...options, worker: false });
  }
  info.done = true;
  state.models[`${key}:loadMs`] = performance.now() - t0;
  if (session !== state.session) {
    tracker.close();
    throw new Cancelled();
  }
  for (const [k, tr] of trackers) {
    if (!k.startsWith(`${variant}:`)) {
      tr.close();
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
