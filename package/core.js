// fourier-hand-flow: the wasm core and the package's files. init() loads one of the two builds
// (wasm-feature-detect picks SIMD or not) and keeps the bindings in `wasm` for the other modules;
// models and wasm load from URLs relative to this file (fetch in browsers, the file system in
// Node) or from bytes the caller passes. ready() / needsFull() are the other modules' guards.
import { simd as detectSimd } from 'wasm-feature-detect';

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

export const isNode = typeof process !== 'undefined' && !!process.versions?.node && typeof window === 'undefined';

function nodeFs() {
  const fs = globalThis.process?.getBuiltinModule?.('node:fs');
  if (!fs) throw new Error('reading files needs Node ≥ 20.16 (process.getBuiltinModule)');
  return fs;
}

/** A URL from a URL, an absolute URL string, or (Node) a file path. */
export function toUrl(src) {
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
export async function loadBytes(src, what) {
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

let initPromise = null;
let initInfo = null;
export let wasmModule = null; // the compiled WebAssembly.Module (sent to workers)
export let wasmSource = null; // where it came from (a URL string), for workers that cannot take the module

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

export function ready(what) {
  if (!initInfo) throw new Error(`${what}: call (and await) init() first`);
}

/** Ψ and the learned networks are in the SIMD build only. */
export function needsFull(what) {
  ready(what);
  if (initInfo.tracker) return;
  const why = initInfo.simdSupported ? 'init({ simd: false }) loaded the core build' : 'this engine has no WebAssembly SIMD, so init() loaded the core build';
  throw new Error(`${what} needs the SIMD build of fourier-hand-flow (Ψ and the learned networks run in tract, whose dependencies carry SIMD code): ${why}, which fits LPF flows, samples them and converts MediaPipe results`);
}
