// Fourier Hand Flow demo, a client of the npm package (www/pkg through the import map): loads the wasm core, fits per-frame joints into a HandFlow and plays it
// with the WebGL2 renderer. Sources: the bundled synthetic clip (or a joints JSON you open), the
// webcam (the hand estimator Ψ on every frame, the last ~2 s refitted live and drawn over the
// video) and uploads (a video decoded frame by frame, or a set of photos, tracked, fitted, played
// back over the video and in the free 3D view). Texture transfer: a texture on the template's UVs
// (the bundled UV checker, or an image you load) paints both hands in every view and source.
// Exposes window.__fhf for tests and debugging (src/hooks.js). This file boots the page; the
// modules under src/ hold the rest (src/core.js is the one that imports the npm package, www/pkg).
import { createRenderer, init, isSoftwareGl } from './src/core.js';
import { DEFAULT_TEXTURE, state, ui } from './src/state.js';
import { fetchOk, messageOf, nextFrame, notify, progress, setState, showError } from './src/status.js';
import { fitJointsDoc } from './src/methods.js';
import { applyView, draw, resizeCanvas, useFlow } from './src/view.js';
import { frame } from './src/playback.js';
import { setPlotOn } from './src/plot.js';
import { loadTexture } from './src/texture.js';
import { bindControls } from './src/controls.js';
import { installHooks } from './src/hooks.js';

async function main() {
  setState('loading');
  bindControls();
  installHooks();

  // the sample and the texture download while the wasm does (index.html preloads all three)
  const sampleText = fetchOk('sample/joints.json').then((r) => r.text());
  const textureBlob = fetchOk(DEFAULT_TEXTURE).then((r) => r.blob());
  sampleText.catch(() => {}); // awaited below
  textureBlob.catch(() => {});
  isSoftwareGl(); // asked once (a throwaway WebGL context) while the downloads run: the renderer's MSAA default
  progress('Loading the wasm core…', 0);
  // the package's SIMD build (the demo runs Ψ, which needs it; www/pkg has no other)
  try {
    await init({ simd: true, onProgress: ({ fraction }) => progress(`Loading the wasm core… ${Math.round(fraction * 100)}%`, 0.6 * fraction) });
  } catch (e) {
    throw new Error(`the wasm core could not be loaded (this demo needs WebAssembly SIMD: Chrome 91, Firefox 89, Safari 16.4 or newer): ${messageOf(e)}`, { cause: e });
  }

  progress('Loading the sample clip…', 0.6);
  const jointsText = await sampleText;
  state.joints = { text: jointsText, name: 'sample/joints.json' };

  progress('Fitting Fourier windows…', 0.85);
  await nextFrame();
  state.method = ui.method.value;
  document.body.dataset.method = state.method;
  const flow = await fitJointsDoc(jointsText);

  progress('Uploading to the GPU…', 0.95);
  await nextFrame();
  resizeCanvas();
  let renderer;
  try {
    renderer = createRenderer(ui.canvas);
  } catch (e) {
    throw new Error(`WebGL2 renderer unavailable: ${messageOf(e)}`);
  }
  state.renderer = renderer;
  renderer.showJoints = ui.showJoints.checked;
  window.__fhf.renderer = renderer;
  progress('Loading the texture…', 0.97);
  try {
    await loadTexture(await textureBlob, DEFAULT_TEXTURE);
  } catch (e) {
    notify(`The default texture could not be loaded (${messageOf(e)}); "Load texture…" still works.`);
  }
  renderer.setTextureEnabled(ui.texture.checked); // a browser may restore the checkbox on reload
  applyView();
  useFlow(flow, 'sample/joints.json');
  draw();
  setPlotOn(ui.showPlot.checked);
  // the first frame of the sample is drawn, and (the next animation frame) on screen: bench/browser_bench.mjs
  performance.mark('fhf:first-draw');
  requestAnimationFrame(() => performance.mark('fhf:first-frame'));

  progress('Ready', 1);
  ui.loading.hidden = true;
  ui.play.disabled = false;
  ui.scrubber.disabled = false;
  setState('ready');
  requestAnimationFrame(frame);
}

main().catch((e) => showError(e));
