// init({ assetsBase, cache }) in headless Chromium: the package's modules from one place (www/pkg/, the
// page's import map) and every file it loads — the wasm, the models, the tracker's worker script — from
// assetsBase (pkg/): no wasm, model or worker request goes next to the modules; the tracker (in its
// worker, from assetsBase) finds the hand in the real photo; with cache: true the models are kept in the
// Cache API, and a reload loads them from there without a request; process(frame, { latest: true }) keeps the
// newest frame (the ones it replaced resolve to null). Needs pkg/ and www/pkg/ built, Chromium.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { watchPage, servedSuite } from './fixtures.mjs';

const served = servedSuite({ needs: ['pkg/worker.js', 'www/pkg/worker.js'] });

/** Loads the page, inits with assetsBase /pkg/ and cache, loads the tracker and the flow networks, tracks the photo. */
async function visit(page) {
  const requests = [];
  const onRequest = (r) => requests.push(new URL(r.url()).pathname);
  page.context().on('request', onRequest); // the page's and its worker's
  await page.goto(`${served.base}/tests/browser/pages/assets.html`);
  const r = await page.evaluate(async () => {
    const { init, createTracker, loadFlowModels, modelUrl, DEFAULT_CACHE } = await import('fourier-hand-flow');
    const info = await init({ assetsBase: '/pkg/', cache: true });
    const again = await init({ assetsBase: '/www/pkg/' }).then(() => 'accepted', (e) => e.message);
    const tracker = await createTracker({ model: 'lite', staticMode: true });
    await loadFlowModels({ shape: false });
    const bitmap = await createImageBitmap(await (await fetch('/tests/data/photos/halfcurl.jpg')).blob());
    const frame = await tracker.process(bitmap);
    tracker.close();
    const cache = await caches.open(DEFAULT_CACHE ?? 'fourier-hand-flow-models');
    const kept = (await cache.keys()).map((k) => new URL(k.url).pathname).sort();
    return { wasm: info.wasm, model: modelUrl('joint_flow').href, again, hands: frame.hands.length, inWorker: tracker.inWorker, kept };
  });
  page.context().off('request', onRequest);
  return { ...r, requests };
}

/** A fresh page on tests/browser/pages/assets.html (the package under its import map), watched for errors. */
async function assetsPage() {
  const page = await served.browser.newPage();
  const problems = [];
  watchPage(page, problems);
  await page.goto(`${served.base}/tests/browser/pages/assets.html`);
  return { page, problems };
}

test('assetsBase: every file from there; cache: the models from the Cache API on the next visit', { timeout: 180_000 }, async () => {
  const context = await served.browser.newContext();
  const page = await context.newPage();
  const problems = [];
  watchPage(page, problems);
  const first = await visit(page);
  const files = (rs) => rs.filter((p) => /\.(wasm|onnx)$|\/worker\.js$/.test(p));
  console.log(`# assets, first visit: ${files(first.requests).join(' ')}; kept ${first.kept.join(' ')}`);
  assert.match(first.wasm, /\/pkg\/wasm\/simd\/fourier_hand_flow_bg\.wasm$/);
  assert.ok(!first.wasm.includes('/www/'), first.wasm);
  assert.match(first.model, /^http:\/\/127\.0\.0\.1:\d+\/pkg\/models\/joint_flow\.onnx$/);
  assert.match(first.again, /already initialised with assetsBase .*\/pkg\//);
  assert.equal(first.inWorker, true);
  assert.equal(first.hands, 1, 'the tracker (worker from assetsBase) finds the hand');
  assert.deepEqual(files(first.requests).filter((p) => !p.startsWith('/pkg/')), [], 'nothing loaded next to the modules');
  for (const f of ['/pkg/wasm/simd/fourier_hand_flow_bg.wasm', '/pkg/worker.js', '/pkg/models/palm_detection_lite.onnx', '/pkg/models/hand_landmark_lite.onnx', '/pkg/models/joint_flow.onnx']) {
    assert.ok(first.requests.includes(f), `${f} requested`);
  }
  assert.deepEqual(first.kept, ['/pkg/models/hand_landmark_lite.onnx', '/pkg/models/joint_flow.onnx', '/pkg/models/palm_detection_lite.onnx'], 'the three models kept');
  // the next visit (same browser profile): the models come from the Cache API, not the network
  const second = await visit(page);
  console.log(`# assets, second visit: ${files(second.requests).join(' ')}`);
  assert.equal(second.hands, 1);
  assert.deepEqual(second.requests.filter((p) => p.endsWith('.onnx')), [], 'no model requested');
  assert.deepEqual(problems, []);
  await context.close();
});

test('tracker.process(frame, { latest: true }): the newest frame wins, the ones it replaced resolve to null', { timeout: 120_000 }, async () => {
  const { page, problems } = await assetsPage();
  const r = await page.evaluate(async () => {
    const { init, createTracker } = await import('fourier-hand-flow');
    await init();
    // deferSearch off: its search for a second hand after the fifth frame (redetectEvery 4) would keep the
    // worker busy at the close() below, so that `a` waited and `b` replaced it (the rule tested above)
    const tracker = await createTracker({ model: 'lite', deferSearch: false });
    const photo = await createImageBitmap(await (await fetch('/tests/data/photos/halfcurl.jpg')).blob());
    // six frames at once (a camera faster than Ψ): the first runs, the last waits, the four between are dropped
    const calls = Array.from({ length: 6 }, (_, i) => tracker.process(photo, { time: 10 + i / 30, latest: true }));
    const pendingAfterCalls = [];
    await new Promise((res) => setTimeout(res, 0));
    pendingAfterCalls.push(tracker.pending);
    const results = await Promise.all(calls);
    // without latest every frame runs, in order
    const all = await Promise.all([0, 1, 2].map((i) => tracker.process(photo, { time: 20 + i / 30 })));
    const out = {
      results: results.map((f) => (f ? { time: f.time, hands: f.hands.length } : null)),
      dropped: tracker.dropped,
      pending: pendingAfterCalls,
      all: all.map((f) => f.time),
    };
    // close() rejects a waiting frame
    const a = tracker.process(photo, { latest: true });
    const b = tracker.process(photo, { latest: true });
    await new Promise((res) => setTimeout(res, 0));
    tracker.close();
    out.closed = await Promise.allSettled([a, b]).then((s) => s.map((x) => (x.status === 'rejected' ? x.reason.message : 'resolved')));
    return out;
  });
  console.log(`# latest: ${JSON.stringify(r.results)}; dropped ${r.dropped}; pending ${r.pending}`);
  assert.equal(r.results[0]?.time, 10, 'the first frame runs');
  assert.equal(r.results[5]?.time, 10 + 5 / 30, 'the newest frame runs');
  assert.deepEqual(r.results.slice(1, 5), [null, null, null, null], 'the frames between are dropped');
  assert.equal(r.results[5].hands, 1);
  assert.equal(r.dropped, 4);
  assert.ok(r.pending[0] <= 1, `one frame in the worker at a time (${r.pending})`);
  assert.deepEqual(r.all, [20, 20 + 1 / 30, 20 + 2 / 30], 'without latest: every frame, in order');
  assert.deepEqual(r.closed, ['tracker: closed', 'tracker: closed']);
  assert.deepEqual(problems, []);
  await page.close();
});

test('tracker.process(VideoFrame): a clone goes to the worker (the caller may close its frame at once), the same hands as the ImageBitmap, scaled to maxSide there', { timeout: 120_000 }, async () => {
  const { page, problems } = await assetsPage();
  const r = await page.evaluate(async () => {
    const { init, createTracker } = await import('fourier-hand-flow');
    await init();
    const photo = await createImageBitmap(await (await fetch('/tests/data/photos/halfcurl.jpg')).blob());
    const maxDiff = (a, b) => Math.max(...a.hands[0].joints.flatMap((j, i) => j.map((x, k) => Math.abs(x - b.hands[0].joints[i][k]))));
    // what the frames' messages to the worker carry (the page's postMessage, watched)
    const sent = [];
    const post = Worker.prototype.postMessage;
    Worker.prototype.postMessage = function (msg, transfer) {
      if (msg?.type === 'frame') sent.push(msg.bitmap?.constructor.name ?? 'pixels');
      return post.call(this, msg, transfer);
    };
    const out = { sent };
    for (const maxSide of [1280, 320]) {
      const tracker = await createTracker({ model: 'lite', staticMode: true, maxSide });
      const viaBitmap = await tracker.process(photo, { time: 1 });
      const frame = new VideoFrame(photo, { timestamp: 2_500_000 });
      const answer = tracker.process(frame); // its time: the frame's timestamp (µs)
      const openAfterCall = frame.format !== null && frame.displayWidth === photo.width;
      frame.close(); // the caller's to close as soon as process() has returned
      const viaFrame = await answer;
      const closed = new VideoFrame(photo, { timestamp: 0 });
      closed.close();
      const refused = await tracker.process(closed).then(() => 'resolved', (e) => `${e.name}: ${e.message}`);
      tracker.close();
      out[maxSide] = {
        openAfterCall,
        time: viaFrame.time,
        size: [viaFrame.width, viaFrame.height],
        bitmapSize: [viaBitmap.width, viaBitmap.height],
        hands: [viaFrame.hands.length, viaBitmap.hands.length],
        maxDiff: viaFrame.hands.length && viaBitmap.hands.length ? maxDiff(viaFrame, viaBitmap) : null,
        refused,
      };
    }
    return out;
  });
  console.log(`# VideoFrame: ${JSON.stringify(r)}`);
  // per tracker: the ImageBitmap, then the VideoFrame itself (no ImageBitmap made of it on this thread)
  assert.deepEqual(r.sent, ['ImageBitmap', 'VideoFrame', 'ImageBitmap', 'VideoFrame']);
  for (const maxSide of ['1280', '320']) {
    const x = r[maxSide];
    assert.equal(x.openAfterCall, true, 'the caller\'s frame is still open after process() (a clone was sent)');
    assert.equal(x.time, 2.5, 'the time is the frame\'s timestamp');
    assert.deepEqual(x.size, x.bitmapSize, `Ψ saw the frame at the ImageBitmap's size (maxSide ${maxSide})`);
    assert.deepEqual(x.hands, [1, 1]);
    assert.match(x.refused, /TypeError: process: the source has no pixels/);
  }
  assert.deepEqual(r['1280'].size, [480, 640]);
  assert.deepEqual(r['320'].size, [240, 320]);
  // the same pixels at full size; scaled in the worker (canvas drawImage) against createImageBitmap's
  // resize here, the two resamplers differ a little
  assert.ok(r['1280'].maxDiff < 1e-6, `full size: joints ${r['1280'].maxDiff} m from the ImageBitmap's`);
  assert.ok(r['320'].maxDiff < 0.01, `scaled to 320: joints ${r['320'].maxDiff} m from the ImageBitmap's`);
  assert.deepEqual(problems, []);
  await page.close();
});

test('createTracker({ workers: 2 }): two module workers, answers in the order given, the hand handed from one worker to the other', { timeout: 120_000 }, async () => {
  const { page, problems } = await assetsPage();
  const r = await page.evaluate(async () => {
    const { init, createTracker } = await import('fourier-hand-flow');
    await init();
    const pool = await createTracker({ model: 'lite', workers: 2 });
    const photo = await createImageBitmap(await (await fetch('/tests/data/photos/halfcurl.jpg')).blob());
    const out = { workers: pool.workers, inWorker: pool.inWorker, runs: [] };
    // one at a time: the first worker runs the palm model, the second is told its hand
    for (let i = 0; i < 3; i++) out.runs.push((await pool.process(photo, { time: i / 30 })).runs[0]);
    const busy = [];
    const four = [1, 1.1, 1.2, 1.3].map((time) => pool.process(photo, { time }));
    await new Promise((res) => setTimeout(res, 50));
    busy.push(pool.pending);
    out.order = (await Promise.all(four)).map((f) => f.time);
    out.busy = busy;
    const latest = await Promise.all([0, 1, 2, 3, 4].map((i) => pool.process(photo, { time: 2 + i / 30, latest: true })));
    out.latest = latest.map((f) => f && f.time);
    out.dropped = pool.dropped;
    pool.close();
    out.closed = await pool.process(photo).then(() => 'resolved', (e) => e.message);
    return out;
  });
  console.log(`# pool of 2: palm runs ${r.runs}; order ${r.order}; pending ${r.busy}; latest ${JSON.stringify(r.latest)}`);
  assert.equal(r.workers, 2);
  assert.equal(r.inWorker, true);
  assert.deepEqual(r.runs, [1, 0, 0], 'the palm model ran once: the second worker took the hand from the first');
  assert.deepEqual(r.order, [1, 1.1, 1.2, 1.3], 'answers in the order the frames were given');
  assert.equal(r.latest[0], 2);
  assert.equal(r.latest[1], 2 + 1 / 30, 'two frames run at once');
  assert.equal(r.latest[4], 2 + 4 / 30, 'the newest frame runs');
  assert.deepEqual(r.latest.slice(2, 4), [null, null], 'the frames between are dropped');
  assert.equal(r.dropped, 2);
  assert.match(r.closed, /used after close/);
  assert.deepEqual(problems, []);
  await page.close();
});
