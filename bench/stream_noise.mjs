// The learned joint flow against LPF on the simulated live stream of tests/node/stream-sim.mjs, with the
// synthesised Ψ-like jitter scaled by k (0: noise-free joints, 1: as in the stream test) and the display
// sampling either the window's newest edge (lag 0, lead 0) or 0.5 s inside it. One line per row:
//   noise=K lag_s=L lpf_mm=… learned_mm=… ratio=…
// Needs pkg/ (scripts/build-package.sh; the learned rows use pkg/models/joint_flow.onnx) and a built fhf.
//   node bench/stream_noise.mjs [--stride 3]   (the LPF stream's stride; default the stream's own, "auto")
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { repo, loadClip, run } from '../tests/node/stream-sim.mjs';

const { init } = await import(pathToFileURL(path.join(repo, 'pkg/index.js')).href);
await init();
const at = process.argv.indexOf('--stride');
const stride = at > 0 ? (process.argv[at + 1] === 'auto' ? 'auto' : Number(process.argv[at + 1])) : undefined;
const clip = loadClip();
for (const lag of [0, 0.5]) {
  for (const noise of [0, 0.5, 1, 2, 4]) {
    const row = {};
    for (const method of ['lpf', 'learned']) row[method] = (await run(clip, { lead: 0, method, noise, lag, stride: method === 'lpf' ? stride : undefined })).mpjpe * 1000;
    console.log(`noise=${noise} lag_s=${lag} lpf_mm=${row.lpf.toFixed(2)} learned_mm=${row.learned.toFixed(2)} ratio=${(row.learned / row.lpf).toFixed(2)}`);
  }
}
