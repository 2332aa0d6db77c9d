// tract-wasm built with +simd128 against +simd128,+relaxed-simd (fused multiply-add in tract-linalg's
// wasm matrix kernels), interleaved run by run on each Ψ model in Node: the measurement behind the
// decision not to ship a relaxed-SIMD build yet (README, Benchmarks). Run by bench/relaxed_simd.sh,
// which builds both; Node 20 needs --experimental-wasm-relaxed-simd (the script passes it).
//   node --experimental-wasm-relaxed-simd bench/relaxed_simd.mjs SIMD_DIR RELAXED_DIR [RUNS]
import fs from 'node:fs';
import path from 'node:path';
import { median } from './timing.mjs';

const [simdDir, relaxedDir] = process.argv.slice(2, 4).map((d) => path.resolve(d));
const runs = Number(process.argv[4] ?? 20);
const root = new URL('..', import.meta.url).pathname;
const load = async (dir) => {
  const m = await import(path.join(dir, 'fourier_hand_flow.js'));
  m.initSync({ module: fs.readFileSync(path.join(dir, 'fourier_hand_flow_bg.wasm')) });
  return m;
};
const [a, b] = [await load(simdDir), await load(relaxedDir)];
for (const [name, side, outputs] of [['palm_detection_full', 192, 2], ['palm_detection_lite', 192, 2], ['hand_landmark_full', 224, 4], ['hand_landmark_lite', 224, 4]]) {
  const bytes = fs.readFileSync(`${root}models/psi/${name}.onnx`);
  const [ma, mb] = [new a.ModelBench(bytes, side, outputs), new b.ModelBench(bytes, side, outputs)];
  const [ta, tb] = [[], []];
  ma.run();
  mb.run();
  for (let i = 0; i < runs; i++) {
    let t = performance.now();
    ma.run();
    ta.push(performance.now() - t);
    t = performance.now();
    mb.run();
    tb.push(performance.now() - t);
  }
  ma.free();
  mb.free();
  const [x, y] = [median(ta), median(tb)];
  console.log(`model=${name} simd128_ms=${x.toFixed(2)} relaxed_ms=${y.toFixed(2)} relaxed/simd128=${(y / x).toFixed(2)}`);
}
