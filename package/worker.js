// The inference worker of fourier-hand-flow: runs Ψ (HandTracker, MediaPipe's hand models in
// tract/wasm) off the main thread. Started by createTracker() in index.js as a module worker;
// the main thread only sends frames (ImageBitmaps, or RGBA pixels) and gets per-frame hands back.
//
// Messages in:  {id, type: 'init', module | wasm, palm, landmark, options}
//               {id, type: 'frame', time, bitmap} | {id, type: 'frame', time, width, height, data}
//               {id, type: 'reset'}
// Messages out: {id, ok: true, result} | {id, ok: false, error}
import initWasm, { HandTracker } from './wasm/simd/fourier_hand_flow.js'; // Ψ is in the SIMD build only
import { handsFromTracker, pixelsOf } from './shared.js';

let tracker = null;
const canvas = {};

async function bytes(src) {
  if (src instanceof ArrayBuffer || ArrayBuffer.isView(src)) return src instanceof ArrayBuffer ? new Uint8Array(src) : new Uint8Array(src.buffer, src.byteOffset, src.byteLength);
  const res = await fetch(src);
  if (!res.ok) throw new Error(`could not load ${src}: HTTP ${res.status} ${res.statusText}`);
  return new Uint8Array(await res.arrayBuffer());
}

async function handle(msg) {
  switch (msg.type) {
    case 'init': {
      await initWasm({ module_or_path: msg.module ?? msg.wasm });
      const [palm, landmark] = await Promise.all([bytes(msg.palm), bytes(msg.landmark)]);
      const o = msg.options;
      tracker = new HandTracker(palm, landmark, o.staticMode, o.mirrored, o.maxHands, o.redetectEvery);
      return { ready: true };
    }
    case 'frame': {
      if (!tracker) throw new Error('the worker has no tracker yet');
      let { width, height, data } = msg;
      if (msg.bitmap) {
        ({ width, height } = msg.bitmap);
        data = pixelsOf(msg.bitmap, width, height, canvas);
        msg.bitmap.close();
      }
      const t0 = performance.now();
      const hands = handsFromTracker(tracker.processRgba(width, height, data));
      const ms = performance.now() - t0;
      const runs = tracker.lastRuns();
      return { time: msg.time, width, height, hands, ms, runs: [runs[0], runs[1]] };
    }
    case 'reset':
      tracker?.reset();
      return {};
    case 'close':
      tracker?.free();
      tracker = null;
      return {};
    default:
      throw new Error(`unknown message ${msg.type}`);
  }
}

self.onmessage = async (e) => {
  const msg = e.data;
  try {
    self.postMessage({ id: msg.id, ok: true, result: await handle(msg) });
  } catch (err) {
    msg.bitmap?.close?.();
    self.postMessage({ id: msg.id, ok: false, error: err instanceof Error ? err.message : String(err) });
  }
};
