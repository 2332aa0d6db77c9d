// Type declarations of fourier-hand-flow's high-level API (index.js). The low-level wasm-bindgen
// API of the loaded build is `wasm` (declared in wasm/simd/fourier_hand_flow.d.ts; the core build
// has the same minus HandTracker, JointFlow, ShapeFlow, ModelBench and placeJoints).
import type * as WasmApi from './wasm/simd/fourier_hand_flow.js';

/** The wasm-bindgen API of the build init() loaded; null before init(). */
export let wasm: typeof WasmApi | null;

/** Joints per hand (MediaPipe order: 0 wrist; 1–4 thumb; 5–8 index; 9–12 middle; 13–16 ring; 17–20 pinky). */
export const JOINT_COUNT: 21;
/** Bones of the skeleton (bone b ends at joint b + 1). */
export const BONE_COUNT: 20;
/** How far past its newest frame a flow can be sampled, seconds. */
export const MAX_LEAD: 0.25;
/** The Cache API cache `init({ cache: true })` keeps the models in. */
export const DEFAULT_CACHE: 'fourier-hand-flow-models';
/**
 * The 25 WebXR Hand Input joint names (`XRHandJoint`), in the spec's order: the order of the poses
 * and radii {@link HandFlow.fillJointPoses} writes (frozen).
 * @example const i = XR_JOINT_NAMES.indexOf('index-finger-tip'); // 9: poses[16 * i + 12 .. 16 * i + 14] is its position
 */
export const XR_JOINT_NAMES: readonly [
  'wrist',
  'thumb-metacarpal', 'thumb-phalanx-proximal', 'thumb-phalanx-distal', 'thumb-tip',
  'index-finger-metacarpal', 'index-finger-phalanx-proximal', 'index-finger-phalanx-intermediate', 'index-finger-phalanx-distal', 'index-finger-tip',
  'middle-finger-metacarpal', 'middle-finger-phalanx-proximal', 'middle-finger-phalanx-intermediate', 'middle-finger-phalanx-distal', 'middle-finger-tip',
  'ring-finger-metacarpal', 'ring-finger-phalanx-proximal', 'ring-finger-phalanx-intermediate', 'ring-finger-phalanx-distal', 'ring-finger-tip',
  'pinky-finger-metacarpal', 'pinky-finger-phalanx-proximal', 'pinky-finger-phalanx-intermediate', 'pinky-finger-phalanx-distal', 'pinky-finger-tip',
];
/** A WebXR Hand Input joint name. */
export type XRJointName = (typeof XR_JOINT_NAMES)[number];

/** A hand's side. */
export type Handedness = 'left' | 'right';
/** A point [x, y, z]: metres in the camera frame (x right, y down, z forward) for joints. */
export type Vec3 = [number, number, number];
/** A wasm build: URL, path (Node), bytes, a Response or a compiled module. */
export type WasmSource = URL | string | BufferSource | Response | WebAssembly.Module;
/** A model file: URL, path (Node) or bytes. */
export type ModelSource = URL | string | BufferSource | Response;

/** A download's progress: the bytes of every file the call loads, together. */
export interface Progress {
  /** Bytes received so far (all files). */
  loaded: number;
  /** Bytes in all (the sum of the Content-Lengths / file sizes); 0 when a size is not known. */
  total: number;
  /** loaded / total, or null when total is not known. */
  fraction: number | null;
  /** Which file these bytes came from (e.g. "palm model", "wasm (simd build)"). */
  what: string;
}

/**
 * Called as files download (streamed: res.body.getReader(); in Node files are read in chunks);
 * calls start once every file's size is known (or known to be unknown), and the last one has
 * loaded === total when the sizes are known. Bytes passed in count as loaded at once.
 */
export type ProgressCallback = (progress: Progress) => void;

/** init()'s options. */
export interface InitOptions {
  /**
   * Force the SIMD build (true: everything) or the non-SIMD core build (false: LPF fits, sampling,
   * meshes, bone matrices, streams; no tracker, no learned networks); default: detected
   * (wasm-feature-detect).
   */
  simd?: boolean;
  /** Where the build is, or both builds; default: the package's own wasm/ files. */
  wasm?: WasmSource | { simd?: WasmSource; core?: WasmSource };
  /**
   * Progress of the wasm file's download (not called for a WebAssembly.Module); over http(s) it is
   * still compiled while it streams. Only the call that starts the load reports.
   */
  onProgress?: ProgressCallback;
  /**
   * A URL (or Node path) of a directory laid out as the package (wasm/, models/, worker.js): every
   * file the package loads (the wasm, the models, the worker script) comes from there instead of
   * from next to the package's modules (a CDN, a versioned static path). Set by the first init().
   */
  assetsBase?: string | URL;
  /**
   * Keep the models in the Cache API (true: the cache `"fourier-hand-flow-models"`, or a cache name):
   * a later load reads them from there without a request. Keyed by URL: version your URLs (or
   * delete the cache) when the models change. Browsers and workers; ignored where there is no Cache API.
   */
  cache?: boolean | string;
}

/** What init() loaded. */
export interface InitInfo {
  /** The SIMD build is running. */
  simd: boolean;
  /** The engine validates wasm SIMD (wasm-feature-detect). */
  simdSupported: boolean;
  /** Which build: "simd" (everything) or "core" (no SIMD, no Ψ, no learned networks). */
  build: 'simd' | 'core';
  /** createTracker() is available. */
  tracker: boolean;
  /** fit() methods "learned" and "full" are available. */
  learned: boolean;
  /** URL of the build, or "bytes". */
  wasm: string;
}

/**
 * Loads the wasm core once (the SIMD build, or the core build where wasm SIMD is missing); later
 * calls return the same promise. Every other call but fromMediaPipe and isSoftwareGl needs it.
 * @param options - the build, where its files are (wasm, assetsBase), the model cache, download progress
 * @returns what was loaded: the build, whether Ψ and the learned networks are in it, its URL
 * @throws rejects when the wasm cannot be fetched or compiled, on a bad option, or when a later call
 *   asks for another build or assetsBase than the first loaded
 * @example const info = await init({ onProgress: ({ fraction }) => (bar.value = fraction ?? 0) });
 */
export function init(options?: InitOptions): Promise<InitInfo>;

/** The models that ship in the package (models/). */
export type ModelName =
  | 'palm_detection_lite'
  | 'palm_detection_full'
  | 'hand_landmark_lite'
  | 'hand_landmark_full'
  | 'joint_flow'
  | 'shape_flow';

/**
 * The URL of a shipped model: next to the package's modules (a file: URL in Node), or under init's assetsBase.
 * @param name - one of ModelName
 * @returns its URL
 * @throws TypeError for a name the package does not ship
 * @example const url = modelUrl('hand_landmark_lite');
 */
export function modelUrl(name: ModelName): URL;
/**
 * The bytes of a shipped model (fetched, or read in Node).
 * @param name - one of ModelName
 * @returns the ONNX file's bytes
 * @throws TypeError for an unknown name; rejects when the file cannot be loaded (naming its URL)
 * @example const bytes = await loadModel('joint_flow');
 */
export function loadModel(name: ModelName): Promise<Uint8Array>;

/** One hand in one frame. */
export interface Hand {
  handedness: Handedness;
  /** Confidence in [0, 1] (weighs the fit); default 1. */
  score?: number;
  /** 21 joints, metres, camera frame; or 63 numbers. */
  joints: Vec3[] | Float32Array | number[];
  /** Confidence of the handedness label. */
  handednessScore?: number;
  /** 21 × [x px, y px, z] in the frame given to the tracker. */
  imageLandmarks?: Vec3[];
}

/** One frame: its time (seconds, any clock that increases) and the hands in it. */
export interface Frame {
  time?: number;
  hands: Hand[];
}

/** What the tracker returns per frame. */
export interface TrackedFrame extends Frame {
  time: number;
  hands: Array<Required<Pick<Hand, 'handedness' | 'score' | 'handednessScore' | 'imageLandmarks'>> & { joints: Vec3[] }>;
  /** Size of the frame Ψ saw (after scaling to maxSide). */
  width: number;
  height: number;
  /** Milliseconds Ψ took (in the worker when there is one). */
  ms: number;
  /** [palm model runs, landmark model runs] of this frame. */
  runs: [number, number];
}

/** Pixels Node (or any caller) can pass: RGBA rows, top first. */
export interface RgbaImage {
  width: number;
  height: number;
  data: Uint8Array | Uint8ClampedArray;
}

/** What a tracker takes: anything with pixels. */
export type FrameSource =
  | HTMLVideoElement
  | HTMLImageElement
  | HTMLCanvasElement
  | OffscreenCanvas
  | ImageBitmap
  | VideoFrame
  | ImageData
  | RgbaImage;

/** Pinhole intrinsics in pixels: focal lengths and principal point. */
export interface Intrinsics {
  fx: number;
  fy: number;
  cx: number;
  cy: number;
}

/** createTracker()'s options. */
export interface TrackerOptions {
  /** Ψ's model pair: "full" (default) or "lite" (faster). */
  model?: 'lite' | 'full';
  /** The frames are a mirrored (selfie) view: handedness is reported for the real hands either way. */
  mirrored?: boolean;
  /** 1..4 (2). */
  maxHands?: number;
  /** Detect palms on every frame (photos) instead of tracking. */
  staticMode?: boolean;
  /**
   * While a hand is tracked (and fewer than maxHands), look for more palms on every n-th frame only:
   * 1..30 (4; 1 is MediaPipe's every frame). The palm model costs 2–3 landmark runs, so with one hand
   * in view and maxHands 2 this roughly halves a tracking frame; a second hand appears ≤ n − 1 frames later.
   */
  redetectEvery?: number;
  /**
   * Back-off of that search: after each look that found no new hand the interval doubles, from redetectEvery up
   * to this many frames (1..120; default 4 × redetectEvery: 16, and 1, no back-off, with redetectEvery 1); a look
   * that adds a hand, or a tracked hand lost, starts it at redetectEvery again. A second hand then appears at most
   * redetectMax − 1 frames later (each tracker of a pool counts its own frames). Live, 16 against none: 0.27× the
   * palm runs and 1.12–1.13× the tracked frames (README, "Benchmarks").
   */
  redetectMax?: number;
  /**
   * In a worker, answer a frame on which that look is due from the landmark model alone and run the palm model
   * after the answer, the worker counted busy meanwhile (default true; without a worker the look stays in the
   * frame). A hand it finds is tracked from that worker's next frame on: one frame later than inline.
   */
  deferSearch?: boolean;
  /** Frames are scaled down to this longest side first (1280). */
  maxSide?: number;
  /**
   * The camera's horizontal field of view in degrees, in (1, 179) (60, a typical webcam's), principal
   * point at the centre: the metric joints (and their depth) are placed through it.
   */
  hfov?: number;
  /**
   * The camera's intrinsics instead of hfov: pixels of frames of `width × height` (the tracker scales
   * them to each frame's size). Calibrated intrinsics give true depth; the default 60° is a guess.
   */
  intrinsics?: Intrinsics & { width: number; height: number };
  /** Run Ψ in a module worker (default true in browsers; Node always runs on the calling thread). */
  worker?: boolean;
  /**
   * Ψ in a pool of this many module workers, 1..8 (1): frames alternate between them, so this many
   * run at once on as many cores, and results come back in the order the frames were given. Each
   * worker has its own models and wasm instance (memory × n) and is told the newest hands any worker
   * found before its frame, so a hand one found is tracked by all without another palm run. Without
   * workers (Node, `worker: false`) the trackers take turns on the calling thread (no parallelism).
   * Keep `workers` frames in flight to use them (Tracker.workers).
   */
  workers?: number;
  /** The model files instead of the package's. */
  models?: { palm?: ModelSource; landmark?: ModelSource };
  /**
   * Progress of the two models' download (both together). With a worker the models are then
   * downloaded on this thread and their bytes posted to it (without, the worker fetches them).
   */
  onProgress?: ProgressCallback;
}

/**
 * Ψ on frames. Bad input (a wrong-size buffer, a frame without pixels) rejects with an Error and the
 * tracker stays usable. A crash — a trap in the wasm (WebAssembly.RuntimeError, e.g. a Rust panic)
 * — leaves Ψ stopped mid-frame: that call and every later process() / reset() reject with an Error
 * "the tracker crashed (…) and cannot be used again: close it and create a new one" (in a worker the
 * frames are no longer sent); close() it and createTracker() again (a worker: a fresh wasm instance).
 */
/**
 * Predicted hands for a frame: 63 floats per hand (21 joints × x, y, z in metres, camera frame, MediaPipe
 * order; HandStream.predict), or hands of 21 [x, y, z]. At most 4 hands; null/undefined for none.
 */
export type Prediction = Float32Array | number[] | [number, number, number][][] | null;

export interface Tracker {
  /** Whether Ψ runs in a worker. */
  readonly inWorker: boolean;
  /** How many frames Ψ runs at once: TrackerOptions.workers (1 without a pool). */
  readonly workers: number;
  /** The options as checked (the camera is in intrinsics()). */
  readonly options: Required<Omit<TrackerOptions, 'worker' | 'models' | 'onProgress' | 'hfov' | 'intrinsics'>>;
  /** The size (px) Ψ sees a width × height frame at: scaled down (never up) to options.maxSide (e.g. to decode a photo at it once). */
  sizeFor(width: number, height: number): { width: number; height: number };
  /**
   * The intrinsics a `width × height` frame's joints are placed through (the tracker's hfov or intrinsics).
   * @throws RangeError when the size is not positive whole pixels
   * @example const camera = trackerCamera({ width: 640, height: 480, intrinsics: tracker.intrinsics(640, 480) });
   */
  intrinsics(width: number, height: number): Intrinsics;
  /**
   * null, or the Error every call now rejects with: the wasm trapped (a crash, see above) or, in a
   * worker, the worker failed. A crashed tracker is never usable again: close() it and create
   * another. (A closed tracker is not crashed: its calls reject with "used after close()".)
   */
  readonly crashed: Error | null;
  /**
   * Hands in one frame. `time` defaults to the VideoFrame's timestamp or performance.now() / 1000.
   * Frames are processed in order; await one before sending the next to keep latency low.
   * A VideoFrame (a MediaStreamTrackProcessor's, a decoder's) is cloned when process() is called and
   * the clone goes to the worker, which converts and scales it: the caller's frame is its own to
   * close as soon as process() has returned, and this thread does no pixel work for it (a video
   * element or canvas is copied into an ImageBitmap here first).
   * `predict`: where the hands will be in this frame (HandStream.predict(time)): each hand is looked
   * for there first — the ROI of its predicted joints, projected through the tracker's camera,
   * replaces the one from the last landmarks, and a hand lost in the last frame is looked for there
   * before the palm model runs. Experimental: with the LPF stream as the predictor it was measured worse than
   * the default (more lost tracks and palm runs, larger 2D error: README, `fhf roi-eval`), so nothing uses it by default.
   */
  process(source: FrameSource, options?: { time?: number; latest?: false; predict?: Prediction }): Promise<TrackedFrame>;
  /**
   * Live input, the newest frame wins: the frame is captured now; while one is in the worker one more
   * waits, and a newer `latest` frame takes its place — the replaced call resolves to null (dropped,
   * never run). Results stay at most a frame behind, whatever rate frames come in at.
   * @param source - a video, image, canvas, VideoFrame or {width, height, data} RGBA
   * @param options - `time`: the capture time in seconds (default: now, or a VideoFrame's timestamp)
   * @returns the tracked frame, or null when a newer frame replaced this one before it ran
   * @throws TypeError for a source without pixels; rejects after close() or a crash
   * @example video.requestVideoFrameCallback(async () => { const f = await tracker.process(video, { latest: true }); if (f) stream.push(f); });
   */
  process(source: FrameSource, options: { time?: number; latest: true; predict?: Prediction }): Promise<TrackedFrame | null>;
  /** Frames `latest` dropped (replaced while waiting) so far. */
  readonly dropped: number;
  /** Palm searches run after their frame's answer so far (deferSearch; 0 without a worker): not in a result's runs. */
  readonly searches: number;
  /** The same, synchronously: only a tracker without a worker (Node, or `worker: false`) has it. */
  processSync?(source: FrameSource, options?: { time?: number; predict?: Prediction }): TrackedFrame;
  /** Forget tracked hands (after a seek or a cut). */
  reset(): Promise<void>;
  /** Frees the models (terminates the worker). */
  close(): void;
  /** The same as close(): `using x = …` releases it at the end of the block. */
  [Symbol.dispose](): void;
}

/**
 * The hand estimator Ψ (MediaPipe's palm and landmark models in wasm): in a module worker in
 * browsers, on the calling thread in Node. Needs the SIMD build (InitInfo.tracker).
 * @param options - model pair, camera (hfov or intrinsics), tracking, worker, model sources, progress
 * @returns a Tracker once both models are loaded
 * @throws rejects with an Error on the core build, a TypeError or RangeError naming a bad option, an
 *   Error when a model cannot be loaded or is not a model
 * @example const tracker = await createTracker({ model: 'lite', hfov: 70 }); const frame = await tracker.process(video);
 */
export function createTracker(options?: TrackerOptions): Promise<Tracker>;

/** A MediaPipe landmark ({x, y, z} of @mediapipe/tasks-vision). */
export interface MediaPipeLandmark {
  x: number;
  y: number;
  z?: number;
  visibility?: number;
}
/** A handedness category of a MediaPipe result. */
export interface MediaPipeCategory {
  categoryName?: string;
  displayName?: string;
  label?: string;
  score?: number;
  index?: number;
}
/** @mediapipe/tasks-vision HandLandmarkerResult (or the legacy @mediapipe/hands Results). */
export interface MediaPipeHandResult {
  landmarks?: MediaPipeLandmark[][];
  worldLandmarks?: MediaPipeLandmark[][];
  handedness?: MediaPipeCategory[][];
  handednesses?: MediaPipeCategory[][];
  multiHandLandmarks?: MediaPipeLandmark[][];
  multiHandWorldLandmarks?: MediaPipeLandmark[][];
  multiHandedness?: MediaPipeCategory[];
}

/** fromMediaPipe()'s options. */
export interface FromMediaPipeOptions {
  /** Size in pixels of the image MediaPipe saw (required: the camera model needs the aspect). */
  width: number;
  height: number;
  /** The frame's time (seconds), copied to the result. */
  time?: number;
  /** The image was mirrored (selfie): keep MediaPipe's label as the handedness. */
  mirrored?: boolean;
  /** Horizontal field of view of the camera, degrees (60). */
  hfov?: number;
}

/**
 * Per-frame hands (joints in metres, camera frame) from a MediaPipe result, placed through the
 * core's camera model (init() first).
 * @param results - a HandLandmarkerResult of @mediapipe/tasks-vision (landmarks, worldLandmarks, handedness)
 * @param options - the image's width and height (whole pixels), the frame's time, mirrored, hfov
 * @returns a frame for fit() or stream.push()
 * @throws TypeError naming the first malformed field (a hole, NaN, a wrong type, a non-finite time),
 *   RangeError for more than 64 hands, coordinates beyond float32 or a bad size or hfov
 * @example stream.push(fromMediaPipe(landmarker.detectForVideo(video, now), { width: video.videoWidth, height: video.videoHeight, time: now / 1000 }));
 */
export function fromMediaPipe(results: MediaPipeHandResult, options: FromMediaPipeOptions & { time: number }): MediaPipeFrame & { time: number };
export function fromMediaPipe(results: MediaPipeHandResult, options: FromMediaPipeOptions): MediaPipeFrame;

/** fromMediaPipe()'s frame: with a `time` option it has that time, and stream.push() takes it as it is. */
export type MediaPipeFrame = Frame & { hands: Array<Hand & { joints: Vec3[]; imageLandmarks: Vec3[] }> };

/** How per-frame joints become a flow: raw (as they are), lpf (Fourier least squares), learned (+ joint flow network), full (+ shape flow). */
export type FitMethod = 'raw' | 'lpf' | 'learned' | 'full';

/** Sources of the learned networks instead of the package's. */
export interface FlowModels {
  /** The joint flow network (default: the package's models/joint_flow.onnx). */
  jointFlow?: ModelSource;
  /** The shape flow network (default: the package's models/shape_flow.onnx). */
  shapeFlow?: ModelSource;
}

/** How fit() fits. */
export interface FitOptions {
  /** "lpf" (default): least squares per window; "learned": + joint flow network; "full": + shape flow network;
   * "raw": the per-frame joints themselves (no temporal model; what the flows are compared against). */
  method?: FitMethod;
  /** Frame rate of the grid the frames are placed on; default: from the frames' times. */
  fps?: number;
  /** Source frames between window samples, or "auto" (fit()'s default): chosen per input among 2–6, for "lpf"
   * from the fit's own residuals (an error estimate per stride under an AR(1) noise model), for "learned" and
   * "full" the stride nearest the networks' trained 0.1 s sample spacing, at most LPF's choice. "learned" and
   * "full" take "auto" or 3; "raw" takes none. */
  stride?: number | 'auto';
  /** LPF only: harmonics N (6). */
  harmonics?: number;
  models?: FlowModels;
  /** fit() in browsers: "learned" and "full" run in a worker (true, the default; the same flow, and the calling thread
   * stays free); false runs them on the calling thread (as Node always does, and a page that cannot start the worker). */
  worker?: boolean;
}

/** What fit() takes: tracker/fromMediaPipe frames, a joints document {fps, frames}, or its JSON text. */
export type FitInput = Frame[] | { fps: number; frames: Frame[] } | string;

/**
 * Fits a HandFlow, loading the networks its method needs first.
 * @param frames - tracker/fromMediaPipe frames, a joints document {fps, frames}, or that document's JSON
 *   text (parsed and bounded by the core: a file's fastest path; no `fps` option)
 * @param options - method, grid fps, stride, LPF harmonics, network sources
 * @returns the flow, sampled at the frames' own (absolute) times
 * @throws rejects with a TypeError naming the first malformed frame or hand, a RangeError for an fps out of
 *   0.001–10⁴, more than 10⁶ frames or grid slots or more than 64 hands in a frame, an Error when a network is missing
 * @example const flow = await fit(frames, { method: 'lpf' }); flow.joints(flow.startTime + 0.5, 'right');
 */
export function fit(frames: FitInput, options?: FitOptions): Promise<HandFlow>;

/**
 * fit(), synchronously (a render or capture loop).
 * @param frames - as fit()'s
 * @param options - as fit()'s, without network sources
 * @returns the flow
 * @throws as fit() rejects; and an Error when "learned" or "full" is asked before loadFlowModels() loaded its network
 * @example await loadFlowModels(); const flow = fitSync(frames, { method: 'learned' });
 */
export function fitSync(frames: FitInput, options?: Omit<FitOptions, 'models' | 'worker'>): HandFlow;

/**
 * Loads the learned networks now (fit() does it when first needed), e.g. before fitSync.
 * @param options - network sources, `shape` (also the shape flow network, default true), download progress
 * @returns which networks are loaded (the shape flow is false when the package ships none)
 * @throws rejects on the core build, or when a network cannot be loaded or is not the network
 * @example await loadFlowModels({ shape: false, onProgress: ({ fraction }) => (bar.value = fraction ?? 0) });
 */
export function loadFlowModels(options?: FlowModels & { shape?: boolean; onProgress?: ProgressCallback }): Promise<{ jointFlow: boolean; shapeFlow: boolean }>;

/** A track index, or a side (the track of that hand). */
export type Track = number | Handedness;

/** Positions and normals from one skinning pass (3·V floats each). */
export interface Mesh {
  /** 3·V floats, metres, camera frame. */
  positions: Float32Array;
  /** 3·V unit normals. */
  normals: Float32Array;
}

/** A fitted 4D hand, sampled at absolute times t (the frames' clock). Results are null when the hand is absent at t. */
export class HandFlow {
  private constructor();
  static fromJSON(doc: string | object): HandFlow;
  /** The wasm HandFlow (e.g. for wasm.Renderer#setFlow); its times are t − timeOffset. */
  readonly raw: WasmApi.HandFlow;
  readonly timeOffset: number;
  /** Input frames merged into a grid slot another frame already had (closer than 1 / fps; the higher-scored hand per side kept). */
  readonly mergedFrames: number;
  readonly startTime: number;
  readonly endTime: number;
  readonly duration: number;
  readonly method: FitMethod;
  readonly trackCount: number;
  readonly hasShapeFlow: boolean;
  readonly tracks: Array<{ track: number; handedness: Handedness }>;
  handedness(track: Track): Handedness;
  /** 63 floats (21 joints). */
  joints(t: number, track?: Track): Float32Array | null;
  /** 3·V vertex positions (with shape flow). */
  positions(t: number, track?: Track): Float32Array | null;
  /** 3·V unit normals. */
  normals(t: number, track?: Track): Float32Array | null;
  /** Positions and normals in one pass. */
  mesh(t: number, track?: Track): Mesh | null;
  /** 20 column-major 4×4 bone matrices (320 floats) for a SkinnedMesh with identity bind matrices / bone inverses. */
  boneMatrices(t: number, track?: Track): Float32Array | null;
  /**
   * The shape flow at t in bind space (3·V floats): rest positions + this, skinned with boneMatrices(t),
   * is positions(t) with the shape flow (for a SkinnedMesh's position attribute; zeros without shape flow).
   */
  bindDisplacements(t: number, track?: Track): Float32Array | null;
  /**
   * The WebXR Hand Input joint poses at t, the way `XRFrame.fillPoses` writes them: 25 column-major
   * 4×4 matrices in {@link XR_JOINT_NAMES} order, in the flow's frame (the camera frame and metres of
   * joints(t): x right, y down, z forward). Each pose's position is the joint (the 21 MediaPipe
   * joints exactly; the four finger metacarpals, which MediaPipe lacks, between the wrist and the
   * knuckle as on the WebXR generic hand); -Z points along the joint's bone towards the fingertip
   * (a tip takes its distal joint's orientation), +Y out of the back of the hand (the thumb: out of
   * its nail), X = Y × Z: proper rotations, det +1. Radii, like `XRFrame.fillJointRadii`: the
   * distance from each joint to the template's skin (metres), times the hand's scale. No allocation.
   * @param t - absolute time (s), the frames' clock
   * @param track - track index, or "left" / "right"
   * @param poses - at least 400 floats; the first 400 are written
   * @param radii - at least 25 floats; the first 25 are written
   * @returns true when written; false, nothing written, when the hand is absent at t (joints(t) is null)
   * @throws TypeError when poses or radii is not a Float32Array that large, t is not finite or track is neither an index nor a side
   * @example
   * const poses = new Float32Array(16 * XR_JOINT_NAMES.length), radii = new Float32Array(XR_JOINT_NAMES.length);
   * if (flow.fillJointPoses(t, 'right', poses, radii)) drawSpheres(poses, radii);
   */
  fillJointPoses(t: number, track: Track, poses: Float32Array, radii?: Float32Array): boolean;
  /** Every hand present at t. */
  sample(t: number): Array<{ track: number; handedness: Handedness; joints: Float32Array }>;
  /** The HandFlow document (format "fourier-hand-flow", plus time_offset). */
  toJSON(): object;
  free(): void;
  /** The same as free(): `using x = …` releases it at the end of the block. */
  [Symbol.dispose](): void;
}

/** The canonical hand mesh of a side. */
export interface Template {
  side: Handedness;
  vertexCount: number;
  boneCount: 20;
  /** 3·V rest positions (what boneMatrices transforms). */
  positions: Float32Array;
  normals: Float32Array;
  /** 2·V glTF UVs (v = 0 is the image's top row). */
  uvs: Float32Array;
  /** Triangles, 3 vertex indices each (left hands: mirrored, winding flipped). */
  indices: Uint32Array;
  /** 4 bone indices per vertex. */
  skinIndices: Uint16Array;
  /** 4 weights per vertex, summing to 1. */
  skinWeights: Float32Array;
}

/**
 * The canonical hand mesh of a side (cached, read-only): what positions(t) skins, with UVs and skin weights.
 * @param side - "right" (default) or "left"
 * @returns the template's arrays
 * @throws TypeError for another side; Error before init()
 * @example const { uvs, indices } = template('left');
 */
export function template(side?: Handedness): Template;

/** createStream()'s options. */
export interface StreamOptions {
  /** Seconds of recent frames kept and refitted (2); a "learned" or "full" stream keeps at least one full-length network
   * window and a frame and a half more (16 strides of the stride nearest 0.1 s: 1.6 s at 30 fps, 2.3 s at 14 fps, 3.2 s at 10 fps). */
  window?: number;
  /** Seconds sampled past the newest frame to hide latency, 0..0.25 (1/30: one frame; see the README for measurements). */
  lead?: number;
  /** "lpf" (default), "learned", "full", or "raw" (the newest frame's joints as they are: no prediction, the lead is not used). */
  method?: FitMethod;
  /** Frame rate of the fit's grid; default: from the frame times. */
  fps?: number;
  /** "auto" (the default): the LPF window length chosen on every refit by how well each candidate stride (2–6)
   * predicts the frames just after its newest window, the extrapolation the leads sample (README, "Window length
   * per input"; not fit()'s "auto", which scores the fit inside the window); "learned" and "full" take their
   * translation from the LPF fit at that stride and their own stride from it. Or a number of frames: any for
   * "lpf", 3 for "learned" and "full" (translation then from fit()'s choice). Not for "raw". */
  stride?: number | 'auto';
  models?: FlowModels;
  /** Method "full" only. "worker" (the default where there are module workers, i.e. browsers): the joint flow is
   * refitted on every push and the shape flow network runs in a worker of its own on the newest window whenever
   * that worker is idle; each refit takes the shape flow of the newest window it fitted, at the same absolute times
   * (so it is `shapeAge` s behind the pose; "learned" until the first answer; `shapeInterval`). "inline" (the default in Node): both
   * networks on every push, on the calling thread. */
  shape?: 'worker' | 'inline';
  /** A worker-shaped full stream: the least seconds of frames between the newest frames of two windows sent to its worker
   * (0.5; 0: whenever the worker is idle). The shape flow is a slow correction; a worker fitting back to back takes a core. */
  shapeInterval?: number;
  /** Stride "auto" only. "worker": the refits run in a worker of their own and the calling thread only adds frames,
   * samples and draws; push() returns at once and the flow is replaced when the worker answers (`onRefit`), fitted
   * to `fittedTo`, which is a refit behind the newest frame while the worker is busy (the newest window waits for
   * it). A "full" stream needs `shape: "worker"` with it. Browsers only. "inline" (the default): push() refits. */
  refit?: 'worker' | 'inline';
  /** Called after every refit that replaced the flow (with a flow or null): inside push() inline, on the worker's answer otherwise. */
  onRefit?: (stream: HandStream) => void;
}

/**
 * A live HandStream: push() each tracked frame; it refits the last `window` seconds and samples `lead` past the newest.
 * @param options - window, lead, method, grid fps, stride, network sources
 * @returns the stream (after loading the networks its method needs)
 * @throws rejects with a TypeError or RangeError naming a bad option, or as loadFlowModels() does
 * @example const stream = await createStream({ lead: 1 / 30 }); stream.push(await tracker.process(video)); stream.mesh(performance.now() / 1000, 'right');
 */
export function createStream(options?: StreamOptions): Promise<HandStream>;

/** A live stream of frames refitted over a sliding window and sampled ahead of the newest frame. */
export class HandStream {
  private constructor();
  lead: number;
  readonly window: number;
  readonly method: FitMethod;
  /** The flow of the current window (null before two frames with a hand). */
  readonly flow: HandFlow | null;
  readonly frames: Frame[];
  readonly lastFrameTime: number | null;
  /** Milliseconds of the last refit; after push() / pushAll() with the stride choice of each frame added (stride "auto"). */
  fitMs: number;
  /** Why the last refit made no flow, else null. */
  fitError: string | null;
  /** Whether a "full" stream's shape flow runs in a worker (createStream's `shape`). */
  readonly shapeInWorker: boolean;
  /** A worker-shaped stream: seconds from the newest frame of the window its shape flow was fitted to, to the newest frame; null before the first answer and for other streams. */
  readonly shapeAge: number | null;
  /** A worker-shaped stream: milliseconds of the worker's last fit (0 before one, and for other streams). */
  readonly shapeMs: number;
  /** A worker-shaped stream: windows the worker has fitted. */
  readonly shapeFits: number;
  /** A worker-shaped stream: why the last shape fit (or taking its shape flow) failed, else null; the flow then keeps the older shape flow or none. */
  readonly shapeError: string | null;
  /** Resolves once the shape worker has no fit under way (at once for other streams); the next refit takes its answer. */
  shapeIdle(): Promise<void>;
  /** Whether the refits run in a worker (createStream's `refit`; false again once that worker failed). */
  readonly refitInWorker: boolean;
  /** refit "worker": milliseconds of the worker's last refit (0 before the first). */
  refitMs: number;
  /** refit "worker": why the refit worker stopped (the stream then refits on the calling thread), else null. */
  refitError: string | null;
  /** The newest frame time the current flow fitted (null without a flow); a refit behind the newest frame while a refit worker is busy. */
  readonly fittedTo: number | null;
  /** Resolves once no refit is under way or waiting in the refit worker (at once for inline refits). */
  refitIdle(): Promise<void>;
  /** Adds a frame (times must increase) and refits. */
  push(frame: Frame & { time: number }): HandFlow | null;
  /**
   * Adds several frames (times increasing, after the newest) and refits once; checks every frame
   * before adding any, so a bad frame leaves the stream as it was.
   * @param frames - frames with capture times (s), oldest first
   * @returns the new flow, or null when the window has no hand seen in two frames
   * @throws TypeError or RangeError naming the first bad frame
   * @example stream.pushAll(previous.frames) // seed a new stream with another's window
   */
  pushAll(frames: ReadonlyArray<Frame & { time: number }>): HandFlow | null;
  refit(): HandFlow | null;
  /** min(now, newest frame time + lead); newest + lead when now is omitted (a "raw" stream: lead 0; refit "worker": from fittedTo). */
  evalTime(now?: number): number | null;
  sample(now?: number): { time: number | null; hands: Array<{ track: number; handedness: Handedness; joints: Float32Array }> };
  /**
   * Where the hands will be at `time` (s; e.g. the next frame's capture time): the flow's joints there
   * (its extrapolation, at most 0.25 s past the newest frame), 63 floats per hand, for
   * `tracker.process(frame, { time, predict })`. null without a flow, for method "raw", or past the extrapolation.
   */
  predict(time: number): Float32Array | null;
  joints(now: number | undefined, track?: Track): Float32Array | null;
  positions(now: number | undefined, track?: Track): Float32Array | null;
  normals(now: number | undefined, track?: Track): Float32Array | null;
  mesh(now: number | undefined, track?: Track): Mesh | null;
  boneMatrices(now: number | undefined, track?: Track): Float32Array | null;
  bindDisplacements(now: number | undefined, track?: Track): Float32Array | null;
  /**
   * {@link HandFlow.fillJointPoses} of the current flow at evalTime(now).
   * @param now - the display time (s; omitted: the newest frame + lead)
   * @param track - track index, or "left" / "right"
   * @param poses - at least 400 floats (25 column-major 4×4 matrices, {@link XR_JOINT_NAMES} order)
   * @param radii - at least 25 floats (metres)
   * @returns false, nothing written, while there is no flow or the hand is absent then
   * @throws TypeError on a wrong buffer
   * @example if (stream.fillJointPoses(performance.now() / 1000, 'left', poses)) updateJoints(poses);
   */
  fillJointPoses(now: number | undefined, track: Track, poses: Float32Array, radii?: Float32Array): boolean;
  reset(): void;
  free(): void;
  /** The same as free(): `using x = …` releases it at the end of the block. */
  [Symbol.dispose](): void;
}

/** DisplayClock's tuning (the defaults are the demo's). */
export interface DisplayClockOptions {
  /** Results whose capture spacing + latency the delay covers (6). */
  spans?: number;
  /** Which of those spans, largest first (0: the largest). */
  rank?: number;
  /** How much slower than real time the clock may run to grow its delay (0.1). */
  slew?: number;
  /** How much faster than real time it may run to shrink its delay (0.25). */
  catchUp?: number;
  /** Seconds of delay error that steer at the full slew or catch-up (0.5). */
  settle?: number;
  /** The most the shown time stays behind real time (s, 1.5). */
  maxDelay?: number;
  /**
   * The most margin short of newest + lead when a result is on time, which is also the ease's time constant
   * (s, 0.05). The margin in force is the recent spans' largest less their median, between minEase and this.
   */
  ease?: number;
  /** The least margin (s, 1/60: one 60 Hz frame); minEase = ease fixes it (the 50 ms of before). */
  minEase?: number;
}

/**
 * The capture time a live page shows on each animation frame between a tracker's results, so the
 * hand moves on every frame: real time less a delay steered to the recent results' spacing +
 * latency less the lead, never past newest frame + lead nor real time, never back, no jumps.
 * Times in seconds on any one clock (e.g. performance.now() / 1000).
 */
export class DisplayClock {
  constructor(options?: DisplayClockOptions);
  /** Seconds the shown time is behind `now` after the last shown(). */
  readonly delay: number;
  /** The delay it steers to. */
  readonly target: number;
  /** The shown time's rate over the last frame (× real time). */
  readonly step: number;
  /** The last frame was held back by a late result (within the margin of newest + lead). */
  readonly late: boolean;
  /** The margin in force (s): how unevenly the recent results came, between minEase and ease. */
  readonly margin: number;
  /** A result for the frame captured at `captured` arrived at `arrived`. */
  arrived(captured: number, arrived: number): void;
  /** The capture time to show at `now` with `lead` (s); null before the first result. */
  shown(now: number, lead: number): number | null;
  /** Forgets every result (a new stream). */
  reset(): void;
}

/** createRenderer()'s options. */
export interface RendererOptions {
  /**
   * Multisampled (4× MSAA) context; default: on, off when WebGL renders in software (SwiftShader,
   * llvmpipe), where MSAA more than doubles the time of a frame. Ignored when the canvas already has
   * a WebGL2 context (that one is used as it is).
   */
  antialias?: boolean;
  /** Other attributes of the WebGL2 context made here (antialias is the option above). */
  contextAttributes?: WebGLContextAttributes;
  /** Joints and bones drawn over the mesh (true). */
  showJoints?: boolean;
}

/**
 * The WebGL2 renderer (the wasm Renderer: hand meshes skinned and shape-flowed on the GPU) of a
 * HandFlow, at absolute times: draw(t) shows the flow at t (its wasm flow at t − timeOffset).
 */
export class HandRenderer {
  private constructor();
  readonly canvas: HTMLCanvasElement;
  readonly context: WebGL2RenderingContext;
  /** Whether the context is multisampled. */
  readonly antialias: boolean;
  /** A flow is shown (setFlow(flow), not null). */
  readonly hasFlow: boolean;
  /** The shown flow's timeOffset (0 without one). */
  readonly timeOffset: number;
  /**
   * Shows a flow, or nothing (null). The renderer keeps its own copy (and the timeOffset): the
   * HandFlow may be freed right after. A flow the renderer refuses throws; the previous one stays.
   */
  setFlow(flow: HandFlow | null): void;
  /** Clears and draws the hands present at absolute time t; returns how many (0 outside the flow, or without one). */
  draw(t: number): number;
  /** Orbit camera: yaw, pitch (radians), distance (metres); leaves the camera overlay. */
  setView(yaw: number, pitch: number, distance: number): void;
  /** Draw through the tracker's camera (horizontal field of view, degrees; 60) on a transparent background, over the video. */
  setCameraOverlay(hfovDeg?: number): void;
  showJoints: boolean;
  /** Albedo texture: 4 × width × height bytes, rows top first (glTF UVs); throws keeping the old one if refused. */
  setTexture(width: number, height: number, rgba: Uint8Array | Uint8ClampedArray): void;
  setTextureEnabled(on: boolean): void;
  readonly textureEnabled: boolean;
  /** [width, height] of the texture set, or null. */
  readonly textureSize: [number, number] | null;
  /** The largest side setTexture() takes. */
  readonly maxTextureSize: number;
  /** Column-major 4×4: clip = M · (x, y, z, 1). */
  viewProjection(): Float32Array;
  /** The GPU path's 3·V vertex positions of a track at absolute time t (transform feedback); null when absent. */
  capturePositions(t: number, track?: Track): Float32Array | null;
  /** Frees the wasm renderer; the canvas and its context stay. */
  free(): void;
  /** The same as free(): `using x = …` releases it at the end of the block. */
  [Symbol.dispose](): void;
}

/**
 * Whether WebGL renders in software here (SwiftShader, llvmpipe): asked once (a throwaway context), then cached.
 * @returns true for a software renderer (createRenderer then turns MSAA off) or no WebGL2
 * @throws nothing; needs no init()
 * @example const renderer = createRenderer(canvas, { antialias: !isSoftwareGl() });
 */
export function isSoftwareGl(): boolean;

/**
 * The package's WebGL2 renderer of a HandFlow on a canvas (either wasm build; needs init()).
 * @param canvas - a canvas without a 2d or WebGL1 context
 * @param options - antialias (off on software WebGL by default), context attributes, showJoints
 * @returns the renderer: setFlow(flow), draw(t) at absolute times
 * @throws TypeError for a non-canvas, Error when the canvas gives no WebGL2 context
 * @example const renderer = createRenderer(canvas); renderer.setFlow(flow); renderer.draw(flow.startTime);
 */
export function createRenderer(canvas: HTMLCanvasElement, options?: RendererOptions): HandRenderer;
