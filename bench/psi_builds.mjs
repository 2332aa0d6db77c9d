// Two wasm builds of the package side by side on Ψ's models (issue #14: a change to how tract plans
// them, e.g. crate/src/psi/layout.rs), with onnxruntime-web on the same files: each run times every
// engine once, interleaved run by run, so a machine whose speed drifts biases none of them.
//   node bench/psi_builds.mjs [RUNS] LABEL=PKG_DIR LABEL=PKG_DIR ...   (PKG_DIR: a www/pkg or pkg/ copy)
// One line per model: model=NAME LABEL_ms=… ort_web_ms=… LABEL/ort=… (medians), then the shipped shape
// flow network per window as bench/shape_flow_models.mjs measures it (a full fit of the demo clip less
// its learned fit, over the windows the shape flow ran on): model=shape_flow_per_window …, then whole Ψ
// frames on a real photo as bench/wasm_bench.mjs times them (a detection frame in static mode, a
// tracking frame), each build against the first: frame=NAME LABEL_ms=… LABEL/FIRST=….
// A PKG_DIR ending in @8x8 loads that build's models with its own 4×8 matrix kernel switched off
// (ModelBench.setMatmulKernel(false): tract's 8×8, crate/src/wasm_matmul.rs), so one build can be
// compared with itself: `node bench/psi_builds.mjs 20 t8x8=www/pkg@8x8 f4x8=www/pkg`.
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { benchPhoto, median, ort, shapeFlowFeed, shapeFlowWindowMs, shapeFlowWindows } from './timing.mjs';

const root = new URL('..', import.meta.url).pathname;
const runs = Number(process.argv[2] ?? 20);
const builds = process.argv.slice(3).map((a) => {
  const spec = a.split('=').slice(1).join('=');
  const tract8x8 = spec.endsWith('@8x8');
  return { label: a.split('=')[0], dir: path.resolve(tract8x8 ? spec.slice(0, -4) : spec), tract8x8 };
});
if (!builds.length) throw new Error('usage: node bench/psi_builds.mjs [RUNS] LABEL=PKG_DIR ...');
for (const b of builds) {
  // each build's glue is its own module instance (its own wasm memory)
  b.glue = await import(pathToFileURL(path.join(b.dir, 'wasm/simd/fourier_hand_flow.js')).href);
  b.glue.initSync({ module: fs.readFileSync(path.join(b.dir, 'wasm/simd/fourier_hand_flow_bg.wasm')) });
  if (b.tract8x8 && !b.glue.ModelBench.setMatmulKernel) throw new Error(`${b.dir}: this build has no matmul kernel switch (@8x8)`);
}
/** Builds `fn()`'s models with build b's kernel setting (a plan keeps the kernel it was optimised with). */
function load(b, fn) {
  b.glue.ModelBench.setMatmulKernel?.(!b.tract8x8);
  const made = fn();
  b.glue.ModelBench.setMatmulKernel?.(true);
  return made;
}
/** One result line: every build's median and its ratio to onnxruntime-web's. */
function printLine(name, times, ortTimes, extra = '') {
  const o = median(ortTimes);
  const cells = builds.map((b, k) => `${b.label}_ms=${median(times[k]).toFixed(2)}`);
  const ratios = builds.map((b, k) => `${b.label}/ort=${(median(times[k]) / o).toFixed(2)}`);
  console.log(`model=${name} ${cells.join(' ')} ort_web_ms=${o.toFixed(2)} ${ratios.join(' ')}${extra}`);
}

for (const [name, side, outputs] of [['palm_detection_full', 192, 2], ['palm_detection_lite', 192, 2], ['hand_landmark_full', 224, 4], ['hand_landmark_lite', 224, 4]]) {
  const bytes = fs.readFileSync(`${root}models/psi/${name}.onnx`);
  const benches = builds.map((b) => load(b, () => new b.glue.ModelBench(bytes, side, outputs)));
  const session = await ort.InferenceSession.create(bytes, { executionProviders: ['wasm'] });
  const x = new ort.Tensor('float32', new Float32Array(side * side * 3).fill(0.5), [1, side, side, 3]);
  const times = builds.map(() => []);
  const ortTimes = [];
  benches.forEach((m) => m.run());
  await session.run({ [session.inputNames[0]]: x });
  for (let i = 0; i < runs; i++) {
    benches.forEach((m, k) => {
      const t0 = performance.now();
      m.run();
      times[k].push(performance.now() - t0);
    });
    const t0 = performance.now();
    await session.run({ [session.inputNames[0]]: x });
    ortTimes.push(performance.now() - t0);
  }
  benches.forEach((m) => m.free());
  await session.release();
  printLine(name, times, ortTimes);
}

// the shape flow: each build fits the demo clip learned and full in turn, ort-web runs one window
{
  const clip = fs.readFileSync(`${root}www/sample/joints.json`, 'utf8');
  const jfBytes = fs.readFileSync(`${root}models/joint_flow/joint_flow.onnx`);
  const sfBytes = fs.readFileSync(`${root}models/shape_flow/shape_flow.onnx`);
  const engines = builds.map((b) => {
    const jf = load(b, () => new b.glue.JointFlow(jfBytes));
    const sf = load(b, () => new b.glue.ShapeFlow(sfBytes));
    const full = b.glue.HandFlow.fitFull(clip, jf, sf);
    const windows = shapeFlowWindows(JSON.parse(full.toJson()));
    full.free();
    return { glue: b.glue, jf, sf, windows, times: [] };
  });
  const session = await ort.InferenceSession.create(sfBytes, { executionProviders: ['wasm'] });
  const feed = shapeFlowFeed(engines.length ? engines[0].glue.templateVertexCount() : 0);
  await session.run(feed);
  const ortTimes = [];
  const sfRuns = Math.max(3, Math.ceil(runs / 4));
  for (let i = 0; i < sfRuns; i++) {
    for (const e of engines) {
      e.times.push(shapeFlowWindowMs(e.glue.HandFlow, clip, e.jf, e.sf, e.windows));
    }
    const t0 = performance.now();
    await session.run(feed);
    ortTimes.push(performance.now() - t0);
  }
  await session.release();
  printLine('shape_flow_per_window', engines.map((e) => e.times), ortTimes, ` windows=${engines.map((e) => e.windows).join('/')}`);
  engines.forEach((e) => {
    e.jf.free();
    e.sf.free();
  });
}

// whole frames: the image work around the models (crop, decoding) as well as the models
{
  const { rgba, w, h } = benchPhoto();
  for (const v of ['lite', 'full']) {
    const palm = fs.readFileSync(`${root}models/psi/palm_detection_${v}.onnx`);
    const lm = fs.readFileSync(`${root}models/psi/hand_landmark_${v}.onnx`);
    const trackers = builds.map((b) => load(b, () => ({ detect: new b.glue.HandTracker(palm, lm, true, false, 2), track: new b.glue.HandTracker(palm, lm, false, false, 1) })));
    for (const kind of ['detect', 'track']) {
      const times = builds.map(() => []);
      trackers.forEach((t) => t[kind].processRgba(w, h, rgba));
      for (let i = 0; i < runs; i++) {
        trackers.forEach((t, k) => {
          const t0 = performance.now();
          const r = JSON.parse(t[kind].processRgba(w, h, rgba));
          times[k].push(performance.now() - t0);
          if (r.hands.length !== 1) throw new Error(`${builds[k].label}: ${kind} frame found ${r.hands.length} hands`);
        });
      }
      const first = median(times[0]);
      const cells = builds.map((b, k) => `${b.label}_ms=${median(times[k]).toFixed(2)}`);
      const ratios = builds.slice(1).map((b, k) => `${b.label}/${builds[0].label}=${(median(times[k + 1]) / first).toFixed(2)}`);
      console.log(`frame=${kind}_${v} ${cells.join(' ')} ${ratios.join(' ')}`.trimEnd());
    }
    trackers.forEach((t) => {
      t.detect.free();
      t.track.free();
    });
  }
}
