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

/**
 * Where the package's files come from (init's `assetsBase` and `cache`): `base` null = next to this
 * module (literal URLs, which bundlers see and copy); else a URL (or Node path) of a directory laid
 * out as the package is (wasm/, models/, worker.js). `cache`: the Cache API cache name the models
 * are kept in, or null.
 */
const assets = { base: null, cache: null };

/** A file of the package: under assetsBase when init was given one, else the literal URL next to this module. */
export function assetUrl(rel, literal) {
  return assets.base ? new URL(rel, assets.base) : literal();
}

/** The worker script's URL under assetsBase, or null (the caller keeps its literal new URL('./worker.js', import.meta.url)). */
export function workerAssetUrl() {
  return assets.base ? new URL('worker.js', assets.base) : null;
}

/** The two builds: glue module and wasm file (literal URLs, so that bundlers see and copy them). */
const BUILDS = {
  simd: { glue: () => import('./wasm/simd/fourier_hand_flow.js'), url: () => assetUrl('wasm/simd/fourier_hand_flow_bg.wasm', () => new URL('./wasm/simd/fourier_hand_flow_bg.wasm', import.meta.url)) },
  core: { glue: () => import('./wasm/core/fourier_hand_flow.js'), url: () => assetUrl('wasm/core/fourier_hand_flow_bg.wasm', () => new URL('./wasm/core/fourier_hand_flow_bg.wasm', import.meta.url)) },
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
  return assetUrl(`models/${name}.onnx`, u);
}

/** Whether init was asked to keep the models in the Cache API (then loadModelBytes goes through it). */
export const cachingModels = () => assets.cache !== null && typeof caches !== 'undefined';

/**
 * A model's bytes (loadBytes), through the Cache API when init({ cache }) asked for it and the
 * source is an http(s) URL: a cached response is used as it is (no request), else the response
 * is fetched and a copy put in the cache. Entries are keyed by URL: serve versioned URLs (e.g. an
 * assetsBase with the version in it) or delete the cache when the models change.
 */
export async function loadModelBytes(src, what, onProgress) {
  const url = src instanceof URL || typeof src === 'string' ? toUrl(src) : null;
  if (!url || !cachingModels() || (url.protocol !== 'http:' && url.protocol !== 'https:')) return loadBytes(src, what, onProgress);
  let cache;
  try {
    cache = await caches.open(assets.cache);
  } catch {
    return loadBytes(src, what, onProgress); // e.g. an opaque origin: no Cache API
  }
  const hit = await cache.match(url);
  if (hit) return loadBytes(hit, what, onProgress);
  const bytes = await loadBytes(url, what, onProgress);
  try {
    await cache.put(url, new Response(bytes, { headers: { 'Content-Type': 'application/octet-stream', 'Content-Length': String(bytes.length) } }));
  } catch {
    // quota or a private mode: the model still loads, it is only not kept
  }
  return bytes;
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

/**
 * Bytes of a model or wasm: bytes as given, else fetched (http, data, blob URLs; a Response) or
 * read (file URLs, paths). `onProgress(loaded, total)`, when given, is called as the bytes come:
 * first (0, total) once the size is known (the response's headers, the file's stat), then after
 * every chunk, the last call with loaded === total; total is 0 when the size is not known (no
 * Content-Length, or a Content-Encoding, whose length is not the body's), and the last call then
 * has (loaded, 0). Bytes passed in report (n, n) once. Without onProgress a body is read at once.
 */
export async function loadBytes(src, what, onProgress) {
  const done = (bytes) => {
    onProgress?.(bytes.length, bytes.length);
    return bytes;
  };
  if (src instanceof Uint8Array) return done(src);
  if (src instanceof ArrayBuffer) return done(new Uint8Array(src));
  if (ArrayBuffer.isView(src)) return done(new Uint8Array(src.buffer, src.byteOffset, src.byteLength));
  if (typeof Response !== 'undefined' && src instanceof Response) return readBody(src, what, 'the Response', onProgress);
  if (src == null) throw new TypeError(`${what}: no source`);
  const url = toUrl(src);
  if (url.protocol === 'file:') {
    try {
      return onProgress ? await readFileChunked(url, onProgress) : new Uint8Array(await nodeFs().promises.readFile(url));
    } catch (e) {
      throw new Error(`${what}: could not read ${url.href}: ${e.message}`);
    }
  }
  const res = await fetch(url);
  if (!res.ok) throw new Error(`${what}: could not load ${url.href}: HTTP ${res.status} ${res.statusText}`);
  return readBody(res, what, url.href, onProgress);
}

/** A response's body as bytes; with onProgress, streamed (res.body.getReader()) and counted. */
async function readBody(res, what, where, onProgress) {
  try {
    if (!onProgress) return new Uint8Array(await res.arrayBuffer());
    const total = bodyLength(res);
    onProgress(0, total);
    let bytes;
    if (!res.body) {
      bytes = new Uint8Array(await res.arrayBuffer());
    } else {
      const reader = res.body.getReader();
      const chunks = [];
      let loaded = 0;
      for (;;) {
        const { done, value } = await reader.read();
        if (done) break;
        chunks.push(value);
        loaded += value.length;
        // past its Content-Length (a server's mistake): the size is not known after all
        if (total === 0 || loaded > total) onProgress(loaded, 0);
        else if (loaded < total) onProgress(loaded, total);
      }
      bytes = chunks.length === 1 ? chunks[0] : new Uint8Array(loaded);
      if (chunks.length !== 1) {
        let at = 0;
        for (const c of chunks) {
          bytes.set(c, at);
          at += c.length;
        }
      }
    }
    onProgress(bytes.length, bytes.length === total ? total : 0);
    return bytes;
  } catch (e) {
    throw new Error(`${what}: could not load ${where}: ${e?.message ?? e}`, { cause: e });
  }
}

/** A file read in 1 MiB chunks, reporting progress (Node). */
async function readFileChunked(url, onProgress) {
  const handle = await nodeFs().promises.open(url, 'r');
  try {
    const { size } = await handle.stat();
    const bytes = new Uint8Array(size);
    onProgress(0, size);
    let loaded = 0;
    while (loaded < size) {
      const { bytesRead } = await handle.read(bytes, loaded, Math.min(1 << 20, size - loaded), loaded);
      if (bytesRead === 0) throw new Error(`the file ended at ${loaded} of ${size} bytes`);
      loaded += bytesRead;
      if (loaded < size) onProgress(loaded, size);
    }
    onProgress(size, size);
    return bytes;
  } finally {
    await handle.close();
  }
}

/**
 * The public onProgress over downloads made at once: one loadBytes onProgress per part (all
 * undefined when `onProgress` is not given; a TypeError naming `caller` when it is not a function).
 * `onProgress({loaded, total, fraction, what})` counts the bytes of every part together: total is
 * the sum of the parts' sizes, or 0 when any is not known (fraction is then null); calls start once
 * every part has said its size (or that it has none), so total does not grow as parts start;
 * `what` names the part whose bytes just came (the first calls name, once each, the parts that
 * reported before the last part said its size). The last call (every part done) has loaded ===
 * total when the sizes are known.
 */
export function progressParts(onProgress, whats, caller) {
  if (onProgress == null) return whats.map(() => undefined);
  if (typeof onProgress !== 'function') throw new TypeError(`${caller}: onProgress must be a function, got ${onProgress === null ? 'null' : typeof onProgress}`);
  const loaded = whats.map(() => 0);
  const totals = whats.map(() => null); // null: not started
  let open = false;
  return whats.map((what, i) => (l, t) => {
    loaded[i] = l;
    totals[i] = t;
    if (totals.includes(null)) return;
    const total = totals.every((x) => x > 0) ? totals.reduce((a, b) => a + b, 0) : 0;
    const sum = loaded.reduce((a, b) => a + b, 0);
    const call = (w) => onProgress({ loaded: sum, total, fraction: total > 0 ? Math.min(1, sum / total) : null, what: w });
    // The parts that reported before the last one said its size (a small file read whole, bytes
    // given) are named once as the calls start, so that every part is named at least once.
    if (!open) for (const [j, w] of whats.entries()) if (j !== i) call(w);
    open = true;
    call(what);
  });
}

/** Loads a model shipped in the package (`modelUrl(name)`) as bytes. */
export function loadModel(name) {
  return loadBytes(modelUrl(name), `model ${name}`);
}

/** The Cache API cache init({ cache: true }) keeps the models in. */
export const DEFAULT_CACHE = 'fourier-hand-flow-models';

/** assetsBase as a directory URL (a trailing slash added, so that relative files resolve inside it). */
function baseUrl(src) {
  if (!(src instanceof URL || typeof src === 'string') || String(src) === '') throw new TypeError(`init: assetsBase must be a URL or a path, got ${src === null ? 'null' : typeof src}`);
  const u = new URL(toUrl(src).href);
  if (!u.pathname.endsWith('/')) u.pathname += '/';
  return u;
}

let initPromise = null;
let initInfo = null;
export let wasmModule = null; // the compiled WebAssembly.Module (sent to workers)
export let wasmSource = null; // where it came from (a URL string), for workers that cannot take the module

/** The size a response's body will have, or 0 when not known (a compressed body's Content-Length is not it). */
function bodyLength(res) {
  const encoding = res.headers.get('Content-Encoding');
  const length = Number(res.headers.get('Content-Length') ?? NaN);
  return (!encoding || encoding === 'identity') && Number.isSafeInteger(length) && length > 0 ? length : 0;
}

/** A wasm response whose body counts its bytes (onProgress(loaded, total)) on its way to compileStreaming. */
function countedWasm(res, onProgress) {
  const total = bodyLength(res);
  let loaded = 0;
  onProgress(0, total);
  const counter = new TransformStream({
    transform(chunk, out) {
      loaded += chunk.byteLength;
      onProgress(loaded, total > 0 && loaded <= total ? total : 0);
      out.enqueue(chunk);
    },
    flush() {
      onProgress(loaded, loaded);
    },
  });
  return new Response(res.body.pipeThrough(counter), { headers: { 'Content-Type': 'application/wasm' } });
}

async function compile(src, what, onProgress) {
  if (src instanceof WebAssembly.Module) return src;
  const viaFetch = !(src instanceof Uint8Array || src instanceof ArrayBuffer || ArrayBuffer.isView(src)) && !(typeof Response !== 'undefined' && src instanceof Response);
  if (viaFetch) {
    const url = toUrl(src);
    if (url.protocol !== 'file:' && typeof WebAssembly.compileStreaming === 'function') {
      const res = await fetch(url);
      if (!res.ok) throw new Error(`${what}: could not load ${url.href}: HTTP ${res.status} ${res.statusText}`);
      // compiled while it downloads; with onProgress the body is counted on its way to the compiler
      if (onProgress && res.body) {
        try {
          return await WebAssembly.compileStreaming(countedWasm(res, onProgress));
        } catch {
          return WebAssembly.compile(await loadBytes(src, what, onProgress)); // e.g. no streaming compile of a stream here
        }
      }
      try {
        return await WebAssembly.compileStreaming(res.clone()); // needs Content-Type: application/wasm
      } catch {
        return WebAssembly.compile(await res.arrayBuffer());
      }
    }
  }
  return WebAssembly.compile(await loadBytes(src, what, onProgress));
}

/**
 * Loads and instantiates the wasm core once (later calls return the same promise). `simd`: true
 * (the SIMD build, everything) or false (the core build: no Ψ, no learned networks) forces a
 * build; undefined detects SIMD (wasm-feature-detect). `wasm`: where the build is (URL, path,
 * bytes, Response or WebAssembly.Module), or `{simd, core}` for both; default the package's files.
 * `onProgress({loaded, total, fraction, what})`: called as the wasm file downloads (see
 * progressParts; total 0 without a Content-Length; not called for a WebAssembly.Module); over
 * http(s) it is still compiled while it streams (the body is counted on its way to compileStreaming). Only the call that starts the load
 * reports progress: a later one gets the same promise. `assetsBase`: a URL (or Node path) of a
 * directory laid out as the package (wasm/, models/, worker.js) every file is loaded from instead
 * of the package's own (a CDN or a versioned static path); `cache`: true (or a cache name) keeps the
 * models in the Cache API (browsers and workers; see loadModelBytes).
 */
export function init({ wasm: source, simd, onProgress, assetsBase, cache } = {}) {
  let base;
  let cacheName;
  try {
    progressParts(onProgress, [], 'init'); // checks it
    base = assetsBase == null ? null : baseUrl(assetsBase);
    cacheName = cache === undefined || cache === false ? null : cache === true ? DEFAULT_CACHE : cache;
    if (cacheName !== null && (typeof cacheName !== 'string' || !cacheName)) throw new TypeError(`init: cache must be true, false or a cache name, got ${JSON.stringify(cache)}`);
  } catch (e) {
    return Promise.reject(e);
  }
  if (initPromise) {
    if (simd !== undefined && initInfo && initInfo.simd !== !!simd) {
      return Promise.reject(new Error(`fourier-hand-flow is already initialised with simd ${initInfo.simd}; init({ simd: ${simd} }) needs a fresh page or process`));
    }
    if (assetsBase !== undefined && (base?.href ?? null) !== (assets.base?.href ?? null)) {
      return Promise.reject(new Error(`fourier-hand-flow is already initialised with assetsBase ${assets.base?.href ?? '(the package itself)'}; another needs a fresh page or process`));
    }
    return initPromise;
  }
  assets.base = base;
  assets.cache = cacheName;
  initPromise = (async () => {
    const supported = await detectSimd();
    const useSimd = simd === undefined ? supported : !!simd;
    const flavour = useSimd ? 'simd' : 'core';
    let src = source;
    if (src && typeof src === 'object' && !(src instanceof URL) && !(src instanceof WebAssembly.Module) && !ArrayBuffer.isView(src) && !(src instanceof ArrayBuffer) && !(typeof Response !== 'undefined' && src instanceof Response)) {
      src = src[flavour];
    }
    src ??= BUILDS[flavour].url();
    const [glue, module] = await Promise.all([BUILDS[flavour].glue(), compile(src, `wasm (${flavour} build)`, progressParts(onProgress, [`wasm (${flavour} build)`], 'init')[0])]);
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
    assets.base = null;
    assets.cache = null;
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
