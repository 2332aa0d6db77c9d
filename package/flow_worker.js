// fourier-hand-flow: the fits in a module worker (worker.js as a fitter): fit()'s "learned"
// and "full" fits in browsers, a "full" stream's shape flow, and a stream's refits (createStream's
// `refit: "worker"`). The networks cost 10–100 ms a
// window in wasm (a full fit of the 8 s two-hand sample ~2–3 s); run on the page's thread they held
// it that long (an upload's full fit, for seconds). The worker gets the networks' bytes once (those
// loadFlowModels() loaded), fits joints documents with them as the calling thread would
// (HandFlow.fitLearned / fitFull, or a stream's fitStreamFull) and answers each flow in its binary
// form (HandFlow.toBytes), which the caller reads with HandFlow.fromBytes in well under a millisecond
// a hand.
import { isNode, wasm, wasmModule, wasmSource, workerAssetUrl } from './core.js';
import { WorkerClient } from './shared.js';

/** Whether a fitter worker can run here: browsers (and their workers); Node has no module Worker. */
export const canFitInWorker = () => !isNode && typeof Worker !== 'undefined';

export class FlowWorker {
  #rpc;
  #busy = null; // offer()'s answer under way (a Promise), else null
  #inFlight = 0; // fit() calls not answered yet
  #retiring = false;
  /** Milliseconds the worker's last fit took. */
  ms = 0;
  /** Why the last offer()ed fit failed, else null. */
  error = null;
  /** Fits offer() got answers for. */
  fits = 0;

  constructor(worker, name) {
    this.#rpc = new WorkerClient(worker, {
      failure: (message) => new Error(`the ${name} worker failed: ${message || 'its script (worker.js, next to index.js) could not be loaded or run'}`),
      afterClose: () => new Error(`the ${name} worker was closed`),
    });
  }

  /**
   * A worker with the networks loaded: `jointFlow` and (for "full" fits) `shapeFlow`, ONNX bytes
   * (copied to it: the caller keeps its own); neither for an LPF stream's refits. `name` says what
   * it is for, in errors.
   */
  static async start({ jointFlow, shapeFlow }, name = 'fit') {
    // the literal new Worker(new URL('./worker.js', import.meta.url), {type: 'module'}) is what bundlers
    // recognise and bundle as a worker (as in tracker.js): kept as it is, assetsBase takes the other branch
    const fromBase = workerAssetUrl();
    const label = `fourier-hand-flow ${name}`;
    const worker = fromBase ? new Worker(fromBase, { type: 'module', name: label }) : new Worker(new URL('./worker.js', import.meta.url), { type: 'module', name: label });
    const fitter = new FlowWorker(worker, name);
    try {
      const base = { type: 'init-flows', jointFlow, shapeFlow };
      try {
        await fitter.#rpc.call({ ...base, module: wasmModule });
      } catch (e) {
        // a browser that cannot post a WebAssembly.Module compiles the build itself (tracker.js does the same)
        if (!(e instanceof DOMException) || !wasmSource) throw e;
        await fitter.#rpc.call({ ...base, wasm: wasmSource });
      }
    } catch (e) {
      fitter.close();
      throw e;
    }
    return fitter;
  }

  /**
   * Fits a joints document's JSON `text` in the worker: `method` "learned" or "full", `autoStride`
   * (fit()'s stride "auto"), or with a stream's stride scores `memory` (Float64Array(5), copied)
   * as the stream's refit does (`refineFrom`: the document's time from which windows are refined,
   * HandFlow.fitStreamFull's). Resolves to the wasm HandFlow (the caller frees it).
   */
  async fit(text, { method, autoStride = false, memory = null, refineFrom }) {
    const msg = { type: 'fit', text, method, autoStride };
    if (memory) msg.memory = Float64Array.from(memory);
    if (refineFrom !== undefined) msg.refineFrom = refineFrom;
    this.#inFlight++;
    try {
      const { bytes, ms } = await this.#rpc.call(msg);
      this.ms = ms;
      return wasm.HandFlow.fromBytes(bytes);
    } finally {
      this.#inFlight--;
      if (this.#retiring && !this.#inFlight) this.close();
    }
  }

  /**
   * A stream's refit (stride "auto") in the worker: `method` "lpf" or "learned", the stream's
   * stride scores `memory` (Float64Array(5), copied; with `score` the newest frame's scores are
   * folded in first) and `refineFrom` (the document's clock) as HandFlow.fitStream /
   * fitStreamLearned take them. Resolves to {flow: the wasm HandFlow (the caller frees it), ms,
   * memory: the scores after}.
   */
  async refit(text, { method, memory, score, refineFrom }) {
    const msg = { type: 'refit', text, method, memory: Float64Array.from(memory), score: !!score };
    if (refineFrom !== undefined) msg.refineFrom = refineFrom;
    this.#inFlight++;
    try {
      const { bytes, ms, memory: after } = await this.#rpc.call(msg);
      this.ms = ms;
      return { flow: wasm.HandFlow.fromBytes(bytes), ms, memory: after };
    } finally {
      this.#inFlight--;
      if (this.#retiring && !this.#inFlight) this.close();
    }
  }

  /** Closes the worker once the fits it has are answered (at once when it has none). */
  retire() {
    this.#retiring = true;
    if (!this.#inFlight) this.close();
  }

  /** Whether offer()'s fit is under way. */
  get busy() { return this.#busy !== null; }

  /**
   * A stream's window to fit (fit()'s arguments) unless offer()'s last is still under way;
   * `done(flow)` gets the wasm HandFlow (and frees it). Returns whether it was sent.
   */
  offer(text, opts, done) {
    if (this.#busy) return false;
    this.#busy = this.fit(text, opts)
      .then((flow) => {
        this.fits++;
        this.error = null;
        done(flow);
      })
      .catch((e) => {
        this.error = e instanceof Error ? e.message : String(e);
      })
      .finally(() => {
        this.#busy = null;
      });
    return true;
  }

  /** Resolves once offer()'s fit is not under way (at once when none is). */
  async idle() {
    while (this.#busy) await this.#busy;
  }

  /** Null, or the Error every call now rejects with (the worker failed or its wasm trapped). */
  get failed() { return this.#rpc.failed; }

  close() {
    this.#rpc.close(new Error('closed'));
  }
}
