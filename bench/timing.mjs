// What the Node benchmarks share (wasm_bench.mjs, profile_psi.mjs, live.mjs): onnxruntime-web set up
// as every one of them runs it (wasm backend, 1 thread, SIMD), and the median of timed runs.
import * as ort from 'onnxruntime-web';

ort.env.wasm.numThreads = 1;
ort.env.wasm.simd = true;
export { ort };

/** The median of `xs` (a copy is sorted). */
export const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];

/** Median ms of `runs` awaited calls of `fn` after one warm-up call. */
export async function timeMedian(runs, fn) {
  await fn();
  const t = [];
  for (let i = 0; i < runs; i++) {
    const t0 = performance.now();
    await fn();
    t.push(performance.now() - t0);
  }
  return median(t);
}
