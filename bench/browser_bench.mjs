// The demo page in headless Chromium (Debian's, the launch flags of tests/browser/fixtures.mjs plus
// --disable-gpu-vsync --disable-frame-rate-limit so the render loop is not held to 60 fps):
//   (a) load: navigation start → the first frame of the sample drawn (performance.mark
//       'fhf:first-draw' in www/main.js), and → the next animation frame (on screen);
//   (b) playback of the sample (both hands) with method full and with LPF over ~3 s: frames per
//       second the render loop sustains, and the median time of renderer.draw(t);
//   (c) GPU-path sampling throughput: vertex samples / s = template vertices × hands × draws / s;
//   (d) live tracking: Chromium's fake webcam at 30 fps (fixtures.webcamClip(30), made by ffmpeg),
//       lite models, Ψ in its worker, in a second browser with the usual display-rate animation
//       frames: tracker frames / s, per-frame Ψ ms, capture → hands latency,
//       and the main thread's live draws / s (the hand drawn up to `lead` past the newest frame)
//       over ~5 s.
// The WebGL renderer (WEBGL_debug_renderer_info) is reported: SwiftShader (software) here.
// FHF_BENCH_WWW=<dir> serves that copy of www/ instead; FHF_BENCH_LIVE_S=0 skips (d).
// Prints one JSON object; progress goes to stderr. Needs www/pkg (scripts/build-wasm.sh, with the
// models), www/sample/joints.json, ffmpeg and /usr/bin/chromium. Run: node bench/browser_bench.mjs
import os from 'node:os';
import { chromium } from 'playwright-core';
import { serve } from '../scripts/serve.mjs';
import { CHROMIUM, CHROMIUM_ARGS, webcamClip } from '../tests/browser/fixtures.mjs';
import { liveRun } from './live-run.mjs';

const PLAY_SECONDS = Number(process.env.FHF_BENCH_PLAY_S ?? 3);
const LIVE_SECONDS = Number(process.env.FHF_BENCH_LIVE_S ?? 5);
const started = performance.now();
const log = (msg) => console.error(`[browser-bench ${((performance.now() - started) / 1000).toFixed(1)} s] ${msg}`);
const round = (x, d = 2) => (x == null || !Number.isFinite(x) ? x : Math.round(x * 10 ** d) / 10 ** d);

const CAMERA_FPS = 30;
const clip = webcamClip(CAMERA_FPS);
// FHF_BENCH_WWW: serve another copy of www/ (e.g. an older commit's, with its own www/pkg) to
// compare two versions of the demo side by side in one session
const server = await serve(0, process.env.FHF_BENCH_WWW ? { root: process.env.FHF_BENCH_WWW } : {}).ready;
const url = `http://127.0.0.1:${server.address().port}/`;
const extra = ['--disable-gpu-vsync', '--disable-frame-rate-limit'];
const browser = await chromium.launch({
  executablePath: CHROMIUM,
  args: [...CHROMIUM_ARGS, ...extra],
});
const out = {
  bench: 'browser_bench',
  date: new Date().toISOString(),
  chromium: browser.version(),
  flags: [...CHROMIUM_ARGS, ...extra],
  host: { cpus: os.cpus().length, cpu: os.cpus()[0]?.model, loadavg_1m: round(os.loadavg()[0]) },
};
try {
  const page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
  page.on('pageerror', (e) => log(`page error: ${e.message}`));
  page.on('console', (m) => m.type() === 'error' && log(`console.error: ${m.text()}`));

  // (a) load
  log('loading the demo');
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.state !== 'loading', null, { timeout: 120_000, polling: 10 });
  const state = await page.evaluate(() => document.body.dataset.state);
  if (state !== 'ready') throw new Error(`demo did not become ready: ${await page.textContent('#error-text')}`);
  out.load = await page.evaluate(async () => {
    const mark = performance.getEntriesByName('fhf:first-draw')[0];
    if (!performance.getEntriesByName('fhf:first-frame').length) await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
    const shown = performance.getEntriesByName('fhf:first-frame')[0];
    const nav = performance.getEntriesByType('navigation')[0];
    const res = (suffix) => performance.getEntriesByType('resource').find((r) => r.name.endsWith(suffix));
    const wasm = res('_bg.wasm');
    return {
      first_draw_ms: mark?.startTime,
      first_frame_ms: shown?.startTime,
      dom_content_loaded_ms: nav?.domContentLoadedEventEnd,
      wasm_bytes: wasm?.encodedBodySize || wasm?.transferSize,
      wasm_fetch_ms: wasm ? wasm.responseEnd - wasm.startTime : null,
    };
  });

  // the GPU
  out.gpu = await page.evaluate(() => {
    const gl = document.createElement('canvas').getContext('webgl2');
    if (!gl) return { webgl2: false };
    const ext = gl.getExtension('WEBGL_debug_renderer_info');
    const vendor = ext ? gl.getParameter(ext.UNMASKED_VENDOR_WEBGL) : gl.getParameter(gl.VENDOR);
    const renderer = ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return { webgl2: true, vendor, renderer, source: ext ? 'WEBGL_debug_renderer_info' : 'RENDERER' };
  });
  out.gpu.software = /swiftshader|llvmpipe|software/i.test(`${out.gpu.vendor} ${out.gpu.renderer}`);
  out.gpu.demo_antialias = await page.evaluate(() => document.getElementById('view').getContext('webgl2').getContextAttributes().antialias);
  out.gpu.note = out.gpu.software ? 'SwiftShader: WebGL2 rendered in software on the CPU (no GPU here); GPU numbers are CPU-bound' : 'hardware WebGL2';

  // (b, c) playback
  const V = await page.evaluate(() => window.__fhf.wasm.templateVertexCount());
  const canvas = await page.evaluate(() => ({ w: document.getElementById('view').width, h: document.getElementById('view').height }));
  out.playback = { seconds: PLAY_SECONDS, canvas: `${canvas.w}×${canvas.h}`, vertices: V };
  for (const [key, method, plot] of [['full', 'full', true], ['lpf', 'lpf', true], ['lpf_plot_off', 'lpf', false]]) {
    log(`playback, method ${method}, plot ${plot ? 'on' : 'off'}`);
    await page.evaluate((on) => window.__fhf.setPlotOn(on), plot);
    const ok = await page.evaluate((m) => window.__fhf.setMethod(m), method);
    if (!ok) {
      out.playback[key] = { error: await page.textContent('#error-text') };
      continue;
    }
    await page.waitForFunction((m) => window.__fhf.flow?.method === m && document.getElementById('loading').hidden, method, { timeout: 120_000 });
    out.playback[key] = await page.evaluate(async (seconds) => {
      const f = window.__fhf;
      const r = f.renderer;
      const draw = Object.getPrototypeOf(r).draw;
      const ms = [];
      let hands = 0;
      r.draw = function (t) {
        const t0 = performance.now();
        const n = draw.call(this, t);
        ms.push(performance.now() - t0);
        hands += n;
        return n;
      };
      let frames = 0;
      let on = true;
      const count = () => {
        frames++;
        if (on) requestAnimationFrame(count);
      };
      f.setSpeed(1);
      f.setPlaying(true);
      await new Promise((res) => requestAnimationFrame(res)); // the loop is running
      ms.length = 0;
      hands = 0;
      frames = 0;
      requestAnimationFrame(count);
      const t0 = performance.now();
      await new Promise((res) => setTimeout(res, seconds * 1000));
      const elapsed = (performance.now() - t0) / 1000;
      const draws = ms.length;
      on = false;
      f.setPlaying(false);
      delete r.draw; // the prototype's again
      const sorted = [...ms].sort((a, b) => a - b);
      // draws waited for: renderer.draw(t) and a 1-pixel readPixels, which returns once the GPU
      // (SwiftShader) has finished the frame: vertex shading and raster included
      const gl = document.getElementById('view').getContext('webgl2');
      const px = new Uint8Array(4);
      const a = f.flow.startTime;
      const b = f.flow.endTime;
      const sync = [];
      let syncHands = 0;
      for (let i = -2; i < 30; i++) {
        const t0 = performance.now();
        const n = r.draw(a + ((b - a) * Math.max(0, i)) / 30);
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
        if (i >= 0) {
          sync.push(performance.now() - t0);
          syncHands += n;
        }
      }
      f.draw(); // back at the current time
      sync.sort((x, y) => x - y);
      return {
        fps: draws / elapsed,
        raf_per_s: frames / elapsed,
        draws,
        hands_per_draw: draws ? hands / draws : 0,
        draw_ms_median: sorted.length ? sorted[Math.floor(sorted.length / 2)] : null,
        draw_ms_p90: sorted.length ? sorted[Math.floor(sorted.length * 0.9)] : null,
        draw_sync_ms_median: sync[Math.floor(sync.length / 2)],
        sync_hands_per_draw: syncHands / sync.length,
        has_shape_flow: typeof f.flow.hasShapeFlow === 'function' ? f.flow.hasShapeFlow() : f.flow.hasShapeFlow, // the package's HandFlow: a getter (a raw wasm flow before the demo used the package)
      };
    }, PLAY_SECONDS);
    const p = out.playback[key];
    p.vertex_samples_per_s = Math.round(V * p.hands_per_draw * p.fps);
    p.vertex_samples_per_s_sync = Math.round((V * p.sync_hands_per_draw * 1000) / p.draw_sync_ms_median);
    delete p.sync_hands_per_draw;
    for (const k of ['fps', 'raf_per_s', 'hands_per_draw', 'draw_ms_median', 'draw_ms_p90', 'draw_sync_ms_median']) p[k] = round(p[k], 2);
    log(`  ${key}: ${p.fps} fps, draw ${p.draw_ms_median} ms (${p.draw_sync_ms_median} ms waited for)`);
  }
  await page.evaluate(() => window.__fhf.setPlotOn(true));
  // the animation-frame rate of this browser while the demo is paused (nothing redrawn but a
  // counter): shows that the flags lift the 60 fps cap, so the playback numbers are the loop's own
  out.playback.raf_per_s_paused = await page.evaluate(async () => {
    const div = Object.assign(document.createElement('div'), { style: 'position:fixed;left:0;top:0' });
    document.body.append(div);
    const n = await new Promise((res) => {
      let k = 0;
      const t0 = performance.now();
      const step = () => {
        k++;
        div.textContent = String(k);
        if (performance.now() - t0 < 1000) requestAnimationFrame(step);
        else res(k / ((performance.now() - t0) / 1000));
      };
      requestAnimationFrame(step);
    });
    div.remove();
    return n;
  });
  out.playback.raf_per_s_paused = round(out.playback.raf_per_s_paused, 0);

  // FHF_BENCH_LIVE_S=0 skips the live part (load and playback only)
  if (LIVE_SECONDS > 0) {
    // (d) live tracking on the fake webcam, lite models (bench/live-run.mjs)
    out.live = await liveRun(url, { seconds: LIVE_SECONDS, cameraFps: CAMERA_FPS, clip, log });
  }
  out.load.first_draw_ms = round(out.load.first_draw_ms, 1);
  out.load.first_frame_ms = round(out.load.first_frame_ms, 1);
  out.load.dom_content_loaded_ms = round(out.load.dom_content_loaded_ms, 1);
  out.load.wasm_fetch_ms = round(out.load.wasm_fetch_ms, 1);
  out.host.loadavg_1m_end = round(os.loadavg()[0]);
  out.wall_s = round((performance.now() - started) / 1000, 1);
  console.log(JSON.stringify(out, null, 2));
} finally {
  await browser.close();
  await new Promise((r) => server.close(r));
}
