// The npm package's Ψ worker (pkg/worker.js) in Node, on the real wasm: the script is loaded
// in-process with a stand-in `self` and talks to the real WorkerClient (package/shared.js) through a
// stand-in Worker. One tracker per worker: a second init is refused with a clear Error and the first
// tracker keeps working. A trap in the wasm (simulated: HandTracker#processRgba throws a
// WebAssembly.RuntimeError, as a Rust panic does) is answered as a crash, and every later request
// (frames, reset) is refused with the same message, whatever the wasm would do now; bitmaps of
// refused frames are closed. The inline tracker (createTracker in Node) does the same.
// A request the worker cannot deserialize (messageerror) is reported instead of left unanswered.
// As a fitter (fit()'s learned and full fits in browsers, a full stream's shape worker) it fits joints
// documents with the networks, as fit() does here; and a stream's refits (refit "worker"), its stride
// scores round-tripped. With deferSearch (issue #14) a frame on which the search for another hand is
// due is answered without the palm model and the pool asks the worker for that search afterwards: the
// second hand of a two-hand frame is tracked from the next frame on.
// Needs pkg/ (scripts/build-package.sh) with the lite models.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const pkg = path.join(repo, 'pkg');
const url = (p) => pathToFileURL(path.join(pkg, p)).href;
const { WorkerClient } = await import(url('shared.js'));
const { PoolTracker } = await import(url('pool.js'));
const { decodeRgba } = await import('./photo.mjs');
const glue = await import(url('wasm/simd/fourier_hand_flow.js')); // the module the worker imports
const fhf = await import(url('index.js'));

const model = (n) => new Uint8Array(fs.readFileSync(path.join(pkg, 'models', `${n}.onnx`)));
const OPTIONS = { staticMode: true, mirrored: false, maxHands: 2, redetectEvery: 1 };
const CRASH_MESSAGE = /^the tracker crashed \(RuntimeError: unreachable\) and cannot be used again: close it and create a new one$/;
const CRASHED = { message: CRASH_MESSAGE };
const gray = { width: 64, height: 48, data: new Uint8Array(64 * 48 * 4).fill(128) };

let module;
let loaded = 0;

before(async () => {
  module = await WebAssembly.compile(fs.readFileSync(path.join(pkg, 'wasm/simd/fourier_hand_flow_bg.wasm')));
  await fhf.init();
});

/** Makes HandTracker#processRgba trap (as a Rust panic does) until the returned function is called. */
function trapping() {
  const proto = glue.HandTracker.prototype;
  const real = proto.processRgba;
  let traps = 0;
  proto.processRgba = function () {
    traps++;
    throw new WebAssembly.RuntimeError('unreachable');
  };
  return () => {
    proto.processRgba = real;
    return traps;
  };
}

/**
 * A fresh instance of pkg/worker.js (a module per query string) behind a stand-in Worker, and the
 * WorkerClient talking to it: posts are delivered asynchronously, both ways, until terminate().
 */
async function startWorker() {
  const worker = {
    onmessage: null,
    onerror: null,
    onmessageerror: null,
    terminated: false,
    sent: [],
    postMessage(msg) {
      this.sent.push(msg);
      setTimeout(() => this.terminated || scope.onmessage({ data: msg }));
    },
    terminate() {
      this.terminated = true;
    },
  };
  const answers = [];
  const scope = {
    postMessage(data) {
      answers.push(data);
      setTimeout(() => worker.terminated || worker.onmessage?.({ data }));
    },
  };
  globalThis.self = scope;
  await import(`${url('worker.js')}?instance=${++loaded}`);
  assert.equal(typeof scope.onmessage, 'function', 'the worker script listens');
  const client = new WorkerClient(worker, { failure: (m) => new Error(`the tracker worker failed: ${m}`), afterClose: () => new Error('tracker: used after close()') });
  return { worker, scope, client, answers };
}

const init = (client) => client.call({ type: 'init', module, palm: model('palm_detection_lite'), landmark: model('hand_landmark_lite'), options: OPTIONS });
const frame = (client, f = gray) => client.call({ type: 'frame', time: 0, width: f.width, height: f.height, data: new Uint8Array(f.data) });

const started = [];
after(() => {
  for (const w of started) w.client.close(new Error('closed'));
  delete globalThis.self;
});

test('the worker runs Ψ on RGBA frames and keeps working after a bad frame (a plain Error)', async () => {
  const w = await startWorker();
  started.push(w);
  assert.deepEqual(await init(w.client), { ready: true });
  const r = await frame(w.client);
  assert.deepEqual(r.hands, []);
  assert.equal(r.width, 64);
  await assert.rejects(w.client.call({ type: 'frame', time: 0, width: 64, height: 48, data: new Uint8Array(10) }), (e) => e instanceof Error && !/crashed/.test(e.message));
  assert.deepEqual((await frame(w.client)).hands, [], 'a bad frame is not a crash');
});

test('deferSearch: the worker answers a frame before its palm search, which the pool asks for after it', async () => {
  // one hand (left half), then two: halfcurl.jpg and nocurl.jpg side by side (480 × 640 each)
  const photos = ['halfcurl.jpg', 'nocurl.jpg'].map((f) => decodeRgba(path.join(repo, 'tests/data/photos', f)));
  const composite = (n) => {
    const [width, height] = [960, 640];
    const data = new Uint8Array(width * height * 4).fill(40);
    for (let i = 0; i < n; i++) for (let y = 0; y < height; y++) data.set(photos[i].data.subarray(y * 480 * 4, (y + 1) * 480 * 4), (y * width + 480 * i) * 4);
    return { width, height, data };
  };
  const [one, two] = [composite(1), composite(2)];
  const run = async (deferSearch) => {
    const w = await startWorker();
    started.push(w);
    const options = { staticMode: false, mirrored: false, maxHands: 2, redetectEvery: 1, redetectMax: 1, deferSearch };
    await w.client.call({ type: 'init', module, palm: model('palm_detection_lite'), landmark: model('hand_landmark_lite'), options });
    // a pool member over the real worker (WorkerTracker's protocol: frame, then search when due)
    const member = {
      crashed: null,
      capture: async (src, time) => [{ type: 'frame', time, width: src.width, height: src.height, data: new Uint8Array(src.data) }, []],
      send: (msg) => w.client.call(msg),
      search: () => w.client.call({ type: 'search' }),
      reset: () => w.client.call({ type: 'reset' }),
      close: () => {},
    };
    const pool = new PoolTracker([member]);
    const frames = [];
    for (const [i, f] of [one, one, two, two, two].entries()) {
      const r = await pool.process(f, { time: i / 30 });
      assert.equal('searchDue' in r, false, 'the caller gets the frame as the inline tracker gives it');
      frames.push([r.hands.length, r.runs[0]]);
    }
    // what the pool sent the worker, in order (a search goes right after its frame's answer)
    const sent = w.worker.sent.filter((m) => m.type !== 'init').map((m) => m.type[0]).join('');
    return { frames, sent, counted: pool.searches };
  };
  // inline: the palm model in each frame until both hands are tracked, then none
  assert.deepEqual(await run(false), { frames: [[1, 1], [1, 1], [2, 1], [2, 0], [2, 0]], sent: 'fffff', counted: 0 });
  // deferred: frame 0 finds the first hand (nothing tracked: palm inline); frames 1 and 2 are answered
  // without the palm model, each search after its answer; frame 2's finds the second hand, tracked from frame 3
  assert.deepEqual(await run(true), { frames: [[1, 1], [1, 0], [1, 0], [2, 0], [2, 0]], sent: 'ffsfsff', counted: 2 });
});

test('a second init is refused with a clear Error, and the first tracker keeps working', async () => {
  const w = await startWorker();
  started.push(w);
  await init(w.client);
  // before, the second init replaced the tracker and leaked the first one's models in the wasm heap
  await assert.rejects(init(w.client), { message: 'the worker already has a tracker or networks: a second init would leak the first (create another worker instead)' });
  assert.deepEqual((await frame(w.client)).hands, [], 'the first tracker still answers');
  // two inits at once: the second is refused while the first is still loading
  const w2 = await startWorker();
  started.push(w2);
  const [a, b] = await Promise.allSettled([init(w2.client), init(w2.client)]);
  assert.equal(a.status, 'fulfilled');
  assert.equal(b.status, 'rejected');
  assert.match(b.reason.message, /already has a tracker/);
  // after close the worker may be given a tracker again
  await w2.client.call({ type: 'close' });
  assert.deepEqual(await init(w2.client), { ready: true });
});

test('as a fitter the worker fits joints documents with the networks and answers in the binary form', async () => {
  // what fit()'s worker and a full stream's shape worker do (package/flow_worker.js): the networks once, then documents
  const w = await startWorker();
  started.push(w);
  const nets = { type: 'init-flows', module, jointFlow: model('joint_flow'), shapeFlow: model('shape_flow') };
  assert.deepEqual(await w.client.call(nets), { ready: true });
  await assert.rejects(init(w.client), /already has a tracker or networks/);
  await assert.rejects(frame(w.client), /has no tracker yet/);
  const sample = JSON.parse(fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8'));
  const text = JSON.stringify({ fps: sample.fps, frames: sample.frames.slice(0, 60) });
  await fhf.loadFlowModels();
  // fit()'s fits (stride 3 and "auto") and a stream's refit with its stride scores: the flows of this thread
  // (in Node the worker script shares its wasm instance)
  for (const [method, autoStride] of [['full', false], ['learned', true], ['full', true]]) {
    const { bytes, ms } = await w.client.call({ type: 'fit', text, method, autoStride });
    assert.ok(bytes instanceof Uint8Array && ms > 0);
    const flow = fhf.wasm.HandFlow.fromBytes(bytes);
    assert.equal(flow.method, method);
    assert.equal(flow.hasShapeFlow(), method === 'full');
    const here = await fhf.fit(text, { method, stride: autoStride ? 'auto' : 3 });
    assert.equal(flow.toJson(), here.raw.toJson(), `${method}, autoStride ${autoStride}`);
    flow.free();
    here.free();
  }
  const memory = new Float64Array(5).fill(NaN);
  const scored = fhf.wasm.HandFlow.fromBytes((await w.client.call({ type: 'fit', text, method: 'full', memory })).bytes);
  assert.ok(scored.hasShapeFlow());
  scored.free();
  // bad documents and methods are plain Errors, not crashes
  await assert.rejects(w.client.call({ type: 'fit', text: '{"fps": 30}', method: 'full' }), (e) => e instanceof Error && !/crashed/.test(e.message));
  await assert.rejects(w.client.call({ type: 'fit', text, method: 'lpf' }), /fits the methods "learned" and "full"/);
  // a fitter given only the joint flow network fits "learned" and refuses "full"
  const j = await startWorker();
  started.push(j);
  await j.client.call({ type: 'init-flows', module, jointFlow: model('joint_flow') });
  assert.ok((await j.client.call({ type: 'fit', text, method: 'learned', autoStride: true })).bytes.length > 0);
  await assert.rejects(j.client.call({ type: 'fit', text, method: 'full' }), /no shape flow network/);
  // a stream's refit (refit "worker"): the stride scores go in and come back updated, the flow is this
  // thread's HandFlow.fitStreamLearned with the same scores; a fitter without networks refits LPF only
  const jn = new fhf.wasm.JointFlow(model('joint_flow'));
  for (const [client, method] of [[j.client, 'learned'], [null, 'lpf']]) {
    let c = client;
    if (!c) {
      const none = await startWorker();
      started.push(none);
      assert.deepEqual(await none.client.call({ type: 'init-flows', module }), { ready: true });
      await assert.rejects(none.client.call({ type: 'refit', text, method: 'learned', memory: new Float64Array(5).fill(NaN), score: true }), /no joint flow network/);
      await assert.rejects(none.client.call({ type: 'fit', text, method: 'learned' }), /no joint flow network/);
      c = none.client;
    }
    const sent = new Float64Array(5).fill(NaN);
    const answer = await c.call({ type: 'refit', text, method, memory: sent, score: true, refineFrom: 1 });
    const mine = new Float64Array(5).fill(NaN);
    const here = method === 'lpf' ? fhf.wasm.HandFlow.fitStream(text, mine, true) : fhf.wasm.HandFlow.fitStreamLearned(text, mine, true, jn, 1);
    assert.ok(answer.memory.some((x) => !Number.isNaN(x)), `${method}: the scores came back updated`);
    assert.deepEqual([...answer.memory], [...mine], `${method}: the scores this thread's refit folds in`);
    const flow = fhf.wasm.HandFlow.fromBytes(answer.bytes);
    assert.equal(flow.toJson(), here.toJson(), `${method}: the flow this thread's refit gives`);
    flow.free();
    here.free();
    await assert.rejects(c.call({ type: 'refit', text, method: 'full', memory: sent, score: true }), /refits streams of the methods "lpf" and "learned"/);
    await assert.rejects(c.call({ type: 'refit', text, method, score: true }), /a refit needs memory/);
  }
  jn.free();
});

test('a trap in the wasm is a crash: that frame and every later request reject, bitmaps of refused frames are closed', async () => {
  const w = await startWorker();
  started.push(w);
  await init(w.client);
  const restore = trapping();
  let traps;
  try {
    await assert.rejects(frame(w.client), CRASHED);
  } finally {
    traps = restore(); // the wasm works again: the worker must not use it anyway
  }
  assert.equal(traps, 1);
  const trapAnswer = w.answers.at(-1);
  assert.equal(trapAnswer.crashed, true, 'the answer says it crashed');
  // the client refuses by itself now (nothing more is posted) ...
  const posted = w.worker.sent.length;
  await assert.rejects(frame(w.client), CRASHED);
  await assert.rejects(w.client.call({ type: 'reset' }), CRASHED);
  assert.equal(w.worker.sent.length, posted, 'the client posts nothing to a crashed worker');
  // ... and so does the worker, for requests that were already on their way
  const bitmap = { closed: 0, close() { this.closed++; } };
  const answers = w.answers.length;
  w.scope.onmessage({ data: { id: 99, type: 'frame', time: 0, bitmap } });
  w.scope.onmessage({ data: { id: 100, type: 'frame', time: 0, width: 64, height: 48, data: new Uint8Array(gray.data) } });
  w.scope.onmessage({ data: { id: 101, type: 'init', module, palm: model('palm_detection_lite'), landmark: model('hand_landmark_lite'), options: OPTIONS } });
  await new Promise((r) => setTimeout(r, 20));
  const later = w.answers.slice(answers);
  assert.deepEqual(later.map((a) => [a.id, a.ok, a.crashed]), [[99, false, true], [100, false, true], [101, false, true]]);
  for (const a of later) assert.match(a.error, CRASH_MESSAGE);
  assert.equal(bitmap.closed, 1, "a refused frame's bitmap is closed");
  // close is still answered (the client terminates the worker)
  w.scope.onmessage({ data: { id: 102, type: 'close' } });
  await new Promise((r) => setTimeout(r, 20));
  assert.deepEqual(w.answers.at(-1), { id: 102, ok: true, result: {} });
});

test('a frame whose bitmap arrives before the tracker is refused and the bitmap closed', async () => {
  const w = await startWorker();
  started.push(w);
  const bitmap = { closed: 0, close() { this.closed++; } };
  await assert.rejects(w.client.call({ type: 'frame', time: 0, bitmap }), { message: 'the worker has no tracker yet' });
  assert.equal(bitmap.closed, 1);
});

test('a request the worker cannot deserialize (messageerror) is reported: what is pending rejects', async () => {
  const w = await startWorker();
  started.push(w);
  assert.equal(typeof w.scope.onmessageerror, 'function', 'the worker listens for messageerror');
  // a pending call whose request is the one that could not be read: it would wait for ever
  const pending = new Promise((resolve, reject) => {
    w.worker.postMessage = function (msg) {
      this.sent.push(msg);
      setTimeout(() => w.scope.onmessageerror({ data: null }));
    };
    w.client.call({ type: 'frame' }).then(resolve, reject);
  });
  await assert.rejects(pending, /could not be deserialized \(messageerror\)/);
  assert.equal(w.client.pending, 0);
});

test('the inline tracker (Node) turns a trap into a crash too: that call and every later one reject; close() does not touch the wasm', async () => {
  const tracker = await fhf.createTracker({ model: 'lite', staticMode: true });
  assert.equal(tracker.inWorker, false);
  assert.deepEqual((await tracker.process(gray, { time: 0 })).hands, []);
  const restore = trapping();
  try {
    await assert.rejects(tracker.process(gray, { time: 1 }), (e) => CRASH_MESSAGE.test(e.message) && e.cause instanceof WebAssembly.RuntimeError);
  } finally {
    restore();
  }
  // before, the next frame ran on the stopped tracker (here it would even succeed)
  await assert.rejects(tracker.process(gray, { time: 2 }), CRASHED);
  assert.throws(() => tracker.processSync(gray, { time: 3 }), CRASHED);
  await assert.rejects(tracker.reset(), CRASHED);
  const free = glue.HandTracker.prototype.free;
  let freed = 0;
  glue.HandTracker.prototype.free = function () {
    freed++;
    return free.call(this);
  };
  try {
    tracker.close();
  } finally {
    glue.HandTracker.prototype.free = free;
  }
  assert.equal(freed, 0, 'a crashed tracker is not freed (that would run on the stopped instance)');
  await assert.rejects(tracker.process(gray, { time: 4 }), CRASHED, 'still the crash after close()');
  // a new tracker works
  const fresh = await fhf.createTracker({ model: 'lite', staticMode: true });
  try {
    assert.deepEqual((await fresh.process(gray, { time: 5 })).hands, []);
  } finally {
    fresh.close();
  }
});
