// The npm package (pkg/, scripts/build-package.sh) in Node: init with and without SIMD (the SIMD
// build has everything, the non-SIMD core build no Ψ / networks), the tracker on a real photo,
// fromMediaPipe on mediapipe's own output and on malformed objects, fit (lpf / learned / full) and
// sampling, boneMatrices against meshPositions through CPU skinning.
// Needs pkg/ (WASM_PROFILE=wasm-dev bash scripts/build-package.sh), www/sample/joints.json, ffmpeg.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { decodeRgba } from './photo.mjs';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const pkgDir = path.join(repo, 'pkg');
if (!fs.existsSync(path.join(pkgDir, 'index.js'))) throw new Error('pkg/ is missing: run WASM_PROFILE=wasm-dev bash scripts/build-package.sh');
const entry = pathToFileURL(path.join(pkgDir, 'index.js')).href;
const fhf = await import(entry);
const { init, createTracker, createStream, fit, fitSync, fromMediaPipe, template, HandFlow, JOINT_COUNT, BONE_COUNT } = fhf;
const hasValidator = (() => {
  try {
    execFileSync('wasm-validate', ['--version'], { stdio: 'ignore' });
    return true;
  } catch {
    return false;
  }
})();

const sample = JSON.parse(fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8'));
const golden = JSON.parse(fs.readFileSync(path.join(repo, 'tests/data/psi_golden.json'), 'utf8'));
const PHOTO = path.join(repo, 'tests/data/photos/halfcurl.jpg');
const hasShape = fs.existsSync(path.join(pkgDir, 'models/shape_flow.onnx'));

const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - (b[2] ?? 0));
const at = (arr, i) => [arr[3 * i], arr[3 * i + 1], arr[3 * i + 2]];
let info;
const trackers = [];
let flow;

before(async () => {
  info = await init();
  flow = await fit(sample); // a joints document {fps, frames}
});

after(() => {
  for (const t of trackers) t.close();
  flow?.free();
});

/** Runs a module in a fresh Node process (the wasm instance is per process) and parses its JSON output. */
function child(code) {
  const out = execFileSync(process.execPath, ['--input-type=module', '-e', code], { encoding: 'utf8', cwd: repo, maxBuffer: 1 << 26 });
  return JSON.parse(out.trim().split('\n').at(-1));
}

test('the package layout: ESM entry, types, worker, both wasm builds, the models', () => {
  const manifest = JSON.parse(fs.readFileSync(path.join(pkgDir, 'package.json'), 'utf8'));
  assert.equal(manifest.type, 'module');
  assert.equal(manifest.exports['.'].default, './index.js');
  assert.equal(manifest.exports['.'].types, './index.d.ts');
  assert.ok(manifest.dependencies['wasm-feature-detect']);
  // index.js re-exports one module per concern (package/*.js)
  for (const name of ['init', 'modelUrl', 'loadModel', 'template', 'HandFlow', 'fit', 'loadFlowModels', 'fromMediaPipe', 'createTracker', 'createStream', 'HandStream', 'DisplayClock', 'createRenderer', 'HandRenderer']) {
    assert.equal(typeof fhf[name], 'function', `the package exports ${name}`);
  }
  for (const f of ['index.js', 'core.js', 'template.js', 'frames.js', 'handflow.js', 'fit.js', 'mediapipe.js', 'tracker.js', 'pool.js', 'stream.js', 'flow_worker.js', 'clock.js', 'renderer.js', 'index.d.ts', 'shared.js', 'worker.js', 'README.md', 'wasm/simd/fourier_hand_flow.js', 'wasm/simd/fourier_hand_flow.d.ts', 'wasm/simd/fourier_hand_flow_bg.wasm', 'wasm/core/fourier_hand_flow.js', 'wasm/core/fourier_hand_flow_bg.wasm', 'models/palm_detection_lite.onnx', 'models/palm_detection_full.onnx', 'models/hand_landmark_lite.onnx', 'models/hand_landmark_full.onnx', 'models/LICENSE-mediapipe-Apache-2.0.txt', 'models/joint_flow.onnx']) {
    assert.ok(fs.existsSync(path.join(pkgDir, f)), `pkg/${f}`);
  }
  const simd = fs.readFileSync(path.join(pkgDir, 'wasm/simd/fourier_hand_flow_bg.wasm'));
  const base = fs.readFileSync(path.join(pkgDir, 'wasm/core/fourier_hand_flow_bg.wasm'));
  assert.ok(base.length < simd.length / 4, 'the core build is much smaller');
  if (hasValidator) {
    // the core build validates on an engine without SIMD; the SIMD build does not (wabt)
    execFileSync('wasm-validate', ['--disable-simd', path.join(pkgDir, 'wasm/core/fourier_hand_flow_bg.wasm')]);
    assert.throws(() => execFileSync('wasm-validate', ['--disable-simd', path.join(pkgDir, 'wasm/simd/fourier_hand_flow_bg.wasm')], { stdio: 'ignore' }));
  }
  // npm pack lists everything (no publish)
  const [packed] = JSON.parse(execFileSync('npm', ['pack', '--dry-run', '--json'], { cwd: pkgDir, encoding: 'utf8', stdio: ['ignore', 'pipe', 'ignore'] }));
  const files = new Set(packed.files.map((f) => f.path));
  for (const f of ['index.js', 'index.d.ts', 'three.js', 'three.d.ts', 'worker.js', 'wasm/simd/fourier_hand_flow_bg.wasm', 'wasm/core/fourier_hand_flow_bg.wasm', 'models/hand_landmark_full.onnx', 'models/joint_flow.onnx', 'models/LICENSE-mediapipe-Apache-2.0.txt', 'LICENSE-MIT', 'LICENSE-APACHE', 'LICENSE-webxr-input-profiles.md']) {
    assert.ok(files.has(f), `npm pack lists ${f}`);
  }
  // ready to publish: the licence the manifest names and every bundled asset's licence text ship; three is an optional peer
  assert.equal(manifest.license, 'MIT OR Apache-2.0');
  assert.match(fs.readFileSync(path.join(pkgDir, 'LICENSE-webxr-input-profiles.md'), 'utf8'), /MIT|Permission is hereby granted/);
  assert.match(fs.readFileSync(path.join(pkgDir, 'LICENSE-APACHE'), 'utf8'), /Apache License\s+Version 2\.0/);
  assert.equal(manifest.exports['./three'].default, './three.js');
  assert.equal(manifest.peerDependenciesMeta.three.optional, true);
  for (const k of ['repository', 'homepage', 'bugs']) if (k in manifest) assert.ok(JSON.stringify(manifest[k]).includes('https://'), `${k}: ${JSON.stringify(manifest[k])}`);
  if (hasShape) assert.ok(files.has('models/shape_flow.onnx'));
  console.log(`# npm pack: ${packed.entryCount} files, ${packed.size} bytes packed, ${packed.unpackedSize} unpacked; SIMD wasm ${simd.length} B, core (non-SIMD) ${base.length} B; shape_flow.onnx ${hasShape ? 'included' : 'not built yet'}; wasm-validate ${hasValidator ? 'ran' : 'not installed'}`);
});

test('init detects SIMD in Node; the SIMD and the non-SIMD core build both fit and sample alike', () => {
  assert.equal(info.simdSupported, true, 'Node 20 has wasm SIMD');
  assert.equal(info.simd, true, 'auto picks the SIMD build');
  assert.equal(info.build, 'simd');
  assert.equal(info.tracker, true);
  assert.match(info.wasm, /wasm\/simd\/fourier_hand_flow_bg\.wasm$/);
  const g = golden.pipeline['halfcurl/full'];
  const run = (opts) =>
    child(`
      import fs from 'node:fs';
      import { init, fit, fromMediaPipe, createTracker, createStream, wasm } from ${JSON.stringify(entry)};
      const info = await init(${opts});
      const flow = await fit(JSON.parse(fs.readFileSync('www/sample/joints.json', 'utf8')));
      const t = (flow.startTime + flow.endTime) / 2;
      const refused = async (f) => { try { await f(); return null; } catch (e) { return e.message; } };
      const mp = fromMediaPipe(${JSON.stringify(tasksResult(g))}, { width: ${g.width}, height: ${g.height} });
      console.log(JSON.stringify({
        info, exports: Object.keys(wasm).length,
        joints: Array.from(flow.joints(t, 0)), mesh: Array.from(flow.positions(t, 0).slice(0, 300)), bones: Array.from(flow.boneMatrices(t, 0)),
        mp: mp.hands[0].joints,
        tracker: await refused(() => createTracker()), learned: await refused(() => fit(JSON.parse(fs.readFileSync('www/sample/joints.json', 'utf8')), { method: 'learned' })),
        stream: await refused(async () => (await createStream()).push({ time: 0, hands: [] })),
      }));
    `);
  const simd = run('{ simd: true }');
  const core = run('{ simd: false }');
  const auto = run('');
  assert.equal(simd.info.simd, true);
  assert.equal(auto.info.simd, true);
  assert.equal(core.info.simd, false);
  assert.equal(core.info.build, 'core');
  assert.equal(core.info.tracker, false);
  assert.match(core.info.wasm, /wasm\/core\/fourier_hand_flow_bg\.wasm$/);
  assert.ok(core.exports < simd.exports, 'the core build exports less');
  let worst = 0;
  for (const k of ['joints', 'mesh', 'bones']) simd[k].forEach((v, i) => (worst = Math.max(worst, Math.abs(v - core[k][i]))));
  console.log(`# SIMD vs core (non-SIMD) build: max |Δ| ${worst.toExponential(2)} over joints, 100 vertices and the bone matrices`);
  assert.ok(worst < 1e-5, `${worst}`);
  assert.deepEqual(core.mp, simd.mp, 'fromMediaPipe is the same in both (plain JS)');
  assert.equal(simd.tracker, null);
  assert.equal(simd.learned, null);
  assert.match(core.tracker, /createTracker needs the SIMD build .*init\(\{ simd: false \}\) loaded the core build/);
  assert.match(core.learned, /needs the SIMD build/);
  assert.equal(core.stream, null, 'LPF streams work in the core build');
  console.log(`# core build, createTracker: ${core.tracker}`);
});

test('init({ assetsBase }): the wasm and the models from another copy of the package layout (Node paths)', () => {
  // a copy of pkg/'s files (not its modules) elsewhere: the package's modules stay in pkg/
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'fhf-assets-'));
  try {
    fs.cpSync(path.join(pkgDir, 'wasm'), path.join(dir, 'wasm'), { recursive: true });
    fs.cpSync(path.join(pkgDir, 'models'), path.join(dir, 'models'), { recursive: true });
    const r = child(`
      import fs from 'node:fs';
      import { init, modelUrl, loadFlowModels, fit } from ${JSON.stringify(entry)};
      const info = await init({ assetsBase: ${JSON.stringify(dir)} });
      const again = await init({ assetsBase: ${JSON.stringify(pkgDir)} }).then(() => 'accepted', (e) => e.message);
      await loadFlowModels({ shape: false });
      const flow = await fit(JSON.parse(fs.readFileSync('www/sample/joints.json', 'utf8')), { method: 'learned' });
      console.log(JSON.stringify({ wasm: info.wasm, model: modelUrl('joint_flow').href, again, method: flow.method }));
    `);
    const base = pathToFileURL(dir).href;
    assert.ok(r.wasm.startsWith(`${base}/wasm/simd/`), r.wasm);
    assert.equal(r.model, `${base}/models/joint_flow.onnx`);
    assert.match(r.again, /already initialised with assetsBase/);
    assert.equal(r.method, 'learned', 'the joint flow network loaded from assetsBase');
    // a base without the files: init says which file it could not read
    const missing = child(`
      import { init } from ${JSON.stringify(entry)};
      console.log(JSON.stringify(await init({ assetsBase: ${JSON.stringify(path.join(dir, 'nothing'))} }).then(() => 'loaded', (e) => e.message)));
    `);
    assert.match(missing, /could not read .*nothing\/wasm\/simd\/fourier_hand_flow_bg\.wasm/);
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
});

test('init twice returns the same; a conflicting simd choice is an Error', async () => {
  assert.deepEqual(await init(), info);
  await assert.rejects(init({ simd: false }), /already initialised with simd true/);
});

test('template: mesh, uvs, indices and skin for both sides', () => {
  for (const side of ['left', 'right']) {
    const t = template(side);
    const V = t.vertexCount;
    assert.equal(V, 1360);
    assert.equal(t.positions.length, 3 * V);
    assert.equal(t.normals.length, 3 * V);
    assert.equal(t.uvs.length, 2 * V);
    assert.equal(t.skinIndices.length, 4 * V);
    assert.equal(t.skinWeights.length, 4 * V);
    assert.equal(t.indices.length % 3, 0);
    assert.ok(t.indices.every((i) => i < V));
    assert.ok(t.skinIndices.every((b) => b < BONE_COUNT));
    for (let v = 0; v < V; v++) {
      const s = t.skinWeights[4 * v] + t.skinWeights[4 * v + 1] + t.skinWeights[4 * v + 2] + t.skinWeights[4 * v + 3];
      assert.ok(Math.abs(s - 1) < 1e-4, `weights of vertex ${v} sum to ${s}`);
    }
  }
  assert.equal(template('left').positions[0], -template('right').positions[0], 'left mirrors right in x');
  assert.throws(() => template('middle'), /left.*right/);
});

test('createTracker finds the hand in a real photo (Node: no worker), like mediapipe', async () => {
  const photo = decodeRgba(PHOTO);
  for (const model of ['lite', 'full']) {
    const tracker = await createTracker({ model, staticMode: true, worker: true });
    trackers.push(tracker);
    assert.equal(tracker.inWorker, false, 'Node runs Ψ on the calling thread');
    const frame = await tracker.process(photo, { time: 1.5 });
    assert.equal(frame.time, 1.5);
    assert.equal(frame.width, photo.width);
    assert.equal(frame.hands.length, 1);
    const [hand] = frame.hands;
    assert.equal(hand.joints.length, JOINT_COUNT);
    assert.equal(hand.imageLandmarks.length, JOINT_COUNT);
    assert.ok(hand.score > 0.5 && hand.handednessScore >= 0.5);
    const want = golden.pipeline[`halfcurl/${model}`].hands[0];
    const err = Math.max(...hand.imageLandmarks.map((p, i) => Math.hypot(p[0] - want.image_landmarks[i][0], p[1] - want.image_landmarks[i][1])));
    assert.ok(err < 6, `${model}: ${err} px from mediapipe`);
    assert.equal(hand.handedness, want.label === 'Left' ? 'right' : 'left');
    assert.ok(hand.joints.every((j) => j[2] > 0.05 && j[2] < 3));
    console.log(`# tracker (${model}): ${hand.handedness} hand, ${err.toFixed(2)} px from mediapipe, ${frame.ms.toFixed(0)} ms, runs ${frame.runs}`);
  }
  const lite = trackers[0];
  // a plain {width, height, data} with a Uint8ClampedArray works; a wrong size is a clear Error
  const clamped = { ...photo, data: new Uint8ClampedArray(photo.data.buffer, photo.data.byteOffset, photo.data.length) };
  assert.equal((await lite.process(clamped)).hands.length, 1);
  await assert.rejects(lite.process({ width: 10, height: 10, data: new Uint8Array(7) }), /RGBA needs 400 bytes, got 7/);
  await assert.rejects(lite.process(document()), /in Node pass ImageData-like/);
  await assert.rejects(createTracker({ model: 'huge' }), /model must be "lite" or "full"/);
  await assert.rejects(createTracker({ redetectEvery: 0 }), /redetectEvery must be an integer in 1\.\.30/);
  // tracking a video (the photo over and over), one hand of maxHands 2: the palm model looks for
  // the second hand on every redetectEvery-th frame (the default 4), on every frame with 1
  const palmRuns = async (opts) => {
    const t = await createTracker({ model: 'lite', ...opts });
    trackers.push(t);
    const runs = [];
    for (let i = 0; i < 6; i++) {
      const f = await t.process(photo);
      assert.equal(f.hands.length, 1);
      runs.push(f.runs[0]);
    }
    return runs;
  };
  assert.deepEqual(await palmRuns({}), [1, 0, 0, 0, 1, 0]); // (then every 8th, up to redetectMax 16)
  assert.deepEqual(await palmRuns({ redetectEvery: 1 }), [1, 1, 1, 1, 1, 1]);
  // redetectMax: each look that found no second hand doubles the wait, up to redetectMax frames (1 by
  // default with redetectEvery 1: MediaPipe's every frame)
  assert.deepEqual(await palmRuns({ redetectEvery: 1, redetectMax: 4 }), [1, 1, 0, 1, 0, 0]);
  await assert.rejects(createTracker({ redetectMax: 0 }), /redetectMax must be an integer in 1\.\.120, got 0/);
  await assert.rejects(createTracker({ models: { palm: new Uint8Array(100), landmark: new Uint8Array(100) } }), /model/i);
});

test('createTracker({ workers: 2 }): frames alternate, answers keep their order, a hand one tracker found is tracked by the other without the palm model', async () => {
  const photo = decodeRgba(PHOTO);
  const pool = await createTracker({ model: 'lite', workers: 2 });
  trackers.push(pool);
  assert.equal(pool.workers, 2);
  assert.equal(pool.options.workers, 2);
  assert.equal(pool.inWorker, false, 'Node: the two trackers take turns on this thread');
  // one at a time: frame 0 goes to the first tracker (palm model: nothing tracked yet); frame 1 to
  // the second, which has never seen the hand — told the first's hand, it finds it without the palm model
  const runs = [];
  for (let i = 0; i < 6; i++) {
    const f = await pool.process(photo, { time: i / 30 });
    assert.equal(f.hands.length, 1, `frame ${i}: the hand`);
    runs.push(f.runs[0]);
  }
  // redetectEvery 4 counts each tracker's own frames: their 4th frames would be the pool's 7th and 8th
  assert.deepEqual(runs, [1, 0, 0, 0, 0, 0], 'palm runs per frame: only the first');
  // four at once: answered in the order given (each tracker's queue, then the pool's order)
  const times = [1, 1.1, 1.2, 1.3];
  const all = await Promise.all(times.map((time) => pool.process(photo, { time })));
  assert.deepEqual(all.map((f) => f.time), times);
  assert.ok(all.every((f) => f.hands.length === 1));
  // latest: two trackers, so two frames run and one waits; the ones a newer frame replaced are null
  const latest = await Promise.all([0, 1, 2, 3, 4].map((i) => pool.process(photo, { time: 2 + i / 30, latest: true })));
  assert.deepEqual(latest.map((f) => f && f.time), [2, 2 + 1 / 30, null, null, 2 + 4 / 30]);
  assert.equal(pool.dropped, 2);
  assert.equal(pool.pending, 0);
  // reset forgets the hand in both: the next frame runs the palm model again
  await pool.reset();
  assert.equal((await pool.process(photo, { time: 3 })).runs[0], 1);
  await assert.rejects(pool.process({ width: 10, height: 10, data: new Uint8Array(7) }), /RGBA needs 400 bytes, got 7/);
  assert.equal((await pool.process(photo, { time: 3.1 })).hands.length, 1, 'a bad frame leaves the pool usable');
  await assert.rejects(createTracker({ workers: 0 }), /workers must be an integer in 1\.\.8/);
  await assert.rejects(createTracker({ workers: 1.5 }), /workers must be an integer in 1\.\.8/);
  const one = await createTracker({ model: 'lite', workers: 1 });
  trackers.push(one);
  assert.equal(one.workers, 1);
  pool.close();
  await assert.rejects(pool.process(photo), /used after close/);
});

test('createTracker: the camera (hfov or intrinsics) places the joints, and tracker.intrinsics says how', async () => {
  const photo = decodeRgba(PHOTO);
  const { width: w, height: h } = photo;
  const joints = async (opts) => {
    const t = await createTracker({ model: 'lite', staticMode: true, ...opts });
    trackers.push(t);
    const [hand] = (await t.process(photo)).hands;
    return { t, hand };
  };
  const base = await joints({});
  const wide = await joints({ hfov: 90 });
  const f60 = w / 2 / Math.tan(Math.PI / 6);
  const k0 = base.t.intrinsics(w, h);
  assert.deepEqual(Object.keys(k0), ['fx', 'fy', 'cx', 'cy']);
  assert.ok(Math.abs(k0.fx - f60) < 1e-3 && k0.fy === k0.fx && k0.cx === w / 2 && k0.cy === h / 2, `the default: 60°, centred (${JSON.stringify(k0)})`);
  // intrinsics given for frames twice the size: the same camera as the default, so the same joints
  const k2 = { fx: 2 * f60, fy: 2 * f60, cx: w, cy: h, width: 2 * w, height: 2 * h };
  const same = await joints({ intrinsics: k2 });
  const kk = same.t.intrinsics(w, h);
  assert.ok(Math.abs(kk.fx - f60) < 1e-3 && Math.abs(kk.cx - w / 2) < 1e-3, `intrinsics scaled to the frame: ${JSON.stringify(kk)}`);
  assert.ok(same.hand.joints.every((j, i) => Math.hypot(...j.map((v, d) => v - base.hand.joints[i][d])) < 1e-5), 'the same camera, the same joints');
  // a wider field of view: a shorter focal length, so the hand (of the same metric size) is nearer:
  // its centre's depth ∝ f (tan 30° / tan 45°), the joints' depths about it kept from the world landmarks
  const meanZ = (hand) => hand.joints.reduce((a, j) => a + j[2], 0) / hand.joints.length;
  const ratio = meanZ(wide.hand) / meanZ(base.hand);
  console.log(`# camera: mean joint depth ${meanZ(base.hand).toFixed(3)} m at 60°, ${meanZ(wide.hand).toFixed(3)} m at 90° (ratio ${ratio.toFixed(3)}, focal ratio ${(1 / Math.sqrt(3)).toFixed(3)})`);
  assert.ok(Math.abs(ratio - 1 / Math.sqrt(3)) < 0.03, `depth at 90° / at 60°: ${ratio.toFixed(4)} (tan 30° = ${(1 / Math.sqrt(3)).toFixed(4)})`);
  // and the joints reproject onto the landmarks through the tracker's own intrinsics
  for (const { t, hand } of [base, wide, same]) {
    const k = t.intrinsics(w, h);
    const err = Math.max(...hand.joints.map(([x, y, z], i) => Math.hypot(k.fx * x / z + k.cx - hand.imageLandmarks[i][0], k.fy * y / z + k.cy - hand.imageLandmarks[i][1])));
    assert.ok(err < 0.05, `joints project onto the landmarks within ${err} px`);
  }
  await assert.rejects(createTracker({ hfov: 200 }), /createTracker: .*field of view must be in \(1, 179\)/);
  await assert.rejects(createTracker({ hfov: 60, intrinsics: k2 }), /hfov or intrinsics, not both/);
  await assert.rejects(createTracker({ intrinsics: { fx: 1, fy: 1 } }), /intrinsics must be \{fx, fy, cx, cy, width, height\}/);
  await assert.rejects(createTracker({ intrinsics: { ...k2, fx: -5 } }), /focal lengths must be positive/);
  await assert.rejects(createTracker({ intrinsics: { ...k2, width: 10.5 } }), /whole pixels/);
  assert.throws(() => base.t.intrinsics(0, 10), /positive whole pixels/);
});

/** Something that is not an image in Node (a stand-in for an HTMLVideoElement). */
function document() {
  return { videoWidth: 640, videoHeight: 480 };
}

/** mediapipe's output for a photo as @mediapipe/tasks-vision's HandLandmarkerResult. */
function tasksResult(g) {
  const { width, height } = g;
  return {
    landmarks: g.hands.map((h) => h.image_landmarks.map(([x, y, z]) => ({ x: x / width, y: y / height, z: z / width, visibility: 0 }))),
    worldLandmarks: g.hands.map((h) => h.world.map(([x, y, z]) => ({ x, y, z, visibility: 0 }))),
    handedness: g.hands.map((h, i) => [{ score: h.label_score, index: i, categoryName: h.label, displayName: h.label }]),
    handednesses: g.hands.map((h, i) => [{ score: h.label_score, index: i, categoryName: h.label, displayName: h.label }]),
  };
}

test('fromMediaPipe: tasks-vision results become camera-frame joints like our tracker makes', async () => {
  const g = golden.pipeline['halfcurl/full'];
  const { width, height } = g;
  const frame = fromMediaPipe(tasksResult(g), { width, height, time: 2 });
  assert.equal(frame.time, 2);
  assert.equal(frame.hands.length, 1);
  const [hand] = frame.hands;
  assert.equal(hand.handedness, g.hands[0].label === 'Left' ? 'right' : 'left', 'MediaPipe labels assume a mirrored view: swapped');
  assert.equal(fromMediaPipe(tasksResult(g), { width, height, mirrored: true }).hands[0].handedness, g.hands[0].label.toLowerCase());
  assert.ok(Math.abs(hand.score - g.hands[0].label_score) < 1e-6);
  // the joints reproject onto mediapipe's image landmarks through the 60° pinhole
  const f = width / 2 / Math.tan(Math.PI / 6);
  let reproj = 0;
  hand.joints.forEach((j, i) => {
    const u = [f * (j[0] / j[2]) + width / 2, f * (j[1] / j[2]) + height / 2];
    reproj = Math.max(reproj, Math.hypot(u[0] - g.hands[0].image_landmarks[i][0], u[1] - g.hands[0].image_landmarks[i][1]));
  });
  assert.ok(reproj < 0.05, `reprojection ${reproj} px`);
  // the same as our tracker's joints on the same photo (its landmarks are within ~2 px of mediapipe's)
  const ours = (await trackersOr(() => createTracker({ model: 'full', staticMode: true }))).processSync(decodeRgba(PHOTO)).hands[0];
  const d = hand.joints.map((j, i) => dist(j, ours.joints[i]));
  const mean = d.reduce((a, b) => a + b, 0) / d.length;
  console.log(`# fromMediaPipe vs the package's tracker on halfcurl.jpg: mean ${(mean * 1000).toFixed(1)} mm, max ${(Math.max(...d) * 1000).toFixed(1)} mm; reprojection ${reproj.toExponential(1)} px`);
  assert.ok(mean < 0.01, `mean joint distance ${mean} m`);
  // legacy @mediapipe/hands results give the same
  const legacy = {
    multiHandLandmarks: tasksResult(g).landmarks,
    multiHandWorldLandmarks: tasksResult(g).worldLandmarks,
    multiHandedness: g.hands.map((h, i) => ({ index: i, score: h.label_score, label: h.label })),
  };
  assert.deepEqual(fromMediaPipe(legacy, { width, height }).hands[0].joints, hand.joints);
  // no hands
  assert.deepEqual(fromMediaPipe({ landmarks: [], worldLandmarks: [], handedness: [] }, { width, height }), { hands: [] });
  // frames from fromMediaPipe fit directly
  const frames = Array.from({ length: 10 }, (_, i) => fromMediaPipe(tasksResult(g), { width, height, time: 5 + i / 30 }));
  const still = await fit(frames);
  try {
    assert.equal(still.trackCount, 1);
    assert.ok(Math.abs(still.startTime - 5) < 1e-9, `startTime ${still.startTime}`);
    assert.ok(dist(at(still.joints(5.1, hand.handedness), 0), hand.joints[0]) < 1e-3);
  } finally {
    still.free();
  }
});

async function trackersOr(make) {
  const t = trackers.find((x) => x.options.model === 'full' && x.options.staticMode) ?? (await make());
  if (!trackers.includes(t)) trackers.push(t);
  return t;
}

test('fromMediaPipe refuses malformed results with clear Errors', () => {
  const g = golden.pipeline['halfcurl/full'];
  const size = { width: g.width, height: g.height };
  const good = () => tasksResult(g);
  const cases = [
    ['no results', null, size, /results must be a HandLandmarkerResult/],
    ['a string', 'hands', size, /results must be a HandLandmarkerResult/],
    ['no image size', good(), {}, /pass the image size/],
    ['a zero width', good(), { width: 0, height: 10 }, /pass the image size/],
    ['no landmarks', { ...good(), landmarks: undefined }, size, /results\.landmarks must be an array/],
    ['no worldLandmarks', { ...good(), worldLandmarks: null }, size, /results\.worldLandmarks must be an array/],
    ['no handedness', { landmarks: good().landmarks, worldLandmarks: good().worldLandmarks }, size, /results\.handedness must be an array/],
    ['counts that differ', { ...good(), worldLandmarks: [] }, size, /one entry per hand \(got 1, 0, 1\)/],
    ['20 landmarks', { ...good(), landmarks: [good().landmarks[0].slice(1)] }, size, /landmarks\[0\] must be 21 landmarks.*got 20/],
    ['a NaN coordinate', (() => { const r = good(); r.worldLandmarks[0][7].y = NaN; return r; })(), size, /worldLandmarks\[0\]\[7\] must be \{x, y, z\} of finite numbers/],
    ['a missing landmark', (() => { const r = good(); r.landmarks[0][3] = null; return r; })(), size, /landmarks\[0\]\[3\]/],
    ['an unknown label', (() => { const r = good(); r.handedness[0][0].categoryName = 'Middle'; delete r.handedness[0][0].displayName; return r; })(), size, /category "Left" or "Right", got "Middle"/],
    ['an empty category list', (() => { const r = good(); r.handedness[0] = []; return r; })(), size, /category "Left" or "Right", got undefined/],
    ['a score above 1', (() => { const r = good(); r.handedness[0][0].score = 3; return r; })(), size, /score must be in \[0, 1\]/],
  ];
  for (const [what, results, opts, pattern] of cases) {
    let thrown;
    try {
      fromMediaPipe(results, opts);
    } catch (e) {
      thrown = e;
    }
    assert.ok(thrown instanceof TypeError, `${what}: threw ${thrown}`);
    assert.match(thrown.message, pattern, what);
    console.log(`# ${what}: ${thrown.message}`);
  }
});

/** CPU linear blend skinning of the template with a bone palette (column-major 4×4 each). */
function skin(tmpl, bones) {
  const V = tmpl.vertexCount;
  const out = new Float64Array(3 * V);
  for (let v = 0; v < V; v++) {
    const [x, y, z] = at(tmpl.positions, v);
    for (let k = 0; k < 4; k++) {
      const w = tmpl.skinWeights[4 * v + k];
      if (!w) continue;
      const m = bones.subarray(16 * tmpl.skinIndices[4 * v + k], 16 * tmpl.skinIndices[4 * v + k] + 16);
      out[3 * v] += w * (m[0] * x + m[4] * y + m[8] * z + m[12]);
      out[3 * v + 1] += w * (m[1] * x + m[5] * y + m[9] * z + m[13]);
      out[3 * v + 2] += w * (m[2] * x + m[6] * y + m[10] * z + m[14]);
    }
  }
  return out;
}

test('fit + sample: joints, mesh, normals; boneMatrices skin the template into meshPositions', () => {
  assert.equal(flow.method, 'lpf');
  assert.equal(flow.trackCount, 2);
  assert.deepEqual(flow.tracks.map((t) => t.handedness).sort(), ['left', 'right']);
  let worst = 0;
  let cases = 0;
  const ts = Array.from({ length: 9 }, (_, i) => flow.startTime + ((flow.endTime - flow.startTime) * (i + 0.37)) / 9);
  for (const t of ts) {
    for (const side of ['left', 'right']) {
      const p = flow.positions(t, side);
      if (!p) continue;
      const tmpl = template(side);
      const m = flow.mesh(t, side);
      assert.deepEqual(m.positions, p, 'mesh() positions = positions()');
      assert.deepEqual(m.normals, flow.normals(t, side), 'mesh() normals = normals()');
      for (let v = 0; v < tmpl.vertexCount; v++) {
        const n = at(m.normals, v);
        assert.ok(Math.abs(Math.hypot(...n) - 1) < 1e-4, 'unit normals');
      }
      const bones = flow.boneMatrices(t, side);
      assert.ok(bones instanceof Float32Array);
      assert.equal(bones.length, 16 * BONE_COUNT);
      for (let b = 0; b < BONE_COUNT; b++) assert.deepEqual([bones[16 * b + 3], bones[16 * b + 7], bones[16 * b + 11], bones[16 * b + 15]], [0, 0, 0, 1], 'affine, column-major');
      const cpu = skin(tmpl, bones);
      for (let i = 0; i < p.length; i++) worst = Math.max(worst, Math.abs(cpu[i] - p[i]));
      // the wrist joint is where bone 0 (wrist → thumb CMC) starts
      const j = flow.joints(t, side);
      assert.equal(j.length, 3 * JOINT_COUNT);
      cases++;
    }
  }
  console.log(`# boneMatrices → CPU LBS vs positions(): max |Δ| ${worst.toExponential(2)} m over ${cases} hands`);
  assert.ok(cases >= 12, `${cases} hands compared`);
  assert.ok(worst < 1e-5, `${worst} m`);
  // absent: null everywhere
  const far = flow.endTime + 10;
  for (const name of ['joints', 'positions', 'normals', 'mesh', 'boneMatrices']) assert.equal(flow[name](far, 0), null, name);
  assert.equal(flow.joints(flow.startTime, 7), null, 'no track 7');
  assert.deepEqual(flow.sample(far), []);
  assert.throws(() => flow.joints(NaN, 0), /finite/);
  assert.throws(() => flow.handedness(5), /no track 5/);
});

test('fit places timed frames on their clock; toJSON / fromJSON keep it', async () => {
  const t0 = 1000.25;
  const frames = sample.frames.map((f, i) => ({ time: t0 + i / sample.fps, hands: f.hands }));
  const timed = await fit(frames);
  try {
    assert.ok(Math.abs(timed.startTime - (flow.startTime + t0)) < 1e-6);
    const t = t0 + 2.5;
    assert.deepEqual(timed.joints(t, 'right'), flow.joints(2.5, 'right'));
    const back = HandFlow.fromJSON(JSON.stringify(timed));
    try {
      assert.equal(back.timeOffset, timed.timeOffset);
      assert.ok(Math.abs(timed.timeOffset - t0) < 1e-9, `slot 0 at ${timed.timeOffset}, the first frame at ${t0}`);
      assert.deepEqual(back.joints(t, 'right'), timed.joints(t, 'right'));
    } finally {
      back.free();
    }
    // irregular frame times (Ψ's spacing jitters): the grid is anchored at the newest frame, which
    // keeps its own time (a stream's lead is measured from it); the others round to a slot
    const jitter = frames.slice(0, 30).map((f, i) => ({ ...f, time: t0 + 0.22 * i + (i % 3 === 1 ? 0.07 : 0) + (i === 29 ? 0.1 : 0) }));
    const irregular = await fit(jitter, { method: 'raw' });
    try {
      const last = jitter.at(-1).time;
      assert.ok(Math.abs(irregular.endTime - last) < 1e-9, `the newest frame at ${last}, the flow's end at ${irregular.endTime}`);
      // raw: the newest frame's own joints at its own time
      const want = jitter.at(-1).hands.find((h) => h.handedness === 'right').joints.flat();
      const got = irregular.joints(last, 'right');
      assert.ok(Math.max(...want.map((v, i) => Math.abs(v - got[i]))) < 1e-6, 'the newest frame is drawn at its capture time');
    } finally {
      irregular.free();
    }
    // a dropped frame leaves an empty slot (bridged), not a shifted clock
    const dropped = await fit(frames.filter((_, i) => i !== 40));
    assert.ok(Math.max(...Array.from(dropped.joints(t0 + 3, 'right'), (v, i) => Math.abs(v - timed.joints(t0 + 3, 'right')[i]))) < 5e-3);
    dropped.free();
  } finally {
    timed.free();
  }
  const freed = await fit(sample);
  freed.free();
  assert.throws(() => freed.joints(1, 0), /after free/);
});

test('fit learned (joint flow network) and full (shape flow network)', async () => {
  const t1 = performance.now();
  const learned = await fit(sample, { method: 'learned' });
  const ms = performance.now() - t1;
  try {
    assert.equal(learned.method, 'learned');
    assert.equal(learned.hasShapeFlow, false);
    const t = (learned.startTime + learned.endTime) / 2;
    const d = dist(at(learned.joints(t, 'right'), 9), at(flow.joints(t, 'right'), 9));
    assert.ok(d < 0.05, `learned vs LPF middle MCP ${d} m`);
    console.log(`# fit learned: ${ms.toFixed(0)} ms for ${sample.frames.length} frames × 2 hands (models loaded on first use)`);
  } finally {
    learned.free();
  }
  if (hasShape) {
    const full = await fit(sample, { method: 'full' });
    try {
      assert.equal(full.method, 'full');
      assert.equal(full.hasShapeFlow, true);
      const t = (full.startTime + full.endTime) / 2;
      const bones = full.boneMatrices(t, 'right');
      const p = full.positions(t, 'right');
      const cpu = skin(template('right'), bones);
      let moved = 0;
      for (let i = 0; i < p.length; i++) moved = Math.max(moved, Math.abs(cpu[i] - p[i]));
      console.log(`# fit full: shape flow moves vertices by up to ${(moved * 1000).toFixed(2)} mm beyond the skinning`);
      assert.ok(moved > 0, 'positions carry the shape flow, bone matrices do not');
    } finally {
      full.free();
    }
  } else {
    await assert.rejects(fit(sample, { method: 'full' }), /method "full" needs the shape flow network/);
  }
});

test('fit refuses bad frames with clear Errors', async () => {
  const hand = sample.frames[0].hands[0];
  const cases = [
    ['no frames array', 42, {}, /frames must be an array/],
    ['an unknown method', sample, { method: 'magic' }, /method must be "raw", "lpf", "learned" or "full"/],
    ['frames without times or fps', [{ hands: [hand] }, { hands: [hand] }], {}, /need \{ fps \}/],
    ['some times missing', [{ time: 0, hands: [hand] }, { hands: [hand] }], {}, /every frame a finite time/],
    ['decreasing times', [{ time: 1, hands: [hand] }, { time: 0.5, hands: [hand] }], {}, /must not decrease/],
    ['20 joints', [{ time: 0, hands: [{ ...hand, joints: hand.joints.slice(1) }] }, { time: 0.1, hands: [hand] }], {}, /frame 0, hand 0: joints must be 21/],
    ['a bad side', { fps: 30, frames: [{ hands: [{ ...hand, handedness: 'both' }] }] }, {}, /handedness must be "left" or "right"/],
    ['a bad score', { fps: 30, frames: [{ hands: [{ ...hand, score: 2 }] }] }, {}, /score must be in \[0, 1\]/],
    ['one frame', { fps: 30, frames: [{ hands: [hand] }] }, {}, /frame/i],
    ['harmonics with learned', sample, { method: 'learned', harmonics: 4 }, /method "learned" takes stride "auto" or 3 and no harmonics/],
    ['stride 6 with full', sample, { method: 'full', stride: 6 }, /method "full" takes stride "auto" or 3/],
    // a grid the size of the times' span: frames 0.1 ms apart (fps 10⁴), then one 200 s later, would be 2,000,001 slots
    ['a huge grid', [0, 1e-4, 2e-4, 200].map((time) => ({ time, hands: [hand] })), { fps: 1e4 }, /2000001 grid slots, more than 1000000/],
    ['fps from µs-apart times', [0, 1e-5, 2e-5, 20].map((time) => ({ time, hands: [hand] })), {}, /fps must be 0\.001 to 10000 .*from the frame times/],
    ['fps out of range', { fps: 1e5, frames: [{ hands: [hand] }, { hands: [hand] }] }, {}, /fps must be 0\.001 to 10000/],
    ['fps too low', [{ time: 0, hands: [hand] }, { time: 5000, hands: [hand] }], {}, /fps must be 0\.001 to 10000 .*from the frame times/],
  ];
  for (const [what, frames, opts, pattern] of cases) {
    await assert.rejects(fit(frames, opts), (e) => e instanceof Error && pattern.test(e.message), what);
  }
  // frames closer than 1 / fps share a slot: per side the higher-scored hand is kept, and the flow says how many merged
  const base = sample.frames.slice(0, 30).map((f, i) => ({ time: i / 30, hands: f.hands }));
  const right = (f) => f.hands.find((h) => h.handedness === 'right');
  const off = { ...right(base[10]), score: 0.2, joints: right(base[10]).joints.map(([x, y, z]) => [x + 0.5, y, z]) };
  const dup = [...base.slice(0, 11), { time: 10 / 30 + 0.001, hands: [off] }, ...base.slice(11)];
  const clean = await fit(base, { fps: 30 });
  const merged = await fit(dup, { fps: 30 });
  assert.equal(clean.mergedFrames, 0);
  assert.equal(merged.mergedFrames, 1, 'one frame merged into an occupied slot');
  const near = (a, b) => a.every((v, i) => Math.abs(v - b[i]) < 1e-5);
  assert.ok(near(merged.joints(10 / 30, 'right'), clean.joints(10 / 30, 'right')), 'the lower-scored duplicate did not replace the hand');
  const better = [...base.slice(0, 11), { time: 10 / 30 + 0.001, hands: [{ ...off, score: 1 }] }, ...base.slice(11)];
  const replaced = await fit(better, { fps: 30 });
  assert.ok(!near(replaced.joints(10 / 30, 'right'), clean.joints(10 / 30, 'right')), 'a higher-scored duplicate replaces it');
  for (const x of [clean, merged, replaced]) x.free();
  // Float32Array(63) joints are accepted
  const flat = { fps: 30, frames: sample.frames.slice(0, 30).map((f) => ({ hands: f.hands.map((h) => ({ ...h, joints: Float32Array.from(h.joints.flat()) })) })) };
  const f = await fit(flat);
  assert.equal(f.trackCount, 2);
  f.free();
});

test('fit\'s stride: "auto" by default (LPF: chosen per input among 2–6; learned: at most that), a number when given, checked', async () => {
  const auto = await fit(sample);
  const chosen = auto.toJSON().stride;
  assert.ok(Number.isInteger(chosen) && chosen >= 2 && chosen <= 6, `the auto fit chose stride ${chosen}`);
  const same = await fit(sample, { stride: chosen });
  const three = await fit(sample, { stride: 3 });
  const named = fitSync(sample, { stride: 'auto' });
  try {
    assert.equal(three.toJSON().stride, 3);
    assert.deepEqual(named.toJSON(), auto.toJSON(), 'stride "auto" is the default');
    assert.deepEqual(same.toJSON(), auto.toJSON(), 'the auto fit is the fit at the stride it chose');
  } finally {
    for (const f of [auto, same, three, named]) f.free();
  }
  for (const bad of [0, 2.5, -1, 'long', null]) {
    await assert.rejects(fit(sample, { stride: bad }), /stride must be a whole number of frames ≥ 1 or "auto"/, `stride ${bad}`);
  }
  // a learned fit: "auto" by default too (the stride nearest the network's 0.1 s sample spacing, at most LPF's
  // choice: at the sample's 30 fps that is 3 or LPF's shorter one), 3 when given
  const learnedAuto = await fit(sample, { method: 'learned' });
  const learnedThree = await fit(sample, { method: 'learned', stride: 3 });
  try {
    assert.equal(learnedAuto.toJSON().stride, Math.min(chosen, 3), `learned auto against LPF's choice ${chosen}`);
    assert.equal(learnedThree.toJSON().stride, 3);
  } finally {
    learnedAuto.free();
    learnedThree.free();
  }
  await assert.rejects(createStream({ stride: 'sometimes' }), /createStream: stride must be/);
  await assert.rejects(createStream({ method: 'raw', stride: 'auto' }), /createStream: stride is for the methods "lpf", "learned" and "full"/);
  await assert.rejects(createStream({ method: 'learned', stride: 4 }), /createStream: method "learned" takes stride "auto" or 3/);
  // an LPF stream chooses its stride on every refit by default (the forward score: window_choice::forward_stride)
  const stream = await createStream({ stride: 'auto' });
  const plain = await createStream();
  const fixed = await createStream({ stride: 3 });
  try {
    const strides = new Set();
    sample.frames.slice(0, 90).forEach((f, i) => {
      for (const s of [stream, plain, fixed]) s.push({ time: i / 30, hands: f.hands });
      if (i === 0) return assert.ok(!stream.flow && !plain.flow, 'one frame: no flow yet');
      assert.deepEqual(plain.flow.toJSON(), stream.flow.toJSON(), `the default is "auto" (frame ${i})`);
      strides.add(stream.flow.toJSON().stride);
      assert.equal(fixed.flow.toJSON().stride, 3);
    });
    assert.ok([...strides].every((s) => [2, 3, 4, 5, 6].includes(s)), `the stream refits with a chosen stride: ${[...strides]}`);
  } finally {
    for (const s of [stream, plain, fixed]) s.free();
  }
});

test('a learned stream: translation from the LPF stream\'s own stride choice, articulation from the network', async () => {
  const lpf = await createStream();
  const learned = await createStream({ method: 'learned' });
  const three = await createStream({ method: 'learned', stride: 3 });
  const centroid = (j) => [0, 1, 2].map((d) => j.filter((_, i) => i % 3 === d).reduce((a, b) => a + b, 0) / 21);
  try {
    let [worst, moved, refined] = [0, 0, 0];
    sample.frames.slice(0, 90).forEach((f, i) => {
      for (const s of [lpf, learned, three]) s.push({ time: i / 30, hands: f.hands });
      if (i < 55) return; // 49 frames make the first window the network refines
      const t = lpf.lastFrameTime;
      const [a, b, c] = [lpf, learned, three].map((s) => s.joints(t));
      worst = Math.max(worst, dist(centroid(b), centroid(a)));
      moved = Math.max(moved, dist(centroid(c), centroid(a)));
      // the root-relative pose is the network's, not LPF's
      refined = Math.max(refined, dist(at(b, 8).map((x, d) => x - b[d]), at(a, 8).map((x, d) => x - a[d])));
    });
    console.log(`# learned stream: centroid ${(worst * 1000).toFixed(3)} mm from LPF's (stride 3: ${(moved * 1000).toFixed(3)} mm), articulation ${(refined * 1000).toFixed(1)} mm`);
    // (refitted in each 48-frame window the network refines, so near, not equal, at the newest frame)
    assert.ok(worst < 1e-3 && worst < 0.5 * moved, `the learned stream's centroid is ${worst} m from the LPF stream's (${moved} m at stride 3, whose translation is fit()'s choice)`);
    assert.ok(refined > 1e-3, `the network changed the articulation (${refined} m at the index tip)`);
    // refit() with no new frame scores nothing twice: the same flow
    const before = learned.flow.toJSON();
    learned.refit();
    assert.deepEqual(learned.flow.toJSON(), before);
  } finally {
    for (const s of [lpf, learned, three]) s.free();
  }
});

test('fit method "raw": the per-frame joints themselves, at each frame\'s time, on the fit\'s hands', async () => {
  const raw = await fit(sample, { method: 'raw' });
  try {
    assert.equal(raw.method, 'raw');
    assert.equal(raw.trackCount, flow.trackCount);
    for (let track = 0; track < raw.trackCount; track++) {
      const side = raw.handedness(track);
      let checked = 0;
      sample.frames.forEach((f, i) => {
        const h = f.hands.find((x) => x.handedness.toLowerCase() === side);
        if (!h) return;
        const got = raw.joints(i / sample.fps, track);
        for (let j = 0; j < 21; j++) assert.ok(dist(at(got, j), h.joints[j]) < 1e-5, `frame ${i}, joint ${j}`);
        checked++;
      });
      assert.ok(checked > 10, `${checked} frames of track ${track}`);
    }
    await assert.rejects(fit(sample, { method: 'raw', stride: 2 }), /stride and harmonics are for the methods "lpf", "learned" and "full"/);
  } finally {
    raw.free();
  }
});
