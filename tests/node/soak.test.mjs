// Soak: FHF_SOAK_FRAMES frames (default 10,000; CI runs fewer, see .ci/run) stream through one wasm
// HandTracker (lite models, tracking mode) in Node, the demo webcam path: real photos (decoded once
// by ffmpeg) cycled with empty and noise frames so both the detection path (palm + landmark) and the
// tracking path (landmark only) run and hands are found, lost and found again; every 10th frame the
// last 30 frames of joints are refitted (HandFlow.fitJoints), sampled, meshed and freed. After a
// warm-up the wasm memory (memory.buffer.byteLength) must not grow by more than WASM_SLACK and the JS
// heap (after a forced GC) by more than HEAP_SLACK; the numbers are printed.
// Two more loops through the npm package (pkg/, its own wasm instance), with the same bounds:
//   - a live HandStream with the learned method: FHF_SOAK_PUSHES frames (default FHF_SOAK_FRAMES / 40,
//     at least 100: once the 2 s window is full every push refits it with the joint flow network)
//     of the bundled sample's two hands, a hand leaving and coming back, each push sampled as a page
//     draws (sample, positions, boneMatrices at the display time); warm-up: the window filling up
//     and a quarter of the rest;
//   - a renderer's per-frame sampling of one fitted flow (the full method where the shape flow
//     network ships, else learned): FHF_SOAK_FRAMES animation frames of boneMatrices,
//     bindDisplacements, mesh, positions, joints and sample over its whole span.
// Needs www/pkg (scripts/build-wasm.sh), pkg/ (scripts/build-package.sh), models/psi/*_lite.onnx,
// www/sample/joints.json and ffmpeg.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import v8 from 'node:v8';
import vm from 'node:vm';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { decodeRgba } from './photo.mjs';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const pkg = path.join(repo, 'www/pkg');
const { initSync, HandTracker, HandFlow } = await import(path.join(pkg, 'wasm/simd/fourier_hand_flow.js'));

const FRAMES = Number(process.env.FHF_SOAK_FRAMES ?? 10_000);
const PUSHES = Number(process.env.FHF_SOAK_PUSHES ?? Math.max(100, Math.round(FRAMES / 40)));
const WARMUP = Math.min(500, Math.floor(FRAMES / 5)); // every path has run many times by then
const WASM_SLACK = 1 << 20; // bytes of wasm memory growth allowed after warm-up (16 pages)
const HEAP_SLACK = 8 << 20; // bytes of JS heap growth allowed after warm-up
const REFIT_EVERY = 10;
const REFIT_FRAMES = 30;

v8.setFlagsFromString('--expose-gc');
const gc = vm.runInNewContext('gc');
const MiB = (b) => `${(b / 2 ** 20).toFixed(2)} MiB`;

test(`soak: ${FRAMES} frames through HandTracker keep wasm and JS memory flat`, { timeout: 3_600_000 }, () => {
  assert.ok(Number.isInteger(FRAMES) && FRAMES >= 50, `FHF_SOAK_FRAMES=${process.env.FHF_SOAK_FRAMES} (at least 50)`);
  const { memory } = initSync({ module: fs.readFileSync(path.join(pkg, 'wasm/simd/fourier_hand_flow_bg.wasm')) });
  const photos = ['halfcurl', 'fullcurl', 'nocurl', 'handSrc'].map((n) => decodeRgba(path.join(repo, `tests/data/photos/${n}.jpg`)));
  const { width: W, height: H } = photos[0];
  const empty = { width: W, height: H, rgba: new Uint8Array(W * H * 4).fill(128) };
  let seed = 12345;
  const rand = () => ((seed = (seed * 1103515245 + 12345) >>> 0) >>> 24);
  const noise = { width: 320, height: 240, rgba: Uint8Array.from({ length: 320 * 240 * 4 }, rand) };
  // 12-frame cycle: a photo held for a few frames (detection, then tracking), cuts to another
  // photo while tracking, the hand leaving (a uniform or noise frame loses the tracked hand; the
  // next one runs the palm model and finds nothing)
  const [a, b, c, d] = photos;
  const cycle = [a, a, a, empty, noise, b, b, noise, c, d, d, empty];

  const model = (n) => fs.readFileSync(path.join(repo, 'models/psi', `${n}.onnx`));
  const tracker = new HandTracker(model('palm_detection_lite'), model('hand_landmark_lite'), false, false, 1);
  const recent = [];
  let palmRuns = 0;
  let landmarkRuns = 0;
  let withHands = 0;
  let fits = 0;
  const snap = () => {
    gc();
    return { wasm: memory.buffer.byteLength, heap: process.memoryUsage().heapUsed, rss: process.memoryUsage().rss };
  };
  const start = snap();
  let warm;
  let peakWasm = 0;
  const t0 = performance.now();
  let tWarm;
  try {
    for (let i = 0; i < FRAMES; i++) {
      if (i === WARMUP) {
        warm = snap();
        tWarm = performance.now();
      }
      const f = cycle[i % cycle.length];
      const { hands } = JSON.parse(tracker.processRgba(f.width, f.height, f.rgba));
      const [palm, landmark] = tracker.lastRuns();
      palmRuns += palm;
      landmarkRuns += landmark;
      if (hands.length) withHands++;
      recent.push({ hands: hands.map(({ handedness, score, joints }) => ({ handedness, score, joints })) });
      if (recent.length > REFIT_FRAMES) recent.shift();
      if (i % REFIT_EVERY === REFIT_EVERY - 1) {
        let flow;
        try {
          flow = HandFlow.fitJoints(JSON.stringify({ fps: 30, frames: recent }));
        } catch (e) {
          assert.match(e.message, /too few frames/, 'only "too few frames" when the hand was mostly away');
        }
        if (flow) {
          fits++;
          const t = flow.endTime;
          assert.ok(JSON.parse(flow.sampleJoints(t)).hands.length >= 1, 'a hand at the end of the window');
          for (let k = 0; k < flow.trackCount; k++) {
            // a track that ended earlier in the window is absent at t: empty arrays
            const j = flow.jointPositions(t, k).length;
            assert.ok(j === 63 || j === 0, `jointPositions: ${j} floats`);
            assert.equal(flow.meshPositions(t, k).length, j ? 3 * 1360 : 0);
          }
          flow.free();
        }
      }
      peakWasm = Math.max(peakWasm, memory.buffer.byteLength);
    }
  } finally {
    tracker.free();
  }
  const ms = performance.now() - t0;
  const end = snap();
  const perFrame = (performance.now() - tWarm) / (FRAMES - WARMUP);
  const report = [
    `${FRAMES} frames in ${(ms / 1000).toFixed(1)} s (${(ms / FRAMES).toFixed(1)} ms a frame; ${perFrame.toFixed(1)} after warm-up), ` +
      `${withHands} with a hand, ${palmRuns} palm runs, ${landmarkRuns} landmark runs, ${fits} refits`,
    `wasm memory: start ${MiB(start.wasm)}, after ${WARMUP} frames ${MiB(warm.wasm)}, end ${MiB(end.wasm)} (peak ${MiB(peakWasm)}; growth after warm-up ${end.wasm - warm.wasm} bytes)`,
    `JS heap (after GC): start ${MiB(start.heap)}, after warm-up ${MiB(warm.heap)}, end ${MiB(end.heap)} (growth after warm-up ${MiB(end.heap - warm.heap)}); RSS ${MiB(start.rss)} → ${MiB(warm.rss)} → ${MiB(end.rss)}`,
  ];
  console.log(report.map((l) => `# soak: ${l}`).join('\n'));
  // both paths ran: palm detections on fewer frames than landmark runs... and tracking frames
  assert.ok(palmRuns > 0 && palmRuns < FRAMES, `palm runs ${palmRuns}: detection ran, but not on every frame (tracking)`);
  assert.ok(landmarkRuns > FRAMES / 3, `landmark runs ${landmarkRuns}`);
  assert.ok(withHands > FRAMES / 3 && withHands < FRAMES, `frames with a hand ${withHands}`);
  assert.ok(fits > 0, 'refits ran');
  assert.ok(end.wasm - warm.wasm <= WASM_SLACK, `wasm memory grew ${end.wasm - warm.wasm} bytes after warm-up (allowed ${WASM_SLACK})`);
  assert.ok(end.heap - warm.heap <= HEAP_SLACK, `JS heap grew ${MiB(end.heap - warm.heap)} after warm-up (allowed ${MiB(HEAP_SLACK)})`);
});

// ---------------------------------------------------------------------------------------------
// the npm package: a live learned stream, a renderer's sampling loop

const fhf = await import(pathToFileURL(path.join(repo, 'pkg/index.js')).href);
const sample = JSON.parse(fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8'));

/** Memory of the package's wasm instance and the JS heap, after a GC. */
function packageSnap() {
  gc();
  return { wasm: fhf.wasm.initSync().memory.buffer.byteLength, heap: process.memoryUsage().heapUsed };
}

/** Asserts the growth after warm-up is within the slack, and prints the numbers. */
function flat(label, start, warm, end) {
  console.log(
    `# soak (${label}): wasm memory ${MiB(start.wasm)} → ${MiB(warm.wasm)} after warm-up → ${MiB(end.wasm)} (growth after warm-up ${end.wasm - warm.wasm} bytes); ` +
      `JS heap ${MiB(start.heap)} → ${MiB(warm.heap)} → ${MiB(end.heap)} (growth after warm-up ${MiB(end.heap - warm.heap)})`,
  );
  assert.ok(end.wasm - warm.wasm <= WASM_SLACK, `${label}: wasm memory grew ${end.wasm - warm.wasm} bytes after warm-up (allowed ${WASM_SLACK})`);
  assert.ok(end.heap - warm.heap <= HEAP_SLACK, `${label}: JS heap grew ${MiB(end.heap - warm.heap)} after warm-up (allowed ${MiB(HEAP_SLACK)})`);
}

test(`soak: a learned HandStream pushed ${PUSHES} frames keeps wasm and JS memory flat`, { timeout: 3_600_000 }, async () => {
  assert.ok(Number.isInteger(PUSHES) && PUSHES >= 100, `FHF_SOAK_PUSHES=${process.env.FHF_SOAK_PUSHES} (at least 100)`);
  const info = await fhf.init();
  assert.equal(info.learned, true, 'the SIMD build (the learned networks)');
  const stream = await fhf.createStream({ method: 'learned', window: 2 });
  const full = 2 * sample.fps + 1; // pushes until the window is full (the network runs from then on)
  const warmup = full + Math.floor((PUSHES - full) / 4);
  const n = sample.frames.length;
  let flows = 0;
  let drawn = 0;
  let absent = 0;
  let start;
  let warm;
  const t0 = performance.now();
  try {
    for (let i = 0; i < PUSHES; i++) {
      if (i === 0) start = packageSnap();
      if (i === warmup) warm = packageSnap();
      const time = i / sample.fps;
      // the clip plays back and forth (no jump); every 90 frames the right hand leaves for 20
      const k = Math.floor(i / (n - 1)) % 2 ? n - 1 - (i % (n - 1)) : i % (n - 1);
      let hands = sample.frames[k].hands;
      if (i % 90 >= 70) hands = hands.filter((h) => h.handedness.toLowerCase() !== 'right');
      const flow = stream.push({ time, hands });
      if (flow) flows++;
      // a page's draw at this time (a little after the newest frame: the lead)
      const shown = stream.sample(time + 0.05);
      if (shown.hands.length) drawn++;
      for (const side of ['left', 'right']) {
        const p = stream.positions(time + 0.05, side);
        const b = stream.boneMatrices(time + 0.05, side);
        if (!p) absent++;
        else assert.equal(b.length, 320);
      }
    }
  } finally {
    stream.free();
  }
  const end = packageSnap();
  const ms = performance.now() - t0;
  console.log(`# soak (stream): ${PUSHES} learned pushes in ${(ms / 1000).toFixed(1)} s (${(ms / PUSHES).toFixed(0)} ms each, last refit ${stream.fitMs.toFixed(0)} ms); ${flows} flows, ${drawn} draws with hands, ${absent} absent hand samples`);
  assert.ok(flows >= PUSHES - 2, `a flow after (nearly) every push: ${flows}`);
  assert.ok(absent > 0, 'the right hand was absent for a while');
  flat('stream', start, warm, end);
});

test(`soak: ${FRAMES} renderer frames sampling one flow keep wasm and JS memory flat`, { timeout: 3_600_000 }, async () => {
  await fhf.init();
  const method = fs.existsSync(path.join(repo, 'pkg/models/shape_flow.onnx')) ? 'full' : 'learned';
  const flow = await fhf.fit(sample, { method });
  const warmup = Math.floor(FRAMES / 5);
  let start;
  let warm;
  let floats = 0;
  const t0 = performance.now();
  try {
    const { startTime: a, duration } = flow;
    for (let i = 0; i < FRAMES; i++) {
      if (i === 0) start = packageSnap();
      if (i === warmup) warm = packageSnap();
      // 60 Hz over the whole span, and a little past both ends (absent: null)
      const t = a - 0.1 + ((i / 60) % (duration + 0.2));
      for (let track = 0; track < flow.trackCount; track++) {
        for (const out of [flow.boneMatrices(t, track), flow.bindDisplacements(t, track), flow.positions(t, track), flow.joints(t, track)]) floats += out?.length ?? 0;
        const m = flow.mesh(t, track);
        if (m) floats += m.positions.length + m.normals.length;
      }
      floats += flow.sample(t).length;
    }
  } finally {
    flow.free();
  }
  const end = packageSnap();
  const ms = performance.now() - t0;
  console.log(`# soak (sampling, ${method}): ${FRAMES} frames in ${(ms / 1000).toFixed(1)} s (${(ms / FRAMES).toFixed(2)} ms each), ${(floats / 1e6).toFixed(0)} M floats returned`);
  assert.ok(floats > FRAMES * 1000, 'meshes were sampled');
  flat('sampling', start, warm, end);
});
