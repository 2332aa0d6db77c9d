// Bad input and resource leaks in headless Chromium: the demo's uploads and the npm package's
// worker tracker. Every ImageBitmap the page makes is recorded (createImageBitmap wrapped in an init
// script), so a test can count those still holding pixels (a closed or transferred bitmap has width
// 0).
//   - a video whose frames stop decoding part-way: the frames tracked before are kept, fitted and
//     shown (as Cancel does), and the status says why it stopped;
//   - photos: the page keeps each still at the size Ψ sees (≤ 1280 px a side), not the full decode;
//     an upload abandoned part-way (another source chosen) closes every bitmap it made;
//   - the package's tracker in its module worker: a short soak of createImageBitmap → process →
//     close keeps the worker's wasm memory and the page's live bitmaps flat; a frame given to a
//     closed tracker rejects and the bitmap it made for it is closed.
// Needs www/pkg and pkg/ (scripts/build-wasm.sh, scripts/build-package.sh), ffmpeg, /usr/bin/chromium.
import { test, before, after, beforeEach } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { chromium } from 'playwright-core';
import { serve } from '../../scripts/serve.mjs';
import { repo, results, CHROMIUM, CHROMIUM_ARGS as ARGS, PHOTO, watchPage, uploadClip, openDemo as openDemoIn, uploadFinished } from './fixtures.mjs';

const photo = (name) => path.join(repo, 'tests/data/photos', name);

let demoServer;
let rootServer;
let browser;
const problems = [];

before(async () => {
  fs.mkdirSync(results, { recursive: true });
  demoServer = await serve(0).ready;
  rootServer = await serve(0, { root: repo }).ready;
  browser = await chromium.launch({ executablePath: CHROMIUM, args: ARGS });
});

beforeEach(() => {
  problems.length = 0;
});

after(async () => {
  await browser?.close();
  for (const s of [demoServer, rootServer]) await new Promise((r) => (s ? s.close(r) : r()));
});

/** In the page before its scripts: every ImageBitmap made is kept in window.__bitmaps. */
function recordBitmaps() {
  const made = [];
  const real = window.createImageBitmap.bind(window);
  window.createImageBitmap = async (...args) => {
    const b = await real(...args);
    made.push(b);
    return b;
  };
  window.__bitmaps = made;
  // the bitmaps still holding pixels (closed and transferred ones read 0 × 0)
  window.__liveBitmaps = () => made.filter((b) => b.width > 0).map((b) => [b.width, b.height]);
}

async function openDemo() {
  const page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
  await page.addInitScript(recordBitmaps);
  watchPage(page, problems);
  await openDemoIn(page, demoServer, problems);
  return page;
}


/** halfcurl.jpg scaled up to 1500 × 2000 (a phone photo's size class), made once with ffmpeg. */
function bigPhoto() {
  const dir = path.join(results, 'fixtures');
  fs.mkdirSync(dir, { recursive: true });
  const file = path.join(dir, 'halfcurl-1500x2000.jpg');
  if (!fs.existsSync(file)) execFileSync('ffmpeg', ['-hide_banner', '-loglevel', 'error', '-y', '-i', PHOTO, '-vf', 'scale=1500:2000', file]);
  return file;
}

test('a video that stops decoding part-way: the frames tracked before are kept, fitted and shown, with the error', { timeout: 300_000 }, async () => {
  const FRAMES = 8;
  const FPS = 8;
  const GOOD = 4; // seeks that work; the 5th fails like an undecodable frame
  const clip = uploadClip(FRAMES, FPS);
  const page = await openDemo();
  await page.selectOption('#model', 'lite');
  // the video's seeks while tracking: the first GOOD work, then the element reports an error
  await page.evaluate((good) => {
    const v = document.getElementById('video');
    const real = Object.getOwnPropertyDescriptor(HTMLMediaElement.prototype, 'currentTime');
    let seeks = 0;
    Object.defineProperty(v, 'currentTime', {
      configurable: true,
      get() {
        return real.get.call(this);
      },
      set(t) {
        if (window.__fhf.upload.status === 'tracking' && ++seeks > good) {
          setTimeout(() => this.dispatchEvent(new Event('error')));
          return;
        }
        real.set.call(this, t);
      },
    });
  }, GOOD);
  await page.setInputFiles('#media-file', clip);
  await uploadFinished(page);
  const up = await page.evaluate(() => {
    const u = window.__fhf.upload;
    return {
      status: u.status,
      error: u.error,
      done: u.done,
      total: u.total,
      tracked: u.result?.hands.length,
      resultError: u.result?.error,
      handFrames: u.handFrames,
      tracks: window.__fhf.flow?.trackCount,
      end: Number(document.getElementById('scrubber').max),
      play: document.getElementById('play').disabled,
      notice: document.getElementById('notice').hidden ? null : document.getElementById('notice-text').textContent,
    };
  });
  await page.evaluate(() => delete document.getElementById('video').currentTime);
  console.log(`# seek failure: ${up.status}, ${up.tracked} of ${up.total} frames kept, ${up.tracks} tracks; notice: ${up.notice}`);
  // before, the error dropped every tracked frame: status "error", no result, no flow
  assert.equal(up.status, 'done', `upload: ${up.status} ${up.error}`);
  assert.equal(up.total, FRAMES);
  assert.equal(up.tracked, GOOD, 'the frames tracked before the failure are kept');
  assert.equal(up.done, GOOD);
  assert.ok(up.handFrames >= GOOD - 1, `a hand in ${up.handFrames} of them`);
  assert.ok(up.tracks >= 1, 'and fitted');
  assert.ok(Math.abs(up.end - (GOOD - 1) / FPS) < 1e-6, `the scrubber spans the kept frames (to ${up.end} s)`);
  assert.equal(up.play, false, 'play is enabled');
  assert.match(up.resultError, /cannot be decoded at 0\.563 s/);
  assert.equal(up.error, up.resultError);
  assert.match(up.notice ?? '', /^Tracking stopped after 4 of 8 frames \(the video cannot be decoded at 0\.563 s\): showing those\.$/);
  assert.ok((await page.evaluate(() => window.__fhf.pixelStats().hands)) >= 1, 'the 3D view draws the hand');
  assert.deepEqual(problems, []);
  await page.close();
});

test('photos: each still is kept at the size Ψ sees, not the full decode; an abandoned upload closes its bitmaps', { timeout: 300_000 }, async () => {
  const big = bigPhoto();
  const page = await openDemo();
  await page.selectOption('#model', 'lite');
  await page.setInputFiles('#media-file', [big, photo('fullcurl.jpg')]);
  await uploadFinished(page);
  const r = await page.evaluate(() => ({
    status: window.__fhf.upload.status,
    stills: window.__fhf.upload.result.stills.map((s) => [s.width, s.height, s.bitmap.width, s.bitmap.height]),
    live: window.__liveBitmaps(),
    made: window.__bitmaps.length,
  }));
  console.log(`# photos: stills ${JSON.stringify(r.stills)}; ${r.live.length} of ${r.made} bitmaps made hold pixels: ${JSON.stringify(r.live)}`);
  assert.equal(r.status, 'done');
  // before, the 1500 × 2000 decode itself was kept (12 MB) and drawn scaled down at every frame
  assert.deepEqual(r.stills, [[960, 1280, 960, 1280], [480, 640, 480, 640]]);
  assert.deepEqual(r.live.sort(), [[480, 640], [960, 1280]], 'only the two stills hold pixels: the full decode and the frames sent to Ψ are closed');

  // a new upload, abandoned after its first photo: every bitmap it made is closed
  const files = [photo('nocurl.jpg'), photo('halfcurl.jpg'), photo('handSrc.jpg'), big, photo('fullcurl.jpg')];
  await page.setInputFiles('#media-file', files);
  await page.waitForFunction(() => window.__fhf.upload.done >= 1 && window.__fhf.upload.status === 'tracking', null, { timeout: 120_000, polling: 20 });
  await page.click('.segmented label:has-text("Sample")');
  await page.waitForFunction(() => window.__fhf.source === 'sample' && window.__fhf.flow?.trackCount === 2);
  // the abandoned loop stops at its next step; nothing of it may hold pixels afterwards (before, its
  // stills were never closed)
  let live;
  for (let i = 0; i < 100; i++) {
    live = await page.evaluate(() => window.__liveBitmaps());
    if (live.length === 0) break;
    await page.waitForTimeout(100);
  }
  const abandoned = await page.evaluate(() => ({ status: window.__fhf.upload.status, result: window.__fhf.upload.result }));
  console.log(`# abandoned upload: status ${abandoned.status}; bitmaps holding pixels: ${JSON.stringify(live)}`);
  assert.equal(abandoned.result, null);
  assert.deepEqual(live, [], 'no bitmap of the abandoned upload (nor of the one before it) holds pixels');
  assert.deepEqual(problems, []);
  await page.close();
});

test("the package's worker tracker: a soak of bitmaps keeps memory flat; a closed tracker leaves no bitmap", { timeout: 180_000 }, async () => {
  const ROUNDS = Number(process.env.FHF_BROWSER_SOAK_ROUNDS ?? 40);
  const WARMUP = Math.floor(ROUNDS / 4);
  const base = `http://127.0.0.1:${rootServer.address().port}`;
  const page = await browser.newPage();
  await page.addInitScript(recordBitmaps);
  watchPage(page, problems);
  // a blank page of the package's origin with its import map (what an app's page has)
  await page.route(`${base}/soak.html`, (route) =>
    route.fulfill({
      contentType: 'text/html',
      body: `<!doctype html><meta charset="utf-8"><link rel="icon" href="data:,"><script type="importmap">{"imports":{"wasm-feature-detect":"/node_modules/wasm-feature-detect/dist/esm/index.js","fourier-hand-flow":"/pkg/index.js"}}</script><p>soak</p>`,
    }),
  );
  await page.goto(`${base}/soak.html`);
  const src = `data:image/jpeg;base64,${fs.readFileSync(PHOTO).toString('base64')}`;
  await page.evaluate(async (s) => {
    const { init, createTracker } = await import('fourier-hand-flow');
    await init();
    const img = new Image();
    img.src = s;
    await img.decode();
    window.__soak = { img, tracker: await createTracker({ model: 'lite' }), hands: 0 };
  }, src);
  const worker = page.workers().find((w) => /\/pkg\/worker\.js$/.test(w.url()));
  assert.ok(worker, `the tracker's worker runs (${page.workers().map((w) => w.url())})`);
  // the worker's wasm memory: its glue module (the same instance the worker imported) hands it out
  const wasmBytes = () => worker.evaluate(async () => (await import('/pkg/wasm/simd/fourier_hand_flow.js')).initSync().memory.buffer.byteLength);
  const round = () =>
    page.evaluate(async () => {
      const { img, tracker } = window.__soak;
      const bitmap = await createImageBitmap(img);
      const r = await tracker.process(bitmap); // the tracker sends its own copy; the caller's stays usable
      bitmap.close();
      if (r.hands.length) window.__soak.hands++;
      return window.__liveBitmaps().length;
    });
  let warm;
  const liveCounts = [];
  for (let i = 0; i < ROUNDS; i++) {
    if (i === WARMUP) warm = await wasmBytes();
    liveCounts.push(await round());
  }
  const end = await wasmBytes();
  const hands = await page.evaluate(() => window.__soak.hands);
  console.log(`# worker soak: ${ROUNDS} bitmaps tracked (${hands} with a hand); worker wasm memory ${(warm / 2 ** 20).toFixed(2)} MiB after ${WARMUP} → ${(end / 2 ** 20).toFixed(2)} MiB; live bitmaps after each round: max ${Math.max(...liveCounts)}`);
  assert.equal(hands, ROUNDS, 'the hand is found in every round');
  assert.ok(end - warm <= 1 << 20, `the worker's wasm memory grew ${end - warm} bytes after warm-up`);
  assert.deepEqual([...new Set(liveCounts)], [0], 'no bitmap is left holding pixels after a round');

  // a frame for a closed tracker: rejected before any bitmap is made for it (once, one was made and kept its pixels)
  const closed = await page.evaluate(async () => {
    const { img, tracker } = window.__soak;
    tracker.close();
    const made = window.__bitmaps.length;
    let error = null;
    try {
      await tracker.process(img);
    } catch (e) {
      error = e.message;
    }
    return { error, made: window.__bitmaps.length - made, live: window.__liveBitmaps() };
  });
  assert.equal(closed.error, 'tracker: used after close()');
  assert.equal(closed.made, 0, 'refused before a bitmap of the image was made (package/pool.js checks first)');
  assert.deepEqual(closed.live, [], 'no bitmap left holding pixels');
  assert.deepEqual(problems, []);
  await page.close();
});
