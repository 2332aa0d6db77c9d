// fourier-hand-flow: a "full" stream's shape flow in a module worker (worker.js as a shaper). The
// shape flow network takes ~0.1 s a window in wasm; a stream refits on every frame, so run inline
// it would hold the page for a quarter of a second per frame. Here the stream (stream.js) refits the
// joint flow on every frame itself and hands its window to this worker whenever the worker is
// idle; the worker fits it with both networks (HandFlow.fitStreamFull, as an inline "full" stream
// would) and answers the flow in its binary form (HandFlow.toBytes), which the stream keeps and every later refit takes its shape flow
// from (HandFlow.takeShapeFlow: the displacement at the same absolute times).
import { isNode, loadModelBytes, modelUrl, wasm, wasmModule, wasmSource, workerAssetUrl } from './core.js';
import { WorkerClient } from './shared.js';

/** Whether a shape worker can run here: browsers (and their workers); Node has no module Worker. */
export const canShapeInWorker = () => !isNode && typeof Worker !== 'undefined';

export class ShapeWorker {
  #rpc;
  #busy = null; // the answer under way (a Promise), else null
  /** Milliseconds the worker's last fit took (both networks, the window's every refined window). */
  ms = 0;
  /** Why the last fit in the worker failed, else null. */
  error = null;
  /** Windows the worker has fitted. */
  fits = 0;

  constructor(worker) {
    this.#rpc = new WorkerClient(worker, {
      failure: (message) => new Error(`the shape flow worker failed: ${message || 'its script (worker.js, next to index.js) could not be loaded or run'}`),
      afterClose: () => new Error('stream: used after free()'),
    });
  }

  /** A worker with the networks (the package's unless `models` {jointFlow, shapeFlow} sources are given) loaded. */
  static async start(models = {}) {
    // the literal new Worker(new URL('./worker.js', import.meta.url), {type: 'module'}) is what bundlers
    // recognise and bundle as a worker (as in tracker.js): kept as it is, assetsBase takes the other branch
    const fromBase = workerAssetUrl();
    const name = 'fourier-hand-flow shape flow';
    const worker = fromBase ? new Worker(fromBase, { type: 'module', name }) : new Worker(new URL('./worker.js', import.meta.url), { type: 'module', name });
    const shaper = new ShapeWorker(worker);
    try {
      const [jointFlow, shapeFlow] = await Promise.all([
        loadModelBytes(models.jointFlow ?? modelUrl('joint_flow'), 'joint flow network (models/joint_flow.onnx)'),
        loadModelBytes(models.shapeFlow ?? modelUrl('shape_flow'), 'shape flow network (models/shape_flow.onnx)'),
      ]);
      const base = { type: 'init-shape', jointFlow, shapeFlow };
      try {
        await shaper.#rpc.call({ ...base, module: wasmModule });
      } catch (e) {
        // a browser that cannot post a WebAssembly.Module compiles the build itself (tracker.js does the same)
        if (!(e instanceof DOMException) || !wasmSource) throw e;
        await shaper.#rpc.call({ ...base, wasm: wasmSource });
      }
    } catch (e) {
      shaper.close();
      throw e;
    }
    return shaper;
  }

  /** Whether a fit is under way in the worker. */
  get busy() { return this.#busy !== null; }

  /**
   * Sends a window (its joints document text, the frames' timeOffset, and the stride scores
   * `memory` for stride "auto", else null) unless a fit is under way; `done(flow, timeOffset)` gets
   * the fitted wasm HandFlow (the callee keeps it, and frees it). Returns whether it was sent.
   */
  offer(text, timeOffset, memory, done) {
    if (this.#busy) return false;
    const msg = { type: 'fit-full', text };
    if (memory) msg.memory = Float64Array.from(memory); // the worker's copy: the stream's own scores are not touched
    this.#busy = this.#rpc
      .call(msg)
      .then(({ bytes, ms }) => {
        this.ms = ms;
        this.fits++;
        this.error = null;
        done(wasm.HandFlow.fromBytes(bytes), timeOffset);
      })
      .catch((e) => {
        this.error = e instanceof Error ? e.message : String(e);
      })
      .finally(() => {
        this.#busy = null;
      });
    return true;
  }

  /** Resolves once no fit is under way (at once when none is). */
  async idle() {
    while (this.#busy) await this.#busy;
  }

  close() {
    this.#rpc.close(new Error('stream: freed'));
  }
}
