// The demo's trajectory plot (bottom right of the 3D view, the "plot" toggle): the index
// fingertip's image-vertical y of the first track, the raw per-frame joints of the sample vs the
// sampled flow, in headless Chromium. Both series are drawn, the flow curve is much smoother than
// the raw one, it follows the time and it switches off. Screenshot: test-results/plot.png.
// Needs www/pkg (scripts/build-wasm.sh), www/sample/joints.json and /usr/bin/chromium.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serve } from '../../scripts/serve.mjs';
import { repo, results, CHROMIUM, CHROMIUM_ARGS as ARGS, watchPage, webcamClip, openDemo } from './fixtures.mjs';

let server;
let browser;
let page;
const problems = [];
const sample = JSON.parse(fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8'));

before(async () => {
  fs.mkdirSync(results, { recursive: true });
  server = await serve(0).ready;
  const clip = webcamClip();
  browser = await chromium.launch({
    executablePath: CHROMIUM,
    args: [...ARGS, '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream', `--use-file-for-fake-video-capture=${clip}`],
  });
  page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
  watchPage(page, problems);
  await openDemo(page, server, problems);
});

after(async () => {
  await browser?.close();
  await new Promise((r) => (server ? server.close(r) : r()));
});

/** Sets the time and waits for the plot to be redrawn there. */
async function plotAt(t) {
  await page.evaluate((x) => window.__fhf.setTime(x), t);
  await page.waitForFunction((x) => Math.abs(window.__fhf.plotSeries().t - x) < 1e-9, t);
  return page.evaluate(() => ({ series: window.__fhf.plotSeries(), stats: window.__fhf.plotStats() }));
}

/** Mean |second difference| of values at equally spaced times. */
function meanD2(v) {
  let s = 0;
  for (let i = 1; i < v.length - 1; i++) s += Math.abs(v[i + 1] - 2 * v[i] + v[i - 1]);
  return s / (v.length - 2);
}

/** The flow curve at times `ts`, linearly interpolated between its dense samples. */
function flowAt(flow, ts) {
  const dt = flow.t[1] - flow.t[0];
  return ts.map((t) => {
    const x = (t - flow.t[0]) / dt;
    const i = Math.max(0, Math.min(flow.v.length - 2, Math.floor(x)));
    const f = x - i;
    return flow.v[i] * (1 - f) + flow.v[i + 1] * f;
  });
}

test('the plot draws the raw joints and the smoother flow of the index fingertip', { timeout: 120_000 }, async () => {
  assert.equal(await page.isChecked('#show-plot'), true, 'the plot is on by default');
  assert.equal(await page.isVisible('#plot'), true);
  // bottom right of the 3D view
  const view = await page.locator('#view').boundingBox();
  const box = await page.locator('#plot').boundingBox();
  assert.ok(box.x > view.x + view.width / 2 && box.y > view.y + view.height / 2, `plot at ${JSON.stringify(box)} in the view ${JSON.stringify(view)}`);
  assert.ok(Math.abs(box.width - 240) < 1 && Math.abs(box.height - 90) < 1, `plot ${box.width}×${box.height}`);

  const t = 4.0;
  const { series, stats } = await plotAt(t);
  assert.equal(series.joint, 8);
  assert.equal(series.axis, 'y');
  assert.ok(Math.abs(series.rate - 120) < 1e-6, `flow sampled at ${series.rate} Hz`);
  assert.deepEqual(series.window, [t - 2.5, t + 0.5]);
  const handedness = await page.evaluate(() => window.__fhf.flow.handedness(0));
  assert.equal(series.handedness, handedness);
  // the raw series is the sample's per-frame joints
  assert.ok(series.raw.t.length >= 85 && series.raw.t.length <= 95, `${series.raw.t.length} raw frames in 3 s at 30 fps`);
  series.raw.t.forEach((tt, k) => {
    const i = Math.round(tt * sample.fps);
    const hand = sample.frames[i].hands.find((h) => h.handedness.toLowerCase() === handedness);
    assert.ok(Math.abs(series.raw.v[k] - hand.joints[8][1]) < 1e-6, `raw frame ${i}`);
  });
  // the flow series is HandFlow.jointPositions at 1/120 s
  assert.ok(series.flow.t.length >= 355 && series.flow.t.length <= 361, `${series.flow.t.length} flow samples`);
  const check = await page.evaluate(
    ([tt, want]) => window.__fhf.flow.joints(tt, 0)[3 * 8 + 1] - want,
    [series.flow.t[100], series.flow.v[100]],
  );
  assert.ok(Math.abs(check) < 1e-6, `flow sample = jointPositions (Δ ${check})`);

  // drawn: pixels of both colours
  console.log(`# plot ${stats.width}×${stats.height}: ${stats.raw} raw-coloured, ${stats.flow} flow-coloured of ${stats.drawn} drawn pixels`);
  assert.ok(stats.raw > 100, `${stats.raw} raw-coloured pixels`);
  assert.ok(stats.flow > 150, `${stats.flow} flow-coloured pixels`);

  // smoother: mean |second difference| at the raw frame times
  const raw = meanD2(series.raw.v);
  const flow = meanD2(flowAt(series.flow, series.raw.t));
  console.log(`# mean |Δ²y| at 30 fps: raw ${(raw * 1000).toFixed(2)} mm, flow (LPF) ${(flow * 1000).toFixed(2)} mm (${(raw / flow).toFixed(1)}× smoother)`);
  assert.ok(flow < 0.25 * raw, `flow ${flow} vs raw ${raw}: the flow should be much smoother`);
  await page.locator('#view-pane').screenshot({ path: path.join(results, 'plot.png') });
  assert.deepEqual(problems, []);
});

test('the plot follows the time and the method, and switches off', { timeout: 120_000 }, async () => {
  const a = await plotAt(2.0);
  const b = await plotAt(6.0);
  assert.notDeepEqual(a.series.flow.v, b.series.flow.v, 'another window at another time');
  assert.ok(b.series.raw.t[0] >= 3.5 - 1e-9 && b.series.raw.t.at(-1) <= 6.5 + 1e-9);
  // playing redraws it
  await page.click('#play');
  await page.waitForTimeout(400);
  await page.click('#play');
  const played = await page.evaluate(() => ({ t: window.__fhf.state.t, plotted: window.__fhf.plotSeries().t }));
  assert.ok(Math.abs(played.t - played.plotted) < 0.2, `plotted at ${played.plotted}, t ${played.t}`);

  // raw method: the flow is the raw joints, held
  await page.selectOption('#method', 'raw');
  await page.waitForFunction(() => window.__fhf.flow?.method === 'raw' && document.getElementById('loading').hidden, null, { timeout: 60_000 });
  const r = await plotAt(4.0);
  const held = flowAt(r.series.flow, r.series.raw.t.map((x) => x + 0.2 / sample.fps));
  const worst = Math.max(...held.map((v, i) => Math.abs(v - r.series.raw.v[i])));
  assert.ok(worst < 1e-6, `method raw: the flow curve holds each raw frame (max |Δ| ${worst})`);
  await page.selectOption('#method', 'lpf');
  await page.waitForFunction(() => window.__fhf.flow?.method === 'lpf' && document.getElementById('loading').hidden, null, { timeout: 60_000 });

  await plotAt(4.0);
  await page.uncheck('#show-plot');
  assert.equal(await page.isVisible('#plot-box'), false, 'the toggle hides the plot');
  await page.evaluate(() => window.__fhf.setTime(5));
  await page.waitForTimeout(150);
  assert.equal((await page.evaluate(() => window.__fhf.plotSeries())).t, 4.0, 'not redrawn while off');
  await page.check('#show-plot');
  assert.equal(await page.isVisible('#plot-box'), true);
  assert.equal((await page.evaluate(() => window.__fhf.plotSeries())).t, 5, 'redrawn when switched on');
  assert.ok((await page.evaluate(() => window.__fhf.plotStats())).flow > 150);
  assert.deepEqual(problems, []);
});

test('on the webcam the plot shows Ψ\'s joints and the live flow', { timeout: 240_000 }, async () => {
  await page.click('.segmented label:has-text("Webcam")');
  await page.waitForFunction(() => window.__fhf.live.status !== 'starting', null, { timeout: 120_000 });
  assert.equal(await page.evaluate(() => window.__fhf.live.status), 'running', await page.evaluate(() => window.__fhf.live.error));
  await page.waitForFunction(() => window.__fhf.live.framesWithHands >= 4 && window.__fhf.live.flowOk, null, { timeout: 120_000, polling: 250 });
  // the live state and the plot read together, after the plot caught up with the newest frame
  const r = await page.evaluate(
    () =>
      new Promise((resolve) => {
        const f = window.__fhf;
        const check = () => {
          const s = f.plotSeries();
          if (!f.live.flowOk || s.t !== f.live.t) return requestAnimationFrame(check);
          const side = f.flow.handedness(0);
          const want = f.live.buffer.map((b) => b.hands.filter((h) => h.handedness === side).sort((x, y) => y.score - x.score)[0]?.joints[8][1] ?? null);
          resolve({ series: s, stats: f.plotStats(), want, fps: f.live.fps, side });
        };
        check();
      }),
  );
  const { series, stats, want } = r;
  assert.equal(series.handedness, r.side);
  assert.ok(Math.abs(series.t - series.window[1] + 0.5) < 1e-9, 'the newest frame is the current time');
  // the raw series is the buffer's Ψ joints (the window holds all of its ≤ 2 s)
  assert.equal(series.raw.v.length, want.length, `${series.raw.v.length} raw points, ${want.length} buffered frames`);
  series.raw.v.forEach((v, i) => {
    if (want[i] === null) assert.ok(Number.isNaN(v));
    else assert.ok(Math.abs(v - want[i]) < 1e-6, `frame ${i}: ${v} vs Ψ ${want[i]}`);
  });
  assert.ok(series.flow.v.length > 10, `${series.flow.v.length} flow samples`);
  console.log(`# webcam plot: ${want.length} Ψ frames at ${r.fps.toFixed(1)} fps; ${stats.raw} raw-coloured, ${stats.flow} flow-coloured pixels`);
  assert.ok(stats.raw > 10, `${stats.raw} raw-coloured pixels`);
  assert.ok(stats.flow > 20, `${stats.flow} flow-coloured pixels`);
  await page.click('.segmented label:has-text("Sample")');
  await page.waitForFunction(() => window.__fhf.source === 'sample' && window.__fhf.flow?.trackCount === 2);
  assert.deepEqual(problems, []);
});
