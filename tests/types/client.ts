// A typed client of the npm package (pkg/, as published): `tsc -p tests/types` checks that the
// declarations (pkg/index.d.ts and the wasm-bindgen ones it imports) hold together under --strict
// and cover what the demo and the README examples use. Never run; type-checked only.
import {
  BONE_COUNT,
  createRenderer,
  isSoftwareGl,
  createStream,
  createTracker,
  DisplayClock,
  fit,
  fitSync,
  fromMediaPipe,
  HandFlow,
  init,
  JOINT_COUNT,
  loadFlowModels,
  loadModel,
  MAX_LEAD,
  modelUrl,
  template,
  wasm,
  XR_JOINT_NAMES,
} from '../../pkg/index.js';
import type { Frame, HandRenderer, HandStream, InitInfo, Mesh, Prediction, Progress, ProgressCallback, RendererOptions, TrackedFrame, Tracker, XRJointName } from '../../pkg/index.js';

export async function offline(video: HTMLVideoElement): Promise<Float32Array | null> {
  const bar: ProgressCallback = ({ loaded, total, fraction, what }: Progress) => {
    console.log(`${what}: ${loaded} of ${total || '?'} bytes${fraction === null ? '' : ` (${Math.round(100 * fraction)} %)`}`);
  };
  const info: InitInfo = await init({ simd: true, onProgress: bar });
  if (!info.tracker) throw new Error(`no tracker in the ${info.build} build`);
  const tracker: Tracker = await createTracker({ model: 'lite', mirrored: true, maxHands: 2, redetectEvery: 4, redetectMax: 16, onProgress: bar });
  const every: number = tracker.options.redetectEvery + tracker.options.redetectMax;
  const pool: Tracker = await createTracker({ model: 'lite', workers: 2, deferSearch: true });
  const inFlight: number = pool.workers + pool.options.workers + pool.searches;
  const deferred: boolean = pool.options.deferSearch;
  if (!deferred) throw new Error('deferSearch was asked for');
  pool.close();
  const frames: TrackedFrame[] = [];
  frames.push(await tracker.process(video));
  frames.push(await tracker.process(video, { time: 1 / 30 }));
  // the flow's extrapolation as the next frame's prediction (HandStream.predict), and hands as joint triples
  const live = await createStream({ lead: 1 / 30 });
  for (const f of frames) live.push(f);
  const predicted: Prediction = live.predict(2 / 30);
  const next = await tracker.process(video, { time: 2 / 30, latest: true, predict: predicted });
  if (next) frames.push(next);
  await tracker.process(video, { time: 3 / 30, predict: [Array.from({ length: 21 }, (): [number, number, number] => [0, 0, 0.5])] });
  live.free();
  if (tracker.crashed instanceof Error) console.warn(`replace the tracker: ${tracker.crashed.message} (${every}, ${inFlight})`);
  tracker.close();
  await loadFlowModels({ shape: false, onProgress: (p) => console.log(p.fraction ?? p.loaded) });
  const flow: HandFlow = await fit(frames, { method: 'learned' });
  const raw: HandFlow = await fit(frames, { method: 'raw' });
  const chosen: HandFlow = await fit(frames, { method: 'lpf', stride: 'auto' });
  const learnedChosen: HandFlow = await fit(frames, { method: 'learned', stride: 'auto' });
  learnedChosen.free();
  chosen.free();
  raw.free();
  const size: { width: number; height: number } = tracker.sizeFor(1920, 1080);
  const fromText: HandFlow = fitSync(JSON.stringify({ fps: 30, frames: [] }), { method: 'lpf' });
  fromText.free();
  fitSync(frames, { method: 'learned' }).free();
  console.log(size.width);
  const t = (flow.startTime + flow.endTime) / 2;
  const joints = flow.joints(t, 'right');
  const mesh: Mesh | null = flow.mesh(t, 0);
  const bones = flow.boneMatrices(t, 0);
  if (bones && bones.length !== 16 * BONE_COUNT) throw new Error('bones');
  const xrPoses = new Float32Array(16 * XR_JOINT_NAMES.length);
  const xrRadii = new Float32Array(XR_JOINT_NAMES.length);
  const tipName: XRJointName = XR_JOINT_NAMES[9];
  if (flow.fillJointPoses(t, 'left', xrPoses, xrRadii) && flow.fillJointPoses(t, 0, xrPoses)) console.log(tipName, xrPoses[16 * 9 + 12], xrRadii[9]);
  if (joints && joints.length !== 3 * JOINT_COUNT) throw new Error('joints');
  if (flow.mergedFrames > 0) console.warn(`${flow.mergedFrames} frames shared a slot`);
  const copy = HandFlow.fromJSON(JSON.stringify(flow));
  copy.free();
  flow.free();
  return mesh ? mesh.positions : null;
}

export function live(stream: HandStream, clock: DisplayClock, frame: TrackedFrame, now: number, lead: number): number | null {
  stream.push(frame);
  clock.arrived(frame.time, now);
  const shown = clock.shown(now, lead);
  if (shown === null) return null;
  const hands = stream.sample(Math.min(shown, now + MAX_LEAD)).hands;
  stream.fillJointPoses(shown, 'right', new Float32Array(400));
  return clock.late || clock.step < 0.25 ? -hands.length : hands.length;
}

export async function fromOtherTracker(result: { landmarks: { x: number; y: number; z: number }[][]; worldLandmarks: { x: number; y: number; z: number }[][]; handedness: { categoryName: string; score: number }[][] }): Promise<number> {
  const frame: Frame = fromMediaPipe(result, { width: 640, height: 480, time: 0, hfov: 60 });
  const stream = await createStream({ window: 2, lead: 1 / 30, method: 'lpf', stride: 'auto' });
  const learnedStream = await createStream({ method: 'learned', stride: 3 });
  learnedStream.free();
  // a full stream's shape flow in its worker (a browser's default), and how far it is behind
  const fullStream = await createStream({ method: 'full', shape: 'worker', shapeInterval: 0.25 });
  await fullStream.shapeIdle();
  const behind: number = (fullStream.shapeAge ?? 0) + fullStream.shapeMs + fullStream.shapeFits + (fullStream.shapeInWorker ? 1 : 0) + (fullStream.shapeError?.length ?? 0);
  fullStream.free();
  // the refits in a worker of the stream's own; onRefit as each flow arrives
  const refitted = await createStream({ method: 'learned', refit: 'worker', onRefit: (s: HandStream) => s.fittedTo });
  await refitted.refitIdle();
  const refitState: number = refitted.refitMs + (refitted.fittedTo ?? 0) + (refitted.refitInWorker ? 1 : 0) + (refitted.refitError?.length ?? 0);
  refitted.free();
  // @ts-expect-error refit is "worker" or "inline"
  await createStream({ refit: 'thread' });
  stream.push({ ...frame, time: 0 });
  // with a time, fromMediaPipe's frame goes to push() as it is
  stream.push(fromMediaPipe(result, { width: 640, height: 480, time: 1 / 30 }));
  // @ts-expect-error without a time it has none, and push() needs one
  stream.push(fromMediaPipe(result, { width: 640, height: 480 }));
  const right = template('right');
  const bytes = await loadModel('joint_flow');
  const url: URL = modelUrl('palm_detection_lite');
  const clock = new DisplayClock({ ease: 0.05, maxDelay: 1.5 });
  clock.reset();
  stream.free();
  return right.vertexCount + bytes.length + url.href.length + (wasm ? 1 : 0) + clock.delay + behind + refitState;
}

export function draw(canvas: HTMLCanvasElement, flow: HandFlow, rgba: Uint8ClampedArray, now: number): number {
  const options: RendererOptions = { antialias: false, contextAttributes: { preserveDrawingBuffer: true, alpha: true }, showJoints: false };
  const software: boolean = isSoftwareGl();
  const renderer: HandRenderer = createRenderer(canvas, { ...options, antialias: !software });
  renderer.setFlow(flow);
  flow.free(); // the renderer keeps its own copy
  renderer.showJoints = !renderer.showJoints;
  renderer.setView(0.3, -0.2, 0.5);
  renderer.setTexture(2, 2, rgba);
  renderer.setTextureEnabled(!renderer.textureEnabled);
  const size: [number, number] | null = renderer.textureSize;
  const vp: Float32Array = renderer.viewProjection();
  const captured: Float32Array | null = renderer.capturePositions(now, 'right');
  renderer.setCameraOverlay(60);
  const hands = renderer.draw(now) + renderer.draw(now - renderer.timeOffset);
  const gl: WebGL2RenderingContext = renderer.context;
  const extra = (renderer.hasFlow ? 1 : 0) + (renderer.antialias ? 1 : 0) + (size ? size[0] : 0) + vp.length + (captured?.length ?? 0) + renderer.maxTextureSize + gl.drawingBufferWidth + renderer.canvas.width;
  renderer.setFlow(null);
  renderer.free();
  return hands + extra;
}

export async function assetsAndDisposal(frames: Frame[], canvas: HTMLCanvasElement): Promise<number> {
  await init({ assetsBase: new URL('https://cdn.example.com/fourier-hand-flow/0.1.0/'), cache: true });
  await init({ assetsBase: '/static/fhf/', cache: 'my-models' });
  using flow = await fit(frames);
  using stream = await createStream();
  using tracker = await createTracker({ model: 'lite' });
  using renderer = createRenderer(canvas);
  renderer.setFlow(flow);
  void tracker.options;
  return flow.duration + (stream.lastFrameTime ?? 0);
}
