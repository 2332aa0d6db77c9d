// Where the time goes while the demo is live: a Chromium trace of one live second (fake webcam,
// lite models, Ψ in its worker, the usual display-rate animation frames), summarised per thread
// (CPU busy ms in the second) and, on the page's main thread, per kind of work: the demo's own
// sections (performance.measure spans written when the page is opened with ?trace: live draw,
// overlay, plot, HUD, sending a frame to Ψ, Ψ result handling with its refit and landmarks), animation-frame callbacks, worker message
// handling, garbage collection, style/layout/paint/commit. Also counted in the page over the same
// second: animation frames, live draws and Ψ results.
// Run: node bench/live_trace.mjs [--lead-ms 150] [--seconds 1] [--camera-fps 30] [--compare] [--method lpf|learned|full]
// (--method: the demo's method picker, set as bench/live-run.mjs sets it, before the webcam starts; default the demo's own)
// (FHF_QUERY=glscale=0.5: added to the demo's URL, e.g. its ?glscale / ?livedraw settings).
// Prints one JSON object (bench/report.py reads it as live_trace.json); progress goes to stderr.
// Needs www/pkg (scripts/build-wasm.sh, with the models), ffmpeg and /usr/bin/chromium.
import os from 'node:os';
import { parseArgs } from 'node:util';
import { chromium } from 'playwright-core';
import { serve } from '../scripts/serve.mjs';
import { CHROMIUM, CHROMIUM_ARGS, webcamClip } from '../tests/browser/fixtures.mjs';

const { values: opt } = parseArgs({
  options: {
    'lead-ms': { type: 'string', default: '150' },
    seconds: { type: 'string', default: '1' },
    'camera-fps': { type: 'string', default: '30' },
    compare: { type: 'boolean', default: false },
    method: { type: 'string' },
  },
});
const LEAD_MS = Number(opt['lead-ms']);
const SECONDS = Number(opt.seconds);
const CAMERA_FPS = Number(opt['camera-fps']);
const started = performance.now();
const log = (msg) => console.error(`[live-trace ${((performance.now() - started) / 1000).toFixed(1)} s] ${msg}`);
const round = (x, d = 1) => (x == null || !Number.isFinite(x) ? x : Math.round(x * 10 ** d) / 10 ** d);

const CATEGORIES = [
  'devtools.timeline',
  'disabled-by-default-devtools.timeline',
  'disabled-by-default-devtools.timeline.frame',
  'blink.user_timing',
  'v8',
  'v8.execute',
  'gpu',
  'viz',
  'cc',
  'toplevel',
  '__metadata',
].join(',');

/** The demo's own sections (www/src/status.js `traced`), in the order they are reported. */
const SECTIONS = ['live:frame', 'live:step', 'live:draw', 'live:overlay', 'live:plot', 'live:hud', 'live:result', 'live:refit', 'live:landmarks'];

/** Sum of the union of [start, end) intervals (µs). */
function unionLength(intervals) {
  const xs = [...intervals].sort((a, b) => a[0] - b[0]);
  let total = 0;
  let [s, e] = [-Infinity, -Infinity];
  for (const [a, b] of xs) {
    if (a > e) {
      if (e > s) total += e - s;
      [s, e] = [a, b];
    } else if (b > e) e = b;
  }
  if (e > s) total += e - s;
  return total;
}

/** Per-thread busy time and the main thread's breakdown over [t0, t1] (µs, trace clock). */
function summarise(events, window) {
  const names = new Map(); // `${pid}:${tid}` → thread name
  const procs = new Map(); // pid → process name
  for (const e of events) {
    if (e.ph !== 'M') continue;
    if (e.name === 'thread_name') names.set(`${e.pid}:${e.tid}`, e.args.name);
    if (e.name === 'process_name') procs.set(e.pid, e.args.name);
  }
  const [t0, t1] = window;
  const clip = (e) => [Math.max(t0, e.ts), Math.min(t1, e.ts + (e.dur ?? 0))];
  const inWindow = (e) => e.ph === 'X' && e.ts < t1 && e.ts + (e.dur ?? 0) > t0;
  // busy = union of the thread's complete events (the scheduler's tasks and what nests in them)
  const perThread = new Map();
  for (const e of events) {
    if (!inWindow(e)) continue;
    const key = `${e.pid}:${e.tid}`;
    if (!perThread.has(key)) perThread.set(key, []);
    perThread.get(key).push(clip(e));
  }
  const threads = [...perThread]
    .map(([key, iv]) => {
      const pid = Number(key.split(':')[0]);
      return { process: procs.get(pid) ?? String(pid), thread: names.get(key) ?? key, busy_ms: unionLength(iv) / 1000 };
    })
    .filter((t) => t.busy_ms >= 1)
    .sort((a, b) => b.busy_ms - a.busy_ms)
    .map((t) => ({ ...t, busy_ms: round(t.busy_ms) }));
  // the page's main thread: the renderer process whose main thread fired the animation frames
  const raf = events.filter((e) => e.name === 'FireAnimationFrame' && inWindow(e));
  const mainKey = raf.length ? `${raf[0].pid}:${raf[0].tid}` : [...names].find(([, n]) => n === 'CrRendererMain')?.[0];
  const onMain = (e) => `${e.pid}:${e.tid}` === mainKey && inWindow(e);
  const kinds = {
    'animation frame callbacks (JS)': ['FireAnimationFrame'],
    'worker messages, timers, events (JS)': ['EventDispatch', 'TimerFire', 'FunctionCall', 'V8.Execute'],
    'microtasks (promise callbacks)': ['RunMicrotasks', 'v8.runMicrotasks'],
    'garbage collection': ['MinorGC', 'MajorGC', 'V8.GCScavenger', 'V8.GCFinalizeMC', 'V8.GC_MARK_COMPACTOR', 'BlinkGC.AtomicPhase', 'V8.GCIncrementalMarking', 'V8.GC_SCAVENGER', 'ThreadState::performIdleLazySweep'],
    'style and layout': ['UpdateLayoutTree', 'Layout', 'RecalculateStyles'],
    'paint and commit': ['PrePaint', 'Paint', 'PaintImage', 'Layerize', 'UpdateLayer', 'Commit', 'CompositeLayers'],
  };
  const breakdown = {};
  for (const [kind, evNames] of Object.entries(kinds)) {
    breakdown[kind] = round(unionLength(events.filter((e) => onMain(e) && evNames.includes(e.name)).map(clip)) / 1000);
  }
  breakdown.busy = round(unionLength(events.filter(onMain).map(clip)) / 1000);
  // the main thread's event names by total time (nested events count in their parents too)
  const byName = new Map();
  for (const e of events) {
    if (!onMain(e)) continue;
    const [a, b] = clip(e);
    byName.set(e.name, (byName.get(e.name) ?? 0) + (b - a));
  }
  const top_events = [...byName].sort((x, y) => y[1] - x[1]).slice(0, 15).map(([name, us]) => ({ name, ms: round(us / 1000) }));
  // the same for the GPU process's main thread (WebGL's commands, SwiftShader in software GL)
  const gpuKey = [...names].find(([k, n]) => n === 'CrGpuMain' && /GPU/i.test(procs.get(Number(k.split(':')[0])) ?? ''))?.[0];
  const gpuByName = new Map();
  for (const e of events) {
    if (`${e.pid}:${e.tid}` !== gpuKey || !inWindow(e)) continue;
    const [a, b] = clip(e);
    gpuByName.set(e.name, (gpuByName.get(e.name) ?? 0) + (b - a));
  }
  const gpu_top_events = [...gpuByName].sort((x, y) => y[1] - x[1]).slice(0, 15).map(([name, us]) => ({ name, ms: round(us / 1000) }));
  // the demo's sections: user-timing measures (async b/e pairs, or complete events)
  const sections = {};
  const open = new Map();
  for (const e of events) {
    if (!String(e.cat).includes('blink.user_timing') || !SECTIONS.includes(e.name)) continue;
    const add = (a, b) => {
      const [s, t] = [Math.max(t0, a), Math.min(t1, b)];
      if (t <= s) return;
      sections[e.name] ??= { ms: 0, count: 0 };
      sections[e.name].ms += (t - s) / 1000;
      sections[e.name].count++;
    };
    if (e.ph === 'X') add(e.ts, e.ts + e.dur);
    else if (e.ph === 'b') open.set(`${e.name}:${e.id ?? e.id2?.local}`, e.ts);
    else if (e.ph === 'e') {
      const k = `${e.name}:${e.id ?? e.id2?.local}`;
      if (open.has(k)) add(open.get(k), e.ts);
      open.delete(k);
    }
  }
  for (const s of Object.values(sections)) s.ms = round(s.ms, 2);
  return { threads, main: breakdown, sections, top_events, gpu_top_events, animation_frames_in_trace: raf.length };
}

const clip = webcamClip(CAMERA_FPS);
const server = await serve(0).ready;
const url = `http://127.0.0.1:${server.address().port}/?trace${process.env.FHF_QUERY ? `&${process.env.FHF_QUERY}` : ''}`;
const browser = await chromium.launch({
  executablePath: CHROMIUM,
  args: [...CHROMIUM_ARGS, '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream', `--use-file-for-fake-video-capture=${clip}`],
});
const out = {
  bench: 'live_trace',
  date: new Date().toISOString(),
  chromium: browser.version(),
  host: { cpus: os.cpus().length, cpu: os.cpus()[0]?.model, loadavg_1m: round(os.loadavg()[0], 2) },
  camera_fps: CAMERA_FPS,
  lead_ms: LEAD_MS,
  compare: opt.compare,
  method: opt.method ?? null,
  seconds: SECONDS,
};
try {
  const page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
  page.on('pageerror', (e) => log(`page error: ${e.message}`));
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.state === 'ready', null, { timeout: 120_000, polling: 100 });
  if (opt.compare) await page.evaluate(() => window.__fhf.setCompareOn(true));
  if (opt.method) {
    log(`method ${opt.method}`);
    if (!(await page.evaluate((m) => window.__fhf.setMethod(m), opt.method))) throw new Error(`the demo refused method ${opt.method}`);
    await page.waitForFunction(() => document.getElementById('loading').hidden, null, { timeout: 120_000, polling: 100 });
  }
  log('webcam (fake camera, lite models)');
  await page.evaluate(() => window.__fhf.selectSource('webcam'));
  await page.waitForFunction(() => window.__fhf.live.status !== 'starting', null, { timeout: 120_000, polling: 100 });
  const status = await page.evaluate(() => ({ status: window.__fhf.live.status, error: window.__fhf.live.error }));
  if (status.status !== 'running') throw new Error(`webcam ${status.status}: ${status.error}`);
  await page.waitForFunction(() => window.__fhf.live.frames >= 6 && window.__fhf.live.flowOk, null, { timeout: 120_000, polling: 100 });
  await page.evaluate((ms) => window.__fhf.setLead(ms), LEAD_MS);
  await page.waitForTimeout(2000); // settle at this lead
  // counted in the page over the traced second: animation frames, live draws, Ψ results
  await page.evaluate(() => {
    const l = window.__fhf.live;
    const c = (window.__count = { frames: 0, draws0: l.draws, results0: l.frames, on: true, t0: performance.now() });
    const tick = () => {
      if (!c.on) return;
      c.frames++;
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
    performance.mark('trace:start');
  });
  await browser.startTracing(page, { categories: CATEGORIES.split(',') });
  const inPage = await page.evaluate(async (s) => {
    const c = window.__count;
    const l = window.__fhf.live;
    c.frames = 0;
    c.draws0 = l.draws;
    c.results0 = l.frames;
    const t0 = performance.now();
    performance.mark('trace:window-start');
    await new Promise((r) => setTimeout(r, s * 1000));
    performance.mark('trace:window-end');
    c.on = false;
    const elapsed = (performance.now() - t0) / 1000;
    return {
      seconds: elapsed,
      animation_frames: c.frames,
      live_draws: l.draws - c.draws0,
      psi_results: l.frames - c.results0,
      psi_ms: l.modelMs,
      latency_ms: l.latencyMs,
    };
  }, SECONDS);
  const trace = JSON.parse((await browser.stopTracing()).toString('utf8'));
  const events = trace.traceEvents ?? trace;
  const mark = (name) => events.find((e) => e.name === name && String(e.cat).includes('blink.user_timing'))?.ts;
  const [w0, w1] = [mark('trace:window-start'), mark('trace:window-end')];
  if (!(w0 && w1)) throw new Error('the trace has no window marks (blink.user_timing)');
  out.in_page = { ...inPage, seconds: round(inPage.seconds, 3), psi_ms: round(inPage.psi_ms), latency_ms: round(inPage.latency_ms) };
  out.trace = summarise(events, [w0, w1]);
  out.trace.window_ms = round((w1 - w0) / 1000);
  log(`${inPage.animation_frames} animation frames, ${inPage.live_draws} live draws, ${inPage.psi_results} Ψ results in ${inPage.seconds.toFixed(2)} s`);
  console.log(JSON.stringify(out, null, 2));
} finally {
  await browser.close();
  await new Promise((r) => server.close(r));
}
