// The package's createRenderer() (package/renderer.js over the wasm WebGL2 Renderer) in headless
// Chromium (SwiftShader WebGL2), served from the repository root by scripts/serve.mjs, pkg/ through
// the import map of tests/browser/pages/renderer.html: draw(t) inside the flow returns the hand
// count and paints pixels, outside it returns 0 and only clears; absolute times after a timeOffset
// ≠ 0 (frames at 1000 s on) draw the same picture; the HandFlow may be freed after setFlow (the
// renderer keeps a copy); setFlow(null) shows nothing; errors name the call; the core build renders too.
// Needs pkg/ (scripts/build-package.sh), www/sample/joints.json, /usr/bin/chromium.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { repo, watchPage, servedSuite } from './fixtures.mjs';

const served = servedSuite({ needs: ['pkg/index.js'] });

/** Opens the test page and runs the checks in it with the build `simd` picks; returns what they saw. */
async function run(simd) {
  const page = await served.browser.newPage();
  const problems = [];
  watchPage(page, problems);
  try {
    await page.goto(`${served.base}/tests/browser/pages/renderer.html`);
    const r = await page.evaluate(async (useSimd) => {
      const { init, fit, createRenderer, HandRenderer, HandFlow } = await import('fourier-hand-flow');
      const info = await init({ simd: useSimd });
      const sample = await (await fetch('/www/sample/joints.json')).json();
      const canvas = document.getElementById('view');
      const renderer = createRenderer(canvas, { showJoints: false });
      const gl = renderer.context;
      /** Draws at t and counts the pixels that differ from the background (read in the same task). */
      const shot = (t) => {
        const hands = renderer.draw(t);
        const w = gl.drawingBufferWidth;
        const h = gl.drawingBufferHeight;
        const px = new Uint8Array(w * h * 4);
        gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
        const bg = [Math.round(0.07 * 255), Math.round(0.08 * 255), Math.round(0.11 * 255)];
        let lit = 0;
        for (let i = 0; i < px.length; i += 4) if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 24) lit++;
        return { hands, lit };
      };
      const errors = {};
      const catching = (name, fn) => {
        try {
          fn();
          errors[name] = null;
        } catch (e) {
          errors[name] = `${e.name}: ${e.message}`;
        }
      };

      // before any flow: nothing drawn
      const empty = shot(0);
      // a flow at the sample's own times (offset 0)
      const a = await fit(sample);
      renderer.setFlow(a);
      renderer.setView(0, 0, 0.6);
      const mid = (a.startTime + a.endTime) / 2;
      const inside = { ...shot(mid), expected: a.sample(mid).length };
      const after = shot(a.endTime + 5);
      const before = shot(a.startTime - 5);
      const aOffset = a.timeOffset;

      // the same frames at 1000 s on: timeOffset ≠ 0, absolute times draw
      const frames = sample.frames.map((f, i) => ({ time: 1000 + i / sample.fps, hands: f.hands }));
      const b = await fit(frames);
      const bInfo = { offset: b.timeOffset, start: b.startTime, end: b.endTime, expected: b.sample(1000 + mid).length };
      renderer.setFlow(b);
      b.free(); // the renderer keeps its own copy
      const shifted = { ...shot(1000 + mid), timeOffset: renderer.timeOffset, hasFlow: renderer.hasFlow };
      const relative = shot(mid); // the flow's own (relative) time is outside it now
      const captured = renderer.capturePositions(1000 + mid, 'right')?.length ?? 0;
      const capturedOutside = renderer.capturePositions(mid, 'right');

      renderer.setFlow(null);
      const cleared = { ...shot(1000 + mid), hasFlow: renderer.hasFlow };
      renderer.setFlow(a);
      const again = shot(mid);

      catching('drawNaN', () => renderer.draw(NaN));
      catching('setFlowObject', () => renderer.setFlow({}));
      catching('setFlowFreed', () => renderer.setFlow(b));
      catching('setViewBad', () => renderer.setView(0, 'x', 1));
      catching('overlayBad', () => renderer.setCameraOverlay(500));
      catching('textureBad', () => renderer.setTexture(2, 2, new Uint8Array(3)));
      catching('notCanvas', () => createRenderer({}));
      const c2d = document.createElement('canvas');
      c2d.getContext('2d');
      catching('twoD', () => createRenderer(c2d));
      catching('construct', () => new HandRenderer());
      renderer.setTexture(2, 2, new Uint8ClampedArray(16).fill(200));
      renderer.setTextureEnabled(true);
      const texture = { size: renderer.textureSize, enabled: renderer.textureEnabled, max: renderer.maxTextureSize };
      const antialias = renderer.antialias;
      const vp = renderer.viewProjection().length;
      renderer.setCameraOverlay();
      renderer.free();
      catching('afterFree', () => renderer.draw(mid));
      a.free();
      return { info, empty, inside, after, before, aOffset, bInfo, shifted, relative, captured, capturedOutside, cleared, again, errors, texture, antialias, vp, flowClass: typeof HandFlow };
    }, simd);
    return { ...r, problems };
  } finally {
    await page.close();
  }
}

test('createRenderer: draw(t) at absolute times paints the hands inside the flow and nothing outside', { timeout: 180_000 }, async () => {
  const r = await run(undefined);
  console.log(`# ${r.info.build} build: ${r.inside.hands} hands, ${r.inside.lit} pixels at the middle; offset flow ${r.shifted.hands} hands, ${r.shifted.lit} pixels (timeOffset ${r.bInfo.offset})`);
  assert.equal(r.info.build, 'simd');
  assert.deepEqual(r.empty, { hands: 0, lit: 0 }, 'no flow: only cleared');
  assert.equal(r.aOffset, 0);
  assert.ok(r.inside.hands > 0, 'hands at the middle of the clip');
  assert.equal(r.inside.hands, r.inside.expected, 'draw returns the hands present (HandFlow.sample)');
  assert.ok(r.inside.lit > 0.005 * 320 * 240, `${r.inside.lit} hand pixels`);
  assert.deepEqual(r.after, { hands: 0, lit: 0 }, 'after the flow: nothing drawn');
  assert.deepEqual(r.before, { hands: 0, lit: 0 }, 'before the flow: nothing drawn');

  assert.ok(Math.abs(r.bInfo.offset - 1000) < 1, `timeOffset ${r.bInfo.offset}`);
  assert.ok(r.bInfo.start >= 999 && r.bInfo.end > 1000, `absolute range ${r.bInfo.start}..${r.bInfo.end}`);
  assert.equal(r.shifted.timeOffset, r.bInfo.offset);
  assert.equal(r.shifted.hasFlow, true);
  assert.equal(r.shifted.hands, r.bInfo.expected, 'after free() of the HandFlow the renderer still draws its copy');
  assert.equal(r.shifted.hands, r.inside.hands);
  assert.ok(Math.abs(r.shifted.lit - r.inside.lit) <= 0.05 * r.inside.lit, `the same picture at 1000 s + t: ${r.shifted.lit} vs ${r.inside.lit} pixels`);
  assert.deepEqual(r.relative, { hands: 0, lit: 0 }, "the flow's relative time is not drawn");
  assert.ok(r.captured > 3000, `capturePositions at an absolute time: ${r.captured} floats`);
  assert.equal(r.capturedOutside, null);
  assert.deepEqual(r.cleared, { hands: 0, lit: 0, hasFlow: false }, 'setFlow(null): nothing drawn');
  assert.deepEqual(r.again, { hands: r.inside.hands, lit: r.again.lit });
  assert.ok(Math.abs(r.again.lit - r.inside.lit) <= 0.05 * r.inside.lit);

  assert.match(r.errors.drawNaN, /^TypeError: HandRenderer\.draw: t must be a finite number/);
  assert.match(r.errors.setFlowObject, /^TypeError: HandRenderer\.setFlow: expected a HandFlow/);
  assert.match(r.errors.setFlowFreed, /^Error: HandFlow: used after free\(\)/);
  assert.match(r.errors.setViewBad, /^TypeError: HandRenderer\.setView: pitch must be a finite number/);
  assert.match(r.errors.overlayBad, /^RangeError: HandRenderer\.setCameraOverlay/);
  assert.match(r.errors.textureBad, /^RangeError: HandRenderer\.setTexture: 2 × 2 RGBA needs 16 bytes, got 3/);
  assert.match(r.errors.notCanvas, /^TypeError: createRenderer: expected an HTMLCanvasElement/);
  assert.match(r.errors.twoD, /^Error: createRenderer: the canvas gives no WebGL2 context/);
  assert.match(r.errors.construct, /^TypeError: HandRenderer: use createRenderer\(\)/);
  assert.match(r.errors.afterFree, /^Error: HandRenderer\.draw: used after free\(\)/);
  assert.deepEqual(r.texture.size, [2, 2]);
  assert.equal(r.texture.enabled, true);
  assert.ok(r.texture.max >= 2048);
  assert.equal(r.vp, 16);
  assert.equal(r.antialias, false, 'SwiftShader (--disable-gpu): MSAA off by default');
  assert.deepEqual(r.problems, [], 'no console errors, WebGL warnings or failed requests');
});

test('createRenderer works on the non-SIMD core build', { timeout: 180_000 }, async () => {
  const r = await run(false);
  assert.equal(r.info.build, 'core');
  assert.ok(r.inside.hands > 0 && r.inside.lit > 0.005 * 320 * 240, `${r.inside.hands} hands, ${r.inside.lit} pixels`);
  assert.equal(r.shifted.hands, r.inside.hands);
  assert.deepEqual(r.relative, { hands: 0, lit: 0 });
  assert.deepEqual(r.problems, []);
});

// (on the same page: the worker path of createTracker's download progress exists in browsers only)
test('createTracker({ onProgress }) with a worker: the models download here with progress, then go to the worker', { timeout: 180_000 }, async () => {
  const sizes = ['palm_detection_lite.onnx', 'hand_landmark_lite.onnx'].map((f) => fs.statSync(path.join(repo, 'pkg/models', f)).size);
  const page = await served.browser.newPage();
  const problems = [];
  watchPage(page, problems);
  try {
    await page.goto(`${served.base}/tests/browser/pages/renderer.html`);
    const r = await page.evaluate(async () => {
      const { init, createTracker } = await import('fourier-hand-flow');
      await init();
      const calls = [];
      const tracker = await createTracker({ model: 'lite', redetectEvery: 2, onProgress: (p) => calls.push(p) });
      try {
        const frame = await tracker.process(new ImageData(64, 48), { time: 5 });
        return { inWorker: tracker.inWorker, crashed: tracker.crashed, calls, keys: Object.keys(frame).sort(), frame: { time: frame.time, size: [frame.width, frame.height], hands: frame.hands.length, runs: frame.runs.length, ms: typeof frame.ms } };
      } finally {
        tracker.close();
      }
    });
    const total = sizes[0] + sizes[1];
    assert.equal(r.inWorker, true);
    assert.equal(r.crashed, null, 'a fresh tracker is not crashed');
    assert.ok(r.calls.length >= 2, `${r.calls.length} progress calls`);
    let last = -1;
    for (const c of r.calls) {
      assert.equal(c.total, total);
      assert.ok(c.loaded >= last);
      last = c.loaded;
      assert.ok(c.what === 'palm model' || c.what === 'landmark model');
    }
    assert.equal(r.calls.at(-1).loaded, total);
    assert.equal(r.calls.at(-1).fraction, 1);
    assert.deepEqual(r.keys, ['hands', 'height', 'ms', 'runs', 'time', 'width'], 'the same shape as the inline tracker');
    assert.deepEqual(r.frame, { time: 5, size: [64, 48], hands: 0, runs: 2, ms: 'number' });
    assert.deepEqual(problems, []);
  } finally {
    await page.close();
  }
});
