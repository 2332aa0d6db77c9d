// fourier-hand-flow: continuous 4D hands for the web (FourierHandFlow in Rust/wasm).
//
//   import { init, createTracker, fit, createStream, fromMediaPipe, template } from 'fourier-hand-flow';
//   await init();                                    // picks the SIMD or the plain wasm build
//   const tracker = await createTracker({ model: 'lite' });
//   const frame = await tracker.process(video);      // {time, hands: [{handedness, score, joints, ...}]}
//   const flow = await fit(frames, { method: 'learned' });
//   flow.positions(t, 'right');                      // Float32Array(3·V), or null when absent at t
//
// Everything the package needs ships in it: two wasm builds (wasm/simd: everything, built with
// SIMD; wasm/core: without SIMD and therefore without Ψ and the learned networks, see below), the
// hand models and the learned flow networks (models/). They load from URLs relative to this file
// (fetch in browsers, the file system in Node), or from bytes the caller passes. Browsers run Ψ in
// a module worker (worker.js); Node runs it on the calling thread. See index.d.ts for the types.
//
// Why the non-SIMD build has no Ψ: tract (the ONNX runtime) turns on rustfft's wasm SIMD kernels,
// and zlib-rs / simd-adler32 (PNG) carry simd128 functions too; LLVM's wasm backend applies a
// codegen unit's features to every function in it, so such a build is full of SIMD instructions
// and does not validate on an engine without SIMD. The core build (LPF fit, sampling, meshes,
// bone matrices, fromMediaPipe, streams) has none; scripts/build-package.sh checks it.
import { simd as detectSimd } from 'wasm-feature-detect';
import { handsFromTracker, trackerOptions, scaledSize, pixelsOf, WorkerClient } from './shared.js';

/** The low-level wasm-bindgen API of the build init() loaded (null before). */
export let wasm = null;

/** Joints per hand (MediaPipe order), bones of the skeleton. */
export const JOINT_COUNT = 21;
export const BONE_COUNT = 20;
/** How far past its last frame a flow may be sampled (s): the core's Fourier extrapolation bound. */
export const MAX_LEAD = 0.25;

/** The two builds: glue module and wasm file (literal URLs, so that bundlers see and copy them). */
const BUILDS = {
  simd: { glue: () => import('./wasm/simd/fourier_hand_flow.js'), url: () => new URL('./wasm/simd/fourier_hand_flow_bg.wasm', import.meta.url) },
  core: { glue: () => import('./wasm/core/fourier_hand_flow.js'), url: () => new URL('./wasm/core/fourier_hand_flow_bg.wasm', import.meta.url) },
};

/** Package-relative model URLs (literal, so that bundlers see and copy the files). */
const MODEL_URLS = {
  palm_detection_lite: () => new URL('./models/palm_detection_lite.onnx', import.meta.url),
  palm_detection_full: () => new URL('./models/palm_detection_full.onnx', import.meta.url),
  hand_landmark_lite: () => new URL('./models/hand_landmark_lite.onnx', import.meta.url),
  hand_landmark_full: () => new URL('./models/hand_landmark_full.onnx', import.meta.url),
  joint_flow: () => new URL('./models/joint_flow.onnx', import.meta.url),
  shape_flow: () => new URL('./models/shape_flow.onnx', import.meta.url),
};

/** The URL of a model that ships in the package. */
export function modelUrl(name) {
  const u = MODEL_URLS[name];
  if (!u) throw new TypeError(`no model ${JSON.stringify(name)} in the package (one of ${Object.keys(MODEL_URLS).join(', ')})`);
  return u();
}

const isNode = typeof process !== 'undefined' && !!process.versions?.node && typeof window === 'undefined';

function nodeFs() {
  const fs = globalThis.process?.getBuiltinModule?.('node:fs');
  if (!fs) throw new Error('reading files needs Node ≥ 20.16 (process.getBuiltinModule)');
  return fs;
}

/** A URL from a URL, an absolute URL string, or (Node) a file path. */
function toUrl(src) {
  if (src instanceof URL) return src;
  const s = String(src);
  if (/^[a-z][a-z0-9+.-]*:/i.test(s) && !/^[a-z]:[\\/]/i.test(s)) return new URL(s);
  if (isNode) {
    const path = globalThis.process.getBuiltinModule('node:path');
    const { pathToFileURL } = globalThis.process.getBuiltinModule('node:url');
    return pathToFileURL(path.resolve(s));
  }
  return new URL(s, globalThis.location?.href ?? import.meta.url);
}

/** Bytes of a model or wasm: bytes as given, else fetched (http, data, blob URLs) or read (file URLs, paths). */
async function loadBytes(src, what) {
  if (src instanceof Uint8Array) return src;
  if (src instanceof ArrayBuffer) return new Uint8Array(src);
  if (ArrayBuffer.isView(src)) return new Uint8Array(src.buffer, src.byteOffset, src.byteLength);
  if (typeof Response !== 'undefined' && src instanceof Response) return new Uint8Array(await src.arrayBuffer());
  if (src == null) throw new TypeError(`${what}: no source`);
  const url = toUrl(src);
  if (url.protocol === 'file:') {
    try {
      return new Uint8Array(await nodeFs().promises.readFile(url));
    } catch (e) {
      throw new Error(`${what}: could not read ${url.href}: ${e.message}`);
    }
  }
  const res = await fetch(url);
  if (!res.ok) throw new Error(`${what}: could not load ${url.href}: HTTP ${res.status} ${res.statusText}`);
  return new Uint8Array(await res.arrayBuffer());
}

/** Loads a model shipped in the package (`modelUrl(name)`) as bytes. */
export function loadModel(name) {
  return loadBytes(modelUrl(name), `model ${name}`);
}

// ---------------------------------------------------------------------------------------------
// init

let initPromise = null;
let initInfo = null;
let wasmModule = null; // the compiled WebAssembly.Module (sent to workers)
let wasmSource = null; // where it came from (a URL string), for workers that cannot take the module

async function compile(src, what) {
  if (src instanceof WebAssembly.Module) return src;
  const viaFetch = !(src instanceof Uint8Array || src instanceof ArrayBuffer || ArrayBuffer.isView(src)) && !(typeof Response !== 'undefined' && src instanceof Response);
  if (viaFetch) {
    const url = toUrl(src);
    if (url.protocol !== 'file:' && typeof WebAssembly.compileStreaming === 'function') {
      const res = await fetch(url);
      if (!res.ok) throw new Error(`${what}: could not load ${url.href}: HTTP ${res.status} ${res.statusText}`);
      try {
        return await WebAssembly.compileStreaming(res.clone()); // needs Content-Type: application/wasm
      } catch {
        return WebAssembly.compile(await res.arrayBuffer());
      }
    }
  }
  return WebAssembly.compile(await loadBytes(src, what));
}

/**
 * Loads and instantiates the wasm core once (later calls return the same promise). `simd`: true
 * (the SIMD build, everything) or false (the core build: no Ψ, no learned networks) forces a
 * build; undefined detects SIMD (wasm-feature-detect). `wasm`: where the build is (URL, path,
 * bytes, Response or WebAssembly.Module), or `{simd, core}` for both; default the package's files.
 */
export function init({ wasm: source, simd } = {}) {
  if (initPromise) {
    if (simd !== undefined && initInfo && initInfo.simd !== !!simd) {
      return Promise.reject(new Error(`fourier-hand-flow is already initialised with simd ${initInfo.simd}; init({ simd: ${simd} }) needs a fresh page or process`));
    }
    return initPromise;
  }
  initPromise = (async () => {
    const supported = await detectSimd();
    const useSimd = simd === undefined ? supported : !!simd;
    const flavour = useSimd ? 'simd' : 'core';
    let src = source;
    if (src && typeof src === 'object' && !(src instanceof URL) && !(src instanceof WebAssembly.Module) && !ArrayBuffer.isView(src) && !(src instanceof ArrayBuffer) && !(typeof Response !== 'undefined' && src instanceof Response)) {
      src = src[flavour];
    }
    src ??= BUILDS[flavour].url();
    const [glue, module] = await Promise.all([BUILDS[flavour].glue(), compile(src, `wasm (${flavour} build)`)]);
    await glue.default({ module_or_path: module });
    wasm = glue;
    wasmModule = module;
    wasmSource = src instanceof URL || typeof src === 'string' ? toUrl(src).href : null;
    const full = typeof glue.HandTracker === 'function';
    initInfo = { simd: useSimd, simdSupported: supported, build: flavour, tracker: full, learned: full, wasm: wasmSource ?? 'bytes' };
    return initInfo;
  })();
  initPromise.catch(() => {
    initPromise = null;
    initInfo = null;
  });
  return initPromise;
}

function ready(what) {
  if (!initInfo) throw new Error(`${what}: call (and await) init() first`);
}

/** Ψ and the learned networks are in the SIMD build only. */
function needsFull(what) {
  ready(what);
  if (initInfo.tracker) return;
  const why = initInfo.simdSupported ? 'init({ simd: false }) loaded the core build' : 'this engine has no WebAssembly SIMD, so init() loaded the core build';
  throw new Error(`${what} needs the SIMD build of fourier-hand-flow (Ψ and the learned networks run in tract, whose dependencies carry SIMD code): ${why}, which fits LPF flows, samples them and converts MediaPipe results`);
}

// ---------------------------------------------------------------------------------------------
// the template

const templates = new Map();

/**
 * The canonical hand mesh for a side: positions and normals (rest pose, metres, camera frame),
 * uvs, triangle indices, and the skin (4 bone indices and weights per vertex) that
 * `HandFlow.boneMatrices` drives. Cached; do not modify the arrays.
 */
export function template(side = 'right') {
  ready('template');
  if (side !== 'left' && side !== 'right') throw new TypeError(`template: side must be "left" or "right", got ${JSON.stringify(side)}`);
  if (!templates.has(side)) {
    templates.set(side, Object.freeze({
      side,
      vertexCount: wasm.templateVertexCount(),
      boneCount: BONE_COUNT,
      positions: wasm.templatePositions(side),
      normals: wasm.templateNormals(side),
      uvs: wasm.templateUvs(),
      indices: wasm.templateTriangles(side),
      skinIndices: Uint16Array.from(wasm.templateSkinIndices()),
      skinWeights: wasm.templateSkinWeights(),
    }));
  }
  return templates.get(side);
}

// ---------------------------------------------------------------------------------------------
// per-frame joints: validation and the fit's input document

const SIDES = new Set(['left', 'right']);

function checkJoints(j, at) {
  if (j instanceof Float32Array || j instanceof Float64Array || (Array.isArray(j) && j.length === 3 * JOINT_COUNT && typeof j[0] === 'number')) {
    if (j.length !== 3 * JOINT_COUNT) throw new TypeError(`${at}: joints needs ${3 * JOINT_COUNT} numbers, got ${j.length}`);
    const out = [];
    for (let i = 0; i < JOINT_COUNT; i++) {
      const p = [j[3 * i], j[3 * i + 1], j[3 * i + 2]];
      if (!p.every(Number.isFinite)) throw new TypeError(`${at}: joint ${i} is not finite`);
      out.push(p);
    }
    return out;
  }
  if (!Array.isArray(j) || j.length !== JOINT_COUNT) throw new TypeError(`${at}: joints must be ${JOINT_COUNT} × [x, y, z] (or ${3 * JOINT_COUNT} numbers), got ${Array.isArray(j) ? `${j.length} entries` : typeof j}`);
  return j.map((p, i) => {
    if (!(p?.length === 3) || ![p[0], p[1], p[2]].every(Number.isFinite)) throw new TypeError(`${at}: joint ${i} must be [x, y, z] of finite numbers`);
    return [+p[0], +p[1], +p[2]];
  });
}

function checkHand(h, at) {
  if (!h || typeof h !== 'object') throw new TypeError(`${at}: a hand must be an object {handedness, score, joints}`);
  const side = typeof h.handedness === 'string' ? h.handedness.toLowerCase() : h.handedness;
  if (!SIDES.has(side)) throw new TypeError(`${at}: handedness must be "left" or "right", got ${JSON.stringify(h.handedness)}`);
  const score = h.score ?? 1;
  if (!(Number.isFinite(score) && score >= 0 && score <= 1)) throw new TypeError(`${at}: score must be in [0, 1], got ${h.score}`);
  return { handedness: side, score, joints: checkJoints(h.joints, at) };
}

function medianStep(times) {
  const d = [];
  for (let i = 1; i < times.length; i++) if (times[i] > times[i - 1]) d.push(times[i] - times[i - 1]);
  if (!d.length) return NaN;
  d.sort((a, b) => a - b);
  return d[d.length >> 1];
}

/**
 * Frames (each `{time?, hands}`) → the core's joints document on a uniform grid at `fps`, and the
 * absolute time of its frame 0. Frames with times are placed at round((time − t₀)·fps) (missing
 * slots stay empty and are bridged by the fit); without times frame i is at i / fps.
 */
function jointsDocument(frames, fps, what = 'fit') {
  if (frames && !Array.isArray(frames) && Array.isArray(frames.frames)) {
    fps ??= frames.fps;
    frames = frames.frames;
  }
  if (!Array.isArray(frames)) throw new TypeError(`${what}: frames must be an array of {time, hands} (or a joints document {fps, frames})`);
  const timed = frames.length > 0 && frames.every((f) => Number.isFinite(f?.time));
  if (!timed && frames.some((f) => f?.time !== undefined)) throw new TypeError(`${what}: give every frame a finite time (seconds), or none and an fps`);
  if (timed) {
    for (let i = 1; i < frames.length; i++) {
      if (!(frames[i].time >= frames[i - 1].time)) throw new TypeError(`${what}: frame times must not decrease (frame ${i}: ${frames[i].time} after ${frames[i - 1].time})`);
    }
  }
  if (fps === undefined) {
    if (!timed) throw new TypeError(`${what}: frames without times need { fps }`);
    fps = 1 / medianStep(frames.map((f) => f.time));
    if (!Number.isFinite(fps)) throw new TypeError(`${what}: cannot tell the frame rate from the frame times; pass { fps }`);
  }
  if (!(Number.isFinite(fps) && fps > 0)) throw new RangeError(`${what}: fps must be a positive number, got ${fps}`);
  const t0 = timed ? frames[0].time : 0;
  const out = [];
  frames.forEach((f, i) => {
    if (!f || !Array.isArray(f.hands)) throw new TypeError(`${what}: frame ${i} must be {hands: [...]}`);
    const slot = timed ? Math.round((f.time - t0) * fps) : i;
    while (out.length <= slot) out.push({ hands: [] });
    out[slot] = { hands: f.hands.map((h, k) => checkHand(h, `${what}: frame ${i}, hand ${k}`)) };
  });
  return { doc: { fps, frames: out }, timeOffset: t0 };
}

// ---------------------------------------------------------------------------------------------
// HandFlow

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

  /** @internal Wraps a wasm HandFlow (use fit() or HandFlow.fromJSON()). */
  constructor(inner, timeOffset = 0) {
    if (!(inner instanceof wasm.HandFlow)) throw new TypeError('HandFlow: use fit() or HandFlow.fromJSON()');
    this.#inner = inner;
    this.#offset = timeOffset;
  }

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
    const [f, tt, i] = this.#at(t, track);
    if (i < 0) return null;
    const j = f.jointPositions(tt, i);
    return j.length ? j : null;
  }

  /** Skinned vertex positions (3·V floats) at t, with shape flow where the flow has it. */
  positions(t, track = 0) {
    const [f, tt, i] = this.#at(t, track);
    if (i < 0) return null;
    const p = f.meshPositions(tt, i);
    return p.length ? p : null;
  }

  /** Unit vertex normals (3·V floats) at t. */
  normals(t, track = 0) {
    const [f, tt, i] = this.#at(t, track);
    if (i < 0) return null;
    const n = f.meshNormals(tt, i);
    return n.length ? n : null;
  }

  /** Positions and normals from one skinning pass: {positions, normals}. */
  mesh(t, track = 0) {
    const [f, tt, i] = this.#at(t, track);
    if (i < 0) return null;
    const m = f.mesh(tt, i);
    if (!m.length) return null;
    const half = m.length / 2;
    return { positions: m.subarray(0, half), normals: m.subarray(half) };
  }

  /**
   * The 20 bone matrices at t (320 floats, column-major 4×4 each): bone b maps the template's
   * canonical vertices to the posed hand, so Σ wᵢ·Mᵢ·p over the template's skin is positions(t)
   * without shape flow. Feed a three.js SkinnedMesh whose bind matrix and bone inverses are identity.
   */
  boneMatrices(t, track = 0) {
    const [f, tt, i] = this.#at(t, track);
    if (i < 0) return null;
    const m = f.boneMatrices(tt, i);
    return m.length ? m : null;
  }

  /**
   * The shape flow at t in bind space (3·V floats): template positions + this, skinned with
   * boneMatrices(t), is positions(t) with the shape flow. Add it to a SkinnedMesh's rest positions
   * every frame for the full hand (zeros for flows without shape flow); null when the hand is absent.
   */
  bindDisplacements(t, track = 0) {
    const [f, tt, i] = this.#at(t, track);
    if (i < 0) return null;
    const d = f.bindDisplacements(tt, i);
    return d.length ? d : null;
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

// ---------------------------------------------------------------------------------------------
// fit

const nets = { jointFlow: null, shapeFlow: null };

/**
 * Loads the learned flow networks once (the package's models unless `jointFlow` / `shapeFlow`
 * sources are given). fit() calls it as needed; call it early to have the first fit fast.
 */
export async function loadFlowModels({ jointFlow, shapeFlow, shape = true } = {}) {
  needsFull(shape ? 'method "full"' : 'method "learned"');
  if (!nets.jointFlow || jointFlow) {
    const bytes = await loadBytes(jointFlow ?? modelUrl('joint_flow'), 'joint flow network (models/joint_flow.onnx)');
    nets.jointFlow?.free();
    nets.jointFlow = new wasm.JointFlow(bytes);
  }
  if (shape && (!nets.shapeFlow || shapeFlow)) {
    let bytes;
    try {
      bytes = await loadBytes(shapeFlow ?? modelUrl('shape_flow'), 'shape flow network (models/shape_flow.onnx)');
    } catch (e) {
      throw new Error(`method "full" needs the shape flow network, which is not available: ${e.message}`);
    }
    nets.shapeFlow?.free();
    nets.shapeFlow = new wasm.ShapeFlow(bytes);
  }
  return { jointFlow: !!nets.jointFlow, shapeFlow: !!nets.shapeFlow };
}

const METHODS = new Set(['lpf', 'learned', 'full']);

function fitNow(frames, { method = 'lpf', fps, stride, harmonics } = {}, what = 'fit') {
  ready(what);
  if (!METHODS.has(method)) throw new TypeError(`${what}: method must be "lpf", "learned" or "full", got ${JSON.stringify(method)}`);
  if (method !== 'lpf' && (stride !== undefined || harmonics !== undefined)) {
    throw new TypeError(`${what}: stride and harmonics are for method "lpf" (the networks are trained for stride 3, 6 harmonics)`);
  }
  const { doc, timeOffset } = jointsDocument(frames, fps, what);
  const text = JSON.stringify(doc);
  let inner;
  if (method === 'lpf') inner = wasm.HandFlow.fitJoints(text, stride, harmonics);
  else if (method === 'learned') inner = wasm.HandFlow.fitLearned(text, nets.jointFlow);
  else inner = wasm.HandFlow.fitFull(text, nets.jointFlow, nets.shapeFlow);
  return new HandFlow(inner, timeOffset);
}

/**
 * Fits a HandFlow to per-frame hands. `frames`: [{time?, hands: [{handedness, score?, joints}]}]
 * (what tracker.process() and fromMediaPipe() return) or a joints document {fps, frames}.
 * `method`: "lpf" (least squares per window), "learned" (+ the joint flow network), "full"
 * (+ the shape flow network). `fps`: the grid the frames are placed on (default: from their times).
 */
export async function fit(frames, options = {}) {
  ready('fit');
  const method = options.method ?? 'lpf';
  if (method === 'learned' || method === 'full') await loadFlowModels({ ...options.models, shape: method === 'full' });
  return fitNow(frames, options);
}

// ---------------------------------------------------------------------------------------------
// MediaPipe (tasks-vision HandLandmarker) results

/**
 * Metric joints in the camera frame, as the package's tracker makes them (psi::camera in the Rust
 * core, ported): `world` (63 floats, metres, image orientation) translated by the T that best
 * projects W + T onto `image` (63 floats, pixels) through a pinhole of `hfov` degrees centred on a
 * width × height image (least squares over fx·(Wx+Tx) = (u−cx)·(Wz+Tz) and the same in y), then
 * each joint on its own image ray at depth Wz + Tz. Degenerate: half a metre in front of the camera.
 */
function placeJoints(world, image, width, height, hfov) {
  const f = width / 2 / Math.tan((hfov * Math.PI) / 360);
  const cx = width / 2;
  const cy = height / 2;
  const a = [0, 0, 0, 0, 0, 0, 0, 0, 0];
  const b = [0, 0, 0];
  for (let i = 0; i < JOINT_COUNT; i++) {
    const [wx, wy, wz] = [world[3 * i], world[3 * i + 1], world[3 * i + 2]];
    const du = image[3 * i] - cx;
    const dv = image[3 * i + 1] - cy;
    for (const [row, rhs] of [[[f, 0, -du], du * wz - f * wx], [[0, f, -dv], dv * wz - f * wy]]) {
      for (let r = 0; r < 3; r++) {
        for (let c = 0; c < 3; c++) a[3 * r + c] += row[r] * row[c];
        b[r] += row[r] * rhs;
      }
    }
  }
  const det3 = (m) => m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
  const det = det3(a);
  let t = null;
  if (Math.abs(det) >= 1e-12) {
    // Cramer's rule
    t = [0, 1, 2].map((k) => det3(a.map((v, i) => (i % 3 === k ? b[(i / 3) | 0] : v))) / det);
    if (!(t.every(Number.isFinite) && t[2] > 0)) t = null;
  }
  const out = new Float32Array(3 * JOINT_COUNT);
  for (let i = 0; i < JOINT_COUNT; i++) {
    if (!t) {
      out.set([world[3 * i], world[3 * i + 1], world[3 * i + 2] + 0.5], 3 * i);
      continue;
    }
    const z = Math.max(world[3 * i + 2] + t[2], 0.01);
    out.set([((image[3 * i] - cx) / f) * z, ((image[3 * i + 1] - cy) / f) * z, z], 3 * i);
  }
  return out;
}

function checkLandmarks(list, at, n = JOINT_COUNT) {
  if (!Array.isArray(list) || list.length !== n) throw new TypeError(`${at} must be ${n} landmarks {x, y, z}, got ${Array.isArray(list) ? list.length : typeof list}`);
  list.forEach((p, i) => {
    if (!p || !Number.isFinite(p.x) || !Number.isFinite(p.y) || !(p.z === undefined || Number.isFinite(p.z))) throw new TypeError(`${at}[${i}] must be {x, y, z} of finite numbers`);
  });
  return list;
}

/**
 * Per-frame hands from a MediaPipe HandLandmarker result ({landmarks, worldLandmarks, handedness}
 * of @mediapipe/tasks-vision; the legacy @mediapipe/hands {multiHandLandmarks,
 * multiHandWorldLandmarks, multiHandedness} too). `width`, `height`: the image's size in pixels
 * (needed for the camera model). The world landmarks are placed in the camera frame like the
 * package's own tracker does it (60° horizontal field of view by default, principal point at the
 * centre); MediaPipe's handedness label (which assumes a mirrored selfie image) is swapped unless
 * `mirrored`. Throws a TypeError naming the first malformed field.
 */
export function fromMediaPipe(results, { width, height, time, mirrored = false, hfov = 60 } = {}) {
  if (!results || typeof results !== 'object') throw new TypeError('fromMediaPipe: results must be a HandLandmarkerResult object');
  if (!(Number.isFinite(width) && width > 0 && Number.isFinite(height) && height > 0)) {
    throw new TypeError('fromMediaPipe: pass the image size, fromMediaPipe(results, { width, height }) (pixels)');
  }
  if (!(Number.isFinite(hfov) && hfov > 1 && hfov < 179)) throw new RangeError(`fromMediaPipe: hfov must be in (1, 179) degrees, got ${hfov}`);
  const legacy = results.multiHandLandmarks !== undefined;
  const image = legacy ? results.multiHandLandmarks : results.landmarks;
  const world = legacy ? results.multiHandWorldLandmarks : results.worldLandmarks;
  const sides = legacy ? results.multiHandedness : (results.handedness ?? results.handednesses);
  const names = legacy ? ['multiHandLandmarks', 'multiHandWorldLandmarks', 'multiHandedness'] : ['landmarks', 'worldLandmarks', 'handedness'];
  [image, world, sides].forEach((a, k) => {
    if (!Array.isArray(a)) throw new TypeError(`fromMediaPipe: results.${names[k]} must be an array (one entry per hand), got ${a === undefined ? 'undefined' : typeof a}`);
  });
  if (image.length !== world.length || image.length !== sides.length) {
    throw new TypeError(`fromMediaPipe: results.${names[0]}, ${names[1]} and ${names[2]} must have one entry per hand (got ${image.length}, ${world.length}, ${sides.length})`);
  }
  const hands = image.map((lm, h) => {
    checkLandmarks(lm, `fromMediaPipe: results.${names[0]}[${h}]`);
    checkLandmarks(world[h], `fromMediaPipe: results.${names[1]}[${h}]`);
    const cat = legacy ? sides[h] : Array.isArray(sides[h]) ? sides[h][0] : sides[h];
    const label = cat?.categoryName ?? cat?.label ?? cat?.displayName;
    if (label !== 'Left' && label !== 'Right') throw new TypeError(`fromMediaPipe: results.${names[2]}[${h}] must carry a category "Left" or "Right", got ${JSON.stringify(label)}`);
    const score = cat.score ?? 1;
    if (!(Number.isFinite(score) && score >= 0 && score <= 1)) throw new TypeError(`fromMediaPipe: results.${names[2]}[${h}] score must be in [0, 1], got ${cat.score}`);
    const px = new Float32Array(3 * JOINT_COUNT);
    const w = new Float32Array(3 * JOINT_COUNT);
    for (let i = 0; i < JOINT_COUNT; i++) {
      px.set([lm[i].x * width, lm[i].y * height, (lm[i].z ?? 0) * width], 3 * i);
      w.set([world[h][i].x, world[h][i].y, world[h][i].z ?? 0], 3 * i);
    }
    const j = placeJoints(w, px, width, height, hfov);
    // MediaPipe labels a mirrored (selfie) image: the real hand of a raw frame is the other one
    const seen = label.toLowerCase();
    const handedness = mirrored ? seen : seen === 'left' ? 'right' : 'left';
    return {
      handedness,
      score,
      handednessScore: score,
      joints: Array.from({ length: JOINT_COUNT }, (_, i) => [j[3 * i], j[3 * i + 1], j[3 * i + 2]]),
      imageLandmarks: Array.from({ length: JOINT_COUNT }, (_, i) => [px[3 * i], px[3 * i + 1], px[3 * i + 2]]),
    };
  });
  const frame = { hands };
  if (time !== undefined) frame.time = time;
  return frame;
}

// ---------------------------------------------------------------------------------------------
// the tracker (Ψ)

function sourceSize(src) {
  if (typeof HTMLVideoElement !== 'undefined' && src instanceof HTMLVideoElement) return [src.videoWidth, src.videoHeight];
  if (typeof HTMLImageElement !== 'undefined' && src instanceof HTMLImageElement) return [src.naturalWidth, src.naturalHeight];
  if (typeof VideoFrame !== 'undefined' && src instanceof VideoFrame) return [src.displayWidth, src.displayHeight];
  return [src.width, src.height];
}

function isRgba(src) {
  return src && typeof src === 'object' && Number.isInteger(src.width) && Number.isInteger(src.height) && src.data && ArrayBuffer.isView(src.data) && !(typeof HTMLCanvasElement !== 'undefined' && src instanceof HTMLCanvasElement);
}

function frameTime(src, time) {
  if (time !== undefined) {
    if (!Number.isFinite(time)) throw new TypeError(`process: time must be a finite number of seconds, got ${time}`);
    return time;
  }
  if (typeof VideoFrame !== 'undefined' && src instanceof VideoFrame && Number.isFinite(src.timestamp)) return src.timestamp / 1e6;
  return performance.now() / 1000;
}

function checkRgba(src) {
  const { width, height, data } = src;
  if (!(width > 0 && height > 0)) throw new TypeError(`process: the frame has no size (${width}×${height})`);
  if (data.length !== 4 * width * height) throw new TypeError(`process: ${width}×${height} RGBA needs ${4 * width * height} bytes, got ${data.length}`);
  return data instanceof Uint8Array || data instanceof Uint8ClampedArray ? data : new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
}

class Tracker {
  #tracker;
  #opts;
  #canvas = {};
  constructor(tracker, opts) {
    this.#tracker = tracker;
    this.#opts = opts;
  }
  get inWorker() { return false; }
  get options() { return this.#opts; }

  async process(source, { time } = {}) {
    return this.processSync(source, { time });
  }

  /** The same, synchronously (main thread / Node only). */
  processSync(source, { time } = {}) {
    if (!this.#tracker) throw new Error('tracker: used after close()');
    const t = frameTime(source, time);
    let width;
    let height;
    let data;
    if (isRgba(source)) {
      ({ width, height } = source);
      data = checkRgba(source);
    } else {
      if (typeof OffscreenCanvas === 'undefined' && typeof document === 'undefined') throw new TypeError('process: in Node pass ImageData-like {width, height, data} (RGBA bytes)');
      const [w, h] = sourceSize(source);
      if (!(w > 0 && h > 0)) throw new TypeError('process: the source has no pixels yet (a video before its first frame?)');
      ({ width, height } = scaledSize(w, h, this.#opts.maxSide));
      data = pixelsOf(source, width, height, this.#canvas);
    }
    const t0 = performance.now();
    const hands = handsFromTracker(this.#tracker.processRgba(width, height, data));
    const ms = performance.now() - t0;
    const runs = this.#tracker.lastRuns();
    return { time: t, width, height, hands, ms, runs: [runs[0], runs[1]] };
  }

  async reset() {
    this.#tracker?.reset();
  }

  close() {
    this.#tracker?.free();
    this.#tracker = null;
  }
}

class WorkerTracker {
  #rpc;
  #opts;
  constructor(worker, opts) {
    this.#rpc = new WorkerClient(worker, {
      failure: (message) => new Error(`the tracker worker failed: ${message || 'its script (worker.js, next to index.js) could not be loaded or run'}`),
      afterClose: () => new Error('tracker: used after close()'),
    });
    this.#opts = opts;
  }
  get inWorker() { return true; }
  get options() { return this.#opts; }
  /** Frames sent and not answered yet. */
  get pending() { return this.#rpc.pending; }

  call(msg, transfer = []) {
    return this.#rpc.call(msg, transfer);
  }

  async process(source, { time } = {}) {
    const t = frameTime(source, time);
    if (isRgba(source)) {
      const data = new Uint8Array(checkRgba(source)); // a copy: the caller's buffer stays usable
      return this.call({ type: 'frame', time: t, width: source.width, height: source.height, data }, [data.buffer]);
    }
    const [w, h] = sourceSize(source);
    if (!(w > 0 && h > 0)) throw new TypeError('process: the source has no pixels yet (a video before its first frame?)');
    const { width, height } = scaledSize(w, h, this.#opts.maxSide);
    const opts = width === w && height === h ? {} : { resizeWidth: width, resizeHeight: height, resizeQuality: 'medium' };
    const bitmap = await createImageBitmap(source, opts);
    return this.call({ type: 'frame', time: t, bitmap }, [bitmap]);
  }

  reset() {
    return this.call({ type: 'reset' });
  }

  close() {
    this.#rpc.close(new Error('tracker: closed'));
  }
}

/**
 * The per-frame hand estimator Ψ (MediaPipe's palm + landmark models in wasm). `model`: "full"
 * (default) or "lite"; `mirrored`: the frames are a selfie view; `maxHands` (2); `staticMode`:
 * detect palms on every frame (photos); `maxSide`: frames are scaled down to this longest side
 * (1280); `worker`: run in a module worker (default in browsers; Node has none); `models`:
 * {palm, landmark} sources instead of the package's. Resolves once the models are loaded.
 */
export async function createTracker(options = {}) {
  needsFull('createTracker');
  const opts = trackerOptions(options);
  const useWorker = (options.worker ?? true) && !isNode && typeof Worker !== 'undefined' && typeof OffscreenCanvas !== 'undefined';
  const palmSrc = options.models?.palm ?? modelUrl(`palm_detection_${opts.model}`);
  const landmarkSrc = options.models?.landmark ?? modelUrl(`hand_landmark_${opts.model}`);
  if (!useWorker) {
    const [palm, landmark] = await Promise.all([loadBytes(palmSrc, 'palm model'), loadBytes(landmarkSrc, 'landmark model')]);
    return new Tracker(new wasm.HandTracker(palm, landmark, opts.staticMode, opts.mirrored, opts.maxHands, opts.redetectEvery), opts);
  }
  // URLs go to the worker (it fetches the models itself); bytes and Responses are read here
  const asMessage = async (src, what) => (src instanceof URL || typeof src === 'string' ? toUrl(src).href : loadBytes(src, what));
  const base = { type: 'init', palm: await asMessage(palmSrc, 'palm model'), landmark: await asMessage(landmarkSrc, 'landmark model'), options: opts };
  const worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module', name: 'fourier-hand-flow tracker' });
  const tracker = new WorkerTracker(worker, opts);
  try {
    try {
      await tracker.call({ ...base, module: wasmModule });
    } catch (e) {
      // a browser that cannot post a WebAssembly.Module compiles the build itself
      if (!(e instanceof DOMException) || !wasmSource) throw e;
      await tracker.call({ ...base, wasm: wasmSource });
    }
  } catch (e) {
    tracker.close();
    throw e;
  }
  return tracker;
}

// ---------------------------------------------------------------------------------------------
// streams

/**
 * A live stream: push() each frame as it arrives; it keeps the last `window` seconds, refits
 * them, and samples `lead` seconds past the newest frame (the flow's Fourier extrapolation) to
 * hide the pipeline's latency. `method`: "lpf" or "learned" (the joint flow network refines
 * every full-length window; windows are 48 frames, so at least 1.6 s of window at 30 fps).
 */
export async function createStream({ window: span = 2, lead = 1 / 30, method = 'lpf', fps, models } = {}) {
  ready('createStream');
  if (method !== 'lpf' && method !== 'learned' && method !== 'full') throw new TypeError(`createStream: method must be "lpf", "learned" or "full", got ${JSON.stringify(method)}`);
  if (!(Number.isFinite(span) && span > 0)) throw new RangeError(`createStream: window must be a positive number of seconds, got ${span}`);
  if (method !== 'lpf') await loadFlowModels({ ...models, shape: method === 'full' });
  return new HandStream({ span, lead, method, fps });
}

function checkLead(lead) {
  if (!(Number.isFinite(lead) && lead >= 0 && lead <= MAX_LEAD)) throw new RangeError(`lead must be in [0, ${MAX_LEAD}] s (the flow extrapolates at most ${MAX_LEAD} s), got ${lead}`);
  return lead;
}

export class HandStream {
  #frames = [];
  #flow = null;
  #opts;
  #lead;
  /** Milliseconds the last refit took. */
  fitMs = 0;
  /** Why the last refit made no flow (e.g. a hand seen in one frame only), else null. */
  fitError = null;

  /** @internal use createStream(). */
  constructor({ span, lead, method, fps }) {
    this.#opts = { span, method, fps };
    this.#lead = checkLead(lead);
  }

  get lead() { return this.#lead; }
  set lead(v) { this.#lead = checkLead(v); }
  get window() { return this.#opts.span; }
  get method() { return this.#opts.method; }
  /** The current flow (null until two frames with a hand), replaced by every push. */
  get flow() { return this.#flow; }
  /** The frames in the window. */
  get frames() { return this.#frames.slice(); }
  get lastFrameTime() { return this.#frames.length ? this.#frames[this.#frames.length - 1].time : null; }

  /** Adds a frame {time, hands} (times must increase) and refits the window. Returns the flow or null. */
  push(frame) {
    if (!frame || !Number.isFinite(frame.time)) throw new TypeError('push: a frame needs a finite time (seconds)');
    const last = this.lastFrameTime;
    if (last !== null && !(frame.time > last)) throw new RangeError(`push: frame times must increase (${frame.time} after ${last})`);
    if (!Array.isArray(frame.hands)) throw new TypeError('push: a frame needs hands: [...]');
    this.#frames.push({ time: frame.time, hands: frame.hands.map((h, k) => checkHand(h, `push: hand ${k}`)) });
    while (this.#frames.length > 2 && frame.time - this.#frames[0].time > this.#opts.span) this.#frames.shift();
    return this.refit();
  }

  /** Refits the window now (push() does it). */
  refit() {
    const t0 = performance.now();
    const old = this.#flow;
    try {
      this.#flow = this.#frames.some((f) => f.hands.length) && this.#frames.length >= 2 ? fitNow(this.#frames, { method: this.#opts.method, fps: this.#opts.fps }, 'stream') : null;
      this.fitError = null;
    } catch (e) {
      this.#flow = null;
      this.fitError = e.message;
    }
    old?.free();
    this.fitMs = performance.now() - t0;
    return this.#flow;
  }

  /** The time the stream shows at `now`: min(now, newest frame + lead); newest + lead without `now`. */
  evalTime(now) {
    const last = this.lastFrameTime;
    if (last === null) return null;
    return now === undefined ? last + this.#lead : Math.min(now, last + this.#lead);
  }

  /** The hands at evalTime(now): {time, hands: [{track, handedness, joints}]}. */
  sample(now) {
    const t = this.evalTime(now);
    return { time: t, hands: this.#flow && t !== null ? this.#flow.sample(t) : [] };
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

  /** Forgets every frame. */
  reset() {
    this.#frames = [];
    this.#flow?.free();
    this.#flow = null;
  }

  free() {
    this.reset();
  }
}
