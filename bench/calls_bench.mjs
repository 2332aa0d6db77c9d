// The npm package's per-call costs in Node (pkg/, the SIMD build): an export that returns a constant
// (the JS → wasm call's own overhead), flow.joints, and flow.fillJointPoses with and without radii, on the
// sample clip, per hand per call: median of 5 × N calls, side by side in one run. Prints one JSON line.
//   node bench/calls_bench.mjs [N=20000]      needs pkg/ (scripts/build-package.sh), www/sample/joints.json
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const fhf = await import(pathToFileURL(path.join(repo, 'pkg/index.js')).href);
const info = await fhf.init();
const flow = await fhf.fit(JSON.parse(fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8')));
const N = Number(process.argv[2] ?? 20000);
const poses = new Float32Array(400);
const radii = new Float32Array(25);
const ts = Array.from({ length: 97 }, (_, i) => flow.startTime + (i / 97) * (flow.endTime - flow.startTime));
const rows = {
  constant_export: () => { for (let i = 0; i < N; i++) fhf.wasm.templateVertexCount(); },
  joints: () => { for (let i = 0; i < N; i++) flow.joints(ts[i % 97], i & 1); },
  fill_joint_poses: () => { for (let i = 0; i < N; i++) flow.fillJointPoses(ts[i % 97], i & 1, poses); },
  fill_joint_poses_radii: () => { for (let i = 0; i < N; i++) flow.fillJointPoses(ts[i % 97], i & 1, poses, radii); },
};
const times = Object.fromEntries(Object.keys(rows).map((k) => [k, []]));
for (let rep = 0; rep < 5; rep++) {
  for (const [k, run] of Object.entries(rows)) {
    const t0 = performance.now();
    run();
    times[k].push(((performance.now() - t0) * 1000) / N);
  }
}
const median = (a) => [...a].sort((x, y) => x - y)[a.length >> 1];
const out = { bench: 'calls', build: info.build, calls: N };
for (const k of Object.keys(rows)) out[`${k}_us`] = Number(median(times[k]).toFixed(3));
console.log(JSON.stringify(out));
