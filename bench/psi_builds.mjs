// Two wasm builds of the package side by side on Ψ's models (issue #14: a change to how tract plans
// them, e.g. crate/src/psi/layout.rs), with onnxruntime-web on the same files: each run times every
// engine once, interleaved run by run, so a machine whose speed drifts biases none of them.
//   node bench/psi_builds.mjs [RUNS] LABEL=PKG_DIR LABEL=PKG_DIR ...   (PKG_DIR: a www/pkg or pkg/ copy)
// One line per model: model=NAME LABEL_ms=… ort_web_ms=… LABEL/ort=… (medians).
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { median, ort } from './timing.mjs';

const root = new URL('..', import.meta.url).pathname;
const runs = Number(process.argv[2] ?? 20);
const builds = process.argv.slice(3).map((a) => ({ label: a.split('=')[0], dir: path.resolve(a.split('=').slice(1).join('=')) }));
if (!builds.length) throw new Error('usage: node bench/psi_builds.mjs [RUNS] LABEL=PKG_DIR ...');
for (const b of builds) {
  // each build's glue is its own module instance (its own wasm memory)
  b.glue = await import(pathToFileURL(path.join(b.dir, 'wasm/simd/fourier_hand_flow.js')).href);
  b.glue.initSync({ module: fs.readFileSync(path.join(b.dir, 'wasm/simd/fourier_hand_flow_bg.wasm')) });
}
for (const [name, side, outputs] of [['palm_detection_full', 192, 2], ['palm_detection_lite', 192, 2], ['hand_landmark_full', 224, 4], ['hand_landmark_lite', 224, 4]]) {
  const bytes = fs.readFileSync(`${root}models/psi/${name}.onnx`);
  const benches = builds.map((b) => new b.glue.ModelBench(bytes, side, outputs));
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
  const o = median(ortTimes);
  const cells = builds.map((b, k) => `${b.label}_ms=${median(times[k]).toFixed(2)}`);
  const ratios = builds.map((b, k) => `${b.label}/ort=${(median(times[k]) / o).toFixed(2)}`);
  console.log(`model=${name} ${cells.join(' ')} ort_web_ms=${o.toFixed(2)} ${ratios.join(' ')}`);
}
