// Test media made at test time with ffmpeg from the real hand photo tests/data/photos/halfcurl.jpg
// (480×640): nothing binary is committed. Files go to test-results/fixtures/.
import { after, before } from 'node:test';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

export const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const results = path.join(repo, 'test-results');
/** Debian's Chromium and the flags this closed network needs (no background connections). */
export const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
export const CHROMIUM_ARGS = [
  '--headless',
  '--no-sandbox',
  '--disable-gpu',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
];
export const PHOTO = path.join(repo, 'tests/data/photos/halfcurl.jpg');
const dir = path.join(repo, 'test-results', 'fixtures');

function ffmpeg(args, out) {
  fs.mkdirSync(dir, { recursive: true });
  const file = path.join(dir, out);
  execFileSync('ffmpeg', ['-hide_banner', '-loglevel', 'error', '-y', ...args, file], { stdio: ['ignore', 'inherit', 'inherit'] });
  return file;
}

/** A slow zoom and pan over the photo: `frames` frames at `fps`, `size` (w×h) out. */
function zoomPan(frames, fps, zoom, size) {
  const n = frames - 1;
  return `zoompan=z='1+${zoom}*on/${n}':x='(iw-iw/zoom)*on/${n}':y='(ih-ih/zoom)/2':d=${frames}:s=${size}:fps=${fps},format=yuv420p`;
}

/**
 * Y4M for Chromium's fake camera (--use-file-for-fake-video-capture): 3 s at `fps` (15 for the
 * tests, 30 for the benchmark), 640×480 like a webcam (the portrait photo scaled to 360×480 on a
 * gray background, then zoomed and panned). Chromium loops it.
 */
export function webcamClip(fps = 15) {
  const frames = 3 * fps;
  const vf = `scale=360:480,pad=640:480:140:0:color=0x5a5f66,${zoomPan(frames, fps, 0.12, '640x480')}`;
  return ffmpeg(['-i', PHOTO, '-vf', vf, '-frames:v', String(frames), '-f', 'yuv4mpegpipe'], fps === 15 ? 'webcam.y4m' : `webcam-${fps}fps.y4m`);
}

/** A short VP8 WebM (plays in Chromium without proprietary codecs): `frames` frames at `fps`. */
export function uploadClip(frames = 8, fps = 8) {
  return ffmpeg(['-i', PHOTO, '-vf', zoomPan(frames, fps, 0.08, '480x640'), '-frames:v', String(frames), '-c:v', 'libvpx', '-b:v', '2M', '-deadline', 'good', '-auto-alt-ref', '0'], `upload-${frames}f-${fps}fps.webm`);
}

/** A uniform gray PNG: no hand in it. */
export function grayImage() {
  return ffmpeg(['-f', 'lavfi', '-i', 'color=c=gray:s=320x240:d=1', '-frames:v', '1'], 'gray.png');
}

/** Records a page's errors into `problems`: console errors, WebGL misuse warnings (bugs too),
 * page errors, failed requests and HTTP errors; echoes errors and warnings (all with FHF_VERBOSE). */
export function watchPage(page, problems) {
  page.on('console', (m) => {
    if (m.type() === 'error') problems.push(`console.error: ${m.text()}`);
    if (m.type() === 'warning' && /WebGL: (INVALID_|CONTEXT_LOST)|GL_INVALID/.test(m.text())) problems.push(`WebGL: ${m.text()}`);
    const noise = /GPU stall due to ReadPixels/.test(m.text()); // SwiftShader's note on readPixels
    if (process.env.FHF_VERBOSE || ((m.type() === 'error' || m.type() === 'warning') && !noise)) {
      console.log(`# [page ${m.type()}] ${m.text()}`);
    }
  });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  page.on('response', (r) => {
    if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`);
  });
}

/**
 * Opens `url` in a new page of `browser`, runs `fn(arg)` there (page.evaluate) and closes the page:
 * resolves to {result: what fn returned, problems: what watchPage recorded meanwhile}.
 */
export async function inPage(browser, url, fn, arg) {
  const page = await browser.newPage();
  const problems = [];
  watchPage(page, problems);
  try {
    await page.goto(url);
    return { result: await page.evaluate(fn, arg), problems };
  } finally {
    await page.close();
  }
}

/** Opens the demo from `server` in `page` and waits until it leaves its loading state; unless it
 * became ready, saves `test-results/<screenshot>.png` (when named) and throws with the page's error
 * text and its recorded `problems`. */
export async function openDemo(page, server, problems, { screenshot } = {}) {
  await page.goto(`http://127.0.0.1:${server.address().port}/`);
  await page.waitForFunction(() => document.body.dataset.state !== 'loading', null, { timeout: 120_000 });
  const status = await page.evaluate(() => ({ state: document.body.dataset.state, error: document.getElementById('error-text')?.textContent }));
  if (status.state !== 'ready') {
    if (screenshot) await page.screenshot({ path: path.join(results, `${screenshot}.png`) });
    throw new Error(`demo did not become ready: state ${status.state}: ${status.error}\n${problems.join('\n')}`);
  }
}

/** Waits until the demo's upload has ended: tracked and fitted ("done"), no hand found, or an error. */
export const uploadFinished = (page) =>
  page.waitForFunction(() => ['done', 'no-hands', 'error'].includes(window.__fhf.upload.status), null, { timeout: 180_000, polling: 250 });

/**
 * The repository root served (scripts/serve.mjs) and a headless Chromium with `args` added to
 * CHROMIUM_ARGS, after checking that `needs` (repository paths, e.g. 'pkg/index.js') are built:
 * {base (the server's URL), browser, close()}. For the pages under tests/browser/pages/.
 */
export async function servedBrowser({ args = [], needs = ['pkg/index.js'] } = {}) {
  for (const f of needs) if (!fs.existsSync(path.join(repo, f))) throw new Error(`${f} is missing: build it first (WASM_PROFILE=wasm-dev bash scripts/build-package.sh; scripts/build-wasm.sh for www/pkg)`);
  const { serve } = await import('../../scripts/serve.mjs');
  const { chromium } = await import('playwright-core');
  const server = await serve(0, { root: repo }).ready;
  let browser;
  try {
    browser = await chromium.launch({ executablePath: CHROMIUM, args: [...CHROMIUM_ARGS, ...args] });
  } catch (e) {
    server.close();
    throw e;
  }
  return {
    base: `http://127.0.0.1:${server.address().port}`,
    browser,
    close: async () => {
      await browser.close();
      await new Promise((r) => server.close(r));
    },
  };
}

/**
 * servedBrowser() for a whole test file: started in the file's before() hook and closed in its
 * after() hook (node:test); the returned object's `base` and `browser` are set once it has started.
 */
export function servedSuite(options) {
  const suite = { base: null, browser: null };
  let served = null;
  before(async () => {
    served = await servedBrowser(options);
    suite.base = served.base;
    suite.browser = served.browser;
  });
  after(() => served?.close());
  return suite;
}
