// fourier-hand-flow: fit() — per-frame hands → HandFlow: raw (the frames themselves), LPF (least squares per window), the
// learned joint flow, or joint + shape flow; the learned networks are loaded once.
import { modelUrl, needsFull, progressParts, ready, wasm, loadModelBytes } from './core.js';
import { jointsDocument } from './frames.js';
import { HandFlow } from './handflow.js';
import { FlowWorker, canFitInWorker } from './flow_worker.js';

// the loaded networks, and their ONNX bytes (for the workers that fit with them: flow_worker.js);
// `generation` counts loads, so a fit worker started with older bytes is replaced
const nets = { jointFlow: null, shapeFlow: null, jointBytes: null, shapeBytes: null, generation: 0 };

/**
 * Loads the learned flow networks once (the package's models unless `jointFlow` / `shapeFlow`
 * sources are given). fit() calls it as needed; call it early to have the first fit fast.
 * `onProgress({loaded, total, fraction, what})`: called as the networks download, the bytes of
 * both together (total 0 when a size is not known; the last call has loaded === total when it
 * is); not called when nothing is to load.
 */
export async function loadFlowModels({ jointFlow, shapeFlow, shape = true, onProgress } = {}) {
  needsFull(shape ? 'method "full"' : 'method "learned"');
  const JOINT = 'joint flow network (models/joint_flow.onnx)';
  const SHAPE = 'shape flow network (models/shape_flow.onnx)';
  const wantJoint = !nets.jointFlow || !!jointFlow;
  const wantShape = shape && (!nets.shapeFlow || !!shapeFlow);
  const whats = [wantJoint && JOINT, wantShape && SHAPE].filter(Boolean);
  const progress = progressParts(onProgress, whats, 'loadFlowModels');
  const [joint, shapes] = await Promise.allSettled([
    wantJoint ? loadModelBytes(jointFlow ?? modelUrl('joint_flow'), JOINT, progress[0]) : null,
    wantShape
      ? loadModelBytes(shapeFlow ?? modelUrl('shape_flow'), SHAPE, progress[whats.indexOf(SHAPE)]).catch((e) => {
          throw new Error(`method "full" needs the shape flow network, which is not available: ${e.message}`, { cause: e });
        })
      : null,
  ]);
  // the joint network is kept when only the shape network failed (method "learned" can use it)
  if (joint.status === 'rejected') throw joint.reason;
  if (joint.value) {
    const net = new wasm.JointFlow(joint.value);
    nets.jointFlow?.free();
    nets.jointFlow = net;
    nets.jointBytes = joint.value;
    nets.generation++;
  }
  if (shapes.status === 'rejected') throw shapes.reason;
  if (shapes.value) {
    const net = new wasm.ShapeFlow(shapes.value);
    nets.shapeFlow?.free();
    nets.shapeFlow = net;
    nets.shapeBytes = shapes.value;
    nets.generation++;
  }
  return { jointFlow: !!nets.jointFlow, shapeFlow: !!nets.shapeFlow };
}

const METHODS = new Set(['raw', 'lpf', 'learned', 'full']);

export function fitNow(frames, { method = 'lpf', fps, stride, harmonics } = {}, what = 'fit') {
  checkFit(method, stride, harmonics, what);
  const { text, timeOffset, merged } = documentText(frames, fps, what);
  let inner;
  if (method === 'raw') inner = wasm.HandFlow.fitRaw(text);
  else if (method === 'lpf') inner = stride === 'auto' ? wasm.HandFlow.fitJoints(text, undefined, harmonics, true) : wasm.HandFlow.fitJoints(text, stride, harmonics);
  else if (method === 'learned') inner = wasm.HandFlow.fitLearned(text, nets.jointFlow, stride === 'auto');
  else inner = wasm.HandFlow.fitFull(text, nets.jointFlow, nets.shapeFlow, stride === 'auto');
  return new HandFlow(inner, timeOffset, merged);
}

/** fitNow()'s checks of a method and its options (and that its networks are loaded). */
function checkFit(method, stride, harmonics, what) {
  ready(what);
  if (!METHODS.has(method)) throw new TypeError(`${what}: method must be "raw", "lpf", "learned" or "full", got ${JSON.stringify(method)}`);
  if (method === 'raw' && (stride !== undefined || harmonics !== undefined)) {
    throw new TypeError(`${what}: stride and harmonics are for the methods "lpf", "learned" and "full"`);
  }
  if ((method === 'learned' || method === 'full') && ((stride !== undefined && stride !== 'auto' && stride !== 3) || harmonics !== undefined)) {
    throw new TypeError(`${what}: method "${method}" takes stride "auto" or 3 and no harmonics (the networks are trained for 6 harmonics at a 0.1 s sample spacing), got stride ${JSON.stringify(stride)}`);
  }
  if (stride !== undefined && stride !== 'auto' && !(Number.isInteger(stride) && stride >= 1)) {
    throw new TypeError(`${what}: stride must be a whole number of frames ≥ 1 or "auto", got ${JSON.stringify(stride)}`);
  }
  needNetworks(method, what);
}

/**
 * The loaded networks' ONNX bytes ({jointFlow, shapeFlow: null when not loaded}), for a worker that
 * fits with them (@internal: stream.js's shape worker).
 */
export function flowModelBytes() {
  return { jointFlow: nets.jointBytes, shapeFlow: nets.shapeBytes };
}

// fit()'s worker for "learned" and "full" in browsers: started on first use with the networks
// loaded then, and replaced when loadFlowModels() has loaded others (the old one retires once the
// fits it has are answered); {generation, ready: Promise<FlowWorker>}
let fitter = null;

async function fitWorker() {
  if (fitter && fitter.generation === nets.generation) {
    const w = await fitter.ready.catch(() => null);
    if (w && !w.failed) return w;
  }
  const old = fitter;
  const ready = FlowWorker.start(flowModelBytes(), 'fit');
  fitter = { generation: nets.generation, ready };
  old?.ready.then((w) => w.retire(), () => {});
  try {
    return await ready;
  } catch (e) {
    if (fitter?.ready === ready) fitter = null; // the next fit tries again
    throw e;
  }
}

/** Throws unless the networks `method` needs are loaded. */
function needNetworks(method, what) {
  if ((method === 'learned' || method === 'full') && !nets.jointFlow) throw new Error(`${what}: method "${method}" needs the joint flow network: await loadFlowModels(${method === 'learned' ? '{ shape: false }' : ''}) first (fit() does it)`);
  if (method === 'full' && !nets.shapeFlow) throw new Error(`${what}: method "full" needs the shape flow network: await loadFlowModels() first (fit() does it)`);
}

/** The joints document the core fits, as JSON text, with the frames' time offset and merged count (@internal: stream.js too). */
export function documentText(frames, fps, what) {
  if (typeof frames === 'string') {
    // a per-frame joints JSON text ({fps, frames: [{hands}]}): the core parses and bounds it as it is
    if (fps !== undefined) throw new TypeError(`${what}: a joints JSON text carries its own fps`);
    return { text: frames, timeOffset: 0, merged: 0 };
  }
  const { doc, timeOffset, merged } = jointsDocument(frames, fps, what);
  return { text: JSON.stringify(doc), timeOffset, merged };
}

/**
 * The stride an LPF stream with stride "auto" fits its window at (stream.js, on every frame added): scores
 * each candidate (2–6) by how well its newest window predicts the frames after it and folds that into
 * `memory` (a Float64Array(5) the stream keeps, NaN at first: the exponential averages, updated in place),
 * whose lowest wins (the core's window_choice::ForwardMemory). fit()'s "auto" scores the fit inside the
 * window instead, which chose windows too long for the leads on fast motion (README, "Window length per input").
 */
export function streamStride(frames, { fps } = {}, memory, what = 'stream') {
  ready(what);
  return wasm.HandFlow.streamStride(documentText(frames, fps, what).text, memory);
}

/**
 * A stream's refit with stride "auto" (stream.js), from one parse of the window's document `doc`
 * (documentText's {text, timeOffset, merged}, which the stream may also send its shape worker): with
 * `score`, the newest frame's forward scores folded into `memory` first (streamStride), else the stride
 * `memory` already chooses; then the fit at that stride: "lpf" at it, "learned" and "full" with their
 * translation from the LPF fit at it and their own stride following it as fit()'s "auto" does (the core's
 * HandFlow::fit_with_lpf_stride). `refineFrom` (absolute seconds): the networks refine only the windows
 * ending at or after it (a stream's newest ones). Returns the flow.
 */
export function fitStream(doc, { method = 'lpf', refineFrom } = {}, memory, score, what = 'stream') {
  ready(what);
  needNetworks(method, what);
  const { text, timeOffset, merged } = doc;
  // refineFrom (absolute s): the networks refine the windows ending at or after it only (on the document's clock)
  const from = refineFrom === undefined ? undefined : refineFrom - timeOffset;
  let inner;
  if (method === 'lpf') inner = wasm.HandFlow.fitStream(text, memory, score);
  else if (method === 'learned') inner = wasm.HandFlow.fitStreamLearned(text, memory, score, nets.jointFlow, from);
  else if (method === 'full') inner = wasm.HandFlow.fitStreamFull(text, memory, score, nets.jointFlow, nets.shapeFlow, from);
  else throw new TypeError(`${what}: method must be "lpf", "learned" or "full" for a stream's own stride, got ${JSON.stringify(method)}`);
  return new HandFlow(inner, timeOffset, merged);
}

/**
 * Fits a HandFlow to per-frame hands. `frames`: [{time?, hands: [{handedness, score?, joints}]}]
 * (what tracker.process() and fromMediaPipe() return), a joints document {fps, frames}, or its
 * JSON text (parsed and bounded by the core as it is: the fastest path for a file).
 * `method`: "raw" (the per-frame joints themselves, no temporal model: what the flows are compared
 * against), "lpf" (least squares per window), "learned" (+ the joint flow network), "full"
 * (+ the shape flow network). `fps`: the grid the frames are placed on (default: from their times).
 * `stride`: source frames between a window's 17 samples, or "auto" (the default): chosen per input among
 * 2–6, for "lpf" from the fit's own residuals, for "learned" and "full" the stride nearest the networks'
 * trained 0.1 s sample spacing up to LPF's choice (the core's window_choice); those two take "auto" or 3.
 * In browsers "learned" and "full" run in a worker (flow_worker.js; the same flow, bit for bit, and the
 * calling thread stays free: a full fit of the 8 s sample is seconds of wasm); `worker: false` runs
 * them here, as Node always does, and so does a page where the worker cannot be started.
 */
export async function fit(frames, options = {}) {
  ready('fit');
  const method = options.method ?? 'lpf';
  if (method === 'learned' || method === 'full') await loadFlowModels({ ...options.models, shape: method === 'full' });
  const opts = withDefaultStride(options);
  if ((method !== 'learned' && method !== 'full') || options.worker === false || !canFitInWorker()) return fitNow(frames, opts);
  // the networks' fit in a worker: the same flow, and this thread is free meanwhile
  checkFit(method, opts.stride, opts.harmonics, 'fit');
  const { text, timeOffset, merged } = documentText(frames, opts.fps, 'fit');
  let worker;
  try {
    worker = await fitWorker();
  } catch {
    return fitNow(frames, opts); // no worker here (e.g. a content security policy without worker-src): on this thread
  }
  return new HandFlow(await worker.fit(text, { method, autoStride: opts.stride === 'auto' }), timeOffset, merged);
}

/** fit()'s stride is "auto" unless given, for every method but "raw" (at or below stride 3 on every measured
 * clip row; the README's "Window length per input"); a stream chooses its own way (streamStride: this C_p lost
 * two of its lead cells at twice the speed). */
function withDefaultStride(options) {
  return (options.method ?? 'lpf') !== 'raw' && options.stride === undefined ? { ...options, stride: 'auto' } : options;
}

/**
 * fit(), synchronously, for a render or capture loop: the same inputs and options; methods
 * "learned" and "full" need their networks loaded first (await loadFlowModels()), else it throws.
 */
export function fitSync(frames, options = {}) {
  return fitNow(frames, withDefaultStride(options), 'fitSync');
}
