// The hand estimator Ψ through the wasm API in Node: HandTracker on a real photo (decoded to RGBA
// by ffmpeg, Node has no image decoder), compared with mediapipe's goldens; nothing on a uniform
// frame; Errors for a wrong-size buffer and corrupt model bytes; tracking state and lastRuns.
// Needs www/pkg (scripts/build-wasm.sh), models/psi/*.onnx and ffmpeg.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { decodeRgba } from './photo.mjs';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const pkg = path.join(repo, 'www/pkg');
const wasm = await import(path.join(pkg, 'wasm/simd/fourier_hand_flow.js'));
const { initSync, HandTracker, HandFlow } = wasm;

const PHOTO = path.join(repo, 'tests/data/photos/halfcurl.jpg');
const golden = JSON.parse(fs.readFileSync(path.join(repo, 'tests/data/psi_golden.json'), 'utf8'));
const model = (name) => fs.readFileSync(path.join(repo, 'models/psi', `${name}.onnx`));

let photo;
const trackers = [];
function tracker(variant, ...opts) {
  const t = new HandTracker(model(`palm_detection_${variant}`), model(`hand_landmark_${variant}`), ...opts);
  trackers.push(t);
  return t;
}

before(() => {
  initSync({ module: fs.readFileSync(path.join(pkg, 'wasm/simd/fourier_hand_flow_bg.wasm')) });
  photo = decodeRgba(PHOTO);
});

after(() => {
  for (const t of trackers) t.free();
});

const inside = (p, w, h, margin = 0) => p[0] >= -margin && p[0] <= w + margin && p[1] >= -margin && p[1] <= h + margin;
const dist2 = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1]);

for (const variant of ['lite', 'full']) {
  test(`HandTracker (${variant}) finds the hand in halfcurl.jpg, like mediapipe`, () => {
    const { width, height, rgba } = photo;
    const t0 = performance.now();
    const tr = tracker(variant, true);
    const loadMs = performance.now() - t0;
    const t1 = performance.now();
    const out = JSON.parse(tr.processRgba(width, height, rgba));
    const ms = performance.now() - t1;
    assert.ok(Array.isArray(out.hands));
    assert.equal(out.hands.length, 1, 'one hand');
    const [hand] = out.hands;
    assert.equal(hand.image_landmarks.length, 21);
    assert.equal(hand.joints.length, 21);
    for (const p of hand.image_landmarks) {
      assert.equal(p.length, 3);
      assert.ok(p.every(Number.isFinite));
      assert.ok(inside(p, width, height), `landmark ${p} inside the ${width}×${height} image`);
    }
    for (const j of hand.joints) {
      assert.equal(j.length, 3);
      assert.ok(j.every(Number.isFinite));
      assert.ok(j[2] > 0.05 && j[2] < 3, `joint depth ${j[2]} m in front of the camera`);
    }
    // metric: a hand is ~15-22 cm from wrist to middle fingertip over the bones
    const chain = [0, 9, 10, 11, 12];
    let len = 0;
    for (let i = 1; i < chain.length; i++) {
      const [a, b] = [hand.joints[chain[i - 1]], hand.joints[chain[i]]];
      len += Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    }
    assert.ok(len > 0.1 && len < 0.3, `wrist→middle tip along the bones ${len} m`);
    // the joints project onto the image landmarks through the 60° pinhole the overlay uses; the
    // world landmarks' shape differs from the image's (thumb tens of px), the placement (a
    // least-squares translation) centres them
    const f = width / 2 / Math.tan(Math.PI / 6);
    const proj = hand.joints.map((j) => [f * (j[0] / j[2]) + width / 2, f * (j[1] / j[2]) + height / 2]);
    const errs = proj.map((u, i) => dist2(u, hand.image_landmarks[i]));
    const reproj = errs.reduce((a, b) => a + b, 0) / errs.length;
    const centroid = (ps) => [0, 1].map((k) => ps.reduce((a, p) => a + p[k], 0) / ps.length);
    const offCentre = dist2(centroid(proj), centroid(hand.image_landmarks));
    assert.ok(reproj < 35, `joints reproject ${reproj.toFixed(1)} px (mean) from the image landmarks`);
    assert.ok(offCentre < 8, `the reprojected joints' centroid is ${offCentre.toFixed(1)} px off the landmarks'`);
    assert.ok(hand.score > 0.5 && hand.score <= 1, `presence ${hand.score}`);
    assert.ok(hand.handedness_score >= 0.5 && hand.handedness_score <= 1);
    assert.ok(['left', 'right'].includes(hand.handedness));
    // against mediapipe 0.10.21 (its label is for mirrored input; these are raw frames)
    const want = golden.pipeline[`halfcurl/${variant}`].hands[0];
    const err = Math.max(...hand.image_landmarks.map((p, i) => dist2(p, want.image_landmarks[i])));
    assert.ok(err < 6, `max landmark distance to mediapipe ${err.toFixed(2)} px`);
    assert.equal(hand.handedness, want.label === 'Left' ? 'right' : 'left', 'handedness (raw frames)');
    assert.deepEqual(Array.from(tr.lastRuns()), [1, 1], 'one palm run, one landmark run');
    console.log(
      `# ${variant}: ${hand.handedness} hand (score ${hand.score.toFixed(3)}), ${err.toFixed(2)} px from mediapipe, ` +
        `joints reproject ${reproj.toFixed(1)} px mean / ${Math.max(...errs).toFixed(1)} px max (centroid ${offCentre.toFixed(1)} px); load ${loadMs.toFixed(0)} ms, frame ${ms.toFixed(0)} ms`,
    );
  });
}

test('mirrored frames swap the handedness', () => {
  const { width, height, rgba } = photo;
  const plain = JSON.parse(tracker('full', true, false).processRgba(width, height, rgba)).hands[0];
  const mirrored = JSON.parse(tracker('full', true, true).processRgba(width, height, rgba)).hands[0];
  assert.notEqual(plain.handedness, mirrored.handedness);
  assert.deepEqual(mirrored.image_landmarks, plain.image_landmarks);
});

test('tracking mode: the second frame reuses the ROI (no palm run), reset forgets it', () => {
  const { width, height, rgba } = photo;
  const tr = tracker('lite', false);
  assert.equal(JSON.parse(tr.processRgba(width, height, rgba)).hands.length, 1);
  assert.deepEqual(Array.from(tr.lastRuns()), [1, 1]);
  const second = JSON.parse(tr.processRgba(width, height, rgba));
  assert.equal(second.hands.length, 1);
  // max_hands is 2: palms are still looked for while only one hand is tracked
  const [palm, landmark] = tr.lastRuns();
  assert.ok(landmark >= 1, `landmark runs ${landmark}`);
  const onlyOne = tracker('lite', false, false, 1);
  onlyOne.processRgba(width, height, rgba);
  onlyOne.processRgba(width, height, rgba);
  assert.deepEqual(Array.from(onlyOne.lastRuns()), [0, 1], 'max_hands 1 and one tracked: no palm run');
  onlyOne.reset();
  onlyOne.processRgba(width, height, rgba);
  assert.deepEqual(Array.from(onlyOne.lastRuns()), [1, 1], 'after reset the palm model runs again');
  console.log(`# tracking with max_hands 2: palm runs ${palm}, landmark runs ${landmark} on the second frame`);
});

// issue #14: where the motion says a lost hand went, the landmark model looks first (no palm run)
test('predict: a hand lost to reset is found again at its predicted joints without the palm model', () => {
  const { width, height, rgba } = photo;
  const run = (t) => JSON.parse(t.processRgba(width, height, rgba)).hands[0];
  // a tracker that keeps tracking: its third frame's ROI is the second frame's landmarks
  const plain = tracker('lite', false, false, 1);
  run(plain);
  run(plain);
  const third = run(plain);
  // one that loses the hand after the second frame and is told where it is: the second frame's joints
  const tr = tracker('lite', false, false, 1);
  run(tr);
  const second = run(tr);
  tr.reset();
  tr.predict(Float32Array.from(second.joints.flat()));
  const again = run(tr);
  assert.ok(again, 'found again');
  assert.deepEqual(Array.from(tr.lastRuns()), [0, 1], 'found at the prediction: no palm run');
  const err = Math.max(...again.image_landmarks.map((p, i) => Math.hypot(p[0] - third.image_landmarks[i][0], p[1] - third.image_landmarks[i][1])));
  assert.ok(err < 0.5, `the landmarks the tracked third frame has (${err.toFixed(2)} px): the predicted joints project onto the landmarks`);
  tr.reset();
  tr.processRgba(width, height, rgba);
  assert.deepEqual(Array.from(tr.lastRuns()), [1, 1], 'a prediction is used once: after reset the palm model runs again');
  for (const bad of [new Float32Array(62), new Float32Array(63 * 5)]) assert.throws(() => tr.predict(bad), /63 floats per hand/);
  // joints behind the camera: ignored, the tracker goes on as without
  tr.reset();
  tr.predict(Float32Array.from(second.joints.flat()).map((v, i) => (i % 3 === 2 ? -v : v)));
  tr.processRgba(width, height, rgba);
  assert.deepEqual(Array.from(tr.lastRuns()), [1, 1]);
});

test('a Uint8ClampedArray (ImageData.data) is accepted', () => {
  const { width, height, rgba } = photo;
  const clamped = new Uint8ClampedArray(rgba.buffer, rgba.byteOffset, rgba.length);
  assert.equal(JSON.parse(tracker('lite', true).processRgba(width, height, clamped)).hands.length, 1);
});

test('a uniform gray frame has no hands', () => {
  const tr = tracker('full', true);
  const gray = new Uint8Array(640 * 480 * 4).fill(128);
  const out = JSON.parse(tr.processRgba(640, 480, gray));
  assert.deepEqual(out, { hands: [] });
  const black = new Uint8Array(64 * 64 * 4);
  assert.deepEqual(JSON.parse(tr.processRgba(64, 64, black)).hands, []);
});

test('a wrong-size buffer is an Error, and the tracker stays usable', () => {
  const tr = tracker('lite', true);
  for (const [w, h, n] of [
    [640, 480, 640 * 480 * 4 - 1],
    [640, 480, 640 * 480 * 3],
    [0, 480, 0],
    [10, 10, 399],
  ]) {
    assert.throws(
      () => tr.processRgba(w, h, new Uint8Array(n)),
      (e) => e instanceof Error && /invalid frame|needs|bytes|small/i.test(e.message),
      `${w}×${h} with ${n} bytes`,
    );
  }
  let msg;
  try {
    tr.processRgba(640, 480, new Uint8Array(5));
  } catch (e) {
    msg = e.message;
  }
  console.log(`# wrong size: ${msg}`);
  const { width, height, rgba } = photo;
  assert.equal(JSON.parse(tr.processRgba(width, height, rgba)).hands.length, 1, 'still works after the errors');
});

test('corrupt model bytes are an Error', () => {
  const good = model('palm_detection_lite');
  const lm = model('hand_landmark_lite');
  const cases = [
    ['garbage palm model', new Uint8Array(1000).fill(7), lm],
    ['truncated palm model', good.subarray(0, good.length >> 1), lm],
    ['empty landmark model', good, new Uint8Array(0)],
    ['the models swapped', lm, good],
  ];
  for (const [what, palm, landmark] of cases) {
    let thrown;
    try {
      new HandTracker(palm, landmark, true).free();
    } catch (e) {
      thrown = e;
    }
    assert.ok(thrown instanceof Error, `${what}: threw ${thrown}`);
    assert.match(thrown.message, /model/i, what);
    console.log(`# ${what}: ${thrown.message.slice(0, 160)}`);
  }
});

test('per-frame joints from the tracker fit into a HandFlow', () => {
  const { width, height, rgba } = photo;
  const tr = tracker('lite', false);
  const frames = [];
  for (let i = 0; i < 4; i++) {
    const { hands } = JSON.parse(tr.processRgba(width, height, rgba));
    frames.push({ hands: hands.map(({ handedness, score, joints }) => ({ handedness, score, joints })) });
  }
  const flow = HandFlow.fitJoints(JSON.stringify({ fps: 15, frames }));
  try {
    assert.equal(flow.trackCount, 1);
    const j = flow.jointPositions(flow.endTime, 0);
    assert.equal(j.length, 63);
    const want = frames[3].hands[0].joints;
    const err = Math.max(...want.map((p, i) => Math.hypot(p[0] - j[3 * i], p[1] - j[3 * i + 1], p[2] - j[3 * i + 2])));
    assert.ok(err < 0.02, `fitted joints within ${err} m of the (static) input`);
  } finally {
    flow.free();
  }
});
