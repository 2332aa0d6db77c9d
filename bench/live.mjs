// Issue #14's live benchmark, one command: node bench/live.mjs [RUNS] [LIVE_SECONDS]
//   1. builds what it needs when missing: www/pkg (scripts/build-wasm.sh, its default profile) and
//      www/sample/joints.json (scripts/make-sample.sh); the fake camera's clip is made by ffmpeg;
//   2. each Ψ model in tract-wasm (the www/pkg build, in Node) and onnxruntime-web (npm, wasm
//      backend, 1 thread, SIMD) side by side on the same ONNX file, median of RUNS (default 20):
//        model=NAME tract_wasm_ms=… ort_web_ms=… ratio=…
//   3. the demo live in headless Chromium from a 30 fps fake camera (bench/live-run.mjs: lite
//      models, Ψ in the package's worker, software WebGL drawing), LIVE_SECONDS (default 5):
//        tracked_fps=… psi_ms=… latency_ms=…
//      tracked_fps: Ψ results per second; psi_ms: median Ψ time per frame in its worker;
//      latency_ms: median, over the live draws at lead 1 frame (33 ms), of how far the drawn hand's
//      time is behind now (frame capture → the drawn mesh, less the lead's extrapolation).
// bash bench/run.sh runs it as its live part. Numbers depend on the machine (they differ 3–5×
// between machines of this kind): compare lines of one run, not runs of two machines.
import fs from 'node:fs';
import { execFileSync } from 'node:child_process';
import { serve } from '../scripts/serve.mjs';
import { webcamClip } from '../tests/browser/fixtures.mjs';
import { liveRun } from './live-run.mjs';

const root = new URL('..', import.meta.url).pathname;
const runs = Number(process.argv[2] ?? 20);
const seconds = Number(process.argv[3] ?? 5);
const log = (msg) => console.error(`[live] ${msg}`);

if (!fs.existsSync(`${root}www/pkg/wasm/simd/fourier_hand_flow_bg.wasm`)) {
  log('www/pkg is missing: bash scripts/build-wasm.sh');
  execFileSync('bash', [`${root}scripts/build-wasm.sh`], { stdio: ['ignore', 'inherit', 'inherit'] });
}
if (!fs.existsSync(`${root}www/sample/joints.json`)) {
  log('www/sample/joints.json is missing: bash scripts/make-sample.sh');
  execFileSync('bash', [`${root}scripts/make-sample.sh`], { stdio: ['ignore', 'inherit', 'inherit'] });
}

const { ort, timeMedian } = await import('./timing.mjs');
const { initSync, ModelBench } = await import('../www/pkg/wasm/simd/fourier_hand_flow.js');
initSync({ module: fs.readFileSync(`${root}www/pkg/wasm/simd/fourier_hand_flow_bg.wasm`) });
const time = (fn) => timeMedian(runs, fn);
for (const [name, side, outputs] of [['palm_detection_full', 192, 2], ['palm_detection_lite', 192, 2], ['hand_landmark_full', 224, 4], ['hand_landmark_lite', 224, 4]]) {
  const bytes = fs.readFileSync(`${root}models/psi/${name}.onnx`);
  const m = new ModelBench(bytes, side, outputs);
  const tractMs = await time(() => m.run());
  m.free();
  const s = await ort.InferenceSession.create(bytes, { executionProviders: ['wasm'] });
  const x = new ort.Tensor('float32', new Float32Array(side * side * 3).fill(0.5), [1, side, side, 3]);
  const ortMs = await time(() => s.run({ [s.inputNames[0]]: x }));
  await s.release();
  console.log(`model=${name} tract_wasm_ms=${tractMs.toFixed(2)} ort_web_ms=${ortMs.toFixed(2)} ratio=${(tractMs / ortMs).toFixed(2)}`);
}

const server = await serve(0).ready;
try {
  const live = await liveRun(`http://127.0.0.1:${server.address().port}/`, { seconds, cameraFps: 30, clip: webcamClip(30), leads: [33.333], log });
  if (live.error) throw new Error(`live run: ${live.error}`);
  const oneFrame = live.latency_by_lead.find((r) => Math.abs(r.lead_ms - 33.3) < 1);
  console.log(`tracked_fps=${live.tracker_fps.toFixed(1)} psi_ms=${live.psi_ms_median.toFixed(1)} latency_ms=${oneFrame.behind_ms_median.toFixed(1)}`);
} finally {
  await new Promise((r) => server.close(r));
}
