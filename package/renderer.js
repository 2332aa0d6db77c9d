// fourier-hand-flow: createRenderer() — the wasm WebGL2 renderer (crate/src/web/gl.rs: the hand
// meshes on the GPU, skinned and shape-flowed in the vertex shader) over a HandFlow, at absolute
// times. In both wasm builds (the renderer needs no SIMD).
import { ready, wasm } from './core.js';
import { HandFlow } from './handflow.js';

let softwareGl = null;

/**
 * Whether WebGL renders in software here (SwiftShader, llvmpipe: headless Chromium, machines
 * without a usable GPU): no context without a "major performance caveat", or a software renderer
 * named by WEBGL_debug_renderer_info. Asked once (a throwaway canvas: tens of ms in software, so a
 * page may ask early, while its downloads run), then cached; createRenderer's antialias default.
 * Needs no init().
 */
export function isSoftwareGl() {
  if (softwareGl !== null) return softwareGl;
  const gl = document.createElement('canvas').getContext('webgl2', { failIfMajorPerformanceCaveat: true });
  if (!gl) return (softwareGl = true);
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = info ? `${gl.getParameter(info.UNMASKED_VENDOR_WEBGL)} ${gl.getParameter(info.UNMASKED_RENDERER_WEBGL)}` : '';
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return (softwareGl = /swiftshader|llvmpipe|softpipe|software/i.test(name));
}

function finiteTime(t, what) {
  if (typeof t !== 'number' || !Number.isFinite(t)) throw new TypeError(`${what}: t must be a finite number of seconds, got ${t}`);
  return t;
}

/**
 * Draws a HandFlow on a canvas with WebGL2 at absolute times (the frames' clock, as HandFlow's
 * own methods): `draw(t)` shows the flow at t, i.e. the wasm flow at t − timeOffset. Made by
 * createRenderer().
 */
export class HandRenderer {
  #inner;
  #canvas;
  #context;
  #offset = 0;
  #shown = false;
  /** A time (the wasm flow's clock) at which no flow the wasm renderer holds has a hand: to clear. */
  #idle = 0;
  #tracks = [];
  #showJoints = true;
  #antialias;

  /** @internal Use createRenderer(). */
  constructor(inner, canvas, context, antialias) {
    if (!(inner instanceof wasm.Renderer)) throw new TypeError('HandRenderer: use createRenderer()');
    this.#inner = inner;
    this.#canvas = canvas;
    this.#context = context;
    this.#antialias = antialias;
  }

  #live(what) {
    if (!this.#inner) throw new Error(`HandRenderer.${what}: used after free()`);
    return this.#inner;
  }

  /** The canvas drawn on. */
  get canvas() { return this.#canvas; }
  /** Its WebGL2 context (e.g. for readPixels right after draw()). */
  get context() { return this.#context; }
  /** Whether the context was made multisampled (options.antialias). */
  get antialias() { return this.#antialias; }
  /** Whether a flow is shown (setFlow(flow) rather than null). */
  get hasFlow() { return this.#shown; }
  /** The shown flow's timeOffset (0 without one): draw(t) draws its wasm flow at t − timeOffset. */
  get timeOffset() { return this.#shown ? this.#offset : 0; }

  /**
   * Shows `flow` (a HandFlow of this package), or nothing (null). The wasm renderer keeps a copy
   * of the flow (and its timeOffset is kept here), so the caller may free() the HandFlow right
   * after, or keep using it. A flow the renderer refuses (a shape flow that does not fit the
   * template) throws, and the flow shown before stays.
   */
  setFlow(flow) {
    const inner = this.#live('setFlow');
    if (flow === null) {
      this.#shown = false;
      return;
    }
    if (!(flow instanceof HandFlow)) throw new TypeError(`HandRenderer.setFlow: expected a HandFlow (from fit() or HandFlow.fromJSON()) or null, got ${flow === undefined ? 'undefined' : Object.prototype.toString.call(flow)}`);
    const raw = flow.raw; // throws "used after free()" for a freed flow
    const idle = raw.startTime - 1000; // before the flow and its extrapolation (≤ MAX_LEAD)
    inner.setFlow(raw);
    this.#offset = flow.timeOffset;
    this.#idle = idle;
    this.#tracks = flow.tracks.map((t) => t.handedness);
    this.#shown = true;
  }

  /**
   * Draws the hands present at absolute time t (clearing the canvas first); returns how many were
   * drawn: 0 without a flow, or at a t outside the flow (before its start, or past its end + its
   * extrapolation), which only clears.
   */
  draw(t) {
    const inner = this.#live('draw');
    finiteTime(t, 'HandRenderer.draw');
    return inner.draw(this.#shown ? t - this.#offset : this.#idle);
  }

  /** Orbit camera around the hands' centre: yaw, pitch (radians; pitch clamped to ±1.5), distance (metres, 0.05..5). Leaves the camera overlay. */
  setView(yaw, pitch, distance) {
    const inner = this.#live('setView');
    for (const [name, v] of [['yaw', yaw], ['pitch', pitch], ['distance', distance]]) {
      if (typeof v !== 'number' || !Number.isFinite(v)) throw new TypeError(`HandRenderer.setView: ${name} must be a finite number, got ${v}`);
    }
    inner.setView(yaw, pitch, distance);
  }

  /**
   * Draws through the tracker's pinhole camera (horizontal field of view in degrees, 60 by
   * default; 1 < hfov < 179) on a transparent background, for overlaying the video the frames came
   * from; setView() returns to the orbit camera.
   */
  setCameraOverlay(hfovDeg = 60) {
    const inner = this.#live('setCameraOverlay');
    if (typeof hfovDeg !== 'number' || !(hfovDeg > 1 && hfovDeg < 179)) throw new RangeError(`HandRenderer.setCameraOverlay: hfovDeg must be a number of degrees in (1, 179), got ${hfovDeg}`);
    inner.setCameraOverlay(hfovDeg);
  }

  /** Joints and bones drawn over the mesh (true by default). */
  get showJoints() { return this.#showJoints; }
  set showJoints(on) {
    this.#live('showJoints').showJoints = !!on;
    this.#showJoints = !!on;
  }

  /**
   * Replaces the albedo texture: `rgba` (Uint8Array, Uint8ClampedArray, ImageData.data) holds
   * 4 × width × height bytes, rows top first; UV (u, v) shows pixel (u·width, v·height) from the
   * top-left (glTF UVs). Throws on a zero size, a side over maxTextureSize or a wrong byte count,
   * keeping the current texture. Shown once setTextureEnabled(true).
   */
  setTexture(width, height, rgba) {
    const inner = this.#live('setTexture');
    if (!Number.isInteger(width) || !Number.isInteger(height) || width < 1 || height < 1) throw new RangeError(`HandRenderer.setTexture: width and height must be positive integers, got ${width} × ${height}`);
    if (!(rgba instanceof Uint8Array || rgba instanceof Uint8ClampedArray)) throw new TypeError('HandRenderer.setTexture: rgba must be a Uint8Array or Uint8ClampedArray (e.g. ImageData.data)');
    if (rgba.length !== 4 * width * height) throw new RangeError(`HandRenderer.setTexture: ${width} × ${height} RGBA needs ${4 * width * height} bytes, got ${rgba.length}`);
    try {
      inner.setTexture(width, height, rgba instanceof Uint8Array ? rgba : new Uint8Array(rgba.buffer, rgba.byteOffset, rgba.byteLength));
    } catch (e) {
      throw new Error(`HandRenderer.setTexture: ${e?.message ?? e}`, { cause: e });
    }
  }

  /** Albedo from the texture (once one is set) or the skin tone (the default); both hands. */
  setTextureEnabled(on) {
    this.#live('setTextureEnabled').setTextureEnabled(!!on);
  }

  get textureEnabled() { return this.#live('textureEnabled').textureEnabled; }

  /** [width, height] of the texture set by setTexture(), or null before. */
  get textureSize() {
    const s = this.#live('textureSize').textureSize();
    return s.length === 2 ? [s[0], s[1]] : null;
  }

  /** The GPU's MAX_TEXTURE_SIZE: the largest side setTexture() takes. */
  get maxTextureSize() { return this.#live('maxTextureSize').maxTextureSize; }

  /** The view-projection matrix of the current view and canvas size (16 floats, column-major): clip = M · (x, y, z, 1). */
  viewProjection() {
    return this.#live('viewProjection').viewProjection();
  }

  /**
   * The GPU path's vertex positions (3·V floats, world metres, read back by transform feedback)
   * of a track (index, or "left" / "right") at absolute time t; null when that hand is absent.
   */
  capturePositions(t, track = 0) {
    const inner = this.#live('capturePositions');
    finiteTime(t, 'HandRenderer.capturePositions');
    if (!this.#shown) return null;
    let i = track;
    if (track === 'left' || track === 'right') i = this.#tracks.indexOf(track);
    else if (typeof track !== 'number') throw new TypeError(`HandRenderer.capturePositions: track must be an index or "left" / "right", got ${JSON.stringify(track)}`);
    if (!Number.isInteger(i) || i < 0 || i >= this.#tracks.length) return null;
    const out = inner.capturePositions(t - this.#offset, i);
    return out.length ? out : null;
  }

  /** Frees the wasm renderer (its GL objects go with the context); unusable afterwards. The canvas and its context stay. */
  free() {
    this.#inner?.free();
    this.#inner = null;
    this.#shown = false;
  }

  /** `using x = …` frees it at the end of the block (explicit resource management). */
  [Symbol.dispose]() {
    this.free();
  }
}

/**
 * A WebGL2 renderer of HandFlows on `canvas` (an HTMLCanvasElement); works with either wasm build
 * (needs init() only). The context is made here first, unless the canvas already has one (then
 * that one is used as it is): `antialias` (default: on, but off when WebGL renders in software —
 * SwiftShader, llvmpipe — where 4× MSAA more than doubles the time of a frame), plus any other
 * `contextAttributes` (e.g. preserveDrawingBuffer, powerPreference). `showJoints` (true): joints
 * and bones over the mesh. Throws an Error when the canvas gives no WebGL2 context.
 */
export function createRenderer(canvas, options = {}) {
  ready('createRenderer');
  if (typeof HTMLCanvasElement === 'undefined' || !(canvas instanceof HTMLCanvasElement)) {
    throw new TypeError(`createRenderer: expected an HTMLCanvasElement, got ${canvas === null ? 'null' : typeof canvas === 'object' ? Object.prototype.toString.call(canvas) : typeof canvas}`);
  }
  if (options === null || typeof options !== 'object') throw new TypeError('createRenderer: options must be an object');
  const { antialias, contextAttributes = {}, showJoints = true } = options;
  if (antialias !== undefined && typeof antialias !== 'boolean') throw new TypeError(`createRenderer: antialias must be a boolean, got ${antialias}`);
  if (contextAttributes === null || typeof contextAttributes !== 'object') throw new TypeError('createRenderer: contextAttributes must be an object (WebGLContextAttributes)');
  const aa = antialias ?? !isSoftwareGl();
  const context = canvas.getContext('webgl2', { ...contextAttributes, antialias: aa });
  if (!context) throw new Error('createRenderer: the canvas gives no WebGL2 context (WebGL2 is unavailable, or the canvas already has a 2d or WebGL1 context)');
  let inner;
  try {
    inner = new wasm.Renderer(canvas);
  } catch (e) {
    throw new Error(`createRenderer: ${e?.message ?? e}`, { cause: e });
  }
  const renderer = new HandRenderer(inner, canvas, context, context.getContextAttributes()?.antialias ?? aa);
  renderer.showJoints = showJoints;
  return renderer;
}
