// The demo's load, side by side: navigation → the first frame of the sample drawn (the page's
// performance mark 'fhf:first-draw') and on screen ('fhf:first-frame'), for each www/ copy given,
// alternating copies for ROUNDS rounds (a fresh browser each load) so that the machine's drift hits
// both alike; prints each load and the medians as JSON. Launch flags: tests/browser/fixtures.mjs's.
//   node bench/demo_load.mjs [DIR ...]      default: www/ alone; e.g. a copy of an older commit's www/
//   FHF_BENCH_ROUNDS=5                       (with its own www/pkg) first, then www
//   FHF_BENCH_NETNS=fhf-netem                serve from that network namespace (bash bench/netem.sh up
//                                            RATE: a rate-limited link) instead of 127.0.0.1
// Needs each DIR's pkg/ built, sample/joints.json and /usr/bin/chromium.
import { spawn } from 'node:child_process';
import path from 'node:path';
import { createInterface } from 'node:readline';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { serve } from '../scripts/serve.mjs';
import { CHROMIUM, CHROMIUM_ARGS } from '../tests/browser/fixtures.mjs';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const roots = process.argv.length > 2 ? process.argv.slice(2).map((d) => path.resolve(d)) : [path.join(repo, 'www')];
const ROUNDS = Number(process.env.FHF_BENCH_ROUNDS ?? 5);
const median = (xs) => [...xs].sort((a, b) => a - b)[xs.length >> 1];
const NETNS = process.env.FHF_BENCH_NETNS;
const NETNS_HOST = '10.77.0.2'; // bench/netem.sh's

/** `root` served: here on 127.0.0.1, or from the namespace NETNS by scripts/serve.mjs as a child process. */
async function startServer(root) {
  if (!NETNS) {
    const server = await serve(0, { root }).ready;
    return { url: `http://127.0.0.1:${server.address().port}/`, close: () => new Promise((r) => server.close(r)) };
  }
  const child = spawn('ip', ['netns', 'exec', NETNS, process.execPath, path.join(repo, 'scripts/serve.mjs'), '0', '--root', root, '--host', NETNS_HOST], { stdio: ['ignore', 'pipe', 'inherit'] });
  const exited = new Promise((resolve) => child.once('exit', resolve));
  const url = await new Promise((resolve, reject) => {
    createInterface({ input: child.stdout }).on('line', (line) => {
      const m = /at (http:\S+)$/.exec(line);
      if (m) resolve(m[1]);
    });
    exited.then((code) => reject(new Error(`the server in namespace ${NETNS} exited (${code}); bash bench/netem.sh up`)));
  });
  return { url, close: () => (child.kill(), exited) };
}

async function load(root) {
  const server = await startServer(root);
  const browser = await chromium.launch({ executablePath: CHROMIUM, args: CHROMIUM_ARGS });
  try {
    const page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
    await page.goto(server.url);
    await page.waitForFunction(() => document.body.dataset.state !== 'loading', null, { timeout: 120_000 });
    return await page.evaluate(async () => {
      if (!performance.getEntriesByName('fhf:first-frame').length) await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
      const at = (name) => performance.getEntriesByName(name)[0]?.startTime ?? null;
      const wasm = performance.getEntriesByType('resource').find((e) => e.name.endsWith('_bg.wasm'));
      const nav = performance.getEntriesByType('navigation')[0];
      return { state: document.body.dataset.state, first_draw_ms: at('fhf:first-draw'), first_frame_ms: at('fhf:first-frame'), dom_content_loaded_ms: nav?.domContentLoadedEventEnd, wasm_start_ms: wasm?.startTime, wasm_end_ms: wasm?.responseEnd };
    });
  } finally {
    await browser.close();
    await server.close();
  }
}

const runs = Object.fromEntries(roots.map((r) => [r, []]));
for (let k = 0; k < ROUNDS; k++) {
  for (const root of roots) {
    const r = await load(root);
    if (r.state !== 'ready') throw new Error(`${root}: the demo did not become ready (${r.state})`);
    runs[root].push(r);
    console.error(`[demo-load] round ${k + 1}: ${path.relative(repo, root) || root} first draw ${r.first_draw_ms.toFixed(0)} ms`);
  }
}
const out = { bench: 'demo_load', date: new Date().toISOString(), rounds: ROUNDS, served: NETNS ? `from namespace ${NETNS} (bench/netem.sh)` : '127.0.0.1', roots: {} };
for (const root of roots) {
  const rs = runs[root];
  out.roots[root] = {
    first_draw_ms: rs.map((r) => Math.round(r.first_draw_ms)),
    first_draw_ms_median: Math.round(median(rs.map((r) => r.first_draw_ms))),
    first_frame_ms_median: Math.round(median(rs.map((r) => r.first_frame_ms))),
    dom_content_loaded_ms_median: Math.round(median(rs.map((r) => r.dom_content_loaded_ms))),
    wasm_fetch_start_ms_median: Math.round(median(rs.map((r) => r.wasm_start_ms))),
    wasm_fetch_end_ms_median: Math.round(median(rs.map((r) => r.wasm_end_ms))),
  };
}
console.log(JSON.stringify(out, null, 2));
