// Fitting methods: raw (per-frame joints), LPF, learned (joint flow network), full (+ shape flow),
// all the package's fit: netsFor loads a method's networks (loadFlowModels, with the loading
// overlay's progress bar), fitJointsDoc / fitNow fit a joints document, setMethod is the switch.
import { fit, fitSync, loadFlowModels } from './core.js';
import { state, ui } from './state.js';
import { messageOf, nextFrame, progress, showError } from './status.js';
import { showJointsDoc } from './sources/sample.js';
import { showUploadResult } from './sources/upload.js';
import { setLiveMethod } from './sources/webcam.js';

/** Which networks are loaded (the package keeps them). */
const loaded = { learned: false, full: false };

/** Loads the networks a method needs (once), with the loading overlay's progress bar. */
export async function netsFor(method) {
  if (method !== 'learned' && method !== 'full') return;
  if (loaded[method]) return;
  const what = method === 'full' ? 'joint and shape flow networks' : 'joint flow network';
  ui.loading.hidden = false;
  try {
    progress(`Loading the ${what}…`, 0);
    await loadFlowModels({
      shape: method === 'full',
      onProgress: ({ fraction }) => progress(`Loading the ${what}… ${Math.round(fraction * 100)}%`, fraction),
    });
    progress(`Preparing the ${what}…`, 1);
    await nextFrame();
    loaded[method] = true;
    if (method === 'full') loaded.learned = true;
  } finally {
    ui.loading.hidden = true;
  }
}

/**
 * Fits a joints document ({fps, frames}, its JSON text, or timed frames [{time, hands}]) with a
 * method (default: the switch's), its networks loaded first; a HandFlow of the package. The
 * package's fit(): "learned" and "full" in its worker, so the page keeps drawing meanwhile (a
 * full fit of the sample is seconds of wasm); the callers check that their source and method
 * are still the chosen ones when it resolves.
 */
export async function fitJointsDoc(doc, method = state.method) {
  await netsFor(method);
  return fit(doc, { method });
}

/** fitJointsDoc once the method's networks are loaded (setMethod loads them before switching). */
export function fitNow(doc, method) {
  return fitSync(doc, { method });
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
    else if (state.source === 'webcam') await setLiveMethod();
  } catch (e) {
    showError(new Error(`Method ${method}: ${messageOf(e)}`), { fatal: false });
    return false;
  }
  return true;
}
