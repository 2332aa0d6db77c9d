// fourier-hand-flow: createStream() — a live HandStream that keeps the last seconds of frames,
// refits them on every push and samples a lead past the newest frame.
import { MAX_LEAD, ready, wasm } from './core.js';
import { checkHands, medianStep } from './frames.js';
import { documentText, fitNow, fitStream, flowModelBytes, loadFlowModels, streamStride } from './fit.js';
import { FlowWorker, canFitInWorker } from './flow_worker.js';
import { HandFlow } from './handflow.js';

/**
 * A live stream: push() each frame as it arrives; it keeps the last `window` seconds, refits
 * them, and samples `lead` seconds past the newest frame (the flow's Fourier extrapolation) to
 * hide the pipeline's latency. `method`: "raw" (each frame's joints as they are: no temporal
 * model, so nothing to predict with — the stream shows the newest frame, the lead is not used),
 * "lpf" or "learned" (the joint flow network refines
 * every full-length window: 16 strides of the stride nearest 0.1 s, 1.6 s at 30 fps, 2.3 s at 14 fps;
 * a learned or full stream keeps at least that much whatever its `window`) or "full".
 * `stride`: "auto" (the default): the LPF window length chosen on every refit by how well each candidate
 * (2–6) predicts the frames just after its newest window over the last third of a second, the
 * extrapolation the leads sample (the core's window_choice::ForwardMemory; README, "Window length per
 * input"); "learned" and "full" take their translation from the LPF fit at that choice and their own
 * stride from it as fit()'s "auto" does. fit()'s own "auto" scores the fit inside the window and is not
 * used here. Or a number of frames: any for "lpf", 3 for "learned" and "full" (the networks' training
 * stride; their translation then from fit()'s choice, the stream's rule before 2026-12-18).
 * `shape` (method "full"): "worker" (the default where there are module workers, i.e. browsers):
 * the stream refits the joint flow on every push and the shape flow network (~0.1 s a window in
 * wasm) runs in a worker of its own on the newest window when that worker is idle and the window's
 * newest frame is `shapeInterval` (s of frames, 0.5) past the last one it was sent; every refit
 * takes its shape flow from the newest window the worker fitted, at the same absolute times
 * (HandFlow.takeShapeFlow), so the shape flow is `shapeAge` seconds behind the pose and push()
 * costs what a "learned" push does. Until the first answer the flow is "learned". "inline" (the
 * default in Node): both networks on every push, on the calling thread.
 * `refit` (methods "lpf", "learned", "full"; stride "auto"): "worker" runs the stream's refits in a
 * worker of their own, so that the calling thread only adds frames, samples and draws: push() sends
 * the window when the worker is idle (else the newest window once it is) and returns at once; the
 * flow is replaced when the worker answers (`onRefit(stream)` is called then), so it fits the
 * frames up to `fittedTo`, a refit behind the newest while the worker is busy; the stride scores are
 * folded in for each window sent (every push while the worker keeps up). "inline" (the default):
 * push() refits before it returns. `onRefit(stream)`: called after every refit that replaced the
 * flow (with the flow or null), inline within push(), else as the worker's answer arrives.
 */
export async function createStream({ window: span = 2, lead = 1 / 30, method = 'lpf', fps, stride, models, shape, shapeInterval, refit, onRefit } = {}) {
  ready('createStream');
  if (!['raw', 'lpf', 'learned', 'full'].includes(method)) throw new TypeError(`createStream: method must be "raw", "lpf", "learned" or "full", got ${JSON.stringify(method)}`);
  if (stride !== undefined && method === 'raw') throw new TypeError('createStream: stride is for the methods "lpf", "learned" and "full"');
  if (stride !== undefined && stride !== 'auto' && !(Number.isInteger(stride) && stride >= 1)) throw new TypeError(`createStream: stride must be a whole number of frames ≥ 1 or "auto", got ${JSON.stringify(stride)}`);
  if ((method === 'learned' || method === 'full') && stride !== undefined && stride !== 'auto' && stride !== 3) throw new TypeError(`createStream: method "${method}" takes stride "auto" or 3 (the networks are trained for stride 3), got ${JSON.stringify(stride)}`);
  if (!(Number.isFinite(span) && span > 0)) throw new RangeError(`createStream: window must be a positive number of seconds, got ${span}`);
  if (shape !== undefined && method !== 'full') throw new TypeError('createStream: shape is for the method "full"');
  if (shape !== undefined && shape !== 'worker' && shape !== 'inline') throw new TypeError(`createStream: shape must be "worker" or "inline", got ${JSON.stringify(shape)}`);
  if (shape === 'worker' && !canFitInWorker()) throw new TypeError('createStream: shape "worker" needs module workers (a browser); Node runs "inline"');
  const inWorker = method === 'full' && (shape ?? (canFitInWorker() ? 'worker' : 'inline')) === 'worker';
  if (shapeInterval !== undefined && !inWorker) throw new TypeError('createStream: shapeInterval is for a full stream that shapes in a worker');
  if (shapeInterval !== undefined && !(Number.isFinite(shapeInterval) && shapeInterval >= 0)) throw new RangeError(`createStream: shapeInterval must be a number of seconds ≥ 0, got ${shapeInterval}`);
  if (refit !== undefined && refit !== 'worker' && refit !== 'inline') throw new TypeError(`createStream: refit must be "worker" or "inline", got ${JSON.stringify(refit)}`);
  if (refit === 'worker' && method === 'raw') throw new TypeError('createStream: refit "worker" is for the methods "lpf", "learned" and "full" ("raw" fits nothing)');
  if (refit === 'worker' && stride !== undefined && stride !== 'auto') throw new TypeError(`createStream: refit "worker" takes stride "auto", got ${JSON.stringify(stride)}`);
  if (refit === 'worker' && method === 'full' && !inWorker) throw new TypeError('createStream: a "full" stream refits in a worker with its shape flow in a worker too (shape "worker")');
  if (refit === 'worker' && !canFitInWorker()) throw new TypeError('createStream: refit "worker" needs module workers (a browser); Node refits "inline"');
  if (onRefit !== undefined && typeof onRefit !== 'function') throw new TypeError(`createStream: onRefit must be a function, got ${onRefit === null ? 'null' : typeof onRefit}`);
  if (method === 'learned' || method === 'full') await loadFlowModels({ ...models, shape: method === 'full' });
  const bytes = flowModelBytes();
  const started = await Promise.allSettled([
    inWorker ? FlowWorker.start(bytes, 'shape flow') : null,
    refit === 'worker' ? FlowWorker.start({ jointFlow: method === 'lpf' ? null : bytes.jointFlow }, 'refit') : null,
  ]);
  const failed = started.find((r) => r.status === 'rejected');
  if (failed) {
    for (const r of started) if (r.status === 'fulfilled') r.value?.close(); // the one that started is not left running
    throw failed.reason;
  }
  const [shaper, refitter] = started.map((r) => r.value);
  return new HandStream({ span, lead, method, fps, stride: method === 'raw' ? undefined : (stride ?? 'auto'), shaper, shapeInterval: shapeInterval ?? SHAPE_INTERVAL, refitter, onRefit });
}

/**
 * Seconds of frames between the windows a worker-shaped stream sends its worker (createStream's
 * `shapeInterval`): the shape flow is a slow correction, and on a 2-core machine a worker fitting
 * back to back takes a core from Ψ (README, "Streams": tracked fps with each).
 */
const SHAPE_INTERVAL = 0.5;

function checkLead(lead) {
  if (!(Number.isFinite(lead) && lead >= 0 && lead <= MAX_LEAD)) throw new RangeError(`lead must be in [0, ${MAX_LEAD}] s (the flow extrapolates at most ${MAX_LEAD} s), got ${lead}`);
  return lead;
}

function checkFrame(frame, last, what) {
  if (!frame || !Number.isFinite(frame.time)) throw new TypeError(`${what}: a frame needs a finite time (seconds)`);
  if (last !== null && !(frame.time > last)) throw new RangeError(`${what}: frame times must increase (${frame.time} after ${last})`);
  if (!Array.isArray(frame.hands)) throw new TypeError(`${what}: a frame needs hands: [...]`);
  return { time: frame.time, hands: checkHands(frame.hands, `${what}: the frame`) };
}

export class HandStream {
  #frames = [];
  #flow = null;
  #opts;
  #lead;
  /** Stride "auto": the forward scores' averages (fit.js streamStride), and whether the newest frame is not yet in them. */
  #memory = new Float64Array(5).fill(NaN);
  #unscored = false;
  /** Milliseconds the last refit took (after a push or pushAll: with the stride choice of each frame added). */
  fitMs = 0;
  /** Why the last refit made no flow (e.g. a hand seen in one frame only), else null. */
  fitError = null;
  /** A "full" stream's shape worker (flow_worker.js), else null; and the newest flow it fitted {flow, offset, newest}. */
  #shaper = null;
  #shaped = null;
  #takeError = null;
  #generation = 0; // reset() counts up: a worker answer for frames reset() forgot is dropped
  #offered = -Infinity; // the newest frame time of the last window sent to the worker
  /** refit "worker": the refit worker (flow_worker.js), a refit under way, a newer window waiting for it. */
  #refitter = null;
  #refitting = false;
  #refitWaiting = false;
  #refitDone = null; // settles when the refit under way has been answered (and a waiting one sent)
  #sent = 0; // windows sent to the refit worker; an answer older than a refit that let the flow go is dropped
  #cleared = 0;
  #fittedTo = null; // the newest frame time the current flow fitted
  #onRefit;
  /** refit "worker": milliseconds the worker's last refit took (0 before the first; inline refits: fitMs). */
  refitMs = 0;
  /** refit "worker": why the refit worker stopped (the stream then refits inline), else null. */
  refitError = null;

  /** @internal use createStream(). */
  constructor({ span, lead, method, fps, stride, shaper = null, shapeInterval = SHAPE_INTERVAL, refitter = null, onRefit = null }) {
    this.#opts = { span, method, fps, stride, shapeInterval };
    this.#lead = checkLead(lead);
    this.#shaper = shaper;
    this.#refitter = refitter;
    this.#onRefit = onRefit;
  }

  get lead() { return this.#lead; }
  set lead(v) { this.#lead = checkLead(v); }
  get window() { return this.#opts.span; }
  get method() { return this.#opts.method; }
  /** Whether a "full" stream's shape flow runs in a worker (createStream's `shape`). */
  get shapeInWorker() { return this.#shaper !== null; }
  /**
   * A worker-shaped stream: how far (s) the shape flow of the current flow is behind its newest
   * frame (the newest frame of the window the worker last fitted, to this refit's newest); null
   * before the worker's first answer, and for other streams.
   */
  get shapeAge() {
    const last = this.lastFrameTime;
    return this.#shaped && last !== null ? last - this.#shaped.newest : null;
  }
  /** A worker-shaped stream: milliseconds the worker's last fit took (0 before the first); else 0. */
  get shapeMs() { return this.#shaper?.ms ?? 0; }
  /** A worker-shaped stream: windows the worker has fitted so far. */
  get shapeFits() { return this.#shaper?.fits ?? 0; }
  /** A worker-shaped stream: why its last fit in the worker failed (the flow then keeps the older shape flow), else null. */
  get shapeError() { return this.#takeError ?? this.#shaper?.error ?? null; }
  /** Resolves once the shape worker has no fit under way (at once for other streams); the next refit takes what it answered. */
  shapeIdle() { return this.#shaper ? this.#shaper.idle() : Promise.resolve(); }
  /** Whether the stream refits in a worker (createStream's `refit: "worker"`; false once that worker failed). */
  get refitInWorker() { return this.#refitter !== null; }
  /** Resolves once no refit is under way or waiting in the worker (at once for inline refits). */
  async refitIdle() {
    while (this.#refitter && (this.#refitting || this.#refitWaiting)) await this.#refitDone;
  }
  /**
   * The newest frame time the current flow fitted (null without a flow): the newest frame's with
   * inline refits, a refit behind it while the refit worker is busy.
   */
  get fittedTo() { return this.#flow ? this.#fittedTo : null; }
  /** The current flow (null until two frames with a hand), replaced by every refit. */
  get flow() { return this.#flow; }
  /** The frames in the window. */
  get frames() { return this.#frames.slice(); }
  get lastFrameTime() { return this.#frames.length ? this.#frames[this.#frames.length - 1].time : null; }

  /**
   * Adds a frame {time, hands} (times must increase) and refits the window (refit "worker": sends
   * it to the worker, or has it wait for the worker's answer). Returns the flow or null.
   */
  push(frame) {
    const t0 = performance.now();
    this.#add(frame, this.lastFrameTime, 'push');
    const flow = this.refit();
    this.fitMs = performance.now() - t0;
    return flow;
  }

  /**
   * Adds several frames (times increasing, after the newest) and refits once: a stream seeded
   * with the frames of another (a method switch) or a recorded burst. Checks every frame before
   * it adds any, so a bad frame leaves the stream as it was. Returns the flow or null.
   */
  pushAll(frames) {
    if (!Array.isArray(frames)) throw new TypeError('pushAll: frames must be an array of {time, hands}');
    const checked = [];
    let last = this.lastFrameTime;
    frames.forEach((f, i) => {
      checked.push(checkFrame(f, last, `pushAll: frame ${i}`));
      last = f.time;
    });
    if (!checked.length) return this.#flow;
    const t0 = performance.now();
    // frame by frame, as pushes would: the window trimmed and (stride "auto") scored at each
    for (const f of checked) this.#append(f);
    const flow = this.refit();
    this.fitMs = performance.now() - t0;
    return flow;
  }

  #add(frame, last, what) {
    this.#append(checkFrame(frame, last, what));
  }

  #append(frame) {
    // a frame of a pushAll burst before its last: scored against the window it ended (the refit scores the
    // last); refit "worker": not here (on the calling thread), the worker scores the newest of each window it is sent
    if (this.#unscored && !this.#refitter) {
      try {
        streamStride(this.#frames, { fps: this.#opts.fps }, this.#memory);
      } catch {
        // a window the core cannot score (e.g. a bad grid): the fit reports it; the averages stay
      }
    }
    this.#frames.push(frame);
    this.#trim();
    this.#unscored = this.#opts.stride === 'auto' && this.#fits();
  }

  #fits() {
    return this.#frames.length >= 2 && this.#frames.some((f) => f.hands.length);
  }

  #trim() {
    const newest = this.#frames[this.#frames.length - 1].time;
    const span = this.#span();
    let drop = 0;
    while (this.#frames.length - drop > 2 && newest - this.#frames[drop].time > span) drop++;
    if (drop) this.#frames.splice(0, drop);
  }

  /**
   * Seconds of frames kept: `window`, and for "learned" and "full" at least one full-length network
   * window and a frame and a half more (wasm.learnedWindowSeconds: 1.6 s at 30 fps, 2.3 s at 14 fps,
   * 3.2 s at 10 fps); the networks refine full-length windows only, so a shorter window would be the
   * LPF fit under the learned method's name. The fit's rate is the median frame step of the window it
   * is given (frames.js); a live rate wanders, so the longest window for a rate 10 % either side.
   */
  #span() {
    const { span, method, fps } = this.#opts;
    if (method !== 'learned' && method !== 'full') return span;
    const rate = fps ?? 1 / medianStep(this.#frames.map((f) => f.time));
    if (!(rate > 0 && rate < Infinity)) return span;
    const need = Math.max(...[0.9, 1, 1.1].map((k) => wasm.learnedWindowSeconds(k * rate)));
    return Math.max(span, need + 1.5 / rate);
  }

  /**
   * From when the networks refine a learned or full stream's windows (stride "auto"): the windows that
   * end within MAX_LEAD of the newest frame. Where a stream is drawn, from MAX_LEAD before its newest
   * frame to MAX_LEAD past it, the older windows have no weight (a window's weight is 0 after its end),
   * so the flow there is the fully refined one, at about half the network runs of a two-window
   * refit; before it the flow is the LPF fit (fit() the frames for a flow refined all through).
   */
  #refineFrom(newest = this.lastFrameTime) {
    return newest - MAX_LEAD;
  }

  /**
   * Refits the window now (push() does it; stride "auto": at the stride the frames so far chose, the
   * newest scored first). refit "worker": sends the window (or has it wait) and returns the current flow.
   */
  refit() {
    if (this.#refitter) return this.#request();
    const t0 = performance.now();
    const old = this.#flow;
    try {
      const { fps, stride } = this.#opts;
      // a worker-shaped "full" stream refits the joint flow here and takes the worker's shape flow
      const method = this.#shaper ? 'learned' : this.#opts.method;
      const score = this.#unscored;
      this.#unscored = false;
      let doc = null; // the window's joints document, parsed once (and offered to a shape worker as it is)
      if (!this.#fits()) this.#flow = null;
      else if (stride === 'auto') {
        doc = documentText(this.#frames, fps, 'stream');
        this.#flow = fitStream(doc, { method, refineFrom: this.#refineFrom() }, this.#memory, score, 'stream');
      } else this.#flow = fitNow(this.#frames, { method, fps, stride }, 'stream');
      this.#fittedTo = this.lastFrameTime;
      this.fitError = null;
      if (this.#shaper && this.#flow) this.#shape(this.#flow, this.#fittedTo, doc);
    } catch (e) {
      this.#flow = null;
      this.fitError = e.message;
    }
    old?.free();
    this.fitMs = performance.now() - t0;
    this.#onRefit?.(this);
    return this.#flow;
  }

  /** refit "worker": the window to the worker now if it is idle, else once it answers. Returns the current flow. */
  #request() {
    if (!this.#fits()) {
      // nothing to fit (as an inline refit): the flow goes now, and answers sent before are dropped
      this.#cleared = this.#sent;
      this.#refitWaiting = false;
      const had = this.#flow;
      this.#flow?.free();
      this.#flow = null;
      this.fitError = null;
      if (had) this.#onRefit?.(this);
      return null;
    }
    if (this.#refitting) {
      this.#refitWaiting = true;
      return this.#flow;
    }
    this.#refitWaiting = false;
    this.#refitting = true;
    const seq = ++this.#sent;
    const generation = this.#generation;
    const refitter = this.#refitter;
    const newest = this.lastFrameTime;
    const method = this.#opts.method === 'lpf' ? 'lpf' : 'learned'; // a full stream's shape flow comes from its shape worker
    const score = this.#unscored;
    this.#unscored = false;
    let sent;
    try {
      const doc = documentText(this.#frames, this.#opts.fps, 'stream');
      const { text, timeOffset, merged } = doc;
      const refineFrom = method === 'learned' ? this.#refineFrom(newest) - timeOffset : undefined; // the document's clock
      sent = refitter.refit(text, { method, memory: this.#memory, score, refineFrom }).then(({ flow: inner, memory }) => {
        const flow = new HandFlow(inner, timeOffset, merged);
        if (generation !== this.#generation || this.#refitter !== refitter || seq <= this.#cleared) {
          flow.free(); // reset, freed, or a refit since let the flow go
          return;
        }
        this.#memory.set(memory);
        this.refitMs = refitter.ms;
        this.fitError = null;
        this.#install(flow, newest, doc);
      });
    } catch (e) {
      sent = Promise.reject(e); // a window the document cannot hold (documentText's errors)
    }
    this.#refitDone = sent
      .catch((e) => {
        if (generation !== this.#generation || this.#refitter !== refitter) return;
        if (refitter.failed) {
          // the worker is gone (its script, a trap): the stream refits on this thread from now on
          this.refitError = e instanceof Error ? e.message : String(e);
          refitter.close();
          this.#refitter = null;
          this.#refitting = false;
          this.#refitWaiting = false;
          this.refit();
          return;
        }
        this.fitError = e instanceof Error ? e.message : String(e);
        this.#cleared = seq;
        this.#flow?.free();
        this.#flow = null;
        this.#onRefit?.(this);
      })
      .finally(() => {
        if (this.#refitter !== refitter) return;
        this.#refitting = false;
        if (this.#refitWaiting) this.#request();
      });
    return this.#flow;
  }

  /** A refit worker's flow (of the window `doc`, to `newest`) in place of the current one (its shape flow taken, onRefit called). */
  #install(flow, newest, doc) {
    const old = this.#flow;
    this.#flow = flow;
    this.#fittedTo = newest;
    if (this.#shaper) this.#shape(flow, newest, doc);
    old?.free();
    this.#onRefit?.(this);
  }

  /**
   * The newest worker-shaped flow's shape flow into `flow` (fitted to `fitted`), and the window `flow` was
   * fitted to (its joints document `doc`, made here when not given) to the worker if it is idle.
   */
  #shape(flow, fitted, doc = null) {
    // only from a window that overlaps this one (a hand back after a long gap waits for its own)
    if (this.#shaped && this.#shaped.newest >= this.#frames[0].time) {
      try {
        const refineFrom = this.#opts.stride === 'auto' ? this.#refineFrom(fitted) - flow.timeOffset : undefined; // the flow's clock
        flow.raw.takeShapeFlow(this.#shaped.flow, flow.timeOffset - this.#shaped.offset, refineFrom);
        this.#takeError = null;
      } catch (e) {
        this.#takeError = e.message; // the flow stays the joint fit's
      }
    }
    const newest = fitted;
    if (this.#shaper.busy || newest - this.#offered < this.#opts.shapeInterval) return;
    this.#offered = newest;
    const { fps, stride } = this.#opts;
    const { text, timeOffset } = doc ?? documentText(this.#frames, fps, 'stream');
    const generation = this.#generation;
    // stride "auto": the worker's fit at the stride the stream's scores choose (a copy; not scored again)
    const refineFrom = stride === 'auto' ? this.#refineFrom(newest) - timeOffset : undefined; // the document's clock
    this.#shaper.offer(text, { method: 'full', memory: stride === 'auto' ? this.#memory : null, refineFrom }, (shaped) => {
      if (this.#shaper === null || generation !== this.#generation) {
        shaped.free(); // freed or reset while the worker fitted
        return;
      }
      this.#shaped?.flow.free();
      this.#shaped = { flow: shaped, offset: timeOffset, newest };
    });
  }

  /**
   * The time the stream shows at `now`: min(now, newest frame + lead); newest + lead without `now`.
   * A "raw" stream has no model to predict with: its lead is taken as 0 (the newest frame at most).
   */
  evalTime(now) {
    // refit "worker": from the newest frame the flow fitted (its extrapolation starts there)
    const last = this.#refitter && this.#flow ? this.#fittedTo : this.lastFrameTime;
    if (last === null) return null;
    const ahead = last + (this.#opts.method === 'raw' ? 0 : this.#lead);
    return now === undefined ? ahead : Math.min(now, ahead);
  }

  /** The hands at evalTime(now): {time, hands: [{track, handedness, joints}]}. */
  sample(now) {
    const t = this.evalTime(now);
    return { time: t, hands: this.#flow && t !== null ? this.#flow.sample(t) : [] };
  }

  /**
   * Where the hands will be at `time` (s), e.g. the next frame's capture time: the flow's joints
   * there (its Fourier extrapolation past the newest frame, up to 0.25 s), 63 floats per hand (21
   * joints × x, y, z, metres, camera frame), for tracker.process(frame, { time, predict }), which
   * then looks for each hand where its motion says it went rather than where it was a frame ago
   * (experimental: measured worse than the tracker's own rule, README "The flow as the tracker's ROI").
   * null without a flow, for a "raw" stream (no model to predict with), or past the extrapolation.
   */
  predict(time) {
    if (!this.#flow || this.#opts.method === 'raw' || !Number.isFinite(time)) return null;
    const hands = this.#flow.sample(time).slice(0, 4);
    if (!hands.length) return null;
    const out = new Float32Array(63 * hands.length);
    hands.forEach((h, i) => out.set(h.joints, 63 * i));
    return out;
  }

  joints(now, track = 0) { return this.#call('joints', now, track); }
  positions(now, track = 0) { return this.#call('positions', now, track); }
  normals(now, track = 0) { return this.#call('normals', now, track); }
  mesh(now, track = 0) { return this.#call('mesh', now, track); }
  boneMatrices(now, track = 0) { return this.#call('boneMatrices', now, track); }
  bindDisplacements(now, track = 0) { return this.#call('bindDisplacements', now, track); }

  #call(name, now, track) {
    const t = this.evalTime(now);
    return this.#flow && t !== null ? this.#flow[name](t, track) : null;
  }

  /**
   * HandFlow#fillJointPoses at evalTime(now): the 25 WebXR joint poses (and radii) of the hand
   * shown at `now` into the caller's buffers; false while there is no flow or the hand is absent.
   */
  fillJointPoses(now, track, poses, radii) {
    const t = this.evalTime(now);
    if (this.#flow && t !== null) return this.#flow.fillJointPoses(t, track, poses, radii);
    if (!(poses instanceof Float32Array && poses.length >= 400) || (radii != null && !(radii instanceof Float32Array && radii.length >= 25))) {
      throw new TypeError('fillJointPoses: poses must be a Float32Array of at least 400 floats and radii, when given, one of at least 25');
    }
    return false;
  }

  /** Forgets every frame. */
  reset() {
    this.#generation++;
    this.#refitWaiting = false;
    this.#offered = -Infinity;
    this.#shaped?.flow.free();
    this.#shaped = null;
    this.#frames = [];
    this.#memory.fill(NaN);
    this.#unscored = false;
    this.#flow?.free();
    this.#flow = null;
  }

  /** Forgets every frame and stops a shape worker (the stream is not used after). */
  free() {
    this.reset();
    this.#shaper?.close();
    this.#shaper = null;
    this.#refitter?.close();
    this.#refitter = null;
  }

  /** `using x = …` frees it at the end of the block (explicit resource management). */
  [Symbol.dispose]() {
    this.free();
  }
}
