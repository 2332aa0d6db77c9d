// LPF's window stride on the simulated live stream of tests/node/stream-sim.mjs (the README's stride table on the
// stream): MPJPE of the displayed pose at lead 0 / 33 / 50 ms and 0.5 s inside the window, for strides 3–6, on the
// noisy stream at 1× and 2× and on clean joints. The stream window is 4 s so that the longest fit window (17
// samples × 6 = 96 frames, 3.2 s) fits; createStream has no stride option, so this script passes one through to
// the core's fitJoints, which the package's LPF fit calls with its stride left undefined.
// Needs pkg/ (scripts/build-package.sh) and a built fhf.
//   node bench/stream_stride.mjs
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { repo, loadClip, run } from '../tests/node/stream-sim.mjs';

const pkg = await import(pathToFileURL(path.join(repo, 'pkg/index.js')).href);
await pkg.init();
const { HandFlow } = pkg.wasm; // the bindings init() loaded (a live export: null before it)
const fitJoints = HandFlow.fitJoints.bind(HandFlow);
let stride;
HandFlow.fitJoints = (text, s, harmonics) => fitJoints(text, s ?? stride, harmonics);
const clip = loadClip();
const mm = (x) => (1000 * x).toFixed(2);
console.log('| stream | stride | lead 0 | 33 ms | 50 ms | 0.5 s inside |');
console.log('|---|---:|---:|---:|---:|---:|');
for (const [input, speed] of [['noisy', 1], ['noisy', 2], ['clean', 1]]) {
  for (stride of [3, 4, 5, 6]) {
    const errs = [];
    for (const lead of [0, 1 / 30, 0.05]) errs.push((await run(clip, { input, speed, lead, window: 4 })).mpjpe);
    errs.push((await run(clip, { input, speed, lead: 0, window: 4, lag: 0.5 })).mpjpe);
    console.log(`| ${input}, ${speed}× | ${stride} | ${errs.map(mm).join(' | ')} |`);
  }
}
