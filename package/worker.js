// The inference worker of fourier-hand-flow, in one of two roles. As a tracker (createTracker() in
// tracker.js) it runs Ψ (HandTracker, MediaPipe's hand models in tract/wasm) off the main thread:
// the main thread only sends frames (ImageBitmaps, VideoFrames, or RGBA pixels) and gets per-frame hands back.
// As a fitter (flow_worker.js: fit()'s learned and full fits in browsers, a full stream's shape
// flow, a stream's refits) it fits joints documents with the joint and shape flow networks and answers each flow in
// its binary form (HandFlow.toBytes), so that the networks' 10–100 ms a window run beside the page,
// not in its frames.
//
// Messages in:  {id, type: 'init', module | wasm, palm, landmark, options}
//               {id, type: 'frame', time, bitmap, predict?} | {id, type: 'frame', time, bitmap: VideoFrame, width, height, predict?}
//               | {id, type: 'frame', time, width, height, data, predict?}
//               (predict: Float32Array, 63 floats per hand: HandTracker.predict before the frame)
//               {id, type: 'search'} (the palm search a frame deferred, answered {added, ms}: options.deferSearch)
//               {id, type: 'reset'}
//               {id, type: 'init-flows', module | wasm, jointFlow, shapeFlow?} (the networks' ONNX bytes or URLs)
//               {id, type: 'fit', text, method, autoStride, memory?, refineFrom?} (a joints document's JSON
//               text; method "learned" or "full"; memory: a stream's Float64Array(5) of stride scores, for
//               HandFlow.fitStreamLearned / fitStreamFull with refineFrom; else fitLearned / fitFull with autoStride)
//               {id, type: 'refit', text, method, memory, score, refineFrom?} (a stream's refit, stride "auto":
//               method "lpf" or "learned"; with score the newest frame's forward scores are folded into
//               memory first; answered with the memory as it is after)
// Messages out: {id, ok: true, result} | {id, ok: false, error}
//               {id, ok: false, error, crashed: true}: the wasm trapped; so is every later answer
//               {ok: false, error, messageError: true}: a request could not be deserialized
//
// One worker holds one tracker or one pair of networks: a second init is refused (it would leak
// the first). A trap
// (WebAssembly.RuntimeError: a Rust panic, an out-of-bounds access) leaves the instance stopped
// mid-call, its tracker possibly borrowed or half-updated: the worker answers that request and
// every later one with the crash (the client, WorkerClient in shared.js, then refuses to send
// more), and a fresh worker (createTracker, createStream) is the way on.
import initWasm, { HandFlow, HandTracker, JointFlow, ShapeFlow } from './wasm/simd/fourier_hand_flow.js'; // Ψ and the networks are in the SIMD build only
import { crashedMessage, handsFromTracker, isTrap, pixelsOf } from './shared.js';

let tracker = null;
let nets = null; // {joint, shape}: the fitter's networks (shape null when none was given)
let starting = false; // an init is under way (it awaits the wasm and the models)
let crashed = null; // the crash message once the wasm trapped, else null
const canvas = {};

async function bytes(src) {
  if (src instanceof ArrayBuffer || ArrayBuffer.isView(src)) return src instanceof ArrayBuffer ? new Uint8Array(src) : new Uint8Array(src.buffer, src.byteOffset, src.byteLength);
  const res = await fetch(src);
  if (!res.ok) throw new Error(`could not load ${src}: HTTP ${res.status} ${res.statusText}`);
  return new Uint8Array(await res.arrayBuffer());
}

/** An init: the wasm from `msg`, then `make()` (what the worker will hold); one per worker. */
async function initOnce(msg, make) {
  if (tracker || nets || starting) throw new Error('the worker already has a tracker or networks: a second init would leak the first (create another worker instead)');
  starting = true;
  try {
    await initWasm({ module_or_path: msg.module ?? msg.wasm });
    await make();
  } finally {
    starting = false; // a failed init may be retried
  }
  return { ready: true };
}

/** A 'fit' message's flow: a stream's refit (with its stride scores) or fit()'s. */
function fitIn({ text, method, autoStride, memory, refineFrom }) {
  if (memory) return method === 'full' ? HandFlow.fitStreamFull(text, memory, false, nets.joint, nets.shape, refineFrom) : HandFlow.fitStreamLearned(text, memory, false, nets.joint, refineFrom);
  return method === 'full' ? HandFlow.fitFull(text, nets.joint, nets.shape, !!autoStride) : HandFlow.fitLearned(text, nets.joint, !!autoStride);
}

/**
 * `fit()`'s flow, timed, as the answer `{ bytes, ms }`: its binary form (transferred; its JSON took
 * the page 22 ms a hand to read), the flow freed here.
 */
function answerFlow(fit) {
  const t0 = performance.now();
  const flow = fit();
  try {
    const ms = performance.now() - t0; // the fit's time, not the serialisation's
    return { bytes: flow.toBytes(), ms };
  } finally {
    flow.free();
  }
}

async function handle(msg) {
  switch (msg.type) {
    case 'init':
      return initOnce(msg, async () => {
        const [palm, landmark] = await Promise.all([bytes(msg.palm), bytes(msg.landmark)]);
        const o = msg.options;
        tracker = new HandTracker(palm, landmark, o.staticMode, o.mirrored, o.maxHands, o.redetectEvery, o.hfov, o.intrinsics, o.redetectMax);
        // the palm search for another hand after the frame's answer, asked for by the pool ('search')
        tracker.setDeferSearch(!!o.deferSearch);
      });
    case 'frame': {
      if (!tracker) throw new Error('the worker has no tracker yet');
      let { width, height, data } = msg;
      if (msg.bitmap) {
        // an ImageBitmap at Ψ's size, or a VideoFrame (width, height: the size to scale it to)
        width ??= msg.bitmap.width;
        height ??= msg.bitmap.height;
        data = pixelsOf(msg.bitmap, width, height, canvas);
        msg.bitmap.close();
      }
      if (msg.predict) tracker.predict(msg.predict);
      const t0 = performance.now();
      const hands = handsFromTracker(tracker.processRgba(width, height, data));
      const ms = performance.now() - t0;
      const runs = tracker.lastRuns();
      return { time: msg.time, width, height, hands, ms, runs: [runs[0], runs[1]], searchDue: tracker.searchDue() };
    }
    case 'search': {
      if (!tracker) throw new Error('the worker has no tracker yet');
      const t0 = performance.now();
      const added = tracker.search();
      return { added, ms: performance.now() - t0 };
    }
    case 'init-flows':
      return initOnce(msg, async () => {
        // no networks at all: an LPF stream's refitter
        const [joint, shape] = await Promise.all([msg.jointFlow ? bytes(msg.jointFlow) : null, msg.shapeFlow ? bytes(msg.shapeFlow) : null]);
        const j = joint ? new JointFlow(joint) : null;
        try {
          nets = { joint: j, shape: shape ? new ShapeFlow(shape) : null };
        } catch (e) {
          j?.free();
          throw e;
        }
      });
    case 'refit': {
      if (!nets) throw new Error('the worker has no networks yet');
      if (msg.method !== 'lpf' && msg.method !== 'learned') throw new Error(`the worker refits streams of the methods "lpf" and "learned", not ${JSON.stringify(msg.method)}`);
      if (msg.method === 'learned' && !nets.joint) throw new Error('the worker has no joint flow network (method "learned")');
      if (!(msg.memory instanceof Float64Array && msg.memory.length === 5)) throw new Error('a refit needs memory: the stream\'s Float64Array(5) of stride scores');
      const answer = answerFlow(() => (msg.method === 'lpf' ? HandFlow.fitStream(msg.text, msg.memory, !!msg.score) : HandFlow.fitStreamLearned(msg.text, msg.memory, !!msg.score, nets.joint, msg.refineFrom)));
      return { ...answer, memory: msg.memory }; // the scores, updated by the refit
    }
    case 'fit': {
      if (!nets) throw new Error('the worker has no networks yet');
      if (!nets.joint) throw new Error('the worker has no joint flow network');
      if (msg.method !== 'learned' && msg.method !== 'full') throw new Error(`the worker fits the methods "learned" and "full", not ${JSON.stringify(msg.method)}`);
      if (msg.method === 'full' && !nets.shape) throw new Error('the worker has no shape flow network (method "full")');
      return answerFlow(() => fitIn(msg));
    }
    case 'reset':
      tracker?.reset();
      return {};
    case 'close':
      tracker?.free();
      tracker = null;
      nets?.joint?.free();
      nets?.shape?.free();
      nets = null;
      return {};
    default:
      throw new Error(`unknown message ${msg.type}`);
  }
}

self.onmessage = async (e) => {
  const msg = e.data;
  if (crashed) {
    msg.bitmap?.close?.();
    if (msg.type === 'close') self.postMessage({ id: msg.id, ok: true, result: {} });
    else self.postMessage({ id: msg.id, ok: false, error: crashed, crashed: true });
    return;
  }
  try {
    const result = await handle(msg);
    // a fitted flow's bytes go over without a copy
    self.postMessage({ id: msg.id, ok: true, result }, result.bytes ? [result.bytes.buffer] : []);
  } catch (err) {
    msg.bitmap?.close?.();
    if (isTrap(err)) {
      // never touched again (not even freed: free() would run on the stopped instance); the
      // worker's memory goes when the client terminates it
      crashed = crashedMessage(err);
      tracker = null;
      nets = null;
      self.postMessage({ id: msg.id, ok: false, error: crashed, crashed: true });
      return;
    }
    self.postMessage({ id: msg.id, ok: false, error: err instanceof Error ? err.message : String(err) });
  }
};

// a request that cannot be deserialized here carries no id to answer: say so, and the client
// rejects what is waiting (else that call would wait for ever)
self.onmessageerror = () => {
  self.postMessage({ ok: false, messageError: true, error: 'a request could not be deserialized in the worker (messageerror)' });
};
