// The demo page in headless Chromium (SwiftShader WebGL2): it loads, plays, renders hands,
// reacts to its controls, and the GPU vertex path matches the CPU mesh.
// Needs www/pkg (scripts/build-wasm.sh), www/sample/joints.json and /usr/bin/chromium.
import { test, before, after, beforeEach } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serve } from '../../scripts/serve.mjs';
import { repo, results, CHROMIUM, CHROMIUM_ARGS as ARGS, watchPage, openDemo } from './fixtures.mjs';


let server;
let browser;
let page;
const problems = []; // console errors, WebGL errors, page errors, failed requests (of the running test)
let loadProblems = []; // ... while the page loaded

before(async () => {
  fs.mkdirSync(results, { recursive: true });
  server = await serve(0).ready;
  browser = await chromium.launch({ executablePath: CHROMIUM, args: ARGS });
  page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
  watchPage(page, problems);
  await openDemo(page, server, problems, { screenshot: 'demo-error' });
  loadProblems = problems.splice(0);
});

beforeEach(() => {
  problems.length = 0;
});

after(async () => {
  await browser?.close();
  await new Promise((r) => (server ? server.close(r) : r()));
});

test('the demo loads, plays and renders two hands', { timeout: 120_000 }, async () => {
  assert.deepEqual(loadProblems, [], 'no console errors, page errors or failed requests while loading');
  assert.equal(await page.isVisible('#loading'), false, 'the loading indicator is gone');
  assert.equal(await page.isVisible('#error'), false, 'no error shown');

  const info = await page.evaluate(() => {
    const { flow } = window.__fhf;
    return { start: flow.startTime, end: flow.endTime, tracks: flow.trackCount, t: window.__fhf.state.t };
  });
  assert.equal(info.tracks, 2);
  assert.ok(info.end > info.start);
  // index.html preloads the wasm, the sample and the package's entry: each is fetched once (the
  // package's and the page's own loads matched the preloads, else Chromium fetches them again)
  const fetched = await page.evaluate(() => {
    const count = (suffix) => performance.getEntriesByType('resource').filter((e) => new URL(e.name).pathname.endsWith(suffix)).length;
    return ['/pkg/wasm/simd/fourier_hand_flow_bg.wasm', '/sample/joints.json', '/pkg/index.js', '/pkg/wasm/simd/fourier_hand_flow.js'].map((p) => [p, count(p)]);
  });
  for (const [p, n] of fetched) assert.equal(n, 1, `${p} fetched ${n} times`);
  // every module the page loaded is preloaded (scripts/preload-modules.mjs), and fetched once
  const modules = await page.evaluate(() => {
    const preloaded = new Set([...document.querySelectorAll('link[rel=modulepreload]')].map((l) => new URL(l.href).pathname));
    const loaded = performance.getEntriesByType('resource').map((e) => new URL(e.name)).filter((u) => u.origin === location.origin && u.pathname.endsWith('.js')).map((u) => u.pathname);
    return { preloaded: [...preloaded], loaded };
  });
  const counts = new Map();
  for (const m of modules.loaded) counts.set(m, (counts.get(m) ?? 0) + 1);
  for (const [m, n] of counts) assert.equal(n, 1, `${m} fetched ${n} times`);
  const lazy = ['/main.js'];
  assert.deepEqual([...counts.keys()].filter((m) => !modules.preloaded.includes(m) && !lazy.includes(m)), [], 'modules loaded without a preload');
  assert.ok(modules.preloaded.length >= 25, `${modules.preloaded.length} module preloads`);
  // the wasm's download progress (the package's init onProgress, counted while it compiles streaming)
  const steps = await page.evaluate(() => performance.getEntriesByName('fhf:progress').map((m) => m.detail));
  const wasmSteps = steps.filter((s) => /^Loading the wasm core… \d+%$/.test(s));
  assert.ok(wasmSteps.includes('Loading the wasm core… 100%'), `wasm progress: ${wasmSteps.join(' | ')}`);
  assert.ok(wasmSteps.some((s) => !/ (0|100)%$/.test(s)), `wasm progress between 0 and 100 %: ${wasmSteps.slice(0, 5).join(' | ')}`);

  // play for a while: time advances and the HUD follows
  await page.click('#play');
  await page.waitForTimeout(1500);
  const playing = await page.evaluate(() => ({
    t: window.__fhf.state.t,
    playing: window.__fhf.state.playing,
    hud: document.getElementById('hud-t').textContent,
    scrub: Number(document.getElementById('scrubber').value),
    fps: document.getElementById('hud-fps').textContent,
    label: document.getElementById('play').getAttribute('aria-label'),
  }));
  assert.equal(playing.playing, true);
  assert.equal(playing.label, 'Pause');
  assert.ok(playing.t > info.t + 0.2, `t went from ${info.t} to ${playing.t} in 1.5 s of playback`);
  assert.ok(Math.abs(playing.scrub - playing.t) < 0.5, `scrubber ${playing.scrub} follows t ${playing.t}`);
  assert.notEqual(playing.hud, info.t.toFixed(3));
  console.log(`# playing: t ${playing.t.toFixed(3)} s, fps ${playing.fps}`);
  await page.click('#play');
  const paused = await page.evaluate(() => window.__fhf.state.t);
  await page.waitForTimeout(300);
  assert.equal(await page.evaluate(() => window.__fhf.state.t), paused, 'paused: time stands still');

  // two times: hands drawn, and different images
  const t1 = info.start + 0.25 * (info.end - info.start);
  const t2 = info.start + 0.6 * (info.end - info.start);
  const shot = await page.evaluate(
    ([a, b]) => {
      const f = window.__fhf;
      const s1 = f.snapshot(a);
      const s2 = f.snapshot(b);
      const strip = ({ pixels, ...rest }) => rest;
      return { s1: strip(s1), s2: strip(s2), diff: f.imageDifference(s1, s2) };
    },
    [t1, t2],
  );
  const pixels = shot.s1.width * shot.s1.height;
  console.log(
    `# canvas ${shot.s1.width}×${shot.s1.height}: ${shot.s1.foreground} / ${shot.s2.foreground} hand pixels at t ${t1.toFixed(2)} / ${t2.toFixed(2)} s; ` +
      `${(100 * shot.diff).toFixed(2)} % of pixels differ`,
  );
  for (const s of [shot.s1, shot.s2]) {
    assert.equal(s.hands, 2, `two hands drawn at t ${s.t}`);
    assert.ok(s.foreground > 0.005 * pixels, `${s.foreground} foreground pixels of ${pixels} at t ${s.t}`);
    assert.ok(s.foreground < 0.8 * pixels, `${s.foreground} foreground pixels of ${pixels}: nothing but hand?`);
  }
  assert.notEqual(shot.s1.hash, shot.s2.hash);
  assert.ok(shot.diff > 0.001, `only ${shot.diff} of the pixels changed between t ${t1} and ${t2}`);

  // the same, as the user sees it (composited screenshots of the canvas)
  await page.evaluate((t) => window.__fhf.setTime(t), t1);
  await page.waitForTimeout(100);
  const png1 = await page.locator('#view').screenshot();
  await page.evaluate((t) => window.__fhf.setTime(t), t2);
  await page.waitForTimeout(100);
  const png2 = await page.locator('#view').screenshot();
  assert.ok(!png1.equals(png2), 'canvas screenshots at two times differ');
  await page.screenshot({ path: path.join(results, 'demo.png') });
  assert.deepEqual(problems, []);
});

test('the scrubber, speed and camera controls work', { timeout: 60_000 }, async () => {
  const { start, end } = await page.evaluate(() => ({ start: window.__fhf.flow.startTime, end: window.__fhf.flow.endTime }));
  const box = await page.locator('#scrubber').boundingBox();
  await page.mouse.click(box.x + box.width * 0.75, box.y + box.height / 2);
  await page.waitForTimeout(100);
  const t = await page.evaluate(() => window.__fhf.state.t);
  const want = start + 0.75 * (end - start);
  assert.ok(Math.abs(t - want) < 0.05 * (end - start), `scrubbed to ${t}, expected about ${want}`);
  await page.waitForTimeout(150);
  assert.equal(await page.textContent('#time-now'), `${t.toFixed(3)} s`);

  await page.locator('#speed').fill('0.5');
  assert.equal(await page.textContent('#speed-value'), '0.50×');
  assert.equal(await page.evaluate(() => window.__fhf.state.speed), 0.5);
  await page.locator('#speed').fill('2');
  assert.equal(await page.textContent('#speed-value'), '2.00×');
  await page.click('#play');
  await page.waitForTimeout(1000);
  await page.click('#play');
  const played = await page.evaluate(() => window.__fhf.state.t);
  const span = end - start;
  const advanced = (((played - t) % span) + span) % span; // time loops
  assert.ok(advanced > 0.6, `at 2× speed, 1 s of playback moved t by only ${advanced} s`);
  await page.locator('#speed').fill('1');

  // orbit by drag and zoom by wheel change the view and the picture
  const before = await page.evaluate(() => ({ ...window.__fhf.state.view, hash: window.__fhf.pixelStats().hash }));
  const c = await page.locator('#view').boundingBox();
  await page.mouse.move(c.x + c.width / 2, c.y + c.height / 2);
  await page.mouse.down();
  await page.mouse.move(c.x + c.width / 2 + 120, c.y + c.height / 2 + 40, { steps: 6 });
  await page.mouse.up();
  await page.mouse.wheel(0, 200);
  await page.waitForTimeout(100);
  const afterView = await page.evaluate(() => ({ ...window.__fhf.state.view, hash: window.__fhf.pixelStats().hash }));
  assert.notEqual(afterView.yaw, before.yaw, 'drag orbits (yaw)');
  assert.notEqual(afterView.pitch, before.pitch, 'drag orbits (pitch)');
  assert.ok(afterView.distance > before.distance, 'wheel down zooms out');
  assert.notEqual(afterView.hash, before.hash, 'the picture changes with the view');
  await page.click('#reset-view');
  assert.deepEqual(
    await page.evaluate(() => ({ ...window.__fhf.state.view })),
    { yaw: before.yaw, pitch: before.pitch, distance: before.distance },
  );

  // the joints overlay can be switched off and on
  const withJoints = await page.evaluate(() => window.__fhf.pixelStats());
  await page.uncheck('#show-joints');
  const withoutJoints = await page.evaluate(() => window.__fhf.pixelStats());
  await page.check('#show-joints');
  assert.notEqual(withoutJoints.hash, withJoints.hash, 'the joints overlay changes the picture');
  assert.equal(await page.evaluate(() => window.__fhf.pixelStats().hash), withJoints.hash);
  assert.deepEqual(problems, []);
});

test('the output rate: clip frames step in slow motion, display is continuous, 15 fps holds the hand between frames', { timeout: 60_000 }, async () => {
  const r = await page.evaluate(async () => {
    const f = window.__fhf;
    const renderer = f.renderer;
    const draw = Object.getPrototypeOf(renderer).draw;
    let ts = [];
    renderer.draw = function (t) {
      ts.push(t);
      return draw.call(this, t);
    };
    const play = async (rate, speed, ms) => {
      f.setRate(rate);
      f.setSpeed(speed);
      ts = [];
      // counted per animation frame, never as a wall-clock rate: the clip time played and the frames
      let frames = 0;
      let on = true;
      const tick = () => {
        frames++;
        if (on) requestAnimationFrame(tick);
      };
      requestAnimationFrame(tick);
      const c0 = f.state.t;
      f.setPlaying(true);
      await new Promise((res) => setTimeout(res, ms));
      f.setPlaying(false);
      on = false;
      return { ts, frames, played: f.state.t - c0, select: document.getElementById('rate').value };
    };
    const out = {
      fps: JSON.parse(f.state.joints.text).fps,
      start: f.flow.startTime,
      clip: await play('clip', 0.1, 1500),
      display: await play('display', 0.1, 1500),
      held: await play('15', 1, 2000),
    };
    delete renderer.draw;
    f.setRate('display');
    f.setSpeed(1);
    return out;
  });
  const distinct = (ts) => new Set(ts).size;
  const onGrid = (ts, step) => ts.every((t) => Math.abs((t - r.start) / step - Math.round((t - r.start) / step)) < 1e-6);
  console.log(
    `# rate: clip frames ${r.clip.ts.length} draws, ${distinct(r.clip.ts)} times in ${r.clip.frames} animation frames; display ${r.display.ts.length} draws, ` +
      `${distinct(r.display.ts)} times in ${r.display.frames}; 15 fps ${r.held.ts.length} draws for ${r.held.played.toFixed(2)} s played in ${r.held.frames} animation frames`,
  );
  assert.equal(r.clip.select, 'clip');
  assert.ok(onGrid(r.clip.ts, 1 / r.fps), `clip frames: every drawn time is a frame time (${r.clip.ts.slice(0, 5).join(', ')} …)`);
  const frames = r.fps * r.clip.played; // clip frames passed at 0.1×
  assert.ok(distinct(r.clip.ts) >= 2 && distinct(r.clip.ts) <= frames + 2, `clip frames at 0.1×: ${distinct(r.clip.ts)} distinct times for ${frames.toFixed(1)} frames`);
  assert.ok(r.clip.ts.length <= distinct(r.clip.ts) + 1, `held frames are not redrawn (${r.clip.ts.length} draws)`);
  assert.ok(!onGrid(r.display.ts, 1 / r.fps), 'display: times between the clip frames are drawn');
  assert.ok(distinct(r.display.ts) > 3 * distinct(r.clip.ts), `display: continuous (${distinct(r.display.ts)} times vs ${distinct(r.clip.ts)} clip frames)`);
  // 15 fps: at most one draw per 1/15 s of clip time played (+ the first), each on the grid, none redrawn
  const steps = 15 * r.held.played;
  assert.ok(distinct(r.held.ts) >= 2 && r.held.ts.length <= steps + 2, `15 fps: ${r.held.ts.length} draws for ${steps.toFixed(1)} steps of 1/15 s played`);
  assert.ok(r.held.ts.length <= distinct(r.held.ts) + 1, `15 fps: held frames are not redrawn (${r.held.ts.length} draws, ${distinct(r.held.ts)} times)`);
  // (where animation frames come faster than 15 per played second, some of them hold the hand)
  assert.ok(r.held.frames <= 1.5 * steps || r.held.ts.length < r.held.frames, `15 fps: held between animation frames (${r.held.ts.length} draws in ${r.held.frames})`);
  assert.ok(onGrid(r.held.ts, 1 / 15), '15 fps at 1×: drawn every 1/15 s of clip time');
  assert.deepEqual(problems, []);
});

test('GPU vertex positions match the CPU mesh, with shape-flow coefficients', { timeout: 300_000 }, async () => {
  const r = await page.evaluate(() => {
    const { wasm, HandFlow, renderer, flow } = window.__fhf;
    const V = wasm.templateVertexCount();
    const doc = JSON.parse(JSON.stringify(flow));
    const per = 2 * doc.harmonics + 1;
    let seed = 12345;
    const rand = () => {
      seed = (Math.imul(seed, 1664525) + 1013904223) >>> 0;
      return seed / 2 ** 32;
    };
    let windows = 0;
    for (const tr of doc.tracks) {
      for (const seg of tr.segments) {
        for (const w of seg.windows) {
          w.vertices = Array.from({ length: V * 3 * per }, () => (2 * rand() - 1) * 1e-3);
          windows++;
        }
      }
    }
    const shaped = HandFlow.fromJSON(JSON.stringify(doc));
    // the most harmonics a flow may have (16: the widest shape-flow texture, every loop iteration
    // of the shader): the joints' series padded with zero harmonics, random vertex coefficients
    const N = doc.harmonics;
    const M = 16;
    const pad = (c, coords) => {
      const out = [];
      for (let i = 0; i < coords; i++) {
        const x = c.slice(i * (2 * N + 1), (i + 1) * (2 * N + 1));
        out.push(x[0], ...x.slice(1, N + 1), ...new Array(M - N).fill(0), ...x.slice(N + 1), ...new Array(M - N).fill(0));
      }
      return out;
    };
    const wide = { ...doc, harmonics: M };
    wide.tracks = doc.tracks.map((tr) => ({
      ...tr,
      segments: tr.segments.map((seg) => ({
        ...seg,
        windows: seg.windows.map((w) => ({ ...w, joints: pad(w.joints, 63), vertices: Array.from({ length: V * 3 * (2 * M + 1) }, () => (2 * rand() - 1) * 1e-3) })),
      })),
    }));
    const widest = HandFlow.fromJSON(JSON.stringify(wide));
    const compare = (f, label) => {
      renderer.setFlow(f);
      let max = 0;
      let shape = 0;
      let cases = 0;
      const a = f.startTime;
      const b = f.endTime;
      const ts = [a, a + 0.013, ...Array.from({ length: 9 }, (_, i) => a + ((b - a) * (i + 0.5)) / 9 + 0.0071 * i), b];
      for (const t of ts) {
        for (let track = 0; track < f.trackCount; track++) {
          const cpu = f.positions(t, track);
          if (!cpu) continue;
          const gpu = renderer.capturePositions(t, track);
          if (gpu.length !== cpu.length) throw new Error(`${label}: GPU gave ${gpu.length} floats, CPU ${cpu.length} (t ${t}, track ${track})`);
          const plain = flow.positions(t, track);
          for (let i = 0; i < cpu.length; i++) {
            if (!Number.isFinite(gpu[i])) throw new Error(`${label}: non-finite GPU position at t ${t}, track ${track}`);
            max = Math.max(max, Math.abs(gpu[i] - cpu[i]));
            shape = Math.max(shape, Math.abs(cpu[i] - plain[i]));
          }
          cases++;
        }
      }
      return { max, shape, cases };
    };
    try {
      const plain = compare(flow, 'plain');
      const withShape = compare(shaped, 'shape flow');
      const harmonics16 = compare(widest, '16 harmonics');
      return { V, windows, plain, withShape, harmonics16 };
    } finally {
      renderer.setFlow(flow); // restore the original
      shaped.free();
      widest.free();
      window.__fhf.draw();
    }
  });
  console.log(
    `# GPU vs CPU over ${r.plain.cases} cases: max |Δ| ${r.plain.max.toExponential(2)} m without shape flow, ` +
      `${r.withShape.max.toExponential(2)} m with random ±1 mm coefficients on ${r.windows} windows ` +
      `(the shape flow itself moves vertices by up to ${(r.withShape.shape * 1000).toFixed(2)} mm); ` +
      `16 harmonics: ${r.harmonics16.max.toExponential(2)} m (shape flow up to ${(r.harmonics16.shape * 1000).toFixed(2)} mm)`,
  );
  assert.ok(r.plain.cases >= 10 && r.withShape.cases >= 10, 'compared enough hands');
  assert.ok(r.withShape.shape > 1e-3, `the shape flow should visibly move vertices, moved ${r.withShape.shape} m`);
  assert.ok(r.plain.max < 1e-4, `GPU vs CPU without shape flow: ${r.plain.max} m`);
  assert.ok(r.withShape.max < 1e-4, `GPU vs CPU with shape flow: ${r.withShape.max} m`);
  assert.ok(r.harmonics16.cases >= 10 && r.harmonics16.shape > 1e-3, `16 harmonics: ${r.harmonics16.cases} hands, shape flow ${r.harmonics16.shape} m`);
  assert.ok(r.harmonics16.max < 1e-4, `GPU vs CPU with 16 harmonics: ${r.harmonics16.max} m`);

  // the original flow is back
  const restored = await page.evaluate(() => {
    const { renderer, flow } = window.__fhf;
    const t = (flow.startTime + flow.endTime) / 2;
    const gpu = renderer.capturePositions(t, 0);
    const cpu = flow.positions(t, 0);
    let max = 0;
    for (let i = 0; i < cpu.length; i++) max = Math.max(max, Math.abs(gpu[i] - cpu[i]));
    return max;
  });
  assert.ok(restored < 1e-4, `after restoring: ${restored} m`);
  assert.deepEqual(problems, []);
});

test('the renderer allocates shape-flow textures only for tracks with shape flow; a refused flow keeps the old one', { timeout: 120_000 }, async () => {
  const r = await page.evaluate(() => {
    const { wasm, HandFlow, renderer, flow } = window.__fhf;
    const RGBA32F = 0x8814;
    const proto = WebGL2RenderingContext.prototype;
    const real = proto.texStorage2D;
    const made = [];
    proto.texStorage2D = function (target, levels, format, w, h) {
      if (format === RGBA32F) made.push([w, h]);
      return real.call(this, target, levels, format, w, h);
    };
    try {
      const doc = JSON.parse(JSON.stringify(flow));
      const V = wasm.templateVertexCount();
      const per = 2 * doc.harmonics + 1;
      // shape flow on track 1 only
      const one = structuredClone(doc);
      for (const seg of one.tracks[1].segments) for (const w of seg.windows) w.vertices = new Array(V * 3 * per).fill(1e-4);
      const shaped = HandFlow.fromJSON(JSON.stringify(one));
      made.length = 0;
      renderer.setFlow(flow);
      const plain = made.length;
      made.length = 0;
      renderer.setFlow(shaped);
      const withShape = made.slice();
      // a flow whose vertex coefficients do not match the template: refused, the old flow still drawn
      const bad = structuredClone(doc);
      bad.tracks[0].segments[0].windows[0].vertices = new Array(3 * per * 7).fill(0);
      let refused = null;
      const badFlow = HandFlow.fromJSON(JSON.stringify(bad));
      try {
        renderer.setFlow(badFlow);
      } catch (e) {
        refused = String(e.message ?? e);
      } finally {
        badFlow.free();
      }
      const t = (shaped.startTime + shaped.endTime) / 2;
      const gpu = renderer.capturePositions(t, 1);
      const cpu = shaped.positions(t, 1);
      let max = 0;
      for (let i = 0; i < cpu.length; i++) max = Math.max(max, Math.abs(gpu[i] - cpu[i]));
      const error = renderer.draw(t) >= 0 ? document.getElementById('view').getContext('webgl2').getError() : -1;
      renderer.setFlow(flow);
      shaped.free();
      window.__fhf.draw();
      return { plain, withShape, refused, max, error, tracks: doc.tracks.length, harmonics: doc.harmonics, V };
    } finally {
      proto.texStorage2D = real;
    }
  });
  console.log(`# float textures: ${r.plain} for a flow without shape flow, ${JSON.stringify(r.withShape)} with shape flow on one of ${r.tracks} tracks; refused: ${r.refused}`);
  assert.equal(r.plain, 0, 'no float texture for tracks without shape flow');
  assert.equal(r.withShape.length, 1, 'one texture: the one track with shape flow');
  assert.equal(r.withShape[0][0], 32 * (2 * r.harmonics + 1));
  assert.equal(r.withShape[0][1], 2 * Math.ceil(r.V / 32));
  assert.ok(r.refused, 'a flow with the wrong vertex count is refused');
  assert.ok(r.max < 1e-4, `after the refusal the previous flow still draws: GPU vs CPU ${r.max} m`);
  assert.equal(r.error, 0, 'no GL error');
  assert.deepEqual(problems, []);
});

test('a bad joints file shows an error in the page and keeps the demo running', { timeout: 60_000 }, async () => {
  await page.setInputFiles('#file', { name: 'broken.json', mimeType: 'application/json', buffer: Buffer.from('{"fps": 30, "frames": [') });
  await page.waitForSelector('#error', { state: 'visible' });
  const text = await page.textContent('#error-text');
  assert.match(text, /broken\.json: .*malformed/i);
  assert.equal(await page.evaluate(() => document.body.dataset.state), 'ready');
  await page.click('#error-dismiss');
  assert.equal(await page.isVisible('#error'), false);
  assert.equal(await page.evaluate(() => window.__fhf.pixelStats().hands), 2, 'still drawing the sample');
  // the only problem logged is the reported error itself
  assert.ok(problems.length <= 1 && problems.every((p) => /broken\.json/.test(p)), problems.join('\n'));
  problems.length = 0;

  // a good file replaces the flow
  const one = JSON.parse(fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8'));
  one.frames = one.frames.map((f) => ({ hands: f.hands.filter((h) => h.handedness === 'right') }));
  await page.setInputFiles('#file', { name: 'right.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(one)) });
  await page.waitForFunction(() => window.__fhf.flow.trackCount === 1);
  assert.equal(await page.textContent('#source-name'), 'right.json');
  assert.equal(await page.evaluate(() => window.__fhf.pixelStats().hands), 1);
  assert.deepEqual(problems, []);
});
