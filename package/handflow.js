// fourier-hand-flow: HandFlow, a fitted 4D hand sampled at any absolute time t (joints, skinned
// meshes, bone matrices, the shape flow's displacements), over the wasm HandFlow.
import { ready, wasm } from './core.js';

function trackIndex(flow, track) {
  if (typeof track === 'number') return Number.isInteger(track) && track >= 0 && track < flow.trackCount ? track : -1;
  if (track === 'left' || track === 'right') {
    for (let i = 0; i < flow.trackCount; i++) if (flow.trackHandedness(i) === track) return i;
    return -1;
  }
  throw new TypeError(`track must be an index or "left" / "right", got ${JSON.stringify(track)}`);
}

/**
 * A fitted 4D hand: every method samples at an absolute time t (seconds, the clock of the frames
 * it was fitted to) and a track (index, or "left" / "right"); results are null when that hand is
 * absent at t.
 */
export class HandFlow {
  #inner;
  #offset;
  #merged;

  /** @internal Wraps a wasm HandFlow (use fit() or HandFlow.fromJSON()). */
  constructor(inner, timeOffset = 0, mergedFrames = 0) {
    if (!(inner instanceof wasm.HandFlow)) throw new TypeError('HandFlow: use fit() or HandFlow.fromJSON()');
    this.#inner = inner;
    this.#offset = timeOffset;
    this.#merged = mergedFrames;
  }

  /**
   * Input frames that landed on a grid slot another frame already had (times closer than 1 / fps)
   * and were merged into it, keeping the higher-scored hand per side; 0 for a flow read from JSON.
   */
  get mergedFrames() { return this.#merged; }

  /** Reads a HandFlow document (string or object, as written by toJSON()). */
  static fromJSON(doc) {
    ready('HandFlow.fromJSON');
    const text = typeof doc === 'string' ? doc : JSON.stringify(doc);
    const offset = Number(JSON.parse(text).time_offset ?? 0);
    return new HandFlow(wasm.HandFlow.fromJson(text), Number.isFinite(offset) ? offset : 0);
  }

  #live() {
    if (!this.#inner) throw new Error('HandFlow: used after free()');
    return this.#inner;
  }

  #at(t, track) {
    const inner = this.#live();
    if (!Number.isFinite(t)) throw new TypeError(`t must be a finite number of seconds, got ${t}`);
    return [inner, t - this.#offset, trackIndex(inner, track)];
  }

  /** The wasm HandFlow's `name`(t − timeOffset, track index): a Float32Array, or null when the hand is absent. */
  #take(name, t, track) {
    const [f, tt, i] = this.#at(t, track);
    if (i < 0) return null;
    const out = f[name](tt, i);
    return out.length ? out : null;
  }

  /** The wasm HandFlow (for wasm.Renderer#setFlow); its times are t − timeOffset. */
  get raw() { return this.#live(); }
  /** Absolute time of the flow's own t = 0. */
  get timeOffset() { return this.#offset; }
  get startTime() { return this.#live().startTime + this.#offset; }
  get endTime() { return this.#live().endTime + this.#offset; }
  get duration() { return this.#live().duration; }
  /** "lpf", "learned" or "full". */
  get method() { return this.#live().method; }
  get trackCount() { return this.#live().trackCount; }
  get hasShapeFlow() { return this.#live().hasShapeFlow(); }
  /** [{track, handedness}] */
  get tracks() {
    const f = this.#live();
    return Array.from({ length: f.trackCount }, (_, i) => ({ track: i, handedness: f.trackHandedness(i) }));
  }

  /** "left" or "right". */
  handedness(track) {
    const f = this.#live();
    const i = trackIndex(f, track);
    if (i < 0) throw new RangeError(`no track ${JSON.stringify(track)} (the flow has ${f.trackCount})`);
    return f.trackHandedness(i);
  }

  /** 21 joints (63 floats, metres, camera frame) at t. */
  joints(t, track = 0) {
    return this.#take('jointPositions', t, track);
  }

  /** Skinned vertex positions (3·V floats) at t, with shape flow where the flow has it. */
  positions(t, track = 0) {
    return this.#take('meshPositions', t, track);
  }

  /** Unit vertex normals (3·V floats) at t. */
  normals(t, track = 0) {
    return this.#take('meshNormals', t, track);
  }

  /** Positions and normals from one skinning pass: {positions, normals}. */
  mesh(t, track = 0) {
    const m = this.#take('mesh', t, track);
    if (!m) return null;
    const half = m.length / 2;
    return { positions: m.subarray(0, half), normals: m.subarray(half) };
  }

  /**
   * The 20 bone matrices at t (320 floats, column-major 4×4 each): bone b maps the template's
   * canonical vertices to the posed hand, so Σ wᵢ·Mᵢ·p over the template's skin is positions(t)
   * without shape flow. Feed a three.js SkinnedMesh whose bind matrix and bone inverses are identity.
   */
  boneMatrices(t, track = 0) {
    return this.#take('boneMatrices', t, track);
  }

  /**
   * The shape flow at t in bind space (3·V floats): template positions + this, skinned with
   * boneMatrices(t), is positions(t) with the shape flow. Add it to a SkinnedMesh's rest positions
   * every frame for the full hand (zeros for flows without shape flow); null when the hand is absent.
   */
  bindDisplacements(t, track = 0) {
    return this.#take('bindDisplacements', t, track);
  }

  /** Every hand present at t: [{track, handedness, joints}]. */
  sample(t) {
    const f = this.#live();
    const out = [];
    for (let i = 0; i < f.trackCount; i++) {
      const joints = this.joints(t, i);
      if (joints) out.push({ track: i, handedness: f.trackHandedness(i), joints });
    }
    return out;
  }

  /** The HandFlow document (format "fourier-hand-flow"), with time_offset; JSON.stringify(flow) works. */
  toJSON() {
    const doc = JSON.parse(this.#live().toJson());
    doc.time_offset = this.#offset;
    return doc;
  }

  /** Frees the wasm memory; the flow is unusable afterwards. */
  free() {
    this.#inner?.free();
    this.#inner = null;
  }
}
