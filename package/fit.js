// fourier-hand-flow: fit() — per-frame hands → HandFlow: raw (the frames themselves), LPF (least squares per window), the
// learned joint flow, or joint + shape flow; the learned networks are loaded once.
import { loadBytes, modelUrl, needsFull, ready, wasm } from './core.js';
import { jointsDocument } from './frames.js';
import { HandFlow } from './handflow.js';

const nets = { jointFlow: null, shapeFlow: null };

/**
 * Loads the learned flow networks once (the package's models unless `jointFlow` / `shapeFlow`
 * sources are given). fit() calls it as needed; call it early to have the first fit fast.
 */
export async function loadFlowModels({ jointFlow, shapeFlow, shape = true } = {}) {
  needsFull(shape ? 'method "full"' : 'method "learned"');
  if (!nets.jointFlow || jointFlow) {
    const bytes = await loadBytes(jointFlow ?? modelUrl('joint_flow'), 'joint flow network (models/joint_flow.onnx)');
    nets.jointFlow?.free();
    nets.jointFlow = new wasm.JointFlow(bytes);
  }
  if (shape && (!nets.shapeFlow || shapeFlow)) {
    let bytes;
    try {
      bytes = await loadBytes(shapeFlow ?? modelUrl('shape_flow'), 'shape flow network (models/shape_flow.onnx)');
    } catch (e) {
      throw new Error(`method "full" needs the shape flow network, which is not available: ${e.message}`);
    }
    nets.shapeFlow?.free();
    nets.shapeFlow = new wasm.ShapeFlow(bytes);
  }
  return { jointFlow: !!nets.jointFlow, shapeFlow: !!nets.shapeFlow };
}

const METHODS = new Set(['raw', 'lpf', 'learned', 'full']);

export function fitNow(frames, { method = 'lpf', fps, stride, harmonics } = {}, what = 'fit') {
  ready(what);
  if (!METHODS.has(method)) throw new TypeError(`${what}: method must be "raw", "lpf", "learned" or "full", got ${JSON.stringify(method)}`);
  if (method !== 'lpf' && (stride !== undefined || harmonics !== undefined)) {
    throw new TypeError(`${what}: stride and harmonics are for method "lpf" (the networks are trained for stride 3, 6 harmonics)`);
  }
  const { doc, timeOffset, merged } = jointsDocument(frames, fps, what);
  const text = JSON.stringify(doc);
  let inner;
  if (method === 'raw') inner = wasm.HandFlow.fitRaw(text);
  else if (method === 'lpf') inner = wasm.HandFlow.fitJoints(text, stride, harmonics);
  else if (method === 'learned') inner = wasm.HandFlow.fitLearned(text, nets.jointFlow);
  else inner = wasm.HandFlow.fitFull(text, nets.jointFlow, nets.shapeFlow);
  return new HandFlow(inner, timeOffset, merged);
}

/**
 * Fits a HandFlow to per-frame hands. `frames`: [{time?, hands: [{handedness, score?, joints}]}]
 * (what tracker.process() and fromMediaPipe() return) or a joints document {fps, frames}.
 * `method`: "raw" (the per-frame joints themselves, no temporal model: what the flows are compared
 * against), "lpf" (least squares per window), "learned" (+ the joint flow network), "full"
 * (+ the shape flow network). `fps`: the grid the frames are placed on (default: from their times).
 */
export async function fit(frames, options = {}) {
  ready('fit');
  const method = options.method ?? 'lpf';
  if (method === 'learned' || method === 'full') await loadFlowModels({ ...options.models, shape: method === 'full' });
  return fitNow(frames, options);
}
