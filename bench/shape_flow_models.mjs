// Shape flow networks side by side: node bench/shape_flow_models.mjs RUNS LABEL=FILE.onnx [LABEL=FILE.onnx …]
// For each file, in tract-wasm (the www/pkg build, in Node) the shape flow's cost per window as
// bench/wasm_bench.mjs measures it (a full fit of the demo clip less its learned fit, over the
// windows the shape flow ran on), and onnxruntime-web (wasm backend, 1 thread, SIMD) on one window
// of the same file. The files are timed in turn within each of RUNS rounds (this VM's speed drifts;
// interleaving keeps the comparison fair); medians per file, one line each:
//   shape_flow=LABEL tract_wasm_ms_per_window=… ort_web_ms=… ratio=…
// Issue #14's target is ≤ 100 ms a window in wasm.
import fs from 'node:fs';
import { median, ort, shapeFlowFeed, shapeFlowWindowMs, shapeFlowWindows } from './timing.mjs';
import { initSync, HandFlow, JointFlow, ShapeFlow, templateVertexCount } from '../www/pkg/wasm/simd/fourier_hand_flow.js';

const root = new URL('..', import.meta.url).pathname;
const runs = Number(process.argv[2]);
const files = process.argv.slice(3).map((a) => a.split('='));
if (!(runs >= 1) || !files.length || files.some((f) => f.length !== 2)) throw new Error('usage: node bench/shape_flow_models.mjs RUNS LABEL=FILE.onnx …');
initSync({ module: fs.readFileSync(root + 'www/pkg/wasm/simd/fourier_hand_flow_bg.wasm') });
const clip = fs.readFileSync(root + 'www/sample/joints.json', 'utf8');
const jf = new JointFlow(fs.readFileSync(root + 'models/joint_flow/joint_flow.onnx'));
const V = templateVertexCount();
const engines = [];
for (const [label, path] of files) {
  const bytes = fs.readFileSync(path);
  const sf = new ShapeFlow(bytes);
  const full = HandFlow.fitFull(clip, jf, sf);
  const windows = shapeFlowWindows(JSON.parse(full.toJson()));
  full.free();
  const s = await ort.InferenceSession.create(bytes, { executionProviders: ['wasm'] });
  const feed = shapeFlowFeed(V);
  await s.run(feed);
  engines.push({ label, sf, windows, s, feed, tract: [], ortMs: [] });
}
for (let r = 0; r < runs; r++) {
  for (const e of engines) {
    e.tract.push(shapeFlowWindowMs(HandFlow, clip, jf, e.sf, e.windows));
    const t0 = performance.now();
    await e.s.run(e.feed);
    e.ortMs.push(performance.now() - t0);
  }
}
for (const e of engines) {
  const [t, o] = [median(e.tract), median(e.ortMs)];
  console.log(`shape_flow=${e.label} tract_wasm_ms_per_window=${t.toFixed(1)} ort_web_ms=${o.toFixed(1)} ratio=${(t / o).toFixed(2)} windows=${e.windows}`);
  e.sf.free();
  await e.s.release();
}
