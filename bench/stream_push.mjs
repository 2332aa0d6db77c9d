// What one push costs a live stream, per method (issue #14: `full` live is held back by the learned
// refit on the page's thread): node bench/stream_push.mjs [--build pkg|www/pkg] [--profile]
// Pushes the bundled sample's first hand (www/sample/joints.json, 30 fps, 241 frames) into a 2 s
// stream frame by frame, as the demo does live, and prints the median and p90 push time after the
// first 3 s (the window full) for LPF and learned, on the calling thread (Node: no workers; the
// package's build under --build, default pkg/). --profile: a V8 CPU profile of the learned pushes
// only, the 15 functions with the most self time (wasm names where the build keeps its name
// section: the wasm-dev build does, the shipped `wasm` profile strips it).
import fs from 'node:fs';
import inspector from 'node:inspector/promises';

const arg = (name, dflt) => {
  const i = process.argv.indexOf(name);
  return i < 0 ? dflt : process.argv[i + 1];
};
const build = arg('--build', 'pkg');
const profile = process.argv.includes('--profile');
const nets = arg('--joint-flow', '')
  .split(',')
  .filter(Boolean);
const root = new URL('..', import.meta.url);
const { init, createStream, loadFlowModels } = await import(new URL(`${build}/index.js`, root));
await init();
const doc = JSON.parse(fs.readFileSync(new URL('www/sample/joints.json', root)));
const frames = doc.frames.map((f, i) => ({ time: i / doc.fps, hands: f.hands.slice(0, 1) }));
const session = profile ? new inspector.Session() : null;
session?.connect();

const runs = [{ method: 'lpf' }, ...(nets.length ? nets.map((net) => ({ method: 'learned', net })) : [{ method: 'learned' }])];
for (const { method, net } of runs) {
  if (method === 'learned') await loadFlowModels({ shape: false, jointFlow: net ? new Uint8Array(fs.readFileSync(net)) : undefined });
  const stream = await createStream({ window: 2, lead: 1 / 30, method });
  const ms = [];
  const profiled = session && method === 'learned';
  if (profiled) {
    await session.post('Profiler.enable');
    await session.post('Profiler.start');
  }
  for (const f of frames) {
    const t0 = performance.now();
    stream.push(f);
    ms.push(performance.now() - t0);
  }
  const tail = ms.slice(3 * doc.fps).sort((a, b) => a - b);
  console.log(`method=${method}${net ? ` net=${net}` : ''} push_ms_median=${tail[tail.length >> 1].toFixed(2)} push_ms_p90=${tail[Math.floor(0.9 * tail.length)].toFixed(2)} pushes=${tail.length}`);
  stream.free();
  if (profiled) {
    const { profile: p } = await session.post('Profiler.stop');
    const self = new Map();
    p.samples.forEach((id, i) => self.set(id, (self.get(id) ?? 0) + p.timeDeltas[i]));
    const byName = new Map();
    for (const n of p.nodes) {
      const name = n.callFrame.functionName || '(anonymous)';
      byName.set(name, (byName.get(name) ?? 0) + (self.get(n.id) ?? 0));
    }
    const total = [...byName.values()].reduce((a, b) => a + b, 0);
    for (const [name, us] of [...byName].sort((a, b) => b[1] - a[1]).slice(0, 15)) {
      console.log(`  ${(us / 1000).toFixed(1).padStart(8)} ms ${((100 * us) / total).toFixed(1).padStart(5)} %  ${name.slice(0, 110)}`);
    }
  }
}
