// A typed client of the npm package (pkg/, as published): `tsc -p tests/types` checks that the
// declarations (pkg/index.d.ts and the wasm-bindgen ones it imports) hold together under --strict
// and cover what the demo and the README examples use. Never run; type-checked only.
import {
  BONE_COUNT,
  createStream,
  createTracker,
  DisplayClock,
  fit,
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
} from '../../pkg/index.js';
import type { Frame, HandStream, InitInfo, Mesh, TrackedFrame, Tracker } from '../../pkg/index.js';

export async function offline(video: HTMLVideoElement): Promise<Float32Array | null> {
  const info: InitInfo = await init({ simd: true });
  if (!info.tracker) throw new Error(`no tracker in the ${info.build} build`);
  const tracker: Tracker = await createTracker({ model: 'lite', mirrored: true, maxHands: 2, redetectEvery: 4 });
  const frames: TrackedFrame[] = [];
  frames.push(await tracker.process(video));
  frames.push(await tracker.process(video, { time: 1 / 30 }));
  tracker.close();
  await loadFlowModels({ shape: false });
  const flow: HandFlow = await fit(frames, { method: 'learned' });
  const raw: HandFlow = await fit(frames, { method: 'raw' });
  raw.free();
  const t = (flow.startTime + flow.endTime) / 2;
  const joints = flow.joints(t, 'right');
  const mesh: Mesh | null = flow.mesh(t, 0);
  const bones = flow.boneMatrices(t, 0);
  if (bones && bones.length !== 16 * BONE_COUNT) throw new Error('bones');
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
  return clock.late || clock.step < 0.25 ? -hands.length : hands.length;
}

export async function fromOtherTracker(result: { landmarks: { x: number; y: number; z: number }[][]; worldLandmarks: { x: number; y: number; z: number }[][]; handedness: { categoryName: string; score: number }[][] }): Promise<number> {
  const frame: Frame = fromMediaPipe(result, { width: 640, height: 480, time: 0, hfov: 60 });
  const stream = await createStream({ window: 2, lead: 1 / 30, method: 'lpf' });
  stream.push({ ...frame, time: 0 });
  const right = template('right');
  const bytes = await loadModel('joint_flow');
  const url: URL = modelUrl('palm_detection_lite');
  const clock = new DisplayClock({ ease: 0.05, maxDelay: 1.5 });
  clock.reset();
  stream.free();
  return right.vertexCount + bytes.length + url.href.length + (wasm ? 1 : 0) + clock.delay;
}
