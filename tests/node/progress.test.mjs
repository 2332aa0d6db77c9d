// Download progress of the npm package (pkg/) in Node: init({ onProgress }) on the wasm file,
// loadFlowModels({ onProgress }) and createTracker({ onProgress }) over a local http server
// (scripts/serve.mjs: Content-Length), a server without Content-Length (total 0) and file paths;
// the bytes of both files together, calls starting once both sizes are known, the last one with
// loaded === total. And a fresh tracker's `crashed` (null) and the shape of process()'s result.
// Needs pkg/ (WASM_PROFILE=wasm-dev bash scripts/build-package.sh).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { serve } from '../../scripts/serve.mjs';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const pkgDir = path.join(repo, 'pkg');
if (!fs.existsSync(path.join(pkgDir, 'index.js'))) throw new Error('pkg/ is missing: run WASM_PROFILE=wasm-dev bash scripts/build-package.sh');
const { init, createTracker, loadFlowModels } = await import(pathToFileURL(path.join(pkgDir, 'index.js')).href);
const models = path.join(pkgDir, 'models');
const size = (name) => fs.statSync(path.join(models, name)).size;

let server;
let base;
let chunked;
let chunkedBase;
let initCalls;
const trackers = [];

before(async () => {
  server = await serve(0, { root: models }).ready;
  base = `http://127.0.0.1:${server.address().port}`;
  // the same files without a Content-Length (chunked transfer encoding)
  chunked = http.createServer((req, res) => {
    const file = path.join(models, path.basename(decodeURIComponent(new URL(req.url, 'http://localhost').pathname)));
    if (!fs.existsSync(file)) {
      res.writeHead(404).end();
      return;
    }
    res.writeHead(200, { 'Content-Type': 'application/octet-stream' });
    fs.createReadStream(file, { highWaterMark: 1 << 18 }).pipe(res);
  });
  await new Promise((r) => chunked.listen(0, '127.0.0.1', r));
  chunkedBase = `http://127.0.0.1:${chunked.address().port}`;
  initCalls = [];
  await init({ onProgress: (p) => initCalls.push(p) });
});

after(async () => {
  for (const t of trackers) t.close();
  await new Promise((r) => server.close(r));
  await new Promise((r) => chunked.close(r));
});

/** The calls' invariants: loaded never falls, total stays, fraction = loaded / total (or null), the last has loaded === total. */
function checkCalls(calls, total, whats, label, named = whats) {
  assert.ok(calls.length >= 2, `${label}: ${calls.length} calls`);
  let last = -1;
  for (const c of calls) {
    assert.deepEqual(Object.keys(c).sort(), ['fraction', 'loaded', 'total', 'what'], `${label}: the fields of a call`);
    assert.ok(c.loaded >= last, `${label}: loaded ${c.loaded} after ${last}`);
    last = c.loaded;
    assert.equal(c.total, total, `${label}: total ${c.total}`);
    if (total > 0) assert.equal(c.fraction, c.loaded / total);
    else assert.equal(c.fraction, null);
    assert.ok(whats.includes(c.what), `${label}: what ${JSON.stringify(c.what)}`);
  }
  for (const w of named) assert.ok(calls.some((c) => c.what === w), `${label}: a call names ${w}`);
  return calls.at(-1);
}

test('init({ onProgress }) reports the wasm file (read from the package, in chunks)', () => {
  const wasm = fs.statSync(path.join(pkgDir, 'wasm/simd/fourier_hand_flow_bg.wasm')).size;
  const end = checkCalls(initCalls, wasm, ['wasm (simd build)'], 'init');
  assert.equal(end.loaded, wasm);
  assert.equal(end.fraction, 1);
  assert.equal(initCalls[0].loaded, 0, 'the first call comes before any bytes');
  assert.ok(initCalls.length > 3, `${initCalls.length} calls over ${wasm} bytes`);
});

test('progressParts: a part read whole before the other said its size is still named (the order a busy machine gives)', async () => {
  const { progressParts } = await import(pathToFileURL(path.join(pkgDir, 'core.js')).href);
  const calls = [];
  const [palm, landmark] = progressParts((p) => calls.push(p), ['palm model', 'landmark model'], 'test');
  // the landmark file is read whole (its first, middle and last calls) before the palm file's stat
  landmark(0, 300);
  landmark(200, 300);
  landmark(300, 300);
  palm(0, 100);
  palm(100, 100);
  const end = checkCalls(calls, 400, ['palm model', 'landmark model'], 'race');
  assert.equal(end.loaded, 400);
  assert.deepEqual(calls.map((c) => [c.what, c.loaded]), [['landmark model', 300], ['palm model', 300], ['palm model', 400]]);
});

test('onProgress that is not a function is a TypeError naming the call', async () => {
  await assert.rejects(init({ onProgress: 5 }), { name: 'TypeError', message: /^init: onProgress must be a function, got number/ });
  await assert.rejects(loadFlowModels({ onProgress: 'x' }), { name: 'TypeError', message: /^loadFlowModels: onProgress must be a function/ });
  await assert.rejects(createTracker({ onProgress: {} }), { name: 'TypeError', message: /^createTracker: onProgress must be a function, got object/ });
});

test('loadFlowModels({ onProgress }) over http: both networks together, Content-Length known', async () => {
  const calls = [];
  const r = await loadFlowModels({ jointFlow: `${base}/joint_flow.onnx`, shapeFlow: `${base}/shape_flow.onnx`, onProgress: (p) => calls.push(p) });
  assert.deepEqual(r, { jointFlow: true, shapeFlow: true });
  const total = size('joint_flow.onnx') + size('shape_flow.onnx');
  const end = checkCalls(calls, total, ['joint flow network (models/joint_flow.onnx)', 'shape flow network (models/shape_flow.onnx)'], 'loadFlowModels http');
  assert.equal(end.loaded, total);
  assert.equal(end.fraction, 1);
  // nothing left to load: no calls
  const none = [];
  await loadFlowModels({ onProgress: (p) => none.push(p) });
  assert.deepEqual(none, []);
});

test('loadFlowModels({ onProgress }) without Content-Length: total 0, fraction null, every byte counted', async () => {
  const calls = [];
  await loadFlowModels({ jointFlow: `${chunkedBase}/joint_flow.onnx`, shape: false, onProgress: (p) => calls.push(p) });
  const end = checkCalls(calls, 0, ['joint flow network (models/joint_flow.onnx)'], 'loadFlowModels chunked');
  assert.equal(end.loaded, size('joint_flow.onnx'));
  assert.ok(calls.length > 2, 'progress while the body streams');
});

test('loadFlowModels({ onProgress }) from file paths; a 404 rejects naming the file', async () => {
  const calls = [];
  await loadFlowModels({ jointFlow: path.join(models, 'joint_flow.onnx'), shapeFlow: path.join(models, 'shape_flow.onnx'), onProgress: (p) => calls.push(p) });
  const total = size('joint_flow.onnx') + size('shape_flow.onnx');
  assert.equal(checkCalls(calls, total, ['joint flow network (models/joint_flow.onnx)', 'shape flow network (models/shape_flow.onnx)'], 'loadFlowModels files').loaded, total);
  await assert.rejects(loadFlowModels({ jointFlow: `${base}/missing.onnx`, shape: false, onProgress: () => {} }), /joint flow network .*could not load .*missing\.onnx: HTTP 404/);
});

test('createTracker({ onProgress }) over http and from the package (file URLs): both models together', async () => {
  const calls = [];
  const tracker = await createTracker({ model: 'lite', models: { palm: `${base}/palm_detection_lite.onnx`, landmark: `${base}/hand_landmark_lite.onnx` }, onProgress: (p) => calls.push(p) });
  trackers.push(tracker);
  const total = size('palm_detection_lite.onnx') + size('hand_landmark_lite.onnx');
  assert.equal(checkCalls(calls, total, ['palm model', 'landmark model'], 'createTracker http').loaded, total);

  const own = [];
  const packaged = await createTracker({ model: 'lite', onProgress: (p) => own.push(p) });
  trackers.push(packaged);
  assert.equal(checkCalls(own, total, ['palm model', 'landmark model'], 'createTracker package').loaded, total);

  const unknown = [];
  trackers.push(await createTracker({ model: 'lite', models: { palm: `${chunkedBase}/palm_detection_lite.onnx`, landmark: `${base}/hand_landmark_lite.onnx` }, onProgress: (p) => unknown.push(p) }));
  assert.equal(checkCalls(unknown, 0, ['palm model', 'landmark model'], 'createTracker, one size unknown').loaded, total);

  // bytes passed in count as loaded at once
  const given = [];
  const palm = fs.readFileSync(path.join(models, 'palm_detection_lite.onnx'));
  trackers.push(await createTracker({ model: 'lite', models: { palm, landmark: path.join(models, 'hand_landmark_lite.onnx') }, onProgress: (p) => given.push(p) }));
  // (the palm's one call came before the landmark model's size was known: it is named once as the calls start)
  assert.equal(checkCalls(given, total, ['palm model', 'landmark model'], 'createTracker, bytes given').loaded, total);
  assert.equal(given.filter((c) => c.what === 'palm model').length, 1, 'the given palm bytes are named once');
  assert.ok(given[0].loaded >= palm.length, 'the given bytes are counted from the first call');
});

test('a fresh tracker is not crashed; process() gives {time, width, height, hands, ms, runs}; redetectEvery is passed on', async () => {
  const tracker = await createTracker({ model: 'lite', redetectEvery: 7 });
  trackers.push(tracker);
  assert.equal(tracker.crashed, null);
  assert.equal(tracker.inWorker, false);
  assert.equal(tracker.options.redetectEvery, 7);
  assert.equal(tracker.options.redetectMax, 28, 'redetectMax: 4 × redetectEvery unless given');
  const frame = await tracker.process({ width: 32, height: 24, data: new Uint8Array(32 * 24 * 4).fill(128) }, { time: 3 });
  assert.deepEqual(Object.keys(frame).sort(), ['hands', 'height', 'ms', 'runs', 'time', 'width']);
  assert.equal(frame.time, 3);
  assert.deepEqual([frame.width, frame.height], [32, 24]);
  assert.deepEqual(frame.hands, []);
  assert.equal(frame.runs.length, 2);
  // bad input is not a crash
  await assert.rejects(tracker.process({ width: 2, height: 2, data: new Uint8Array(3) }), /needs 16 bytes/);
  assert.equal(tracker.crashed, null);
  await tracker.reset();
  tracker.close();
  assert.equal(tracker.crashed, null, 'closed is not crashed');
  await assert.rejects(createTracker({ redetectEvery: 0 }), { name: 'RangeError', message: /^createTracker: redetectEvery must be an integer in 1\.\.30/ });
});
