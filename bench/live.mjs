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
//      The demo's own pool of Ψ workers (www/src/state.js PSI_WORKERS: 2 on 2+ cores).
//   --workers 1,2: the live run once per pool size (the demo's ?psiworkers=N: createTracker's
//      `workers`), alternating, ROUNDS times (--rounds, default 1), one line each
//        workers=N round=R tracked_fps=… psi_ms=… latency_ms=… draws_per_s=…
//      then the median per pool size; the last line is the first pool size's median.
//   --methods lpf,full: the live run once per fitting method (the demo's switch; "full" runs its
//      shape flow network in the stream's own worker), one line each as --workers', with
//      shape_fits_per_s=… shape_ms=… (the worker's fit of the stream's window) shape_age_s=… for "full";
//      with --workers, every pool size × method.
//   --refit inline,worker: the live run once per place the stream refits (the demo's ?refit=…:
//      createStream's `refit`; "worker": in a worker of the stream's own), one line each as --workers';
//      with --workers and --methods, every combination.
//   --variants Q1,Q2: the live run once per query string added to the demo's URL (e.g.
//      redetectmax=4,redetectmax=16), one line each with variant=Q; combined with the above.
// bash bench/run.sh runs it as its live part. Numbers depend on the machine (they differ 3–5×
// between machines of this kind): compare lines of one run, not runs of two machines.
import fs from 'node:fs';
import { parseArgs } from 'node:util';
import { execFileSync } from 'node:child_process';
import { serve } from '../scripts/serve.mjs';
import { webcamClip } from '../tests/browser/fixtures.mjs';
import { liveRun } from './live-run.mjs';

const root = new URL('..', import.meta.url).pathname;
if (process.argv.includes('--help') || process.argv.includes('-h')) {
  // the usage is this file's header comment
  const head = fs.readFileSync(new URL(import.meta.url), 'utf8').split('\n');
  console.log(head.slice(0, head.findIndex((l) => !l.startsWith('//'))).map((l) => l.replace(/^\/\/ ?/, '')).join('\n'));
  process.exit(0);
}
// strict: an unknown option is an error that names it (node bench/live.mjs --help)
const { values: opt, positionals } = parseArgs({
  options: { workers: { type: 'string' }, methods: { type: 'string' }, refit: { type: 'string' }, variants: { type: 'string' }, rounds: { type: 'string', default: '1' } },
  allowPositionals: true,
});
const list = (v) => (v === undefined ? [null] : v.split(','));
// null: the demo's default (no ?psiworkers), else each pool size given
const workers = opt.workers === undefined ? [null] : opt.workers.split(',').map(Number);
const methods = list(opt.methods);
const refits = list(opt.refit);
if (!refits.every((r) => r === null || r === 'inline' || r === 'worker')) throw new Error('--refit R[,R…] (inline, worker)');
const variants = list(opt.variants);
const rounds = Number(opt.rounds);
if (!workers.every((n) => n === null || (Number.isInteger(n) && n >= 1 && n <= 8)) || !(rounds >= 1)) throw new Error('--workers N[,N…] (1..8), --rounds R (≥ 1)');
if (!methods.every((m) => m === null || ['raw', 'lpf', 'learned', 'full'].includes(m))) throw new Error('--methods M[,M…] (raw, lpf, learned, full)');
const runs = Number(positionals[0] ?? 20);
const seconds = Number(positionals[1] ?? 5);
if (!(Number.isInteger(runs) && runs >= 1) || !(seconds > 0) || positionals.length > 2) throw new Error(`usage: node bench/live.mjs [RUNS ≥ 1] [LIVE_SECONDS > 0] [options] (--help), got ${process.argv.slice(2).join(' ')}`);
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
  // one configuration per pool size × method (null: the demo's default)
  const configs = workers.flatMap((n) => methods.flatMap((m) => refits.flatMap((r) => variants.map((v) => ({ n, m, r, v, key: `${n}/${m}/${r}/${v}` })))));
  const byConfig = new Map(configs.map((c) => [c.key, []]));
  const several = configs.length > 1 || rounds > 1 || opt.methods !== undefined || opt.refit !== undefined || opt.variants !== undefined;
  const label = (c, live) => `${c.v === null ? '' : `variant=${c.v} `}${c.m === null ? '' : `method=${c.m} `}${c.r === null ? '' : `refit=${c.r} `}workers=${live?.workers ?? c.workers ?? c.n}`;
  for (let round = 1; round <= rounds; round++) {
    for (const c of configs) {
      const query = new URLSearchParams();
      if (c.n !== null) query.set('psiworkers', c.n);
      if (c.r !== null) query.set('refit', c.r);
      if (c.v !== null) for (const [k, val] of new URLSearchParams(c.v)) query.set(k, val);
      const url = `http://127.0.0.1:${server.address().port}/${query.size ? `?${query}` : ''}`;
      const live = await liveRun(url, { seconds, cameraFps: 30, clip: webcamClip(30), leads: [33.333], method: c.m ?? undefined, log });
      if (live.error) throw new Error(`live run (${c.n} workers, method ${c.m}): ${live.error}`);
      const oneFrame = live.latency_by_lead.find((r) => Math.abs(r.lead_ms - 33.3) < 1);
      const row = { tracked_fps: live.tracker_fps, psi_ms: live.psi_ms_median, latency_ms: oneFrame.behind_ms_median, late_share: oneFrame.animation_frames ? oneFrame.late_frames / oneFrame.animation_frames : NaN, draws_per_s: live.draws_per_s, fit_ms: live.fit_ms_median ?? NaN, palm_runs_per_100: live.palm_runs_per_100 ?? NaN };
      // camera frames presented by the video (its frame callbacks' metadata), and the shares that a
      // frame callback saw and that went to Ψ: where a live run's missing frames went
      const cam = live.camera_frames;
      if (Number.isFinite(live.send_delay_ms_median)) row.send_delay_ms = live.send_delay_ms_median;
      if (cam?.presented > 0) Object.assign(row, { camera_fps: cam.presented / live.seconds, seen_share: cam.seen / cam.presented, sent_share: cam.sent / cam.presented });
      if (live.method === 'full' && live.shape_ms_median !== null) Object.assign(row, { shape_fits_per_s: live.shape_fits / live.seconds, shape_ms: live.shape_ms_median, shape_age_s: live.shape_age_s_median, shaped_share: live.shaped_share });
      if (live.shape_error) log(`method ${c.m}: the shape worker said: ${live.shape_error}`);
      byConfig.get(c.key).push(row);
      if (c.n !== null && live.workers !== c.n) throw new Error(`?psiworkers=${c.n}: the demo ran ${live.workers} workers`);
      if (c.m !== null && live.method !== c.m) throw new Error(`method ${c.m}: the live stream ran ${live.method}`);
      if (c.r !== null && live.refit !== c.r) throw new Error(`?refit=${c.r}: the live stream refitted ${live.refit}`);
      c.workers = live.workers;
      if (several) console.log(`${label(c, live)} round=${round} ${Object.entries(row).map(([k, v]) => `${k}=${v.toFixed(['shape_age_s', 'shape_fits_per_s', 'shaped_share', 'late_share', 'seen_share', 'sent_share'].includes(k) ? 2 : 1)}`).join(' ')}`);
    }
  }
  const med = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];
  const summary = (c) => {
    const rows = byConfig.get(c.key);
    return `tracked_fps=${med(rows.map((r) => r.tracked_fps)).toFixed(1)} psi_ms=${med(rows.map((r) => r.psi_ms)).toFixed(1)} latency_ms=${med(rows.map((r) => r.latency_ms)).toFixed(1)}`;
  };
  if (configs.length > 1) for (const c of configs.slice(1)) console.log(`${label(c)} median ${summary(c)}`);
  console.log(`${configs.length > 1 ? `${label(configs[0])} median ` : ''}${summary(configs[0])}`);
} finally {
  await new Promise((r) => server.close(r));
}
