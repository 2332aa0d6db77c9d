// tract compiled to wasm (+simd128) and onnxruntime-web (wasm backend, 1 thread) in Node on the
// same ONNX files: median ms per model, and tract-wasm per-frame time of detection frames and
// tracking frames on a real photo. Prints one JSON object. Run by bench/run.sh.
import fs from 'node:fs';
import { execFileSync } from 'node:child_process';
import * as ort from 'onnxruntime-web';
import { initSync, ModelBench, HandTracker } from '../www/pkg/fourier_hand_flow.js';

const root = new URL('..', import.meta.url).pathname;
const runs = Number(process.argv[2] ?? 30);
initSync({ module: fs.readFileSync(root + 'www/pkg/fourier_hand_flow_bg.wasm') });
ort.env.wasm.numThreads = 1;
ort.env.wasm.simd = true;

const median = (xs) => xs.sort((a, b) => a - b)[Math.floor(xs.length / 2)];
async function time(fn) {
  await fn();
  const t = [];
  for (let i = 0; i < runs; i++) {
    const t0 = performance.now();
    await fn();
    t.push(performance.now() - t0);
  }
  return median(t);
}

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
const photo = root + 'tests/data/photos/halfcurl.jpg';
const rgba = execFileSync('ffmpeg', ['-v', 'error', '-i', photo, '-f', 'rawvideo', '-pix_fmt', 'rgba', 'pipe:1'], { maxBuffer: 1 << 26 });
const [w, h] = [480, 640];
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
console.log(JSON.stringify(out));
