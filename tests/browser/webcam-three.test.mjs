// examples/webcam-three in headless Chromium with the fake camera: the README's quick start (package/README.md,
// "webcam → three.js hand"), which is that page's code line for line, tracks the clip, and the three.js hand
// drawn with trackerCamera lands on the hand: the skinned mesh covers the landmarks Ψ finds in the same
// (paused) video frame, and the stream's joints project onto them. Needs pkg/, node_modules/three, ffmpeg, Chromium.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serve } from '../../scripts/serve.mjs';
import { repo, results, CHROMIUM, CHROMIUM_ARGS as ARGS, watchPage, webcamClip } from './fixtures.mjs';

let server;
let browser;
let base;
const problems = [];

/** The quick start: the example's lines between its markers, and the README's code block after its heading. */
function quickStarts() {
  const main = fs.readFileSync(path.join(repo, 'examples/webcam-three/main.js'), 'utf8');
  const example = main.slice(main.indexOf('// quick start begins\n') + 22, main.indexOf('// quick start ends'));
  const readme = fs.readFileSync(path.join(repo, 'package/README.md'), 'utf8');
  const at = readme.indexOf('### Quick start: webcam → three.js hand');
  assert.ok(at >= 0, 'the README has the quick start');
  const block = readme.slice(at).match(/```js\n([\s\S]*?)```/)[1];
  return { example, block, readme: readme.slice(at, at + 2000) };
}

before(async () => {
  if (!fs.existsSync(path.join(repo, 'pkg/three.js'))) throw new Error('pkg/ is missing: run WASM_PROFILE=wasm-dev bash scripts/build-package.sh');
  fs.mkdirSync(results, { recursive: true });
  const clip = webcamClip();
  server = await serve(0, { root: repo }).ready;
  base = `http://127.0.0.1:${server.address().port}`;
  browser = await chromium.launch({ executablePath: CHROMIUM, args: [...ARGS, '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream', `--use-file-for-fake-video-capture=${clip}`] });
});

after(async () => {
  await browser?.close();
  await new Promise((r) => (server ? server.close(r) : r()));
});

test('the README quick start is the example, and it is at most 15 lines of user code', () => {
  const { example, block, readme } = quickStarts();
  assert.equal(block, example, 'package/README.md quick start = examples/webcam-three/main.js between its markers');
  const code = block.split('\n').filter((l) => l.trim() && !l.trim().startsWith('//') && !l.startsWith('import '));
  assert.ok(code.length <= 15, `${code.length} lines of user code:\n${code.join('\n')}`);
  const counted = readme.match(/(\d+) lines of user code/);
  assert.ok(counted, 'the README says how many lines');
  assert.equal(Number(counted[1]), code.length, 'the README counts them right');
});

test('webcam → tracker → stream → HandObject over the video: the hand lands on the hand', { timeout: 240_000 }, async () => {
  const page = await browser.newPage({ viewport: { width: 800, height: 600 } });
  watchPage(page, problems);
  await page.goto(`${base}/examples/webcam-three/`);
  await page.waitForFunction(() => window.__example?.stream?.flow && window.__example.hands.meshes.some((m) => m.visible), null, { timeout: 150_000, polling: 250 });
  // hold the video on one frame; once the window holds only that frame's results the flow is still.
  // Wait for exactly that (every frame in the window tracked after the pause, at least 4 of them), not
  // for a count of frames: a count is reached in 0.13 s on a fast machine and the window still holds
  // the moving frames before it, so the bound would depend on the machine's speed. The wait is the
  // stream's window (2 s) plus one tracker call, on any machine.
  await page.evaluate(() => window.__example.video.pause());
  const r = await page.evaluate(async () => {
    const { THREE, tracker, stream, hands, scene, camera, renderer, video } = window.__example;
    const after = performance.now() / 1000 + 0.1; // frames are stamped when taken; 0.1 s for a frame still on its way to the video element
    const still = () => { const f = stream.frames; return f.length >= 4 && f.every((x) => x.time > after); };
    while (!still()) await new Promise((res) => setTimeout(res, 100));
    const seen = await tracker.process(video); // the landmarks of the frame on screen
    const now = performance.now() / 1000;
    hands.update(stream, now);
    renderer.render(scene, camera); // the page's own scene, drawn now (the animation loop draws it the same)
    const gl = renderer.getContext();
    const w = gl.drawingBufferWidth;
    const h = gl.drawingBufferHeight;
    const px = new Uint8Array(4 * w * h);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity, drawn = 0;
    const covered = (u, v) => {
      const x = Math.round((u * w) / video.videoWidth);
      const y = h - 1 - Math.round((v * h) / video.videoHeight);
      return x >= 0 && y >= 0 && x < w && y < h && px[4 * (y * w + x) + 3] > 0;
    };
    for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) if (px[4 * (y * w + x) + 3] > 0) {
      drawn++;
      x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, h - 1 - y); y1 = Math.max(y1, h - 1 - y);
    }
    const hand = seen.hands[0];
    const joints = hand && stream.joints(now, hand.handedness);
    const errs = [];
    if (joints) for (let j = 0; j < 21; j++) {
      const p = new THREE.Vector3(joints[3 * j], -joints[3 * j + 1], -joints[3 * j + 2]).project(camera);
      const u = ((p.x + 1) / 2) * video.videoWidth;
      const v = ((1 - p.y) / 2) * video.videoHeight;
      errs.push(Math.hypot(u - hand.imageLandmarks[j][0], v - hand.imageLandmarks[j][1]));
    }
    return {
      size: [w, h, video.videoWidth, video.videoHeight],
      drawn,
      bbox: { x0, y0, x1, y1 },
      hands: seen.hands.length,
      landmarks: hand?.imageLandmarks ?? [],
      onMesh: hand ? hand.imageLandmarks.filter(([u, v]) => covered(u, v)).length : 0,
      errs,
      frames: stream.frames.length,
      method: stream.method,
    };
  });
  await page.waitForTimeout(500); // a few animation frames: the loop's own drawing in the screenshot
  await page.screenshot({ path: path.join(results, 'webcam-three.png') });
  const mean = r.errs.reduce((a, b) => a + b, 0) / Math.max(1, r.errs.length);
  console.log(`# webcam-three: ${r.frames} frames in the window, ${r.drawn} hand pixels ${JSON.stringify(r.bbox)} at ${r.size.join('×')}; ${r.onMesh}/21 landmarks on the drawn mesh; joints → pixels vs Ψ's landmarks: mean ${mean.toFixed(1)} px, max ${Math.max(...r.errs).toFixed(1)} px`);
  assert.equal(r.hands, 1, 'Ψ sees the hand in the paused frame');
  assert.equal(r.size[2], 640);
  assert.ok(r.drawn > 0.02 * r.size[0] * r.size[1], `the hand covers ${r.drawn} pixels`);
  assert.ok(r.onMesh >= 16, `${r.onMesh} of 21 landmarks fall on the drawn mesh`);
  assert.equal(r.errs.length, 21);
  assert.ok(mean < 8, `the stream's joints project onto Ψ's landmarks: mean ${mean.toFixed(1)} px`);
  assert.deepEqual(problems, []);
  await page.close();
});
