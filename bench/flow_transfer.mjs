// What a full stream's shape worker costs the page per answer and per push (package/flow_worker.js,
// package/stream.js), in Node on pkg/ (WASM_PROFILE=wasm-dev bash scripts/build-package.sh, or any
// build): the full fit of the sample's first 2 s (one hand, and two) written and read as HandFlow JSON
// (toJson / fromJson) and in the binary form (toBytes / fromBytes, crate::flow_binary), and
// HandFlow.takeShapeFlow (crate::shape_transfer) of that full fit into the learned fit of the same frames,
// every window (refineFrom absent) and a stream's newest only (refineFrom 0.25 s before the newest frame).
// Median of RUNS (default 10). Run: node bench/flow_transfer.mjs [RUNS]
import fs from 'node:fs';
import { median } from './timing.mjs';

const root = new URL('..', import.meta.url).pathname;
const fhf = await import(`${root}pkg/index.js`); // fhf.wasm: a live binding, set by init()
const { init, fit, loadFlowModels } = fhf;
const runs = Number(process.argv[2] ?? 10);
await init();
await loadFlowModels();

/** Median ms of `runs` calls of `fn` (after one). */
function time(fn) {
  fn();
  const t = [];
  for (let i = 0; i < runs; i++) {
    const t0 = performance.now();
    fn();
    t.push(performance.now() - t0);
  }
  return median(t);
}

const sample = JSON.parse(fs.readFileSync(`${root}www/sample/joints.json`, 'utf8'));
for (const hands of ['right', 'both']) {
  const frames = sample.frames.slice(0, 60).map((f, i) => ({ time: i / 30, hands: hands === 'both' ? f.hands : f.hands.filter((h) => h.handedness === 'right') }));
  const full = await fit(frames, { method: 'full', worker: false });
  const learned = await fit(frames, { method: 'learned', worker: false });
  const json = full.raw.toJson();
  const bytes = full.raw.toBytes();
  const row = { hands, json_kb: json.length / 1e3, bytes_kb: bytes.length / 1e3 };
  row.to_json_ms = time(() => full.raw.toJson());
  row.from_json_ms = time(() => fhf.wasm.HandFlow.fromJson(json).free());
  row.to_bytes_ms = time(() => full.raw.toBytes());
  row.from_bytes_ms = time(() => fhf.wasm.HandFlow.fromBytes(bytes).free());
  const plain = learned.raw.toBytes();
  const copy = time(() => fhf.wasm.HandFlow.fromBytes(plain).free());
  const newest = frames.at(-1).time - 0.25 - learned.timeOffset; // the learned flow's clock
  for (const [key, from] of [['take_all_ms', undefined], ['take_newest_ms', newest]]) {
    let given = 0;
    row[key] = time(() => {
      const f = fhf.wasm.HandFlow.fromBytes(plain);
      given = f.takeShapeFlow(full.raw, learned.timeOffset - full.timeOffset, from);
      f.free();
    }) - copy;
    row[key.replace('_ms', '_windows')] = given;
  }
  console.log(Object.entries(row).map(([k, v]) => `${k}=${typeof v === 'number' && !Number.isInteger(v) ? v.toFixed(2) : v}`).join(' '));
  full.free();
  learned.free();
}
