// The live part of the benchmarks (bench/browser_bench.mjs and bench/live.mjs): the demo's webcam
// source on Chromium's fake camera (a clip at `cameraFps`, tests/browser/fixtures.mjs webcamClip),
// lite models, Ψ in the package's worker, in a browser as users run it (animation frames at the
// display rate). Measures over `seconds`: tracker frames / s, Ψ ms per frame (in its worker),
// capture → hands latency, live draws / s; then, per lead (0, 1 frame, 100, 150 ms), the end-to-end
// latency, frame capture → the drawn mesh. `method`: the demo's fitting method live (its switch; default
// the demo's, LPF); a "full" stream also reports its shape worker's fits (shape_fits, shape_ms_median,
// shape_age_s_median: how far its shape flow is behind the newest frame).
import { chromium } from 'playwright-core';
import { CHROMIUM, CHROMIUM_ARGS } from '../tests/browser/fixtures.mjs';

const round = (x, d = 2) => (x == null || !Number.isFinite(x) ? x : Math.round(x * 10 ** d) / 10 ** d);

/**
 * Runs the live demo at `url` (the dev server's) on the fake camera playing `clip`; resolves to the
 * measurements (or {error}). `leads`: the leads (ms) of the per-lead latency runs.
 */
export async function liveRun(url, { seconds = 5, cameraFps = 30, clip, leads = [0, 33.333, 100, 150], method, log = () => {} }) {
  let result;
  // animation frames at the display rate (no --disable-frame-rate-limit, under which an idle page
  // spins its main thread and, on 2 cores, starves Ψ's worker)
  const liveBrowser = await chromium.launch({
    executablePath: CHROMIUM,
    args: [...CHROMIUM_ARGS, '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream', `--use-file-for-fake-video-capture=${clip}`],
  });
  try {
    const livePage = await liveBrowser.newPage({ viewport: { width: 1100, height: 720 } });
    livePage.on('pageerror', (e) => log(`page error: ${e.message}`));
    await livePage.goto(url);
    await livePage.waitForFunction(() => document.body.dataset.state === 'ready', null, { timeout: 120_000, polling: 100 });
    if (method) {
      log(`method ${method}`);
      if (!(await livePage.evaluate((m) => window.__fhf.setMethod(m), method))) throw new Error(`the demo refused method ${method}`);
      await livePage.waitForFunction(() => document.getElementById('loading').hidden, null, { timeout: 120_000, polling: 100 });
    }
    log('webcam (fake camera, lite models)');
    await livePage.evaluate(() => window.__fhf.selectSource('webcam'));
    await livePage.waitForFunction(() => window.__fhf.live.status !== 'starting', null, { timeout: 120_000, polling: 100 });
    const live = await livePage.evaluate(() => ({ status: window.__fhf.live.status, error: window.__fhf.live.error }));
    if (live.status !== 'running') {
      result = { error: `webcam ${live.status}: ${live.error}` };
    } else {
      await livePage.waitForFunction(() => window.__fhf.live.frames >= 3, null, { timeout: 60_000, polling: 100 });
      result = await livePage.evaluate(async (seconds) => {
        const l = () => window.__fhf.live;
        const model = [];
        const latency = [];
        const fit = [];
        const shapeMs = [];
        const shapeAge = [];
        const withShape = [];
        let seen = l().frames;
        let on = true;
        const watch = () => {
          const x = l();
          if (x.frames !== seen) {
            seen = x.frames;
            model.push(x.modelMs);
            latency.push(x.latencyMs);
            if (x.flowOk) fit.push(x.fitMs);
            if (x.hands?.shapeInWorker && x.hands.shapeAge !== null) {
              shapeMs.push(x.hands.shapeMs);
              shapeAge.push(x.hands.shapeAge);
            }
            if (x.hands?.shapeInWorker && x.flowOk) withShape.push(x.hands.flow?.hasShapeFlow ? 1 : 0);
          }
          if (on) requestAnimationFrame(watch);
        };
        const palm0 = l().palmRuns + (l().tracker?.searches ?? 0);
        const frames0 = l().frames;
        const cam0 = { presented: l().framesPresented, seen: l().framesSeen, sent: l().framesSent };
        const hands0 = l().framesWithHands;
        const draws0 = l().draws;
        const fits0 = l().hands?.shapeFits ?? 0;
        const t0 = performance.now();
        requestAnimationFrame(watch);
        await new Promise((res) => setTimeout(res, seconds * 1000));
        on = false;
        const elapsed = (performance.now() - t0) / 1000;
        const med = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)] ?? null;
        return {
          variant: l().variant,
          workers: l().tracker?.workers ?? null,
          seconds: elapsed,
          frames: l().frames - frames0,
          frames_with_hands: l().framesWithHands - hands0,
          tracker_fps: (l().frames - frames0) / elapsed,
          draws_per_s: (l().draws - draws0) / elapsed,
          latency_ms_median: med(latency),
          in_worker: l().inWorker,
          lead_ms: window.__fhf.state.lead * 1000,
          buffer_fps: l().fps,
          psi_ms_median: med(model),
          psi_ms_min: model.length ? Math.min(...model) : null,
          psi_ms_max: model.length ? Math.max(...model) : null,
          fit_ms_median: med(fit),
          method: l().hands?.method ?? null,
          refit: l().hands?.refitInWorker ? 'worker' : 'inline',
          // per frame sent to Ψ, how long after the camera captured it (the video frame callback's captureTime)
          send_delay_ms_median: med(l().sendDelays),
          // where camera frames went missing: presented by the video, seen by a frame callback, sent to Ψ
          camera_frames: { presented: l().framesPresented - cam0.presented, seen: l().framesSeen - cam0.seen, sent: l().framesSent - cam0.sent },
          // the palm runs in the frames' results (every result counted by the page: this loop sees one
          // per animation frame) and those deferred past their answers (the pool's searches), per result
          palm_runs_per_100: l().frames > frames0 ? (100 * (l().palmRuns + (l().tracker?.searches ?? 0) - palm0)) / (l().frames - frames0) : null,
          shape_fits: (l().hands?.shapeFits ?? 0) - fits0,
          shape_ms_median: med(shapeMs),
          shape_age_s_median: med(shapeAge),
          shaped_share: withShape.length ? withShape.reduce((a, b) => a + b, 0) / withShape.length : null,
          shape_error: l().hands?.shapeError ?? null,
          hud: { model_ms: document.getElementById('hud-model-ms').textContent, psi_fps: document.getElementById('hud-model-fps').textContent },
          frame: l().last ? `${l().last.width}×${l().last.height}` : null,
        };
      }, seconds);
      // end-to-end latency, frame capture → the drawn mesh, without and with the lead: per live
      // draw, the newest frame's age and the age less the lead applied (src/sources/webcam.js drawLive)
      result.latency_by_lead = [];
      for (const leadMs of leads) {
        const r = await livePage.evaluate(async ([ms, seconds]) => {
          window.__fhf.setLead(ms);
          const l = window.__fhf.live;
          await new Promise((res) => setTimeout(res, 1000)); // the display clock settles at this lead
          l.lag.length = 0;
          const [n0, k0, m0, q0] = [l.frames, l.ticks, l.moving, l.late];
          const t0 = performance.now();
          await new Promise((res) => setTimeout(res, seconds * 1000));
          const elapsed = (performance.now() - t0) / 1000;
          const med = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)] ?? null;
          const results = l.frames - n0;
          return {
            lead_ms: ms,
            draws: l.lag.length,
            psi_results: results,
            animation_frames: l.ticks - k0,
            moving_frames: l.moving - m0,
            late_frames: l.late - q0,
            psi_per_s: results / elapsed,
            draws_per_result: results ? l.lag.length / results : null,
            age_ms_median: med(l.lag.map((x) => x[0])),
            behind_ms_median: med(l.lag.map((x) => x[1])),
          };
        }, [leadMs, Math.max(3, seconds / 2)]);
        for (const k of ['lead_ms', 'age_ms_median', 'behind_ms_median', 'psi_per_s', 'draws_per_result']) r[k] = round(r[k], 1);
        result.latency_by_lead.push(r);
        log(`  lead ${r.lead_ms} ms: ${r.draws} draws for ${r.psi_results} Ψ results (${r.psi_per_s}/s), drawn frames ${r.age_ms_median} ms old, ${r.behind_ms_median} ms behind now`);
      }
      await livePage.evaluate(() => window.__fhf.setLead(33.333));
      for (const k of ['seconds', 'tracker_fps', 'draws_per_s', 'latency_ms_median', 'lead_ms', 'buffer_fps', 'psi_ms_median', 'psi_ms_min', 'psi_ms_max', 'fit_ms_median']) result[k] = round(result[k], 2);
      result.camera_fps = cameraFps;
      log(`  ${result.tracker_fps} fps, Ψ ${result.psi_ms_median} ms, latency ${result.latency_ms_median} ms, ${result.draws_per_s} draws/s`);
    }
  } finally {
    await liveBrowser.close();
  }
  return result;
}
