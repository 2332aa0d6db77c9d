// tract compiled to wasm (+simd128) and onnxruntime-web (wasm backend, 1 thread) in Node on the
// same ONNX files: median ms per model, and tract-wasm per-frame time of detection frames and
// tracking frames on a real photo. Prints one JSON object. Run by bench/run.sh.
import fs from 'node:fs';
import { benchPhoto, median, ort, rnd, shapeFlowFeed, shapeFlowWindows, timeMedian } from './timing.mjs';
import { initSync, ModelBench, HandTracker, HandFlow, JointFlow, ShapeFlow, templateVertexCount } from '../www/pkg/wasm/simd/fourier_hand_flow.js';

const root = new URL('..', import.meta.url).pathname;
const runs = Number(process.argv[2] ?? 30);
initSync({ module: fs.readFileSync(root + 'www/pkg/wasm/simd/fourier_hand_flow_bg.wasm') });

const time = (fn) => timeMedian(runs, fn);

const out = { ort_web_version: JSON.parse(fs.readFileSync(root + 'node_modules/onnxruntime-web/package.json')).version };
const models = [['palm_detection_full', 192, 2], ['palm_detection_lite', 192, 2], ['hand_landmark_full', 224, 4], ['hand_landmark_lite', 224, 4]];
for (const [name, side, outputs] of models) {
  const bytes = fs.readFileSync(`${root}models/psi/${name}.onnx`);
  const m = new ModelBench(bytes, side, outputs);
  out[`tract_wasm/model/${name}`] = await time(() => m.run());
  m.free();
  const s = await ort.InferenceSession.create(bytes, { executionProviders: ['wasm'] });
  const x = new ort.Tensor('float32', new Float32Array(side * side * 3).fill(0.5), [1, side, side, 3]);
  out[`ort_web/model/${name}`] = await time(() => s.run({ [s.inputNames[0]]: x }));
  await s.release();
}
const { rgba, w, h } = benchPhoto();
for (const v of ['full', 'lite']) {
  const palm = fs.readFileSync(`${root}models/psi/palm_detection_${v}.onnx`);
  const lm = fs.readFileSync(`${root}models/psi/hand_landmark_${v}.onnx`);
  const det = new HandTracker(palm, lm, true, false, 2);
  out[`tract_wasm/frame/detect_${v}`] = await time(() => det.processRgba(w, h, rgba));
  const tr = new HandTracker(palm, lm, false, false, 1);
  tr.processRgba(w, h, rgba);
  out[`tract_wasm/frame/track_${v}`] = await time(() => {
    const r = JSON.parse(tr.processRgba(w, h, rgba));
    if (r.hands.length !== 1) throw new Error('tracking lost the hand');
  });
  det.free();
  tr.free();
}
// the learned flow stages in tract-wasm: whole fits of the demo clip; per window = difference / windows
const clip = fs.readFileSync(root + 'www/sample/joints.json', 'utf8');
const jf = new JointFlow(fs.readFileSync(root + 'models/joint_flow/joint_flow.onnx'));
const sf = new ShapeFlow(fs.readFileSync(root + 'models/shape_flow/shape_flow.onnx'));
const few = Math.max(3, Math.min(runs, 7));
out['tract_wasm/fit/lpf'] = await time(() => HandFlow.fitJoints(clip).free());
out['tract_wasm/fit/lpf_auto'] = await time(() => HandFlow.fitJoints(clip, undefined, undefined, true).free()); // the stride chosen per input
out['tract_wasm/fit/learned'] = await time(() => HandFlow.fitLearned(clip, jf).free());
{
  const t = [];
  for (let i = 0; i < few; i++) {
    const t0 = performance.now();
    HandFlow.fitFull(clip, jf, sf).free();
    t.push(performance.now() - t0);
  }
  out['tract_wasm/fit/full'] = median(t);
}
const full = HandFlow.fitFull(clip, jf, sf);
const flowDoc = JSON.parse(full.toJson());
const windows = shapeFlowWindows(flowDoc);
out['clip/windows_with_shape_flow'] = windows;
out['clip/seconds'] = full.duration;
out['tract_wasm/window/shape_flow'] = (out['tract_wasm/fit/full'] - out['tract_wasm/fit/learned']) / Math.max(windows, 1);
let k = 0;
out['tract_wasm/sample/mesh_cpu'] = await time(() => { k++; full.meshPositions(0.5 + (k % 97) * 0.0371, 0); });
{
  // per hand per call, µs: the 21 joints (jointPositions: a new Float32Array) beside the 25 WebXR
  // joint poses + radii (fillJointPoses into the wasm scratch buffer, copied out with an index loop
  // through a view, as the package's HandFlow#fillJointPoses does), over 1000 calls a timing
  const calls = 1000;
  const at = Array.from({ length: 97 }, (_, i) => 0.5 + i * 0.0371);
  const { wasmMemory, xrScratchPtr } = await import('../www/pkg/wasm/simd/fourier_hand_flow.js');
  const mem = wasmMemory();
  const poses = new Float32Array(400);
  const radii = new Float32Array(25);
  let view = null;
  out['tract_wasm/sample/joints_us'] = (await time(() => { for (let i = 0; i < calls; i++) full.jointPositions(at[i % 97], i & 1); })) * 1000 / calls;
  out['tract_wasm/sample/xr_joint_poses_us'] = (await time(() => {
    for (let i = 0; i < calls; i++) {
      if (full.fillJointPoses(at[i % 97], i & 1) !== 1) continue;
      if (view === null || view.buffer !== mem.buffer) view = new Float32Array(mem.buffer, xrScratchPtr(), 425);
      for (let j = 0; j < 400; j++) poses[j] = view[j];
      for (let j = 0; j < 25; j++) radii[j] = view[400 + j];
    }
  })) * 1000 / calls;
}
out['sample/vertices'] = templateVertexCount();
out['tract_wasm/window/joint_flow'] = (out['tract_wasm/fit/learned'] - out['tract_wasm/fit/lpf']) / Math.max(windows, 1);
{
  // the memory bandwidth the page has (a 64 MiB typed-array copy, read + write counted)
  const n = 16 << 20;
  const a = new Float32Array(n).fill(1);
  const b = new Float32Array(n);
  out['js/copy_gb_s'] = (2 * 4 * n) / (await time(() => b.set(a))) / 1e6;
}
// onnxruntime-web on the same two networks, one window each
const V = templateVertexCount();
const joints = new ort.Tensor('float32', rnd(17 * 21 * 3, 0.1), [1, 17, 21, 3]);
{
  const s = await ort.InferenceSession.create(fs.readFileSync(root + 'models/joint_flow/joint_flow.onnx'), { executionProviders: ['wasm'] });
  const feed = { joints, weights: new ort.Tensor('float32', new Float32Array(17).fill(1), [1, 17]), init: new ort.Tensor('float32', new Float32Array(21 * 39), [1, 21, 39]) };
  out['ort_web/model/joint_flow'] = await time(() => s.run(feed));
  await s.release();
}
{
  const s = await ort.InferenceSession.create(fs.readFileSync(root + 'models/shape_flow/shape_flow.onnx'), { executionProviders: ['wasm'] });
  const feed = shapeFlowFeed(V);
  out['ort_web/model/shape_flow'] = await time(() => s.run(feed));
  await s.release();
}
full.free();
console.log(JSON.stringify(out));
