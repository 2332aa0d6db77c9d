// init({ assetsBase, cache }) in headless Chromium: the package's modules from one place (www/pkg/, the
// page's import map) and every file it loads — the wasm, the models, the tracker's worker script — from
// assetsBase (pkg/): no wasm, model or worker request goes next to the modules; the tracker (in its
// worker, from assetsBase) finds the hand in the real photo; with cache: true the models are kept in the
// Cache API, and a reload loads them from there without a request. Needs pkg/ and www/pkg/ built, Chromium.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serve } from '../../scripts/serve.mjs';
import { repo, CHROMIUM, CHROMIUM_ARGS as ARGS, watchPage } from './fixtures.mjs';

let server;
let browser;
let base;

before(async () => {
  for (const d of ['pkg', 'www/pkg']) if (!fs.existsSync(path.join(repo, d, 'worker.js'))) throw new Error(`${d}/ is missing: build it (scripts/build-package.sh, scripts/build-wasm.sh)`);
  server = await serve(0, { root: repo }).ready;
  base = `http://127.0.0.1:${server.address().port}`;
  browser = await chromium.launch({ executablePath: CHROMIUM, args: ARGS });
});

after(async () => {
  await browser?.close();
  await new Promise((r) => (server ? server.close(r) : r()));
});

/** Loads the page, inits with assetsBase /pkg/ and cache, loads the tracker and the flow networks, tracks the photo. */
async function visit(page) {
  const requests = [];
  const onRequest = (r) => requests.push(new URL(r.url()).pathname);
  page.context().on('request', onRequest); // the page's and its worker's
  await page.goto(`${base}/tests/browser/pages/assets.html`);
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

test('assetsBase: every file from there; cache: the models from the Cache API on the next visit', { timeout: 180_000 }, async () => {
  const context = await browser.newContext();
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
