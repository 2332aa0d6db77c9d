// Fitting methods: raw (per-frame joints), LPF, learned (joint flow network), full (+ shape flow).
// Owns the learned networks (loaded once from pkg/models/); fitJointsDoc / fitNow fit a joints
// document, setMethod is the method switch.
import { HandFlow, pkgUrl, wasm } from './core.js';
import { state, ui } from './state.js';
import { fetchWithProgress, messageOf, nextFrame, progress, showError } from './status.js';
import { showJointsDoc } from './sources/sample.js';
import { showUploadResult } from './sources/upload.js';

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
      bytes = await fetchWithProgress(pkgUrl(`models/${name}.onnx`), (f) => progress(`Loading the ${what}… ${Math.round(f * 100)}%`, f));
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
export async function netsFor(method) {
  if (method === 'learned') return [await loadNet('joint_flow')];
  if (method === 'full') return [await loadNet('joint_flow'), await loadNet('shape_flow')];
  return [];
}

/** Fits a joints document ({fps, frames} or its JSON text) with a method (default: the switch's). */
export async function fitJointsDoc(doc, method = state.method) {
  await netsFor(method);
  return fitNow(doc, method);
}

/** fitJointsDoc once the method's networks are loaded (setMethod loads them before switching). */
export function fitNow(doc, method) {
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
export async function setMethod(method) {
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
