// What the Node benchmarks share (wasm_bench.mjs, profile_psi.mjs, live.mjs, shape_flow_models.mjs): onnxruntime-web set up
// as every one of them runs it (wasm backend, 1 thread, SIMD), and the median of timed runs.
import { execFileSync } from 'node:child_process';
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

/** Deterministic stand-in values (a sine of the index): `o + s·sin(12.9898 i)/2`. */
export const rnd = (n, s = 1, o = 0) => Float32Array.from({ length: n }, (_, i) => o + s * Math.sin(i * 12.9898) * 0.5);

/** One window's inputs of the shape flow network for onnxruntime-web, `v` template vertices. */
export const shapeFlowFeed = (v) => ({
  query: new ort.Tensor('float32', rnd(v * 23), [v, 23]),
  posed: new ort.Tensor('float32', rnd(17 * v * 3, 0.1), [1, 17, v, 3]),
  normals: new ort.Tensor('float32', rnd(17 * v * 3), [1, 17, v, 3]),
  joints: new ort.Tensor('float32', rnd(17 * 21 * 3, 0.1), [1, 17, 21, 3]),
  side: new ort.Tensor('float32', new Float32Array(1), [1]),
});

/** How many windows of a flow document (`HandFlow.toJson()`, parsed) the shape flow ran on. */
export const shapeFlowWindows = (doc) => doc.tracks.flatMap((tr) => tr.segments).reduce((n, sg) => n + sg.windows.filter((w) => w.vertices).length, 0);

/**
 * The shape flow's cost per window in one build's tract-wasm (`HandFlow` of its glue): a full fit of
 * `clip` less its learned fit, over the `windows` the shape flow ran on (bench/shape_flow_models.mjs,
 * bench/psi_builds.mjs).
 */
export function shapeFlowWindowMs(HandFlow, clip, jf, sf, windows) {
  const t0 = performance.now();
  HandFlow.fitLearned(clip, jf).free();
  const t1 = performance.now();
  HandFlow.fitFull(clip, jf, sf).free();
  return (performance.now() - t1 - (t1 - t0)) / Math.max(windows, 1);
}

/** The photo the Ψ frame benchmarks run on (tests/data/photos/halfcurl.jpg, 480 × 640), decoded to RGBA by ffmpeg. */
export function benchPhoto() {
  const photo = new URL('../tests/data/photos/halfcurl.jpg', import.meta.url).pathname;
  const rgba = execFileSync('ffmpeg', ['-v', 'error', '-i', photo, '-f', 'rawvideo', '-pix_fmt', 'rgba', 'pipe:1'], { maxBuffer: 1 << 26 });
  return { rgba, w: 480, h: 640 };
}
