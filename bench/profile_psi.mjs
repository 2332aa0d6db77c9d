// Where Ψ's time goes in tract-wasm (issue #14): each model's optimised plan timed node by node
// (ModelBench.profile, performance.now() around every node), beside a plain median run of the same
// model in tract-wasm and in onnxruntime-web (wasm backend, 1 thread, SIMD) in the same process.
// Prints one JSON object {label: {model: {nodes, tract_wasm_ms, ort_web_ms}}}. Run by bench/profile.sh
// (which builds the release wasm first): node bench/profile_psi.mjs [RUNS] [LABEL=MODEL_DIR ...]
// (default shipped=models/psi; onnxruntime-web runs the first directory's files)
import fs from 'node:fs';
import { median, ort, timeMedian } from './timing.mjs';
import { initSync, ModelBench } from '../www/pkg/wasm/simd/fourier_hand_flow.js';

const root = new URL('..', import.meta.url).pathname;
const runs = Number(process.argv[2] ?? 20);
// shipped=DIR baseline=DIR …: labelled model directories (default: shipped = models/psi)
const dirs = process.argv.slice(3).map((a) => ({ label: a.split('=')[0], dir: a.split('=').slice(1).join('=') }));
if (!dirs.length) dirs.push({ label: 'shipped', dir: root + 'models/psi' });
initSync({ module: fs.readFileSync(root + 'www/pkg/wasm/simd/fourier_hand_flow_bg.wasm') });

const time = (fn) => timeMedian(runs, fn);

// the model directories (the shipped models, then an optional baseline) are run interleaved, run by
// run, so that a machine whose speed drifts (steal time on a shared VM) biases neither
const out = Object.fromEntries(dirs.map((d) => [d.label, {}]));
for (const [name, side, outputs] of [['palm_detection_full', 192, 2], ['palm_detection_lite', 192, 2], ['hand_landmark_full', 224, 4], ['hand_landmark_lite', 224, 4]]) {
  const benches = dirs.map((d) => new ModelBench(fs.readFileSync(`${d.dir}/${name}.onnx`), side, outputs));
  const nodes = benches.map((m) => JSON.parse(m.profile(1))); // warm-up, and the node list
  for (let i = 1; i < runs; i++) {
    benches.forEach((m, k) => {
      const once = JSON.parse(m.profile(1));
      once.forEach((n, j) => (nodes[k][j].ms += n.ms));
    });
  }
  nodes.forEach((list) => list.forEach((n) => (n.ms /= runs)));
  const times = benches.map(() => []);
  benches.forEach((m) => m.run());
  for (let i = 0; i < runs; i++) {
    benches.forEach((m, k) => {
      const t0 = performance.now();
      m.run();
      times[k].push(performance.now() - t0);
    });
  }
  benches.forEach((m) => m.free());
  const bytes = fs.readFileSync(`${dirs[0].dir}/${name}.onnx`);
  const s = await ort.InferenceSession.create(bytes, { executionProviders: ['wasm'] });
  const x = new ort.Tensor('float32', new Float32Array(side * side * 3).fill(0.5), [1, side, side, 3]);
  const ort_web_ms = await time(() => s.run({ [s.inputNames[0]]: x }));
  await s.release();
  dirs.forEach((d, k) => (out[d.label][name] = { nodes: nodes[k], tract_wasm_ms: median(times[k]), ort_web_ms }));
}
console.log(JSON.stringify(out));
