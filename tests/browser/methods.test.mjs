// The demo's method switch (raw / LPF / learned / full) in headless Chromium: each refits the
// sample (and an upload) with its method, the page keeps drawing both hands, raw shows the input
// joints themselves (piecewise constant), learned uses the joint flow network from
// pkg/models/joint_flow.onnx, full adds the shape flow network (or, while pkg/models/shape_flow.onnx
// is not built, says so and keeps the previous method).
// Needs www/pkg (scripts/build-wasm.sh), www/sample/joints.json and /usr/bin/chromium.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serve } from '../../scripts/serve.mjs';
import { repo, results, CHROMIUM, CHROMIUM_ARGS as ARGS, watchPage, openDemo, uploadFinished } from './fixtures.mjs';

let server;
let browser;
let page;
const problems = [];
const sample = JSON.parse(fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8'));
const hasShape = fs.existsSync(path.join(repo, 'www/pkg/models/shape_flow.onnx'));

before(async () => {
  fs.mkdirSync(results, { recursive: true });
  server = await serve(0).ready;
  browser = await chromium.launch({ executablePath: CHROMIUM, args: ARGS });
  page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
  watchPage(page, problems);
  await openDemo(page, server, problems);
});

after(async () => {
  await browser?.close();
  await new Promise((r) => (server ? server.close(r) : r()));
});

/** Switches the method with the select, as a user does, and waits for the refit. */
async function choose(method) {
  await page.selectOption('#method', method);
  await page.waitForFunction((m) => window.__fhf.method === m && window.__fhf.flow?.method === (m === 'lpf' ? 'lpf' : m) && document.getElementById('loading').hidden, method, { timeout: 120_000 });
}

const FRAME = 100; // a frame index of the sample, well inside the clip

test('the method switch refits the sample: raw, LPF, learned, full', { timeout: 300_000 }, async () => {
  assert.equal(await page.evaluate(() => window.__fhf.method), 'lpf');
  assert.equal(await page.evaluate(() => window.__fhf.flow.method), 'lpf');
  const t = FRAME / sample.fps;
  const jointsAt = (tt) =>
    page.evaluate((x) => {
      const f = window.__fhf.flow;
      return Array.from({ length: f.trackCount }, (_, i) => ({ side: f.handedness(i), joints: Array.from(f.joints(x, i)) }));
    }, tt);
  const lpf = await jointsAt(t);

  await choose('raw');
  const raw = await jointsAt(t);
  const between = await jointsAt(t + 0.3 / sample.fps);
  const input = sample.frames[FRAME].hands;
  let worst = 0;
  for (const { side, joints } of raw) {
    const want = input.find((h) => h.handedness.toLowerCase() === side).joints.flat();
    joints.forEach((v, i) => (worst = Math.max(worst, Math.abs(v - want[i]))));
    assert.deepEqual(between.find((b) => b.side === side).joints, joints, 'raw is constant between frames');
  }
  assert.ok(worst < 1e-6, `raw shows the input joints (max |Δ| ${worst})`);
  assert.equal(await page.evaluate(() => window.__fhf.pixelStats().hands), 2);
  const rawVsLpf = Math.max(...raw[0].joints.map((v, i) => Math.abs(v - lpf[0].joints[i])));
  assert.ok(rawVsLpf > 1e-4, 'raw differs from LPF (the noise is not smoothed)');

  await choose('learned');
  const learned = await jointsAt(t);
  const learnedVsLpf = Math.max(...learned[0].joints.map((v, i) => Math.abs(v - lpf[0].joints[i])));
  assert.ok(learnedVsLpf > 1e-5 && learnedVsLpf < 0.05, `learned refines LPF (max |Δ| ${learnedVsLpf} m)`);
  assert.equal(await page.evaluate(() => window.__fhf.pixelStats().hands), 2);
  console.log(`# at t ${t.toFixed(3)} s: raw − LPF up to ${(rawVsLpf * 1000).toFixed(1)} mm, learned − LPF up to ${(learnedVsLpf * 1000).toFixed(1)} mm`);
  assert.deepEqual(problems, []);

  if (hasShape) {
    await choose('full');
    assert.equal(await page.evaluate(() => window.__fhf.flow.hasShapeFlow), true);
    assert.equal(await page.evaluate(() => window.__fhf.pixelStats().hands), 2);
    assert.deepEqual(problems, []);
  } else {
    assert.equal(await page.evaluate(() => window.__fhf.setMethod('full')), false);
    assert.match(await page.textContent('#error-text'), /shape flow network .*not available/);
    assert.equal(await page.evaluate(() => window.__fhf.method), 'learned', 'the previous method stays');
    assert.equal(await page.inputValue('#method'), 'learned');
    assert.ok(problems.every((p) => /shape_flow\.onnx|status of 404/.test(p)), problems.join("\n"));
    problems.length = 0;
    await page.click('#error-dismiss');
    console.log('# full: pkg/models/shape_flow.onnx not built yet: the page says so and keeps "learned"');
  }

  await choose('lpf');
  assert.deepEqual(await jointsAt(t), lpf, 'back to LPF: the same flow as at the start');
  assert.deepEqual(problems, []);
});

test('the method applies to uploads: a photo fitted with learned, then raw', { timeout: 300_000 }, async () => {
  await choose('learned');
  await page.click('input[name="source"][value="upload"]');
  await page.setInputFiles('#media-file', path.join(repo, 'tests/data/photos/handSrc.jpg'));
  await uploadFinished(page);
  assert.equal(await page.evaluate(() => window.__fhf.upload.status), 'done');
  assert.equal(await page.evaluate(() => window.__fhf.flow.method), 'learned');
  await choose('raw');
  const r = await page.evaluate(() => {
    const f = window.__fhf.flow;
    const detected = window.__fhf.upload.result.hands[0][0].joints.flat();
    const j = Array.from(f.joints(0.5, 0));
    return { method: f.method, err: Math.max(...j.map((v, i) => Math.abs(v - detected[i]))), overlay: window.__fhf.overlayStats().hands };
  });
  assert.equal(r.method, 'raw');
  assert.ok(r.err < 1e-6, `raw shows the detected joints (${r.err})`);
  assert.equal(r.overlay, 1, 'drawn over the photo');
  await choose('lpf');
  assert.deepEqual(problems, []);
});

/** In the page: draws at t and counts each compare pane's foreground pixels (read in the same task). */
function comparePanesAt(t) {
  const f = window.__fhf;
  f.setTime(t);
  f.draw();
  return f.compare.panes.map((p) => {
    const gl = p.canvas.getContext('webgl2');
    const w = gl.drawingBufferWidth;
    const h = gl.drawingBufferHeight;
    const px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let fg = 0;
    for (let i = 0; i < px.length; i += 4) if (Math.abs(px[i] - px[0]) + Math.abs(px[i + 1] - px[1]) + Math.abs(px[i + 2] - px[2]) > 24) fg++;
    return { method: p.method, caption: p.canvas.parentElement.querySelector('figcaption').textContent, jitter: p.jitter, flowMethod: p.flow?.method, fraction: fg / (w * h), w, h };
  });
}

test('compare: raw, LPF and learned side by side on the same joints; raw jitters, the flows do not', { timeout: 300_000 }, async () => {
  await page.click('.segmented label:has-text("Sample")');
  await page.waitForFunction(() => window.__fhf.source === 'sample' && window.__fhf.flow?.trackCount === 2);
  await page.check('#compare-toggle');
  await page.waitForFunction(() => window.__fhf.compare.on && window.__fhf.compare.panes?.every((p) => p.flow) && document.getElementById('loading').hidden, null, { timeout: 120_000 });
  const panes = await page.evaluate(comparePanesAt, FRAME / sample.fps);
  console.log(`# compare: ${panes.map((p) => `${p.method} ${p.jitter.toFixed(2)} m/s² (${(100 * p.fraction).toFixed(1)} % of ${p.w}×${p.h} drawn)`).join(', ')}`);
  assert.deepEqual(panes.map((p) => p.method), ['raw', 'lpf', 'learned']);
  assert.deepEqual(panes.map((p) => p.flowMethod), ['raw', 'lpf', 'learned']);
  for (const p of panes) {
    assert.ok(p.fraction > 0.01, `${p.method}: hands cover ${(100 * p.fraction).toFixed(2)} % of its pane`);
    assert.match(p.caption, /jitter \d+\.\d m\/s²/);
  }
  const [raw, lpf, learned] = panes.map((p) => p.jitter);
  assert.ok(raw > 3 * lpf && raw > 3 * learned, `fingertip jitter raw ${raw}, LPF ${lpf}, learned ${learned} m/s²`);
  // the main view's method is independent, its canvas hidden under the panes
  assert.equal(await page.evaluate(() => getComputedStyle(document.getElementById('view')).visibility), 'hidden');
  // one orbit for all three: a drag on the right pane turns the shared view
  const yaw0 = await page.evaluate(() => window.__fhf.state.view.yaw);
  const box = await page.locator('.compare-pane[data-method="learned"] canvas').boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 80, box.y + box.height / 2, { steps: 4 });
  await page.mouse.up();
  assert.ok((await page.evaluate(() => window.__fhf.state.view.yaw)) > yaw0 + 0.1, 'dragging a pane orbits');
  await page.evaluate(() => window.__fhf.setView(0, 0, 0.45));
  await page.evaluate((t) => (window.__fhf.setTime(t), window.__fhf.draw()), FRAME / sample.fps);
  await page.screenshot({ path: path.join(results, 'compare.png') });
  // off again: the main view is back with both hands, the compared flows are freed
  await page.uncheck('#compare-toggle');
  await page.waitForFunction(() => !window.__fhf.compare.on);
  const off = await page.evaluate(() => ({ hidden: document.getElementById('compare').hidden, flows: window.__fhf.compare.panes.map((p) => p.flow), hands: window.__fhf.pixelStats().hands }));
  assert.equal(off.hidden, true);
  assert.deepEqual(off.flows, [null, null, null]);
  assert.equal(off.hands, 2);
  assert.deepEqual(problems, []);
});
