// The wasm-bindgen API in Node: fit the bundled sample, sample it, mesh it, refuse bad input.
// Needs www/pkg (scripts/build-wasm.sh) and www/sample/joints.json.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const pkg = path.join(repo, 'www/pkg');
const wasm = await import(path.join(pkg, 'wasm/simd/fourier_hand_flow.js'));
const { initSync, HandFlow, templateVertexCount } = wasm;

const sampleText = fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8');
const sample = JSON.parse(sampleText);
const NUM_JOINTS = 21;
let flow;

before(() => {
  initSync({ module: fs.readFileSync(path.join(pkg, 'wasm/simd/fourier_hand_flow_bg.wasm')) });
  flow = HandFlow.fitJoints(sampleText);
});

after(() => {
  flow?.free();
});

const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
const points = (arr) => Array.from({ length: arr.length / 3 }, (_, i) => [arr[3 * i], arr[3 * i + 1], arr[3 * i + 2]]);

/** Times spread over [a, b], including both ends. */
function times(a, b, n) {
  return Array.from({ length: n }, (_, i) => a + ((b - a) * i) / (n - 1));
}

test('fits the sample into two tracks, one per hand', () => {
  assert.equal(flow.trackCount, 2);
  const sides = [flow.trackHandedness(0), flow.trackHandedness(1)];
  assert.deepEqual([...sides].sort(), ['left', 'right']);
  const seen = new Set(sample.frames.flatMap((f) => f.hands.map((h) => h.handedness.toLowerCase())));
  assert.deepEqual([...seen].sort(), ['left', 'right']);
});

test('reports the clip time range', () => {
  const duration = (sample.frames.length - 1) / sample.fps;
  assert.ok(Math.abs(flow.duration - duration) < 1e-9, `duration ${flow.duration}, expected ${duration}`);
  assert.ok(flow.startTime >= 0 && flow.startTime < 0.5, `startTime ${flow.startTime}`);
  assert.ok(flow.endTime <= duration + 1e-9 && flow.endTime > duration - 0.5, `endTime ${flow.endTime}`);
  assert.ok(flow.startTime < flow.endTime);
});

test('sampleJoints at frame times stays close to the input joints', () => {
  let sum = 0;
  let count = 0;
  let worst = 0;
  const missing = [];
  sample.frames.forEach((frame, f) => {
    const t = f / sample.fps;
    const got = JSON.parse(flow.sampleJoints(t));
    assert.ok(Array.isArray(got.hands), 'sampleJoints returns {"hands": [...]}');
    for (const hand of frame.hands) {
      const side = hand.handedness.toLowerCase();
      const mine = got.hands.find((h) => h.handedness === side);
      if (!mine) {
        missing.push(`${side} at frame ${f} (t ${t})`);
        continue;
      }
      assert.equal(mine.joints.length, NUM_JOINTS);
      assert.ok(mine.score >= 0 && mine.score <= 1, `score ${mine.score}`);
      for (let j = 0; j < NUM_JOINTS; j++) {
        const d = dist(mine.joints[j], hand.joints[j]);
        sum += d;
        count += 1;
        worst = Math.max(worst, d);
      }
    }
  });
  const mean = sum / count;
  console.log(`# sampleJoints vs input: mean ${(mean * 1000).toFixed(2)} mm, worst ${(worst * 1000).toFixed(2)} mm over ${count} joints`);
  assert.ok(count > 0);
  assert.ok(mean < 0.02, `mean joint distance ${mean} m`);
  assert.deepEqual(missing, [], 'every input hand is sampled at its frame time');
});

test('jointPositions agrees with sampleJoints', () => {
  for (const t of times(flow.startTime, flow.endTime, 13)) {
    const hands = JSON.parse(flow.sampleJoints(t)).hands;
    for (let track = 0; track < flow.trackCount; track++) {
      const p = flow.jointPositions(t, track);
      assert.ok(p instanceof Float32Array);
      const side = flow.trackHandedness(track);
      const hand = hands.find((h) => h.handedness === side);
      if (!hand) {
        assert.equal(p.length, 0);
        continue;
      }
      assert.equal(p.length, 3 * NUM_JOINTS);
      points(p).forEach((q, j) => assert.ok(dist(q, hand.joints[j]) < 1e-5, `t ${t}, track ${track}, joint ${j}`));
    }
  }
});

test('sampling is continuous in t', () => {
  // every 1 ms over the clip, and around every window seam
  const doc = JSON.parse(flow.toJson());
  const seams = doc.tracks.flatMap((tr) => tr.segments.flatMap((s) => s.windows.flatMap((w) => [w.t0, w.t0 + w.span])));
  const ts = [
    ...times(flow.startTime, flow.endTime - 1e-4, Math.round((flow.endTime - flow.startTime) * 1000)),
    ...seams.flatMap((e) => [e - 1e-4, e - 5e-5, e - 1e-9, e, e + 1e-9]),
  ].filter((t) => t >= flow.startTime && t + 1e-4 <= flow.endTime);
  let worst = 0;
  let at = null;
  const vanished = [];
  for (const t of ts) {
    for (let track = 0; track < flow.trackCount; track++) {
      const a = flow.jointPositions(t, track);
      const b = flow.jointPositions(t + 1e-4, track);
      if (!a.length || !b.length) {
        vanished.push(`track ${track} at t ${a.length ? t + 1e-4 : t}`);
        continue;
      }
      for (let i = 0; i < a.length; i++) {
        const d = Math.abs(a[i] - b[i]);
        if (d > worst) [worst, at] = [d, { t, track }];
      }
    }
  }
  console.log(`# largest coordinate step over 0.1 ms: ${(worst * 1000).toFixed(4)} mm (t ${at?.t.toFixed(5)}, track ${at?.track})`);
  assert.ok(worst < 1e-3, `step of ${worst} m over 1e-4 s at t ${at?.t}, track ${at?.track}`);
  assert.deepEqual(vanished, [], 'no hand vanishes inside the clip');
});

test('meshPositions gives a finite skinned mesh around the joints', () => {
  const V = templateVertexCount();
  assert.equal(V, 1360);
  for (const t of times(flow.startTime, flow.endTime, 7)) {
    for (let track = 0; track < flow.trackCount; track++) {
      const m = flow.meshPositions(t, track);
      const j = flow.jointPositions(t, track);
      assert.ok(m instanceof Float32Array);
      if (j.length === 0) {
        assert.equal(m.length, 0);
        continue;
      }
      assert.equal(m.length, 3 * V);
      assert.ok(m.every(Number.isFinite), `non-finite vertex at t ${t}, track ${track}`);
      // every vertex lies within a hand's reach of the wrist, and the mesh is not collapsed
      const wrist = [j[0], j[1], j[2]];
      const verts = points(m);
      const far = Math.max(...verts.map((v) => dist(v, wrist)));
      assert.ok(far < 0.3 && far > 0.05, `farthest vertex ${far} m from the wrist`);
    }
  }
});

test('outside the clip no hand is sampled', () => {
  const t = flow.endTime + 10;
  for (let track = 0; track < flow.trackCount; track++) {
    assert.equal(flow.jointPositions(t, track).length, 0);
    assert.equal(flow.meshPositions(t, track).length, 0);
  }
  assert.deepEqual(JSON.parse(flow.sampleJoints(t)).hands, []);
});

test('toJson / fromJson round-trips', () => {
  const text = flow.toJson();
  const doc = JSON.parse(text);
  assert.equal(doc.format, 'fourier-hand-flow');
  assert.equal(doc.tracks.length, 2);
  const back = HandFlow.fromJson(text);
  try {
    assert.equal(back.trackCount, flow.trackCount);
    for (const t of times(flow.startTime, flow.endTime, 5)) {
      for (let track = 0; track < flow.trackCount; track++) {
        assert.deepEqual(back.jointPositions(t, track), flow.jointPositions(t, track));
      }
    }
  } finally {
    back.free();
  }
});

test('fitJoints takes stride and harmonics', () => {
  const fine = HandFlow.fitJoints(sampleText, 1, 4);
  try {
    assert.equal(fine.trackCount, 2);
    assert.equal(JSON.parse(fine.toJson()).harmonics, 4);
    assert.equal(JSON.parse(fine.toJson()).stride, 1);
  } finally {
    fine.free();
  }
});

function hand(n = NUM_JOINTS) {
  return { handedness: 'right', score: 0.9, joints: sample.frames[0].hands[0].joints.slice(0, n) };
}

const bad = [
  ['malformed JSON', '{"fps": 30, "frames": [', /malformed|json|eof|parse/i],
  ['20 joints', JSON.stringify({ fps: 30, frames: [{ hands: [hand(20)] }, { hands: [hand()] }] }), /20 joints|21/],
  ['empty frames', JSON.stringify({ fps: 30, frames: [] }), /too few frames|frame/i],
  ['a single frame', JSON.stringify({ fps: 30, frames: [{ hands: [hand()] }] }), /too few frames|frame/i],
  ['an unknown handedness', JSON.stringify({ fps: 30, frames: [{ hands: [{ ...hand(), handedness: 'middle' }] }] }), /handedness/i],
  ['a bad fps', JSON.stringify({ fps: -1, frames: [{ hands: [hand()] }, { hands: [hand()] }] }), /fps/i],
];

for (const [what, text, pattern] of bad) {
  test(`fitJoints refuses ${what} with a useful Error`, () => {
    let thrown;
    try {
      HandFlow.fitJoints(text).free();
    } catch (e) {
      thrown = e;
    }
    assert.ok(thrown, 'no exception');
    assert.ok(thrown instanceof Error, `threw a ${typeof thrown}: ${thrown}`);
    assert.match(thrown.message, pattern);
    console.log(`# ${what}: ${thrown.message}`);
  });
}

test('fromJson refuses a bad document with a useful Error', () => {
  const doc = JSON.parse(flow.toJson());
  doc.version = 99;
  assert.throws(() => HandFlow.fromJson(JSON.stringify(doc)), (e) => e instanceof Error && /version/i.test(e.message));
  assert.throws(() => HandFlow.fromJson('nope'), (e) => e instanceof Error && e.message.length > 0);
});

test('the module stays usable after errors', () => {
  for (const [, text] of bad) assert.throws(() => HandFlow.fitJoints(text));
  const again = HandFlow.fitJoints(sampleText);
  try {
    assert.equal(again.trackCount, 2);
    const t = (again.startTime + again.endTime) / 2;
    assert.deepEqual(again.jointPositions(t, 0), flow.jointPositions(t, 0));
    assert.equal(again.meshPositions(t, 0).length, 3 * templateVertexCount());
  } finally {
    again.free();
  }
});
