// The npm package in a Vite app, the way a user gets it: pkg/ is packed with `npm pack`, the
// tarball unpacked into the node_modules/ of a copy of examples/vite (its dependencies copied from
// this repository's node_modules/: no network), `vite build` (the repository's Vite, through its JS
// API) bundles the app, scripts/serve.mjs serves dist/ and headless Chromium runs it: the SIMD
// build is detected, an LPF fit of www/sample/joints.json samples finite joints, and the tracker
// runs in its module worker (bundled by Vite) and finds the hand in tests/data/photos/halfcurl.jpg;
// the core build (?simd=0) loads from the bundle too. The dev server is not tested here (build only).
// Needs pkg/ (scripts/build-package.sh), www/sample/joints.json, node_modules/vite, /usr/bin/chromium.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { build, createLogger, version as viteVersion } from 'vite';
import { serve } from '../../scripts/serve.mjs';
import { repo, results, CHROMIUM, CHROMIUM_ARGS as ARGS, PHOTO, watchPage } from './fixtures.mjs';

const pkgDir = path.join(repo, 'pkg');
const work = path.join(results, 'vite');
const app = path.join(work, 'app');
const dist = path.join(app, 'dist');
const SAMPLE = path.join(repo, 'www/sample/joints.json');

let server;
let browser;
let base;
const buildWarnings = [];

/** npm pack pkg/ into work/, unpack it as app/node_modules/fourier-hand-flow (as `npm install` would). */
function installTarball() {
  const [packed] = JSON.parse(execFileSync('npm', ['pack', '--json', '--ignore-scripts', '--offline', '--pack-destination', work], { cwd: pkgDir, encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'] }));
  const tarball = path.join(work, packed.filename);
  const dest = path.join(app, 'node_modules', 'fourier-hand-flow');
  fs.mkdirSync(dest, { recursive: true });
  execFileSync('tar', ['-xzf', tarball, '-C', dest, '--strip-components=1']);
  const pkg = JSON.parse(fs.readFileSync(path.join(dest, 'package.json'), 'utf8'));
  // its dependencies (wasm-feature-detect) from this repository's node_modules/: no registry needed
  for (const dep of Object.keys(pkg.dependencies ?? {})) {
    const from = path.join(repo, 'node_modules', dep);
    if (!fs.existsSync(from)) throw new Error(`node_modules/${dep} is missing (npm ci)`);
    fs.cpSync(from, path.join(app, 'node_modules', dep), { recursive: true });
  }
  fs.writeFileSync(path.join(app, 'package.json'), `${JSON.stringify({ name: 'fhf-vite-app', private: true, type: 'module', dependencies: { 'fourier-hand-flow': pkg.version, ...pkg.dependencies } }, null, 2)}\n`);
  return { tarball, packed, pkg };
}

before(async () => {
  if (!fs.existsSync(path.join(pkgDir, 'index.js'))) throw new Error('pkg/ is missing: run WASM_PROFILE=wasm-dev bash scripts/build-package.sh');
  if (!fs.existsSync(SAMPLE)) throw new Error('www/sample/joints.json is missing: run bash scripts/make-sample.sh');
  fs.rmSync(work, { recursive: true, force: true });
  fs.mkdirSync(work, { recursive: true });
  fs.cpSync(path.join(repo, 'examples/vite'), app, { recursive: true });
  const t0 = performance.now();
  const { packed, pkg } = installTarball();
  // the app's public/ (copied to dist/ as is): the joints document and the photo
  fs.mkdirSync(path.join(app, 'public'), { recursive: true });
  fs.copyFileSync(SAMPLE, path.join(app, 'public/joints.json'));
  fs.copyFileSync(PHOTO, path.join(app, 'public/hand.jpg'));
  const t1 = performance.now();

  const logger = createLogger('warn');
  const warn = logger.warn;
  logger.warn = (msg, opts) => {
    buildWarnings.push(msg);
    warn(msg, opts);
  };
  await build({ root: app, configFile: path.join(app, 'vite.config.js'), logLevel: 'warn', customLogger: logger });
  const t2 = performance.now();
  console.log(`# Vite ${viteVersion}: ${packed.filename} (${(packed.size / 1e6).toFixed(1)} MB, ${packed.entryCount} files) packed and unpacked in ${((t1 - t0) / 1000).toFixed(1)} s; vite build ${((t2 - t1) / 1000).toFixed(1)} s; fourier-hand-flow ${pkg.version}`);

  server = await serve(0, { root: dist }).ready;
  base = `http://127.0.0.1:${server.address().port}`;
  browser = await chromium.launch({ executablePath: CHROMIUM, args: ARGS });
});

after(async () => {
  await browser?.close();
  await new Promise((r) => (server ? server.close(r) : r()));
});

/** Opens the built app (with `query`) and returns window.__vite.info, the page's problems and the workers it started. */
async function run(query = '') {
  const page = await browser.newPage();
  const problems = [];
  const workers = [];
  const requests = [];
  watchPage(page, problems);
  page.on('worker', (w) => workers.push(new URL(w.url()).pathname));
  page.on('request', (r) => requests.push(new URL(r.url()).pathname));
  try {
    await page.goto(`${base}/${query}`);
    await page.waitForFunction(() => window.__vite?.ready || window.__vite?.error, null, { timeout: 60_000 });
    const { error, info, status } = await page.evaluate(() => ({ ...window.__vite, status: document.getElementById('status').textContent }));
    if (error) {
      await page.screenshot({ path: path.join(work, 'error.png') });
      throw new Error(`the Vite app failed: ${error}\n${problems.join('\n')}`);
    }
    console.log(`# ${query || '/'}: ${status.replaceAll('\n', '\n#   ')}`);
    return { info, problems, workers, requests };
  } finally {
    await page.close();
  }
}

function checkFit(fit) {
  assert.equal(fit.method, 'lpf');
  assert.equal(fit.trackCount, 2, 'the sample has two hands');
  assert.deepEqual(fit.tracks.map((t) => t.handedness).sort(), ['left', 'right']);
  assert.ok(fit.endTime > fit.startTime, `${fit.startTime}..${fit.endTime}`);
  for (const s of fit.samples) {
    assert.ok(s.hands.length >= 1, `hands at t ${s.t}`);
    for (const h of s.hands) {
      assert.equal(h.joints.length, 63);
      assert.ok(h.joints.every(Number.isFinite), `finite joints at t ${s.t}`);
      assert.ok(h.joints.some((v) => v !== 0));
    }
  }
  assert.equal(fit.mesh, 3 * 1360, 'flow.mesh(t): 1360 vertices');
}

test('vite build bundles the package: its wasm builds, models and worker are in dist/', () => {
  const assets = fs.readdirSync(path.join(dist, 'assets'));
  const wasm = assets.filter((f) => f.endsWith('.wasm'));
  const onnx = assets.filter((f) => f.endsWith('.onnx'));
  console.log(`# dist/assets: ${assets.length} files: ${wasm.length} .wasm, ${onnx.length} .onnx, ${assets.filter((f) => f.endsWith('.js')).length} .js`);
  assert.equal(wasm.length, 2, `the SIMD and the core build: ${wasm}`);
  for (const m of ['palm_detection_lite', 'palm_detection_full', 'hand_landmark_lite', 'hand_landmark_full', 'joint_flow']) {
    assert.ok(onnx.some((f) => f.startsWith(`${m}-`)), `${m}.onnx is in dist/assets`);
  }
  assert.ok(assets.some((f) => /^worker-.*\.js$/.test(f)), 'the tracker worker is bundled on its own');
  // Vite's only complaint may be the optional shape flow network, when the package ships without it
  const shipped = fs.existsSync(path.join(app, 'node_modules/fourier-hand-flow/models/shape_flow.onnx'));
  // ([PLUGIN_TIMINGS] is rolldown's build-time heuristic — JavaScript plugin hooks over 100× the link
  // stage — which a loaded 2-core machine trips whatever is bundled: about the machine, not the package)
  const unexpected = buildWarnings.filter((w) => (shipped || !/shape_flow\.onnx/.test(w)) && !/^\[PLUGIN_TIMINGS\]/.test(w));
  assert.deepEqual(unexpected, [], 'vite build warns about nothing else');
});

test('the built app in Chromium: SIMD build, LPF fit, the tracker in its worker finds the hand', { timeout: 90_000 }, async () => {
  const { info, problems, workers, requests } = await run();
  assert.equal(info.init.simdSupported, true, 'Chromium has wasm SIMD (wasm-feature-detect)');
  assert.equal(info.init.simd, true);
  assert.equal(info.init.build, 'simd', 'the SIMD build was chosen');
  assert.equal(info.init.tracker, true);
  assert.match(info.init.wasm, /\/assets\/fourier_hand_flow_bg-[^/]+\.wasm$/, 'the wasm comes from dist/assets');
  checkFit(info.fit);

  console.log(`# tracker: ${JSON.stringify(info.tracker)}; workers ${workers.join(', ')}`);
  assert.equal(info.tracker.inWorker, true, 'Ψ runs in the module worker');
  assert.ok(workers.some((w) => /^\/assets\/worker-[^/]+\.js$/.test(w)), `the bundled worker started (${workers})`);
  assert.deepEqual([info.tracker.width, info.tracker.height], [480, 640]);
  assert.ok(info.tracker.hands.length >= 1, 'a hand in the photo');
  for (const h of info.tracker.hands) {
    assert.ok(h.handedness === 'left' || h.handedness === 'right');
    assert.ok(h.score > 0.5, `score ${h.score}`);
    assert.equal(h.joints, 21);
    assert.ok(h.wrist[0] >= 0 && h.wrist[0] <= 480 && h.wrist[1] >= 0 && h.wrist[1] <= 640, `wrist ${h.wrist} in the photo`);
  }
  assert.ok(requests.some((r) => /\/assets\/hand_landmark_lite-[^/]+\.onnx$/.test(r)), 'the models load from dist/assets');
  assert.deepEqual(problems, [], 'no console errors, page errors or failed requests');
});

test('the built app on the non-SIMD core build (?simd=0): the fit works, the tracker says why not', { timeout: 60_000 }, async () => {
  const { info, problems } = await run('?simd=0');
  assert.equal(info.init.build, 'core');
  assert.equal(info.init.tracker, false);
  assert.match(info.init.wasm, /\/assets\/fourier_hand_flow_bg-[^/]+\.wasm$/);
  checkFit(info.fit);
  assert.match(info.tracker.error, /needs the SIMD build/);
  assert.deepEqual(problems, []);
});
