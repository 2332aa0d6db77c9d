// examples/three in headless Chromium (SwiftShader WebGL2), served from the repository root by
// scripts/serve.mjs: the package from pkg/, three from node_modules/ through the page's import map.
// The hands render in both halves (BufferGeometry from flow.mesh(t), SkinnedMesh from
// flow.boneMatrices(t) + bindDisplacements(t), fitted with the full method), the two agree vertex for
// vertex (three.js's CPU skinning), the wasm build
// was chosen by feature detection (and the non-SIMD core build renders the same), the Ψ worker
// runs in the browser, and the page logs no errors.
// Needs pkg/ (scripts/build-package.sh), www/sample/joints.json, node_modules/three, /usr/bin/chromium.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serve } from '../../scripts/serve.mjs';
import { repo, results, CHROMIUM, CHROMIUM_ARGS as ARGS, PHOTO, watchPage } from './fixtures.mjs';

let server;
let browser;
let page;
let base;
const problems = [];

before(async () => {
  if (!fs.existsSync(path.join(repo, 'pkg/index.js'))) throw new Error('pkg/ is missing: run WASM_PROFILE=wasm-dev bash scripts/build-package.sh');
  fs.mkdirSync(results, { recursive: true });
  server = await serve(0, { root: repo }).ready;
  base = `http://127.0.0.1:${server.address().port}`;
  browser = await chromium.launch({ executablePath: CHROMIUM, args: ARGS });
  page = await browser.newPage({ viewport: { width: 1000, height: 500 } });
  watchPage(page, problems);
});

after(async () => {
  await browser?.close();
  await new Promise((r) => (server ? server.close(r) : r()));
});

test('the three.js example renders the hands both ways, and they agree (shape flow included)', { timeout: 240_000 }, async () => {
  await page.goto(`${base}/examples/three/?method=full`);
  await page.waitForFunction(() => window.__example?.ready || window.__example?.error, null, { timeout: 120_000 });
  const error = await page.evaluate(() => window.__example.error);
  if (error) {
    await page.screenshot({ path: path.join(results, 'three-example-error.png') });
    throw new Error(`the example failed: ${error}\n${problems.join('\n')}`);
  }
  const info = await page.evaluate(() => ({ ...window.__example.info, tracks: window.__example.flow.trackCount, start: window.__example.flow.startTime, end: window.__example.flow.endTime }));
  assert.equal(info.simdSupported, true, 'Chromium has wasm SIMD (wasm-feature-detect)');
  assert.equal(info.simd, true, 'the SIMD build was chosen');
  assert.equal(info.tracks, 2);
  // the full method: the SkinnedMesh carries the shape flow through bindDisplacements(t)
  const shape = await page.evaluate(() => {
    const ex = window.__example;
    const t = (ex.flow.startTime + ex.flow.endTime) / 2;
    const d = ex.flow.bindDisplacements(t, 0);
    return { has: ex.flow.hasShapeFlow, method: ex.flow.method, max: Math.max(...d.map(Math.abs)), n: d.length };
  });
  assert.equal(shape.method, 'full');
  assert.equal(shape.has, true);
  assert.ok(shape.max > 5e-4, `the shape flow moves the rest pose by up to ${shape.max} m`);

  // it animates
  await page.waitForFunction(() => window.__example.frames > 10, null, { timeout: 30_000 });

  const stats = async (t) =>
    page.evaluate((tt) => {
      const ex = window.__example;
      ex.setTime(tt);
      const gl = ex.renderer.getContext();
      const w = gl.drawingBufferWidth;
      const h = gl.drawingBufferHeight;
      const px = new Uint8Array(w * h * 4);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
      const bg = [0x20, 0x24, 0x2a];
      const halves = [0, 0];
      for (let y = 0; y < h; y++) {
        for (let x = 0; x < w; x++) {
          const i = 4 * (y * w + x);
          if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 30) halves[x < w / 2 ? 0 : 1]++;
        }
      }
      return { w, h, halves, agreement: ex.agreement() };
    }, t);
  for (const f of [0.3, 0.7]) {
    const t = info.start + f * (info.end - info.start);
    const s = await stats(t);
    const half = (s.w * s.h) / 2;
    console.log(`# t ${t.toFixed(2)} s: hand pixels ${s.halves[0]} (BufferGeometry) / ${s.halves[1]} (SkinnedMesh) of ${half} per half; max vertex distance between them ${s.agreement.toExponential(2)} m`);
    for (const n of s.halves) {
      assert.ok(n > 0.004 * half, `${n} hand pixels in a half`);
      assert.ok(n < 0.6 * half, `${n} hand pixels: nothing but hand?`);
    }
    assert.ok(Math.abs(s.halves[0] - s.halves[1]) < 0.1 * Math.max(...s.halves), 'both halves show the same hands');
    assert.ok(s.agreement < 1e-5, `BufferGeometry vs SkinnedMesh: ${s.agreement} m`);
  }
  await page.screenshot({ path: path.join(results, 'three-example.png') });
  assert.deepEqual(problems, [], 'no console errors, page errors or failed requests');
});

test('the package in the browser: the tracker in its module worker finds the hand in a photo', { timeout: 180_000 }, async () => {
  const photo = `data:image/jpeg;base64,${fs.readFileSync(PHOTO).toString('base64')}`;
  const r = await page.evaluate(async (src) => {
    const { createTracker, fromMediaPipe } = await import('fourier-hand-flow');
    const img = new Image();
    img.src = src;
    await img.decode();
    const tracker = await createTracker({ model: 'lite', staticMode: true });
    try {
      const fromImage = await tracker.process(img, { time: 1 });
      const bitmap = await createImageBitmap(img);
      const fromBitmap = await tracker.process(bitmap, { time: 2 });
      const canvas = document.createElement('canvas');
      canvas.width = img.naturalWidth;
      canvas.height = img.naturalHeight;
      const g = canvas.getContext('2d');
      g.drawImage(img, 0, 0);
      const fromImageData = await tracker.process(g.getImageData(0, 0, canvas.width, canvas.height), { time: 3 });
      const fromCanvas = await tracker.process(canvas, { time: 4 });
      let malformed = null;
      try {
        fromMediaPipe({ landmarks: [[]], worldLandmarks: [[]], handedness: [[]] }, { width: 10, height: 10 });
      } catch (e) {
        malformed = e.message;
      }
      return { inWorker: tracker.inWorker, bitmapUsable: bitmap.width > 0, frames: [fromImage, fromBitmap, fromImageData, fromCanvas].map((f) => ({ time: f.time, hands: f.hands.length, handedness: f.hands[0]?.handedness, wrist: f.hands[0]?.imageLandmarks[0], ms: f.ms, size: [f.width, f.height] })), malformed };
    } finally {
      tracker.close();
    }
  }, photo);
  console.log(`# worker tracker: ${JSON.stringify(r.frames)}`);
  assert.equal(r.inWorker, true, 'Ψ runs in a module worker');
  assert.equal(r.bitmapUsable, true, "the caller's ImageBitmap is not detached");
  for (const f of r.frames) {
    assert.equal(f.hands, 1, `one hand at time ${f.time}`);
    assert.deepEqual(f.size, [480, 640]);
  }
  const w0 = r.frames[0].wrist;
  for (const f of r.frames) assert.ok(Math.hypot(f.wrist[0] - w0[0], f.wrist[1] - w0[1]) < 3, `every source gives the same landmarks (${f.wrist} vs ${w0})`);
  assert.match(r.malformed, /landmarks\[0\] must be 21 landmarks/);
  assert.deepEqual(problems, []);
});

test('the example on the non-SIMD core build (?simd=0) draws the same picture', { timeout: 180_000 }, async () => {
  const core = await browser.newPage({ viewport: { width: 1000, height: 500 } });
  const mine = [];
  watchPage(core, mine);
  try {
    await core.goto(`${base}/examples/three/?simd=0`);
    await core.waitForFunction(() => window.__example?.ready || window.__example?.error, null, { timeout: 120_000 });
    assert.equal(await core.evaluate(() => window.__example.error), null);
    const hash = (p) =>
      p.evaluate(() => {
        const ex = window.__example;
        ex.setTime((ex.flow.startTime + ex.flow.endTime) / 2);
        const gl = ex.renderer.getContext();
        const px = new Uint8Array(gl.drawingBufferWidth * gl.drawingBufferHeight * 4);
        gl.readPixels(0, 0, gl.drawingBufferWidth, gl.drawingBufferHeight, gl.RGBA, gl.UNSIGNED_BYTE, px);
        let lit = 0;
        for (let i = 0; i < px.length; i += 4) if (Math.abs(px[i] - 0x20) + Math.abs(px[i + 1] - 0x24) + Math.abs(px[i + 2] - 0x2a) > 30) lit++;
        return { build: ex.info.build, simd: ex.info.simd, lit };
      });
    // the same method on both (the core build has no networks): LPF
    await page.goto(`${base}/examples/three/`);
    await page.waitForFunction(() => window.__example?.ready || window.__example?.error, null, { timeout: 120_000 });
    const a = await hash(page);
    const b = await hash(core);
    console.log(`# SIMD build: ${a.lit} hand pixels; core build: ${b.lit}`);
    assert.equal(a.build, 'simd');
    assert.equal(b.build, 'core');
    assert.ok(Math.abs(a.lit - b.lit) <= 0.01 * a.lit, `${a.lit} vs ${b.lit} hand pixels`);
    assert.deepEqual(mine, []);
  } finally {
    await core.close();
  }
});
