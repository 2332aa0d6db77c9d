// The one module that imports the wasm core and its JS helpers (www/pkg/: the bindings made by
// wasm-bindgen, pkg/clock.js, pkg/shared.js) and re-exports what the page uses; pkgUrl gives the
// URL of any other file of the build (the .wasm, the worker, the models). Repoint these imports
// (and PKG) to use the core from elsewhere, e.g. the npm package.
import init, * as wasm from '../pkg/fourier_hand_flow.js';

export { DisplayClock } from '../pkg/clock.js';
export { crashedMessage, handsFromTracker, isTrap, scaledSize, WorkerClient } from '../pkg/shared.js';
export { init, wasm };
export const { HandFlow, Renderer, HandTracker } = wasm;

/** The folder of the wasm build (its .wasm, worker.js, models/). */
const PKG = new URL('../pkg/', import.meta.url);

/** A file of the wasm build, by its path in the build's folder (e.g. 'models/joint_flow.onnx'). */
export const pkgUrl = (path) => new URL(path, PKG);
