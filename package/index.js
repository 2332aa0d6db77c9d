// fourier-hand-flow: continuous 4D hands for the web (FourierHandFlow in Rust/wasm).
//
//   import { init, createTracker, fit, createStream, fromMediaPipe, template, createRenderer } from 'fourier-hand-flow';
//   await init();                                    // picks the SIMD or the plain wasm build
//   const tracker = await createTracker({ model: 'lite' });
//   const frame = await tracker.process(video);      // {time, hands: [{handedness, score, joints, ...}]}
//   const flow = await fit(frames, { method: 'learned' });
//   flow.positions(t, 'right');                      // Float32Array(3·V), or null when absent at t
//   const renderer = createRenderer(canvas);         // WebGL2: renderer.setFlow(flow); renderer.draw(t)
//
// Everything the package needs ships in it: two wasm builds (wasm/simd: everything, built with
// SIMD; wasm/core: without SIMD and therefore without Ψ and the learned networks, see below), the
// hand models and the learned flow networks (models/). They load from URLs relative to this file
// (fetch in browsers, the file system in Node), or from bytes the caller passes. Browsers run Ψ,
// and a "full" stream's shape flow network, in module workers (worker.js); Node runs them on the
// calling thread. See index.d.ts for the types.
//
// Why the non-SIMD build has no Ψ: tract (the ONNX runtime) turns on rustfft's wasm SIMD kernels,
// and zlib-rs / simd-adler32 (PNG) carry simd128 functions too; LLVM's wasm backend applies a
// codegen unit's features to every function in it, so such a build is full of SIMD instructions
// and does not validate on an engine without SIMD. The core build (LPF fit, sampling, meshes,
// bone matrices, fromMediaPipe, streams) has none; scripts/build-package.sh checks it.
//
// One module per concern; this file re-exports the public API:
//   core.js        init(), the wasm bindings, model URLs and loading
//   template.js    template(): the canonical hand mesh
//   frames.js      per-frame hands: validation, the fit's input document (internal)
//   handflow.js    HandFlow: sampling a fitted flow at any time t
//   fit.js         fit(), fitSync(), loadFlowModels()
//   mediapipe.js   fromMediaPipe()
//   tracker.js     createTracker(): Ψ, in a worker (worker.js) or inline
//   stream.js      createStream(), HandStream
//   flow_worker.js the learned fits in a worker (worker.js as a fitter): fit()'s learned/full in browsers, a full stream's shape flow (internal)
//   clock.js       DisplayClock: the capture time to draw on each animation frame while live
//   renderer.js    createRenderer(), HandRenderer: the WebGL2 renderer of a HandFlow, at absolute times
//   shared.js      helpers the worker shares (no bare imports: a module worker has no import map)
export { wasm, JOINT_COUNT, BONE_COUNT, MAX_LEAD, DEFAULT_CACHE, modelUrl, loadModel, init } from './core.js';
export { template } from './template.js';
export { HandFlow, XR_JOINT_NAMES } from './handflow.js';
export { fit, fitSync, loadFlowModels } from './fit.js';
export { fromMediaPipe } from './mediapipe.js';
export { createTracker } from './tracker.js';
export { createStream, HandStream } from './stream.js';
export { DisplayClock } from './clock.js';
export { createRenderer, HandRenderer, isSoftwareGl } from './renderer.js';
