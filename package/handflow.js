// fourier-hand-flow: HandFlow, a fitted 4D hand sampled at any absolute time t (joints, skinned
// meshes, bone matrices, the shape flow's displacements), over the wasm HandFlow.
import { ready, wasm } from './core.js';

/**
 * The 25 WebXR Hand Input joints (XRHandJoint), in the spec's order: the order of the 4×4 poses and
 * radii that fillJointPoses writes.
 */
export const XR_JOINT_NAMES = Object.freeze([
  'wrist',
  'thumb-metacarpal', 'thumb-phalanx-proximal', 'thumb-phalanx-distal', 'thumb-tip',
  'index-finger-metacarpal', 'index-finger-phalanx-proximal', 'index-finger-phalanx-intermediate', 'index-finger-phalanx-distal', 'index-finger-tip',
  'middle-finger-metacarpal', 'middle-finger-phalanx-proximal', 'middle-finger-phalanx-intermediate', 'middle-finger-phalanx-distal', 'middle-finger-tip',
  'ring-finger-metacarpal', 'ring-finger-phalanx-proximal', 'ring-finger-phalanx-intermediate', 'ring-finger-phalanx-distal', 'ring-finger-tip',
  'pinky-finger-metacarpal', 'pinky-finger-phalanx-proximal', 'pinky-finger-phalanx-intermediate', 'pinky-finger-phalanx-distal', 'pinky-finger-tip',
]);
const XR_POSE_FLOATS = 16 * 25;
const XR_RADII = 25;

/** fillJointPoses' buffers: a Float32Array of ≥ 400 floats, radii (optional) one of ≥ 25. */
export function checkPoseBuffers(poses, radii, what) {
  if (!(poses instanceof Float32Array) || poses.length < XR_POSE_FLOATS) {
    throw new TypeError(`${what}: poses must be a Float32Array of at least ${XR_POSE_FLOATS} floats (25 4×4 matrices), got ${poses instanceof Float32Array ? `${poses.length} floats` : Object.prototype.toString.call(poses)}`);
  }
  if (radii != null && (!(radii instanceof Float32Array) || radii.length < XR_RADII)) {
    throw new TypeError(`${what}: radii must be a Float32Array of at least ${XR_RADII} floats, got ${radii instanceof Float32Array ? `${radii.length} floats` : Object.prototype.toString.call(radii)}`);
  }
}

// The wasm scratch buffer fillJointPoses writes (400 pose floats, then 25 radii) as a Float32Array
// view, made again only when init() loaded another build or the memory grew (which detaches the
// old ArrayBuffer): no allocation per call.
let xrBindings = null;
let xrMemory = null;
let xrView = null;
function xrScratch() {
  if (xrBindings !== wasm) {
    xrBindings = wasm;
    xrMemory = wasm.wasmMemory();
    xrView = null;
  }
  if (xrView === null || xrView.buffer !== xrMemory.buffer) xrView = new Float32Array(xrMemory.buffer, wasm.xrScratchPtr(), XR_POSE_FLOATS + XR_RADII);
  return xrView;
}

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
  #sides = null;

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

  /**
   * WebXR Hand Input joint poses at t, like XRFrame.fillPoses: 25 column-major 4×4 matrices in
   * XR_JOINT_NAMES order into `poses` (the first 400 floats), and, when given, each joint's radius
   * (distance to the skin, metres) into `radii` (the first 25), in the flow's frame (the camera
   * frame and metres of joints(t)). Position = the joint; -Z along its bone towards the fingertip
   * (a tip: its distal joint's orientation), +Y out of the back of the hand, X = Y × Z. Returns
   * false, writing nothing, when the hand is absent at t (where joints(t) is null). No allocation.
   */
  fillJointPoses(t, track, poses, radii) {
    const inner = this.#live();
    if (!Number.isFinite(t)) throw new TypeError(`t must be a finite number of seconds, got ${t}`);
    checkPoseBuffers(poses, radii, 'fillJointPoses');
    const i = this.#trackFast(inner, track);
    if (i < 0) return false;
    const status = inner.fillJointPoses(t - this.#offset, i);
    if (status === 0) return false;
    if (status !== 1) throw new Error(`fillJointPoses: ${inner.jointPosesError()}`);
    const s = xrScratch();
    for (let k = 0; k < XR_POSE_FLOATS; k++) poses[k] = s[k];
    if (radii != null) for (let k = 0; k < XR_RADII; k++) radii[k] = s[XR_POSE_FLOATS + k];
    return true;
  }

  /** trackIndex with the tracks' sides read once (trackHandedness makes a string a call). */
  #trackFast(inner, track) {
    if (typeof track === 'number') return Number.isInteger(track) && track >= 0 && track < inner.trackCount ? track : -1;
    if (track === 'left' || track === 'right') {
      this.#sides ??= Array.from({ length: inner.trackCount }, (_, i) => inner.trackHandedness(i));
      return this.#sides.indexOf(track);
    }
    return trackIndex(inner, track);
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

  /** `using x = …` frees it at the end of the block (explicit resource management). */
  [Symbol.dispose]() {
    this.free();
  }
}
