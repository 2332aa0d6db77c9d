// Fourier Hand Flow demo: loads the wasm core, fits the bundled per-frame joints clip into a
// HandFlow and plays it with the WebGL2 renderer. Exposes window.__fhf for tests and debugging.
import init, * as wasm from './pkg/fourier_hand_flow.js';

const { HandFlow, Renderer } = wasm;
const $ = (id) => document.getElementById(id);
const ui = {
  canvas: $('view'),
  loading: $('loading'),
  loadingText: $('loading-text'),
  loadingBar: $('loading-bar'),
  error: $('error'),
  errorText: $('error-text'),
  errorDismiss: $('error-dismiss'),
  play: $('play'),
  scrubber: $('scrubber'),
  timeNow: $('time-now'),
  timeEnd: $('time-end'),
  speed: $('speed'),
  speedValue: $('speed-value'),
  resetView: $('reset-view'),
  showJoints: $('show-joints'),
  file: $('file'),
  sourceName: $('source-name'),
  hudT: $('hud-t'),
  hudFps: $('hud-fps'),
  hudDraw: $('hud-draw'),
  hudHands: $('hud-hands'),
};

const DEFAULT_VIEW = Object.freeze({ yaw: 0, pitch: 0, distance: 0.45 });
const state = {
  flow: null,
  renderer: null,
  t: 0,
  playing: false,
  speed: 1,
  view: { ...DEFAULT_VIEW },
  dirty: true,
  lastFrame: null,
  frameTimes: [],
  drawMs: 0,
  hands: 0,
};

// ---------------------------------------------------------------------------------------------
// status: loading / ready / error

function setState(s) {
  document.body.dataset.state = s;
}

function progress(text, fraction) {
  ui.loadingText.textContent = text;
  ui.loadingBar.style.width = `${Math.round(Math.max(0, Math.min(1, fraction)) * 100)}%`;
}

/** Shows an error in the page. `fatal` errors leave the page in state "error". */
function showError(err, { fatal = true } = {}) {
  const message = err instanceof Error ? err.message : String(err);
  console.error(err);
  ui.errorText.textContent = message;
  ui.error.hidden = false;
  ui.errorDismiss.hidden = fatal;
  ui.loading.hidden = true;
  if (fatal) setState('error');
}

ui.errorDismiss.addEventListener('click', () => {
  ui.error.hidden = true;
});

window.addEventListener('error', (e) => {
  if (document.body.dataset.state === 'loading') showError(e.error ?? e.message);
});
window.addEventListener('unhandledrejection', (e) => {
  if (document.body.dataset.state === 'loading') showError(e.reason);
});

/** fetch() that reports download progress; resolves to an ArrayBuffer. */
async function fetchWithProgress(url, onProgress) {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`could not load ${url}: HTTP ${res.status} ${res.statusText}`);
  const total = Number(res.headers.get('Content-Length')) || 0;
  if (!res.body || !total) return res.arrayBuffer();
  const reader = res.body.getReader();
  const out = new Uint8Array(total);
  let got = 0;
  const chunks = [];
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    if (got + value.length <= total) out.set(value, got);
    else chunks.push(value);
    got += value.length;
    onProgress(Math.min(1, got / total));
  }
  if (!chunks.length && got === total) return out.buffer;
  // the server lied about the length: fall back to concatenating
  const all = new Uint8Array(got);
  all.set(out.subarray(0, Math.min(got, total)));
  let at = Math.min(got, total);
  for (const c of chunks) {
    all.set(c, at);
    at += c.length;
  }
  return all.buffer;
}

const nextFrame = () => new Promise((r) => requestAnimationFrame(() => r()));

// ---------------------------------------------------------------------------------------------
// flow and renderer

function resizeCanvas() {
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  const w = Math.max(1, Math.round(ui.canvas.clientWidth * dpr));
  const h = Math.max(1, Math.round(ui.canvas.clientHeight * dpr));
  if (ui.canvas.width !== w || ui.canvas.height !== h) {
    ui.canvas.width = w;
    ui.canvas.height = h;
    applyView();
  }
}

/** The renderer's field of view is vertical: back off on tall (portrait) canvases. */
function fitDistance(distance) {
  const aspect = ui.canvas.clientWidth / Math.max(1, ui.canvas.clientHeight);
  return distance * Math.max(1, 1.4 / Math.max(aspect, 0.1));
}

function applyView() {
  state.renderer?.setView(state.view.yaw, state.view.pitch, fitDistance(state.view.distance));
  state.dirty = true;
}

/** Replaces the shown flow (frees the previous one). */
function useFlow(flow, name) {
  const old = state.flow;
  state.renderer.setFlow(flow);
  state.flow = flow;
  if (window.__fhf) window.__fhf.flow = flow;
  if (old && old !== flow) old.free();
  ui.scrubber.min = String(flow.startTime);
  ui.scrubber.max = String(flow.endTime);
  ui.scrubber.step = String(Math.max(1e-4, (flow.endTime - flow.startTime) / 10000));
  ui.timeEnd.textContent = `/ ${flow.endTime.toFixed(3)} s`;
  ui.sourceName.textContent = name;
  ui.sourceName.title = `${flow.trackCount} track(s): ${Array.from({ length: flow.trackCount }, (_, i) => flow.trackHandedness(i)).join(', ')}`;
  setTime(flow.startTime);
}

function setTime(t) {
  const f = state.flow;
  if (!f) return;
  const a = f.startTime;
  const b = f.endTime;
  const span = b - a;
  if (!(span > 0)) t = a;
  else if (t > b || t < a) t = a + ((((t - a) % span) + span) % span); // loop
  state.t = t;
  state.dirty = true;
}

function draw() {
  if (!state.renderer || !state.flow) return 0;
  resizeCanvas();
  const t0 = performance.now();
  state.hands = state.renderer.draw(state.t);
  state.drawMs = performance.now() - t0;
  state.dirty = false;
  return state.hands;
}

// ---------------------------------------------------------------------------------------------
// playback loop

function setPlaying(on) {
  state.playing = on && !!state.flow;
  ui.play.classList.toggle('playing', state.playing);
  ui.play.setAttribute('aria-label', state.playing ? 'Pause' : 'Play');
  ui.play.title = state.playing ? 'Pause (space)' : 'Play (space)';
  state.lastFrame = null;
  state.frameTimes.length = 0;
}

let hudUpdated = 0;
function updateHud(now) {
  if (now - hudUpdated < 100) return;
  hudUpdated = now;
  ui.hudT.textContent = state.t.toFixed(3);
  ui.timeNow.textContent = `${state.t.toFixed(3)} s`;
  const ft = state.frameTimes;
  if (state.playing && ft.length >= 2) {
    const fps = (1000 * (ft.length - 1)) / (ft[ft.length - 1] - ft[0]);
    ui.hudFps.textContent = fps.toFixed(0);
  } else {
    ui.hudFps.textContent = '–';
  }
  ui.hudDraw.textContent = state.drawMs.toFixed(2);
  ui.hudHands.textContent = String(state.hands);
}

let scrubbing = false;
function frame(now) {
  requestAnimationFrame(frame);
  if (!state.flow) return;
  if (state.playing && !scrubbing) {
    if (state.lastFrame !== null) {
      const dt = Math.min(0.25, (now - state.lastFrame) / 1000); // tab switches do not jump
      setTime(state.t + dt * state.speed);
    }
    state.lastFrame = now;
    state.frameTimes.push(now);
    while (state.frameTimes.length > 60) state.frameTimes.shift();
    ui.scrubber.value = String(state.t);
  }
  if (state.dirty) {
    try {
      draw();
    } catch (e) {
      setPlaying(false);
      showError(e, { fatal: false });
    }
  }
  updateHud(now);
}

// ---------------------------------------------------------------------------------------------
// controls

function bindControls() {
  ui.play.addEventListener('click', () => setPlaying(!state.playing));

  ui.scrubber.addEventListener('pointerdown', () => (scrubbing = true));
  window.addEventListener('pointerup', () => {
    if (scrubbing) {
      scrubbing = false;
      state.lastFrame = null;
    }
  });
  ui.scrubber.addEventListener('input', () => {
    setTime(Number(ui.scrubber.value));
    hudUpdated = 0;
  });

  const showSpeed = () => {
    state.speed = Number(ui.speed.value);
    ui.speedValue.textContent = `${state.speed.toFixed(2)}×`;
  };
  ui.speed.addEventListener('input', showSpeed);
  showSpeed();

  // orbit: drag; zoom: wheel; reset: double-click
  let drag = null;
  ui.canvas.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY, yaw: state.view.yaw, pitch: state.view.pitch };
    ui.canvas.setPointerCapture(e.pointerId);
    ui.canvas.classList.add('dragging');
  });
  ui.canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const k = 4 / Math.max(200, ui.canvas.clientHeight); // ~4 rad per canvas height
    state.view.yaw = drag.yaw + (e.clientX - drag.x) * k;
    state.view.pitch = Math.max(-1.5, Math.min(1.5, drag.pitch + (e.clientY - drag.y) * k));
    applyView();
  });
  const endDrag = (e) => {
    if (!drag) return;
    drag = null;
    ui.canvas.classList.remove('dragging');
    if (ui.canvas.hasPointerCapture(e.pointerId)) ui.canvas.releasePointerCapture(e.pointerId);
  };
  ui.canvas.addEventListener('pointerup', endDrag);
  ui.canvas.addEventListener('pointercancel', endDrag);
  ui.canvas.addEventListener(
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
  };
  ui.canvas.addEventListener('dblclick', resetView);
  ui.showJoints.addEventListener('change', () => {
    if (state.renderer) state.renderer.showJoints = ui.showJoints.checked;
    state.dirty = true;
  });
  ui.resetView.addEventListener('click', resetView);

  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLButtonElement || (e.target instanceof HTMLInputElement && e.target.type !== 'range')) return;
    if (e.code === 'Space') {
      e.preventDefault();
      setPlaying(!state.playing);
    } else if ((e.code === 'ArrowLeft' || e.code === 'ArrowRight') && e.target !== ui.scrubber && state.flow) {
      e.preventDefault();
      setPlaying(false);
      setTime(state.t + (e.code === 'ArrowRight' ? 1 : -1) / 30);
      ui.scrubber.value = String(state.t);
      hudUpdated = 0;
    }
  });

  // your own clip: file picker or drop
  const openText = (text, name) => {
    try {
      const flow = HandFlow.fitJoints(text);
      useFlow(flow, name);
      ui.error.hidden = true;
    } catch (e) {
      showError(new Error(`${name}: ${e instanceof Error ? e.message : e}`), { fatal: false });
    }
  };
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
    const f = e.dataTransfer?.files?.[0];
    if (f) openText(await f.text(), f.name);
  });

  new ResizeObserver(() => (state.dirty = true)).observe(ui.canvas);
}

// ---------------------------------------------------------------------------------------------
// debug hook for tests

/** Reads the canvas right after drawing at t: counts pixels that differ from the corner pixel. */
function snapshot(t = state.t) {
  setTime(t);
  const hands = draw();
  const gl = ui.canvas.getContext('webgl2');
  const w = gl.drawingBufferWidth;
  const h = gl.drawingBufferHeight;
  const px = new Uint8Array(w * h * 4);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
  const bg = [px[0], px[1], px[2]];
  let foreground = 0;
  let hash = 2166136261;
  for (let i = 0; i < px.length; i += 4) {
    const d = Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]);
    if (d > 24) foreground++;
    hash = Math.imul(hash ^ (px[i] ^ (px[i + 1] << 8) ^ (px[i + 2] << 16)), 16777619) >>> 0;
  }
  return { t: state.t, hands, width: w, height: h, background: bg, foreground, hash, pixels: px };
}

/** Like snapshot, but without the pixel array (cheap to send out of page.evaluate). */
function pixelStats(t) {
  const { pixels, ...rest } = snapshot(t);
  return rest;
}

/** Fraction of pixels that differ between two snapshots. */
function imageDifference(a, b) {
  let diff = 0;
  for (let i = 0; i < a.pixels.length; i += 4) {
    const d = Math.abs(a.pixels[i] - b.pixels[i]) + Math.abs(a.pixels[i + 1] - b.pixels[i + 1]) + Math.abs(a.pixels[i + 2] - b.pixels[i + 2]);
    if (d > 24) diff++;
  }
  return diff / (a.pixels.length / 4);
}

// ---------------------------------------------------------------------------------------------
// start

async function main() {
  setState('loading');
  bindControls();
  window.__fhf = {
    wasm,
    HandFlow,
    Renderer,
    flow: null,
    renderer: null,
    state,
    setTime: (t) => {
      setTime(t);
      ui.scrubber.value = String(state.t);
    },
    setPlaying,
    setSpeed: (s) => {
      ui.speed.value = String(s);
      ui.speed.dispatchEvent(new Event('input'));
    },
    setView: (yaw, pitch, distance) => {
      Object.assign(state.view, { yaw, pitch, distance });
      applyView();
    },
    useFlow: (flow, name = 'flow') => useFlow(flow, name),
    draw,
    snapshot,
    pixelStats,
    imageDifference,
  };

  progress('Loading the wasm core…', 0);
  const wasmBytes = await fetchWithProgress(new URL('./pkg/fourier_hand_flow_bg.wasm', import.meta.url), (f) =>
    progress(`Loading the wasm core… ${Math.round(f * 100)}%`, 0.6 * f),
  );
  await init({ module_or_path: wasmBytes });

  progress('Loading the sample clip…', 0.6);
  const jointsBytes = await fetchWithProgress('sample/joints.json', (f) =>
    progress(`Loading the sample clip… ${Math.round(f * 100)}%`, 0.6 + 0.25 * f),
  );
  const jointsText = new TextDecoder().decode(jointsBytes);

  progress('Fitting Fourier windows…', 0.85);
  await nextFrame();
  const flow = HandFlow.fitJoints(jointsText);

  progress('Uploading to the GPU…', 0.95);
  await nextFrame();
  resizeCanvas();
  let renderer;
  try {
    renderer = new Renderer(ui.canvas);
  } catch (e) {
    throw new Error(`WebGL2 renderer unavailable: ${e instanceof Error ? e.message : e}`);
  }
  state.renderer = renderer;
  renderer.showJoints = ui.showJoints.checked;
  window.__fhf.renderer = renderer;
  applyView();
  useFlow(flow, 'sample/joints.json');
  draw();

  progress('Ready', 1);
  ui.loading.hidden = true;
  ui.play.disabled = false;
  ui.scrubber.disabled = false;
  setState('ready');
  requestAnimationFrame(frame);
}

main().catch((e) => showError(e));
