// LPF's window stride on the simulated live stream of tests/node/stream-sim.mjs (the README's stride table on the
// stream): MPJPE of the displayed pose at lead 0 / 33 / 50 ms and 0.5 s inside the window, for strides 2–6 and
// "auto" (the stream's default: chosen on every refit by the forward score, the core's
// window_choice::forward_stride), on the noisy stream at 1× and 2× and on clean joints, with the mean push() time
// (the refit) of each. The stream window is 4 s by default so that the longest fit window (17 samples × 6 = 96
// frames, 3.2 s) fits. Needs pkg/ (scripts/build-package.sh) and a built fhf.
//   node bench/stream_stride.mjs [--window 2] [--seed 4]   (the clip's fhf synth seed)
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { repo, loadClip, run } from '../tests/node/stream-sim.mjs';

await (await import(pathToFileURL(path.join(repo, 'pkg/index.js')).href)).init();

const at = process.argv.indexOf('--window');
const window = at > 0 ? Number(process.argv[at + 1]) : 4;
const seedAt = process.argv.indexOf('--seed');
const seed = seedAt > 0 ? Number(process.argv[seedAt + 1]) : 4;
const clip = loadClip(seed);
const mm = (x) => (1000 * x).toFixed(2);
console.log(`stream window ${window} s, clip seed ${seed}`);
console.log('| stream | stride | lead 0 | 33 ms | 50 ms | 0.5 s inside | push (ms) |');
console.log('|---|---:|---:|---:|---:|---:|---:|');
for (const [input, speed] of [['noisy', 1], ['noisy', 2], ['clean', 1]]) {
  for (const stride of [2, 3, 4, 5, 6, 'auto']) {
    const errs = [];
    let push = 0;
    for (const lead of [0, 1 / 30, 0.05]) {
      const r = await run(clip, { input, speed, lead, window, stride });
      errs.push(r.mpjpe);
      push += r.pushMs / 3;
    }
    errs.push((await run(clip, { input, speed, lead: 0, window, lag: 0.5, stride })).mpjpe);
    console.log(`| ${input}, ${speed}× | ${stride} | ${errs.map(mm).join(' | ')} | ${push.toFixed(2)} |`);
  }
}
