// The demo's hosting build (scripts/build-demo.mjs: www/ bundled by Vite into one page module, one
// worker module, hashed assets) in headless Chromium: it loads without an error, each file it needs
// is fetched once (the preloads under the bundle's names match the page's and the package's loads),
// it loads a handful of modules instead of the source page's ~30, the learned and full methods find
// their networks among the hashed assets, and an uploaded photo is tracked by Ψ in the bundled worker.
// Needs www/pkg (scripts/build-wasm.sh), www/sample/joints.json and /usr/bin/chromium.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serve } from '../../scripts/serve.mjs';
import { buildDemo } from '../../scripts/build-demo.mjs';
import { repo, results, CHROMIUM, CHROMIUM_ARGS as ARGS, watchPage, openDemo, uploadFinished } from './fixtures.mjs';

let dir;
let server;
let browser;
let page;
const problems = [];
let loadProblems = [];

before(async () => {
  fs.mkdirSync(results, { recursive: true });
  dir = fs.mkdtempSync(path.join(os.tmpdir(), 'fhf-demo-bundle-'));
  const root = await buildDemo(path.join(dir, 'demo'));
  server = await serve(0, { root }).ready;
  browser = await chromium.launch({ executablePath: CHROMIUM, args: ARGS });
  page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
  watchPage(page, problems);
  await openDemo(page, server, problems, { screenshot: 'bundle-error' });
  loadProblems = problems.splice(0);
});

after(async () => {
  await browser?.close();
  await new Promise((r) => (server ? server.close(r) : r()));
  if (dir) fs.rmSync(dir, { recursive: true, force: true });
});

test('the bundled demo loads: two hands, each file fetched once, a few modules', { timeout: 120_000 }, async () => {
  assert.deepEqual(loadProblems, [], 'no console errors, page errors or failed requests while loading');
  const r = await page.evaluate(() => {
    const names = performance.getEntriesByType('resource').map((e) => new URL(e.name)).filter((u) => u.origin === location.origin).map((u) => u.pathname);
    return { tracks: window.__fhf.flow.trackCount, names, drawn: performance.getEntriesByName('fhf:first-draw').length };
  });
  assert.equal(r.tracks, 2);
  assert.equal(r.drawn, 1, 'the first frame was drawn');
  const counts = new Map();
  for (const n of r.names) counts.set(n, (counts.get(n) ?? 0) + 1);
  for (const [n, c] of counts) assert.equal(c, 1, `${n} fetched ${c} times`);
  const wasm = r.names.filter((n) => /\/assets\/fourier_hand_flow_bg-[^/]+\.wasm$/.test(n));
  assert.equal(wasm.length, 1, `the wasm, under its hashed name: ${r.names.join(' ')}`);
  assert.ok(r.names.includes('/sample/joints.json'), 'the sample, by its path');
  const modules = r.names.filter((n) => n.endsWith('.js'));
  assert.ok(modules.length >= 2 && modules.length <= 3, `modules loaded: ${modules.join(' ')}`);
});

test('the bundled demo runs learned and full (networks among the hashed assets) and Ψ on an upload', { timeout: 300_000 }, async () => {
  for (const method of ['learned', 'full']) {
    await page.selectOption('#method', method);
    await page.waitForFunction((m) => window.__fhf.method === m && window.__fhf.flow?.method === m && document.getElementById('loading').hidden, method, { timeout: 120_000 });
  }
  await page.click('input[name="source"][value="upload"]');
  await page.setInputFiles('#media-file', path.join(repo, 'tests/data/photos/handSrc.jpg'));
  await uploadFinished(page);
  assert.equal(await page.evaluate(() => window.__fhf.upload.status), 'done');
  const nets = await page.evaluate(() => performance.getEntriesByType('resource').map((e) => new URL(e.name).pathname).filter((n) => n.endsWith('.onnx')));
  for (const m of ['joint_flow', 'shape_flow', 'palm_detection_full', 'hand_landmark_full']) {
    assert.ok(nets.some((n) => new RegExp(`/assets/${m}-[^/]+\\.onnx$`).test(n)), `${m} loaded from the bundle's assets: ${nets.join(' ')}`);
  }
  assert.deepEqual(problems, []);
});
