// Sources: selectSource (switches between sample, webcam and upload), and the sample source: the
// bundled joints clip, or a joints JSON file the user opens, fitted and shown.
import { state, ui } from '../state.js';
import { clearNotice, messageOf, showError, taskHide } from '../status.js';
import { fitJointsDoc } from '../methods.js';
import { applyView, draw, dropFlow, resetScrubber, useFlow } from '../view.js';
import { compareFit } from '../compare.js';
import { setControlsEnabled, setPlaying } from '../playback.js';
import { clear2d, ensureOverlay } from '../media.js';
import { startWebcam, stopWebcam } from './webcam.js';
import { closeStills, showUploadResult, trackFiles } from './upload.js';

/** Switches the source; `files` (upload) are tracked right away. */
export async function selectSource(source, { files = null } = {}) {
  for (const r of ui.sources) r.checked = r.value === source;
  const session = ++state.session;
  stopWebcam();
  if (['models', 'reading', 'tracking', 'fitting'].includes(state.upload.status)) {
    // an upload still in progress is abandoned (its loop sees the new session and stops, and closes
    // the photos it decoded; a result already made, while fitting, is let go here)
    state.upload.status = 'idle';
    closeStills(state.upload.result);
    state.upload.result = null;
  }
  setPlaying(false);
  ui.video.pause();
  clearNotice();
  taskHide();
  state.source = source;
  document.body.dataset.source = source;
  ui.media.hidden = source === 'sample';
  ui.mediaStatus.hidden = true;
  ui.mediaEmpty.hidden = true;
  ui.mediaFrame.hidden = true;
  ui.mediaFrame.classList.remove('mirrored');
  clear2d();
  if (source === 'sample') {
    try {
      await showJointsDoc();
    } catch (e) {
      showError(new Error(`${state.joints.name}: ${messageOf(e)}`), { fatal: false });
    }
    return;
  }
  dropFlow();
  ensureOverlay();
  setControlsEnabled(false);
  resetScrubber();
  if (source === 'webcam') {
    await startWebcam(session);
  } else if (files) {
    await trackFiles(files, session);
  } else if (state.upload.result) {
    ui.sourceName.textContent = state.upload.name;
    await showUploadResult(session);
  } else {
    ui.sourceName.textContent = 'no file yet';
    ui.mediaEmpty.hidden = false;
  }
}

/** "Sample": the bundled clip, or the joints file opened last, fitted with the chosen method. */
export async function showJointsDoc() {
  const session = state.session;
  const method = state.method;
  const { text, name } = state.joints;
  const flow = await fitJointsDoc(text, method);
  // the learned fits run in a worker: a source or method chosen meanwhile wins over this fit
  if (session !== state.session || state.source !== 'sample' || state.method !== method) {
    flow.free();
    return;
  }
  useFlow(flow, name);
  compareFit(text);
  setControlsEnabled(true);
  applyView();
  draw();
}

/** Your own clip (file picker or drop): fitted, then shown as "Sample". */
export async function openText(text, name) {
  let flow;
  try {
    flow = await fitJointsDoc(text);
  } catch (e) {
    showError(new Error(`${name}: ${messageOf(e)}`), { fatal: false });
    return;
  }
  state.joints = { text, name };
  ui.error.hidden = true;
  if (state.source === 'sample') {
    useFlow(flow, name);
  } else {
    flow.free();
    selectSource('sample');
  }
}
