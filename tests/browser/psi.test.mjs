// The hand estimator Ψ in the demo page, headless Chromium: the webcam (Chromium's fake camera
// playing a clip made from a real hand photo), a denied and a vanishing camera, and uploads (a
// video decoded frame by frame, a set of photos, a photo without hands).
// Needs www/pkg (scripts/build-wasm.sh, with the models), www/sample/joints.json, ffmpeg and
// /usr/bin/chromium. Screenshots: test-results/webcam.png, webcam-denied.png, upload.png,
// upload-photos.png, upload-no-hands.png.
import { test, before, after, beforeEach } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serve } from '../../scripts/serve.mjs';
import { repo, results, CHROMIUM, CHROMIUM_ARGS as ARGS, watchPage, webcamClip, uploadClip, grayImage, openDemo as openDemoIn, uploadFinished } from './fixtures.mjs';

const photo = (name) => path.join(repo, 'tests/data/photos', name);

let server;
let browser;
const problems = []; // console errors, WebGL errors, page errors, failed requests (of the running test)

before(async () => {
  fs.mkdirSync(results, { recursive: true });
  const clip = webcamClip();
  server = await serve(0).ready;
  browser = await chromium.launch({
    executablePath: CHROMIUM,
    args: [...ARGS, '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream', `--use-file-for-fake-video-capture=${clip}`],
  });
});

beforeEach(() => {
  problems.length = 0;
});

after(async () => {
  await browser?.close();
  await new Promise((r) => (server ? server.close(r) : r()));
});

/** A fresh page with the demo loaded (state "ready"). */
async function openDemo({ initScript } = {}) {
  const page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
  if (initScript) await page.addInitScript(initScript);
  watchPage(page, problems);
  await openDemoIn(page, server, problems);
  return page;
}

const chooseSource = (page, name) => page.click(`.segmented label:has-text("${name}")`);

/** Back to Sample: the bundled clip's two hands are drawn again. */
async function sampleStillWorks(page) {
  await chooseSource(page, 'Sample');
  await page.waitForFunction(() => window.__fhf.source === 'sample' && window.__fhf.flow?.trackCount === 2);
  const s = await page.evaluate(() => ({
    hands: window.__fhf.pixelStats().hands,
    media: document.getElementById('media').hidden,
    state: document.body.dataset.state,
    name: document.getElementById('source-name').textContent,
    play: document.getElementById('play').disabled,
  }));
  assert.equal(s.hands, 2, 'the sample draws two hands again');
  assert.equal(s.media, true, 'the video pane is gone');
  assert.equal(s.state, 'ready');
  assert.equal(s.name, 'sample/joints.json');
  assert.equal(s.play, false, 'play is enabled');
}

/** Bounding box of points [[x, y], ...]. */
function bbox(points) {
  const xs = points.map((p) => p[0]);
  const ys = points.map((p) => p[1]);
  return { x0: Math.min(...xs), y0: Math.min(...ys), x1: Math.max(...xs), y1: Math.max(...ys) };
}

/**
 * In the page: the overlay's drawn pixels against the CPU mesh of the same flow at the same t,
 * projected through the estimator's pinhole (60° horizontal FOV, centred principal point).
 */
function overlayVsCpuMesh() {
  const f = window.__fhf;
  // live: the flow's end (its newest hand); the overlay is drawn again now at t, with the flow the CPU
  // mesh below is taken from (a Ψ result may have replaced the flow since the last draw). Not the last
  // drawn time: on a loaded machine Ψ pauses past the fit's max_gap, which splits the window's track, and
  // the display clock (~0.7 s behind) can then stand in the gap, where the flow has no hand
  const t = f.source === 'webcam' ? f.flow.endTime : f.state.t;
  const o = f.overlayStats(t);
  const { w, h } = f.state.mediaSize;
  const focal = w / 2 / Math.tan(Math.PI / 6);
  let x0 = Infinity;
  let y0 = Infinity;
  let x1 = -Infinity;
  let y1 = -Infinity;
  for (let track = 0; track < f.flow.trackCount; track++) {
    const m = f.flow.positions(t, track) ?? [];
    for (let i = 0; i < m.length; i += 3) {
      const u = Math.max(0, Math.min(w, (focal * m[i]) / m[i + 2] + w / 2));
      const v = Math.max(0, Math.min(h, (focal * m[i + 1]) / m[i + 2] + h / 2));
      x0 = Math.min(x0, u);
      y0 = Math.min(y0, v);
      x1 = Math.max(x1, u);
      y1 = Math.max(y1, v);
    }
  }
  return { overlay: o, cpu: { x0, y0, x1, y1 }, w, h, t };
}

function assertOverlayMatchesCpu(r, label) {
  assert.ok(r.overlay.hands >= 1, `${label}: the overlay drew ${r.overlay.hands} hands`);
  assert.ok(r.overlay.fraction > 0.01, `${label}: the mesh covers ${(100 * r.overlay.fraction).toFixed(2)} % of the overlay`);
  const tol = 0.03 * r.w;
  for (const k of ['x0', 'y0', 'x1', 'y1']) {
    assert.ok(Math.abs(r.overlay.bbox[k] - r.cpu[k]) < tol, `${label}: overlay ${k} ${r.overlay.bbox[k].toFixed(1)} px, the CPU mesh projects to ${r.cpu[k].toFixed(1)} px`);
  }
}

/** An init script: every video frame callback's metadata.captureTime (ms) is kept in window.__captureTimes. */
function recordCaptureTimes() {
  const rvfc = HTMLVideoElement.prototype.requestVideoFrameCallback;
  window.__captureTimes = [];
  HTMLVideoElement.prototype.requestVideoFrameCallback = function (cb) {
    return rvfc.call(this, (now, meta) => {
      if (Number.isFinite(meta?.captureTime)) window.__captureTimes.push(meta.captureTime);
      cb(now, meta);
    });
  };
}

test('webcam (fake camera): landmarks on every frame, the live fit drawn over the video', { timeout: 240_000 }, async () => {
  const page = await openDemo({ initScript: recordCaptureTimes });
  await watchProgress(page);
  await chooseSource(page, 'Webcam');
  await page.waitForFunction(() => window.__fhf.live.status !== 'starting', null, { timeout: 120_000 });
  // the models were streamed with a byte count
  const dl = await page.evaluate(() => ({ models: window.__fhf.state.models.lite, progress: window.__progress }));
  const sizes = ['palm_detection_lite', 'hand_landmark_lite'].map((m) => fs.statSync(path.join(repo, 'www/pkg/models', `${m}.onnx`)).size);
  assert.equal(dl.models.total, sizes[0] + sizes[1], 'Content-Length of both models');
  assert.equal(dl.models.received, dl.models.total, 'every byte counted');
  const totalMb = ((sizes[0] + sizes[1]) / 1e6).toFixed(1); // as the page writes it (status.js mb)
  assert.ok(dl.progress.texts.some((t) => t.startsWith('Downloading the lite hand models… ') && t.endsWith(` / ${totalMb} MB`)), `progress texts (of ${totalMb} MB): ${dl.progress.texts.join(' | ')}`);
  const started = await page.evaluate(() => ({ status: window.__fhf.live.status, error: window.__fhf.live.error, variant: window.__fhf.live.variant }));
  assert.equal(started.status, 'running', `webcam: ${started.error}`);
  assert.equal(started.variant, 'lite', 'auto picks the lite models for the webcam');

  await page.waitForFunction(() => window.__fhf.live.framesWithHands >= 6 && window.__fhf.live.flowOk, null, { timeout: 120_000, polling: 250 });
  const { first, seen } = await page.evaluate(() => ({ first: window.__fhf.live.lastWithHands, seen: window.__fhf.live.framesWithHands }));
  assert.equal(first.width, 640);
  assert.equal(first.height, 480);
  assert.ok(first.hands.length >= 1);
  for (const hand of first.hands) {
    assert.equal(hand.imageLandmarks.length, 21);
    for (const p of hand.imageLandmarks) {
      assert.ok(p[0] >= -2 && p[0] <= 642 && p[1] >= -2 && p[1] <= 482, `landmark (${p[0].toFixed(1)}, ${p[1].toFixed(1)}) inside the 640×480 frame`);
    }
    // the photo (scaled into the middle 360 px of the frame) holds a hand of about 200×330 px
    const b = bbox(hand.imageLandmarks);
    assert.ok(b.x0 > 100 && b.x1 < 540, `hand within the photo's columns: ${JSON.stringify(b)}`);
    assert.ok(b.y1 - b.y0 > 150, `hand height ${b.y1 - b.y0} px`);
    assert.ok(hand.joints.every((j) => j[2] > 0.05 && j[2] < 3), 'joints in front of the camera');
  }

  // a moment later: more frames, the clip zooms and pans so the landmarks move
  await page.waitForFunction((n) => window.__fhf.live.framesWithHands >= n + 4, seen, { timeout: 60_000, polling: 250 });
  const live = await page.evaluate(() => {
    const f = window.__fhf;
    const l = f.live;
    return {
      frames: l.frames,
      withHands: l.framesWithHands,
      fps: l.fps,
      modelMs: l.modelMs,
      fitMs: l.fitMs,
      buffer: l.buffer.length,
      span: l.buffer[l.buffer.length - 1].time - l.buffer[0].time,
      gap: l.buffer.length >= 2 ? l.buffer[l.buffer.length - 1].time - l.buffer[l.buffer.length - 2].time : 0,
      previous: l.buffer.length >= 2 ? l.buffer[l.buffer.length - 2].time : null,
      times: l.buffer.map((f) => 1000 * f.time),
      captureTimes: window.__captureTimes,
      last: l.lastWithHands,
      t: l.t,
      shownT: l.shownT,
      delay: 1000 * l.clock.delay,
      lead: f.state.lead,
      draws: l.draws,
      ticks: l.ticks,
      drawPaced: l.drawPaced,
      inWorker: l.inWorker,
      latencyMs: l.latencyMs,
      endTime: f.flow.endTime,
      tracks: f.flow.trackCount,
      hud: ['hud-model-ms', 'hud-model-fps', 'hud-model-hands', 'hud-fit-ms', 'hud-latency'].map((id) => document.getElementById(id).textContent),
      mirrored: document.getElementById('media-frame').classList.contains('mirrored'),
      play: document.getElementById('play').disabled,
    };
  });
  console.log(
    `# webcam: ${live.withHands}/${live.frames} frames with a hand, Ψ ${live.fps.toFixed(1)} fps, model ${live.modelMs.toFixed(0)} ms, ` +
      `fit ${live.fitMs.toFixed(2)} ms over ${live.buffer} frames (${live.span.toFixed(2)} s), latency ${live.latencyMs.toFixed(0)} ms, ${live.draws} draws; HUD ${live.hud.join(' / ')}`,
  );
  assert.ok(live.withHands >= 0.8 * live.frames, `a hand in ${live.withHands} of ${live.frames} frames`);
  assert.ok(live.fps > 0.5, `Ψ at ${live.fps} fps`);
  assert.ok(live.span <= 2.5, `the rolling buffer spans ${live.span} s`);
  // the frames' times are the camera's capture times (the video frame callbacks' captureTime), not the
  // animation frames that sent them (at most one sent before the first callback, at its send time)
  const captured = new Set(live.captureTimes.map((c) => c.toFixed(3)));
  const notCaptured = live.times.filter((t) => !captured.has(t.toFixed(3)));
  assert.ok(live.captureTimes.length > 0, 'the video frame callbacks give capture times');
  assert.ok(notCaptured.length <= 1, `frame times that are no callback's captureTime: ${notCaptured.length} of ${live.times.length} (${notCaptured.slice(0, 4).map((t) => t.toFixed(1)).join(', ')} ms)`);
  assert.ok(live.tracks >= 1);
  // the newest frame ends the flow, unless Ψ paused longer than the fit's max_gap (0.5 s, at least 2 grid
  // steps at these rates) before it on a loaded machine: then it starts a new run of one frame, which the
  // next frame makes a segment, and the flow still ends at the frame before it
  const endsAtNewest = Math.abs(live.t - live.endTime) < 0.05;
  const pausedBefore = live.gap > 0.4 && Math.abs(live.previous - live.endTime) < 0.05;
  assert.ok(endsAtNewest || pausedBefore, `the newest frame ${live.t} (${live.gap.toFixed(2)} s after the one before) is the flow's end ${live.endTime}`);
  // the display clock: `delay` behind real time (the recent Ψ spacing + latency less the lead),
  // never more than the lead past the newest frame
  assert.ok(live.shownT <= live.t + live.lead + 1e-9, `drawn at ${live.shownT}: at most the lead ${live.lead} past the newest frame ${live.t}`);
  assert.ok(live.shownT >= live.t - live.delay / 1000 - 0.1, `drawn at ${live.shownT}: about the display delay ${live.delay.toFixed(0)} ms behind the newest frame ${live.t} at most`);
  assert.equal(live.inWorker, true, 'Ψ runs in the worker (pkg/worker.js)');
  if (live.drawPaced) {
    // software WebGL: the live view draws when the video presents a new camera frame (liveDraw()
    // "video"), so two results between two camera frames are one draw: every such frame with a flow
    // is drawn, and they are about as many as the results (the first ones have no flow yet)
    assert.ok(live.draws >= Math.min(live.ticks - 1, 0.8 * live.ticks), `the live hand is drawn on each new camera frame (${live.draws} draws, ${live.ticks} frames with a flow)`);
    assert.ok(live.ticks >= 0.5 * live.frames, `the live view drew at the camera's frames (${live.ticks} for ${live.frames} Ψ results)`);
  } else {
    // every Ψ result is drawn on the next animation frame (the first has no flow yet; under load two results
    // may land between animation frames, and then only the newest is drawn)
    assert.ok(live.draws >= Math.min(live.frames - 1, 0.8 * live.frames), `the live hand is drawn for each Ψ result (${live.draws} draws, ${live.frames} Ψ frames)`);
  }
  assert.ok(live.latencyMs > 0 && Number(live.hud[4]) > 0, `capture → hands latency ${live.latencyMs} ms, HUD ${live.hud[4]}`);
  const moved = Math.max(...live.last.hands[0].imageLandmarks.map((p, i) => Math.hypot(p[0] - first.hands[0].imageLandmarks[i][0], p[1] - first.hands[0].imageLandmarks[i][1])));
  assert.ok(moved > 1, `the landmarks follow the moving clip (moved ${moved.toFixed(1)} px)`);
  assert.ok(Number(live.hud[0]) > 0, `model ms read-out ${live.hud[0]}`);
  assert.ok(Number(live.hud[1]) > 0, `fps read-out ${live.hud[1]}`);
  assert.ok(Number(live.hud[2]) >= 1, `hands read-out ${live.hud[2]}`);
  assert.equal(live.mirrored, true, 'the webcam is shown mirrored, overlays with it');
  assert.equal(live.play, true, 'play/scrub are off while live');

  // lead 150 ms: the main thread animates the hand between Ψ results. Counted in the page per
  // animation frame and per result, whatever this machine's speed: every animation frame with a live
  // flow either moved the shown time at ≥ ¼ real time or was held back by a late Ψ result (the clock
  // eases into newest + lead, which it never passes) — no third kind; most frames moved; and results
  // that had two or more animation frames before them had two or more draws.
  // (drawing on every animation frame, as on a GPU: headless Chromium's software WebGL paces the live
  // view by the camera's frames, checked above, and with Ψ keeping up there is nothing between results)
  const moving = await page.evaluate(async () => {
    const f = window.__fhf;
    const paced = f.live.drawPaced;
    f.setLiveDraw('display');
    f.setLead(150);
    const l = f.live;
    const [d0, n0, k0, m0, q0, i0] = [l.draws, l.frames, l.ticks, l.moving, l.late, l.frames];
    await new Promise((r) => setTimeout(r, 2000));
    // the intervals of the results that arrived in these 2 s (each pushed when its result arrived)
    const n = l.frames - i0;
    const intervals = n > 0 ? l.intervals.slice(-n) : [];
    const out = {
      draws: l.draws - d0,
      frames: l.frames - n0,
      ticks: l.ticks - k0,
      moved: l.moving - m0,
      late: l.late - q0,
      intervals,
      ahead: l.shownT - l.t,
      delay: 1000 * l.clock.delay,
      latency: l.latencyMs,
    };
    f.setLead(33.333);
    if (paced) f.setLiveDraw('video');
    return out;
  });
  const multi = moving.intervals.filter((i) => i.ticks >= 2);
  const between = multi.filter((i) => i.draws >= 2);
  console.log(
    `# lead 150 ms: ${moving.draws} live draws in ${moving.ticks} animation frames (${moving.moved} moving, ${moving.late} held back by a late result) for ${moving.frames} Ψ results ` +
      `(latency ${moving.latency.toFixed(0)} ms, display delay ${moving.delay.toFixed(0)} ms); ${between.length}/${multi.length} results with ≥ 2 animation frames before them had ≥ 2 draws; ` +
      `last drawn ${(1000 * moving.ahead).toFixed(0)} ms past the newest frame`,
  );
  assert.ok(moving.frames >= 2 && moving.ticks >= moving.frames, `Ψ results (${moving.frames}) and animation frames (${moving.ticks}) while live`);
  assert.ok(multi.length >= 1, `some Ψ results had two animation frames before them (${JSON.stringify(moving.intervals)})`);
  assert.ok(between.length >= 0.75 * multi.length, `drawn between Ψ results: ${between.length} of ${multi.length} (${JSON.stringify(moving.intervals)})`);
  assert.equal(moving.moved + moving.late, moving.ticks, `each animation frame moved the hand or waited for a late result: ${moving.moved} + ${moving.late} of ${moving.ticks}`);
  assert.ok(moving.moved >= 0.5 * moving.ticks, `the hand moves on most animation frames: ${moving.moved} of ${moving.ticks}`);
  assert.ok(moving.draws >= moving.moved, `a frame that moved drew: ${moving.draws} draws, ${moving.moved} moving`);
  assert.ok(moving.ahead <= 0.15 + 1e-9, `${moving.ahead} s ahead, the lead is 0.15 s`);

  // the mesh overlay has drawn pixels where the CPU mesh projects, and the landmarks are drawn
  const r = await page.evaluate(overlayVsCpuMesh);
  console.log(`# overlay: ${(100 * r.overlay.fraction).toFixed(1)} % of pixels, bbox ${JSON.stringify(r.overlay.bbox)} vs CPU ${JSON.stringify(r.cpu)}`);
  assertOverlayMatchesCpu(r, 'webcam');
  const lmBox = bbox(live.last.hands[0].imageLandmarks);
  const cx = (lmBox.x0 + lmBox.x1) / 2;
  const cy = (lmBox.y0 + lmBox.y1) / 2;
  assert.ok(cx > r.overlay.bbox.x0 && cx < r.overlay.bbox.x1 && cy > r.overlay.bbox.y0 && cy < r.overlay.bbox.y1, 'the mesh covers the landmarks\' centre');
  const lm = await page.evaluate(() => window.__fhf.landmarkCanvasStats());
  assert.ok(lm.drawn > 500, `${lm.drawn} landmark/bone pixels drawn`);
  assert.ok((await page.evaluate(() => window.__fhf.pixelStats().hands)) >= 1, 'the 3D view draws the live hand');

  await page.screenshot({ path: path.join(results, 'webcam.png') });
  assert.deepEqual(problems, []);

  // the method switch while live (after the overlay check above: a switch on a loaded machine can leave
  // the display clock's time in a gap of the new window's flow): a new stream starts from the window so
  // far (one refit, pushAll) and the hand goes on being drawn by that method; raw holds each frame (no lead)
  for (const method of ['raw', 'learned', 'lpf']) {
    const before = await page.evaluate(() => {
      const b = window.__fhf.live.buffer;
      return { frames: b.length, draws: window.__fhf.live.draws, newest: b.length ? b[b.length - 1].time : -Infinity };
    });
    await page.selectOption('#method', method);
    await page.waitForFunction(
      ([m, d]) => {
        const l = window.__fhf.live;
        return l.hands?.method === m && l.flowOk && window.__fhf.flow?.method === m && l.draws >= d + 3;
      },
      [method, before.draws],
      { timeout: 90_000, polling: 100 },
    );
    const after = await page.evaluate(
      (newest) => ({
        frames: window.__fhf.live.buffer.length,
        kept: window.__fhf.live.buffer.filter((f) => f.time <= newest).length,
        shownT: window.__fhf.live.shownT,
        t: window.__fhf.live.t,
        end: window.__fhf.flow.endTime,
        notice: document.getElementById('notice-text')?.textContent ?? '',
      }),
      before.newest,
    );
    console.log(`# live method ${method}: ${before.frames} frames before the switch, ${after.frames} after, ${after.kept} of them from before it; drawn ${(1000 * (after.shownT - after.t)).toFixed(0)} ms from the newest frame`);
    // the new stream starts from the window so far: frames captured before the switch are in it. How
    // many depends on how long the switch took on this machine (the oldest slide out of the ~2 s
    // window meanwhile, the count is not compared); a stream started empty would hold none of them,
    // or only a result that was in flight in one of the Ψ workers
    assert.ok(after.kept >= 3, `${method}: the new stream kept the window (${after.kept} of its ${after.frames} frames from before the switch, ${before.frames} before)`);
    if (method === 'raw') assert.ok(after.shownT <= after.end + 1e-9, `raw is drawn at most at its newest frame (${after.shownT} vs ${after.end})`);
    assert.doesNotMatch(after.notice, /Method/, 'no method error');
  }

  await sampleStillWorks(page);
  const stopped = await page.evaluate(() => ({ stream: window.__fhf.live.stream, running: window.__fhf.live.running, src: !!document.getElementById('video').srcObject }));
  assert.deepEqual(stopped, { stream: null, running: false, src: false }, 'the camera is released');
  assert.deepEqual(problems, []);
  await page.close();
});

test('a camera that disappears mid-stream: a message, and the page stays usable', { timeout: 180_000 }, async () => {
  const page = await openDemo();
  await chooseSource(page, 'Webcam');
  await page.waitForFunction(() => window.__fhf.live.frames >= 2, null, { timeout: 120_000 });
  // what the browser does when the camera is unplugged: the track ends
  await page.evaluate(() => window.__fhf.live.stream.getVideoTracks()[0].dispatchEvent(new Event('ended')));
  await page.waitForSelector('#notice', { state: 'visible' });
  assert.match(await page.textContent('#notice-text'), /camera stopped/i);
  assert.equal(await page.evaluate(() => window.__fhf.live.status), 'ended');
  assert.equal(await page.evaluate(() => document.body.dataset.state), 'ready');
  // choosing Webcam again retries
  await chooseSource(page, 'Webcam');
  await page.waitForFunction(() => window.__fhf.live.status === 'running' && window.__fhf.live.frames >= 1, null, { timeout: 120_000 });
  assert.equal(await page.isVisible('#notice'), false, 'the message goes with the retry');
  await sampleStillWorks(page);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a denied camera: a clear message, and Sample still works', { timeout: 120_000 }, async () => {
  const page = await openDemo({
    initScript: () => {
      navigator.mediaDevices.getUserMedia = () => Promise.reject(new DOMException('Permission denied', 'NotAllowedError'));
    },
  });
  await chooseSource(page, 'Webcam');
  await page.waitForSelector('#notice', { state: 'visible' });
  const text = await page.textContent('#notice-text');
  console.log(`# denied: ${text}`);
  assert.match(text, /camera access was denied/i);
  assert.equal(await page.evaluate(() => window.__fhf.live.status), 'denied');
  assert.equal(await page.evaluate(() => document.body.dataset.state), 'ready', 'not a fatal error');
  assert.equal(await page.isVisible('#error'), false, 'no error overlay');
  await page.screenshot({ path: path.join(results, 'webcam-denied.png') });
  await sampleStillWorks(page);
  assert.equal(await page.isVisible('#notice'), false);
  assert.deepEqual(problems, []);
  await page.close();
});

/** Watches the task progress bar in the page (its highest value and its texts). */
async function watchProgress(page) {
  await page.evaluate(() => {
    const bar = document.getElementById('task-progress');
    const text = document.getElementById('task-text');
    window.__progress = { max: 0, texts: [] };
    new MutationObserver(() => {
      window.__progress.max = Math.max(window.__progress.max, Number(bar.getAttribute('aria-valuenow')));
      const last = window.__progress.texts[window.__progress.texts.length - 1];
      if (text.textContent !== last) window.__progress.texts.push(text.textContent);
    }).observe(document.getElementById('task'), { attributes: true, childList: true, subtree: true, characterData: true });
  });
}


test('upload a video: tracked frame by frame with progress, fitted, played over the video', { timeout: 300_000 }, async () => {
  const FRAMES = 8;
  const FPS = 8;
  const clip = uploadClip(FRAMES, FPS);
  const page = await openDemo();
  await watchProgress(page);
  await page.setInputFiles('#media-file', clip);
  await uploadFinished(page);
  const up = await page.evaluate(() => {
    const u = window.__fhf.upload;
    return {
      status: u.status,
      error: u.error,
      kind: u.kind,
      done: u.done,
      total: u.total,
      fps: u.fps,
      measured: u.fpsMeasured,
      handFrames: u.handFrames,
      variant: u.variant,
      modelMs: u.modelMs,
      source: window.__fhf.source,
      progress: window.__progress,
      tracks: window.__fhf.flow?.trackCount,
      scrubber: { min: Number(document.getElementById('scrubber').min), max: Number(document.getElementById('scrubber').max), disabled: document.getElementById('scrubber').disabled },
      name: document.getElementById('source-name').textContent,
      landmarks: u.result.hands.map((hs) => hs[0]?.imageLandmarks[0]),
    };
  });
  console.log(`# upload: ${up.handFrames}/${up.total} frames with a hand at ${up.fps} fps (measured ${up.measured}), ${up.variant} model ${up.modelMs.toFixed(0)} ms/frame; progress texts: ${up.progress.texts.slice(-2).join(' | ')}`);
  assert.equal(up.status, 'done', `upload: ${up.status} ${up.error}`);
  assert.equal(up.source, 'upload');
  assert.equal(up.kind, 'video');
  assert.equal(up.variant, 'full', 'auto picks the full models for uploads');
  assert.equal(up.fps, FPS, 'the frame rate is measured from the video');
  assert.equal(up.total, FRAMES);
  assert.equal(up.done, FRAMES);
  assert.equal(up.progress.max, 100, 'the progress bar reached 100 %');
  assert.ok(up.progress.texts.some((t) => new RegExp(`frame ${FRAMES} / ${FRAMES}`).test(t)), `progress texts: ${up.progress.texts.join(' | ')}`);
  assert.ok(up.handFrames >= FRAMES - 1, `a hand in ${up.handFrames} of ${FRAMES} frames`);
  assert.ok(up.tracks >= 1, 'a flow is fitted');
  assert.equal(up.name, path.basename(clip));
  assert.equal(up.scrubber.disabled, false);
  assert.ok(Math.abs(up.scrubber.max - (FRAMES - 1) / FPS) < 1e-6, `scrubber to ${up.scrubber.max} s`);
  // the clip zooms in: the frames are different frames (seeking works)
  const wrists = up.landmarks.filter(Boolean);
  assert.ok(Math.hypot(wrists[0][0] - wrists.at(-1)[0], wrists[0][1] - wrists.at(-1)[1]) > 2, `the wrist moves over the clip: ${JSON.stringify(wrists)}`);

  // scrub: the video seeks, the overlay and the 3D view draw the hand at that time
  const t = (FRAMES - 1) / FPS / 2;
  await page.evaluate((t) => window.__fhf.setTime(t), t);
  await page.waitForFunction((t) => Math.abs(document.getElementById('video').currentTime - t) < 1e-3 && !document.getElementById('video').seeking, t);
  const r = await page.evaluate(overlayVsCpuMesh);
  assertOverlayMatchesCpu(r, 'upload');
  assert.ok((await page.evaluate(() => window.__fhf.landmarkCanvasStats().drawn)) > 500, 'landmarks drawn');
  assert.ok((await page.evaluate(() => window.__fhf.pixelStats().hands)) >= 1, 'the 3D view draws the hand');

  // play at half speed: the video plays and the time follows it
  await page.evaluate(() => window.__fhf.setSpeed(0.5));
  await page.click('#play');
  await page.waitForTimeout(800);
  const playing = await page.evaluate(() => ({ t: window.__fhf.state.t, paused: document.getElementById('video').paused, rate: document.getElementById('video').playbackRate, v: document.getElementById('video').currentTime }));
  await page.click('#play');
  assert.equal(playing.paused, false, 'the video plays');
  assert.equal(playing.rate, 0.5);
  assert.notEqual(playing.t, t, 'time moved');
  assert.ok(Math.abs(playing.t - Math.min(playing.v, (FRAMES - 1) / FPS)) < 0.2, `t ${playing.t} follows the video ${playing.v}`);
  await page.evaluate(() => window.__fhf.setSpeed(1));
  await page.evaluate((t) => window.__fhf.setTime(t), t);
  await page.waitForTimeout(200);
  await page.screenshot({ path: path.join(results, 'upload.png') });
  assert.deepEqual(problems, []);

  await sampleStillWorks(page);
  // back to Upload: the tracked clip is shown again without tracking it again
  await chooseSource(page, 'Upload');
  await page.waitForFunction(() => window.__fhf.upload.status === 'done' && window.__fhf.flow?.trackCount >= 1);
  assert.equal(await page.evaluate(() => window.__fhf.upload.done), FRAMES);
  assert.deepEqual(problems, []);
  await page.close();
});

test('upload photos: each tracked in static mode, shown for 1 s each; no hands → a message', { timeout: 300_000 }, async () => {
  const gray = grayImage();
  const page = await openDemo();
  await page.selectOption('#model', 'lite');
  await page.setInputFiles('#media-file', [photo('nocurl.jpg'), photo('halfcurl.jpg'), gray, photo('fullcurl.jpg')]);
  await uploadFinished(page);
  const up = await page.evaluate(() => {
    const u = window.__fhf.upload;
    return {
      status: u.status,
      error: u.error,
      kind: u.kind,
      total: u.total,
      fps: u.fps,
      handFrames: u.handFrames,
      perImage: u.result.hands.map((h) => h.length),
      name: document.getElementById('source-name').textContent,
      trackers: [...window.__fhf.trackers.keys()],
      end: Number(document.getElementById('scrubber').max),
    };
  });
  assert.equal(up.status, 'done', `${up.status} ${up.error}`);
  assert.equal(up.kind, 'images');
  assert.equal(up.name, '4 images');
  assert.equal(up.fps, 1, 'one photo per second');
  assert.deepEqual(up.perImage, [1, 1, 0, 1]);
  assert.ok(up.trackers.some((k) => k.startsWith('lite:true:')), `a static-mode tracker: ${up.trackers}`);
  assert.ok(Math.abs(up.end - (4 - 1 / 30)) < 1e-6, `the clip ends at ${up.end} s`);
  for (const i of [0, 1, 3]) {
    // the middle of photo i's second: the flow gives that photo's joints
    const t = i + 0.5;
    await page.evaluate((t) => window.__fhf.setTime(t), t);
    const got = await page.evaluate(() => {
      const f = window.__fhf;
      const hand = f.upload.result.hands[f.frameIndex(f.state.t)][0];
      const j = f.flow.joints(f.state.t, f.flow.handedness(0) === hand.handedness ? 0 : 1);
      let err = 0;
      hand.joints.forEach((p, k) => (err = Math.max(err, Math.hypot(p[0] - j[3 * k], p[1] - j[3 * k + 1], p[2] - j[3 * k + 2]))));
      return { index: f.frameIndex(f.state.t), err };
    });
    assert.equal(got.index, i);
    assert.ok(got.err < 0.005, `photo ${i}: the flow is ${(got.err * 1000).toFixed(1)} mm from its joints`);
    const r = await page.evaluate(overlayVsCpuMesh);
    assertOverlayMatchesCpu(r, `photo ${i}`);
    if (i === 1) await page.screenshot({ path: path.join(results, 'upload-photos.png') });
  }
  // the photo without a hand: nothing drawn over it
  await page.evaluate(() => window.__fhf.setTime(2.5));
  assert.equal((await page.evaluate(() => window.__fhf.overlayStats())).hands, 0);
  assert.deepEqual(problems, []);

  // one photo alone fits too (held for its second)
  await page.setInputFiles('#media-file', photo('handSrc.jpg'));
  await uploadFinished(page);
  assert.equal(await page.evaluate(() => window.__fhf.upload.status), 'done');
  assert.equal(await page.evaluate(() => window.__fhf.flow.trackCount), 1);

  // a photo without a hand: a clear message, not an exception
  await page.setInputFiles('#media-file', gray);
  await uploadFinished(page);
  const none = await page.evaluate(() => ({ status: window.__fhf.upload.status, flow: window.__fhf.flow, play: document.getElementById('play').disabled }));
  assert.equal(none.status, 'no-hands');
  assert.equal(none.flow, null);
  assert.equal(none.play, true);
  await page.waitForSelector('#notice', { state: 'visible' });
  assert.match(await page.textContent('#notice-text'), /no hands found in gray\.png/i);
  await page.screenshot({ path: path.join(results, 'upload-no-hands.png') });
  assert.equal(await page.isVisible('#error'), false);
  assert.equal(await page.evaluate(() => document.body.dataset.state), 'ready');

  // not a medium at all
  await page.setInputFiles('#media-file', { name: 'notes.txt', mimeType: 'text/plain', buffer: Buffer.from('hello') });
  await page.waitForFunction(() => /not a video or an image/.test(document.getElementById('notice-text').textContent));
  await sampleStillWorks(page);
  assert.deepEqual(problems, []);
  await page.close();
});
