// The page's controls: bindControls wires the buttons, sliders, selects, toggles, the orbit view,
// keys, source radios, file pickers, drop and resize observers to the other modules.
import { $, DEFAULT_VIEW, isUploadVideo, state, ui } from './state.js';
import { messageOf, showError } from './status.js';
import { setMethod } from './methods.js';
import { applyView, isScrubbing, setScrubbing, setTime } from './view.js';
import { setCompareOn } from './compare.js';
import { invalidateHud, setPlaying } from './playback.js';
import { setPlotOn, setPlotSize } from './plot.js';
import { clear2d, layoutMedia } from './media.js';
import { loadTexture, setTextureOn } from './texture.js';
import { openText, selectSource } from './sources/sample.js';
import { redrawLive } from './sources/webcam.js';
import { isJson } from './sources/upload.js';

export function bindControls() {
  ui.play.addEventListener('click', () => setPlaying(!state.playing));

  ui.scrubber.addEventListener('pointerdown', () => setScrubbing(true));
  window.addEventListener('pointerup', () => {
    if (isScrubbing()) {
      setScrubbing(false);
      state.lastFrame = null;
    }
  });
  ui.scrubber.addEventListener('input', () => {
    setTime(Number(ui.scrubber.value));
    invalidateHud();
  });

  const showSpeed = () => {
    state.speed = Number(ui.speed.value);
    ui.speedValue.textContent = `${state.speed.toFixed(2)}×`;
    if (isUploadVideo()) ui.video.playbackRate = state.speed;
    state.dirty = true; // a held output rate's grid is speed / rate
  };
  ui.speed.addEventListener('input', showSpeed);
  showSpeed();
  ui.rate.addEventListener('change', () => {
    state.rate = ui.rate.value;
    state.frameTimes.length = 0;
    state.dirty = true;
  });
  state.rate = ui.rate.value;

  // orbit: drag; zoom: wheel; reset: double-click
  // (on the pane: the main canvas and the side-by-side panes)
  const orbit = ui.viewPane;
  let drag = null;
  orbit.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY, yaw: state.view.yaw, pitch: state.view.pitch };
    orbit.setPointerCapture(e.pointerId);
    orbit.classList.add('dragging');
  });
  orbit.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const k = 4 / Math.max(200, orbit.clientHeight); // ~4 rad per canvas height
    state.view.yaw = drag.yaw + (e.clientX - drag.x) * k;
    state.view.pitch = Math.max(-1.5, Math.min(1.5, drag.pitch + (e.clientY - drag.y) * k));
    applyView();
    if (state.source === 'webcam') redrawLive();
  });
  const endDrag = (e) => {
    if (!drag) return;
    drag = null;
    orbit.classList.remove('dragging');
    if (orbit.hasPointerCapture(e.pointerId)) orbit.releasePointerCapture(e.pointerId);
  };
  orbit.addEventListener('pointerup', endDrag);
  orbit.addEventListener('pointercancel', endDrag);
  orbit.addEventListener(
    'wheel',
    (e) => {
      e.preventDefault();
      const scale = e.deltaMode === 1 ? 33 : e.deltaMode === 2 ? 400 : 1;
      state.view.distance = Math.max(0.12, Math.min(3, state.view.distance * Math.exp(e.deltaY * scale * 0.0015)));
      applyView();
    },
    { passive: false },
  );
  const resetView = () => {
    state.view = { ...DEFAULT_VIEW };
    applyView();
    if (state.source === 'webcam') redrawLive();
  };
  orbit.addEventListener('dblclick', resetView);
  ui.showJoints.addEventListener('change', () => {
    if (state.renderer) state.renderer.showJoints = ui.showJoints.checked;
    for (const pane of state.compare.panes ?? []) pane.renderer.showJoints = ui.showJoints.checked;
    state.dirty = true;
    if (state.source === 'webcam') redrawLive();
  });
  ui.resetView.addEventListener('click', resetView);
  ui.showPlot.addEventListener('change', () => setPlotOn(ui.showPlot.checked));
  ui.texture.addEventListener('change', () => setTextureOn(ui.texture.checked));
  ui.textureFile.addEventListener('change', async () => {
    const f = ui.textureFile.files?.[0];
    ui.textureFile.value = '';
    if (!f) return;
    try {
      await loadTexture(f, f.name);
    } catch (e) {
      showError(new Error(`${f.name}: could not use it as a texture: ${messageOf(e)}`), { fatal: false });
      return;
    }
    ui.error.hidden = true;
    setTextureOn(true);
  });

  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLButtonElement || e.target instanceof HTMLSelectElement) return;
    if (e.target instanceof HTMLInputElement && e.target.type !== 'range') return;
    if (e.code === 'Space') {
      e.preventDefault();
      setPlaying(!state.playing);
    } else if ((e.code === 'ArrowLeft' || e.code === 'ArrowRight') && e.target !== ui.scrubber && state.flow && !ui.scrubber.disabled) {
      e.preventDefault();
      setPlaying(false);
      const fps = state.source === 'upload' && state.upload.result ? state.upload.result.fps : 30; // a frame, or a photo
      setTime(state.t + (e.code === 'ArrowRight' ? 1 : -1) / fps);
      ui.scrubber.value = String(state.t);
      invalidateHud();
    }
  });

  // sources: click (not change) so that choosing Webcam again retries a failed camera
  for (const radio of ui.sources) {
    radio.addEventListener('click', () => {
      const again = radio.value === state.source;
      if (!again || (radio.value === 'webcam' && !state.live.running)) selectSource(radio.value);
    });
  }
  ui.method.addEventListener('change', () => setMethod(ui.method.value));
  ui.compareToggle.addEventListener('change', () => setCompareOn(ui.compareToggle.checked));
  const showLead = () => {
    state.lead = Number(ui.lead.value) / 1000;
    state.live.dirty = true;
  };
  ui.lead.addEventListener('change', showLead);
  showLead();
  ui.model.addEventListener('change', () => {
    if (state.source === 'webcam') selectSource('webcam');
    else if (state.source === 'upload' && state.upload.files) selectSource('upload', { files: state.upload.files });
  });
  ui.mediaFile.addEventListener('change', () => {
    const files = [...(ui.mediaFile.files ?? [])];
    ui.mediaFile.value = '';
    if (files.length) selectSource('upload', { files });
  });
  ui.taskCancel.addEventListener('click', () => {
    state.upload.cancel = true;
  });
  ui.showLandmarks.addEventListener('change', () => {
    state.dirty = true;
    if (state.source === 'webcam') redrawLive();
    if (!ui.showLandmarks.checked) clear2d();
  });
  ui.showMesh.addEventListener('change', () => {
    ui.overlayMesh.style.visibility = ui.showMesh.checked ? '' : 'hidden';
  });

  // your own clip: file picker or drop (openText: sources/sample.js)
  ui.file.addEventListener('change', async () => {
    const f = ui.file.files?.[0];
    if (f) openText(await f.text(), f.name);
    ui.file.value = '';
  });
  const stage = $('stage');
  stage.addEventListener('dragover', (e) => {
    e.preventDefault();
    stage.classList.add('drop');
  });
  stage.addEventListener('dragleave', () => stage.classList.remove('drop'));
  stage.addEventListener('drop', async (e) => {
    e.preventDefault();
    stage.classList.remove('drop');
    const files = [...(e.dataTransfer?.files ?? [])];
    if (!files.length) return;
    if (files.length === 1 && isJson(files[0])) openText(await files[0].text(), files[0].name);
    else selectSource('upload', { files });
  });

  new ResizeObserver(() => (state.dirty = true)).observe(ui.canvas);
  new ResizeObserver(([e]) => setPlotSize(e.contentRect.width, e.contentRect.height)).observe(ui.plot);
  new ResizeObserver(() => layoutMedia()).observe(ui.media);
}
