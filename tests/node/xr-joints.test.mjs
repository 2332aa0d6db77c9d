// WebXR Hand Input joint poses from the npm package (pkg/) in Node: XR_JOINT_NAMES, and
// HandFlow#fillJointPoses / HandStream#fillJointPoses on the demo clip (www/sample/joints.json,
// a left and a right hand): the 21 MediaPipe joints copied, proper rotations, -Z along the bones,
// +Y out of the back of the hand for both sides, the metacarpals between wrist and knuckle,
// plausible radii, false where joints() is null, TypeErrors on wrong buffers, no allocation.
// Needs pkg/ (WASM_PROFILE=wasm-dev bash scripts/build-package.sh) and www/sample/joints.json.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { fileURLToPath, pathToFileURL } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
if (!fs.existsSync(path.join(repo, 'pkg/index.js'))) throw new Error('pkg/ is missing: run WASM_PROFILE=wasm-dev bash scripts/build-package.sh');
const { init, fit, createStream, XR_JOINT_NAMES } = await import(pathToFileURL(path.join(repo, 'pkg/index.js')).href);
const sample = JSON.parse(fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8'));

// WebXR joint → MediaPipe joint (null: a finger metacarpal)
const TO_MP = [0, 1, 2, 3, 4, null, 5, 6, 7, 8, null, 9, 10, 11, 12, null, 13, 14, 15, 16, null, 17, 18, 19, 20];
const TIPS = [4, 9, 14, 19, 24];
const METACARPALS = [5, 10, 15, 20];

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => {
  const l = Math.hypot(...a);
  return [a[0] / l, a[1] / l, a[2] / l];
};
const joint = (j, i) => [j[3 * i], j[3 * i + 1], j[3 * i + 2]];
/** Column c (0 X, 1 Y, 2 Z, 3 position) of pose k. */
const column = (p, k, c) => [p[16 * k + 4 * c], p[16 * k + 4 * c + 1], p[16 * k + 4 * c + 2]];

/** Out of the back of the hand from wrist, index and pinky knuckles and the side (right-handed camera frame). */
function backOfHand(j, side) {
  const n = norm(cross(sub(joint(j, 17), joint(j, 0)), sub(joint(j, 5), joint(j, 0))));
  return side === 'right' ? n : n.map((x) => -x);
}

let flow;
let times;

before(async () => {
  await init();
  flow = await fit(sample);
  times = Array.from({ length: 9 }, (_, i) => flow.startTime + ((i + 0.5) / 9) * (flow.endTime - flow.startTime));
});

after(() => flow?.free());

test('XR_JOINT_NAMES: the 25 XRHandJoint names in the spec order, frozen', () => {
  assert.equal(XR_JOINT_NAMES.length, 25);
  assert.ok(Object.isFrozen(XR_JOINT_NAMES));
  assert.equal(XR_JOINT_NAMES[0], 'wrist');
  assert.deepEqual(XR_JOINT_NAMES.slice(1, 5), ['thumb-metacarpal', 'thumb-phalanx-proximal', 'thumb-phalanx-distal', 'thumb-tip']);
  ['index', 'middle', 'ring', 'pinky'].forEach((f, i) => {
    assert.deepEqual(XR_JOINT_NAMES.slice(5 + 5 * i, 10 + 5 * i), ['metacarpal', 'phalanx-proximal', 'phalanx-intermediate', 'phalanx-distal', 'tip'].map((p) => `${f}-finger-${p}`));
  });
  assert.throws(() => {
    XR_JOINT_NAMES[0] = 'x'; // modules are strict: a frozen array throws
  }, TypeError);
});

test('fillJointPoses on the clip: joints copied, proper rotations, -Z along bones, +Y out of the back, both hands', () => {
  assert.deepEqual(flow.tracks.map((t) => t.handedness).sort(), ['left', 'right']);
  const poses = new Float32Array(400);
  const radii = new Float32Array(25);
  let checked = 0;
  for (const side of ['left', 'right']) {
    for (const t of times) {
      const j = flow.joints(t, side);
      assert.ok(j, `${side} at ${t}`);
      assert.equal(flow.fillJointPoses(t, side, poses, radii), true);
      for (let k = 0; k < 25; k++) {
        const p = column(poses, k, 3);
        assert.equal(poses[16 * k + 15], 1);
        assert.deepEqual([poses[16 * k + 3], poses[16 * k + 7], poses[16 * k + 11]], [0, 0, 0]);
        if (TO_MP[k] !== null) assert.ok(Math.hypot(...sub(p, joint(j, TO_MP[k]))) < 1e-3, `${side} ${XR_JOINT_NAMES[k]} at the joint`);
        const [x, y, z] = [0, 1, 2].map((c) => column(poses, k, c));
        for (const [a, b, want] of [[x, x, 1], [y, y, 1], [z, z, 1], [x, y, 0], [y, z, 0], [x, z, 0]]) assert.ok(Math.abs(dot(a, b) - want) < 1e-4, `${side} ${XR_JOINT_NAMES[k]} orthonormal`);
        assert.ok(Math.abs(dot(cross(x, y), z) - 1) < 1e-4, `${side} ${XR_JOINT_NAMES[k]}: det +1`);
        // -Z at the next joint towards the fingertip (the wrist: the middle knuckle; a tip: as its distal)
        const next = k === 0 ? 11 : TIPS.includes(k) ? null : k + 1;
        if (next !== null) assert.ok(-dot(z, norm(sub(column(poses, next, 3), p))) > 1 - 1e-4, `${side} ${XR_JOINT_NAMES[k]}: -Z at ${XR_JOINT_NAMES[next]}`);
        else for (let c = 0; c < 12; c++) assert.equal(poses[16 * k + c], poses[16 * (k - 1) + c], `${XR_JOINT_NAMES[k]} takes its distal's orientation`);
        assert.ok(radii[k] > 0.002 && radii[k] < 0.03, `${side} ${XR_JOINT_NAMES[k]} radius ${radii[k]}`);
      }
      // +Y leaves the back of the hand: the wrist and the palm's joints against the palm normal;
      // each finger's knuckle frame has its fingertip on its -Y side or straight ahead
      const back = backOfHand(j, side);
      for (const k of [0, ...METACARPALS]) assert.ok(dot(column(poses, k, 1), back) > 0.7, `${side} ${XR_JOINT_NAMES[k]} at ${t}: Y · back = ${dot(column(poses, k, 1), back)}`);
      for (const k of [6, 11, 16, 21]) {
        const toTip = sub(column(poses, k + 3, 3), column(poses, k, 3));
        assert.ok(dot(toTip, column(poses, k, 1)) < 0.005, `${side} ${XR_JOINT_NAMES[k]}: the finger does not curl towards +Y`);
      }
      // metacarpals between the wrist and their knuckle
      for (const k of METACARPALS) {
        const [w, knuckle] = [joint(j, 0), column(poses, k + 1, 3)];
        const f = dot(sub(column(poses, k, 3), w), sub(knuckle, w)) / dot(sub(knuckle, w), sub(knuckle, w));
        assert.ok(f > 0.2 && f < 0.6, `${side} ${XR_JOINT_NAMES[k]} at ${f} of wrist → knuckle`);
      }
      checked++;
    }
  }
  assert.equal(checked, 2 * times.length);
  // the two hands' frames differ: a left hand is not the right one's copy
  flow.fillJointPoses(times[4], 'left', poses);
  const left = poses.slice();
  flow.fillJointPoses(times[4], 'right', poses);
  assert.notDeepEqual(left, poses);
  // the index works as the side does
  const i = flow.tracks.find((t) => t.handedness === 'right').track;
  const byIndex = new Float32Array(400);
  assert.equal(flow.fillJointPoses(times[4], i, byIndex), true);
  assert.deepEqual(byIndex, poses);
});

test('fillJointPoses is false where joints() is null, and writes nothing', () => {
  const poses = new Float32Array(400).fill(7);
  const radii = new Float32Array(25).fill(7);
  for (const t of [flow.startTime - 10, flow.endTime + 10]) {
    for (const side of ['left', 'right', 0, 1]) {
      assert.equal(flow.joints(t, side), null);
      assert.equal(flow.fillJointPoses(t, side, poses, radii), false);
    }
  }
  assert.equal(flow.fillJointPoses(times[0], 5, poses, radii), false, 'no track 5');
  assert.equal(flow.fillJointPoses(times[0], 1.5, poses, radii), false, 'not an index');
  assert.ok(poses.every((v) => v === 7) && radii.every((v) => v === 7));
});

test('fillJointPoses throws TypeError on wrong buffers, times and tracks', () => {
  const t = times[3];
  for (const bad of [undefined, null, new Float32Array(399), new Float64Array(400), Array(400).fill(0), new Uint8Array(1600)]) {
    assert.throws(() => flow.fillJointPoses(t, 'right', bad), TypeError);
  }
  for (const bad of [new Float32Array(24), new Float64Array(25), [1, 2]]) {
    assert.throws(() => flow.fillJointPoses(t, 'right', new Float32Array(400), bad), TypeError);
  }
  assert.throws(() => flow.fillJointPoses(NaN, 'right', new Float32Array(400)), TypeError);
  assert.throws(() => flow.fillJointPoses(t, 'middle', new Float32Array(400)), TypeError);
  // longer buffers: the first 400 / 25 floats, the rest untouched
  const long = new Float32Array(420).fill(7);
  const radii = new Float32Array(30).fill(7);
  assert.equal(flow.fillJointPoses(t, 'right', long, radii), true);
  assert.ok(long.subarray(400).every((v) => v === 7) && radii.subarray(25).every((v) => v === 7));
  assert.ok(radii.subarray(0, 25).every((v) => v !== 7));
});

test('fillJointPoses keeps the flow usable and follows the time offset', () => {
  // a flow fitted to frames at absolute times (here 1000 s on): the same poses at the same clip time
  const shifted = (t0) => ({ frames: sample.frames.slice(0, 90).map((f, i) => ({ time: t0 + i / sample.fps, hands: f.hands })) });
  return Promise.all([fit(shifted(0)), fit(shifted(1000))]).then(([a, b]) => {
    const pa = new Float32Array(400);
    const pb = new Float32Array(400);
    assert.equal(a.fillJointPoses(1.5, 'right', pa), true);
    assert.equal(b.fillJointPoses(1001.5, 'right', pb), true);
    for (let k = 0; k < 400; k++) assert.ok(Math.abs(pa[k] - pb[k]) < 1e-5);
    assert.equal(b.fillJointPoses(1.5, 'right', pb), false, 'absolute times');
    a.free();
    b.free();
  });
});

test('HandStream#fillJointPoses at evalTime(now)', async () => {
  const stream = await createStream({ window: 2, lead: 1 / 30 });
  const poses = new Float32Array(400);
  const radii = new Float32Array(25);
  assert.equal(stream.fillJointPoses(0, 'right', poses), false, 'no flow yet');
  assert.throws(() => stream.fillJointPoses(0, 'right', new Float32Array(10)), TypeError);
  for (let i = 0; i < 45; i++) stream.push({ time: 5 + i / 30, hands: sample.frames[i].hands });
  for (const now of [undefined, 5 + 44 / 30, 5 + 44 / 30 + 0.02, 6]) {
    for (const side of ['left', 'right']) {
      const j = stream.joints(now, side);
      assert.ok(j);
      assert.equal(stream.fillJointPoses(now, side, poses, radii), true);
      for (let k = 0; k < 25; k++) if (TO_MP[k] !== null) assert.ok(Math.hypot(...sub(column(poses, k, 3), joint(j, TO_MP[k]))) < 1e-3);
      assert.ok(radii.every((r) => r > 0.002 && r < 0.03));
    }
  }
  stream.reset();
  assert.equal(stream.fillJointPoses(6, 'right', poses), false, 'after reset');
  stream.free();
});

test('fillJointPoses allocates nothing per call (JS heap between GCs) and retains nothing', () => {
  // in a fresh process: the calls above with wrong types leave the method's feedback polymorphic,
  // and its optimised code then boxes (40 bytes a call); an application's hot loop is monomorphic
  const code = `
    import fs from 'node:fs';
    import v8 from 'node:v8';
    import vm from 'node:vm';
    const { init, fit } = await import(${JSON.stringify(pathToFileURL(path.join(repo, 'pkg/index.js')).href)});
    v8.setFlagsFromString('--expose-gc');
    const gc = vm.runInNewContext('gc');
    await init();
    const flow = await fit(JSON.parse(fs.readFileSync(${JSON.stringify(path.join(repo, 'www/sample/joints.json'))}, 'utf8')));
    const poses = new Float32Array(400);
    const radii = new Float32Array(25);
    // the times as HeapNumbers already (an array with a string is not a double array): a double
    // read from a double array and passed to a call that is not inlined is boxed by the caller
    const at = [...Array.from({ length: 9 }, (_, i) => flow.startTime + ((i + 0.5) / 9) * (flow.endTime - flow.startTime)), 'not a time'];
    const sink = new Float64Array(1); // a double in a closure's variable is boxed on every +=
    const loops = {
      side: (i) => { if (flow.fillJointPoses(at[i % 9], i & 1 ? 'left' : 'right', poses, radii)) sink[0] += poses[12]; },
      index: (i) => { if (flow.fillJointPoses(at[i % 9], i & 1, poses, radii)) sink[0] += poses[12]; },
      joints: (i) => { sink[0] += flow.joints(at[i % 9], i & 1)[0]; }, // the control: a new Float32Array a call
    };
    // median JS heap growth per call over 21 runs of 1000 calls, each after a full GC (1000 calls of
    // joints() stay below a scavenge)
    const perCall = (fn) => {
      for (let i = 0; i < 20000; i++) fn(i);
      const d = [];
      for (let c = 0; c < 21; c++) {
        gc();
        const h0 = process.memoryUsage().heapUsed;
        for (let i = 0; i < 1000; i++) fn(i);
        d.push((process.memoryUsage().heapUsed - h0) / 1000);
      }
      return d.sort((a, b) => a - b)[10];
    };
    const out = { joints: perCall(loops.joints), side: perCall(loops.side), index: perCall(loops.index) };
    const soak = () => {
      for (let i = 0; i < 100000; i++) loops.side(i);
    };
    soak(); // its loop compiled (code and feedback count in the heap)
    gc();
    const before = process.memoryUsage().heapUsed;
    soak();
    gc();
    out.retained = process.memoryUsage().heapUsed - before;
    out.finite = Number.isFinite(sink[0]);
    console.log(JSON.stringify(out));`;
  const out = JSON.parse(execFileSync(process.execPath, ['--input-type=module', '-e', code], { encoding: 'utf8', cwd: repo }).trim().split('\n').at(-1));
  console.log(`# JS heap per call: fillJointPoses ${out.side.toFixed(2)} bytes (track by side), ${out.index.toFixed(2)} (by index); joints() ${out.joints.toFixed(1)}; retained by 1e5 more fillJointPoses: ${out.retained} bytes`);
  assert.ok(out.joints > 100, `the measure sees joints()' Float32Array (${out.joints} bytes a call)`);
  assert.ok(out.side < 2 && out.index < 2, `fillJointPoses allocates ${out.side} / ${out.index} bytes a call`);
  assert.ok(out.retained < 256 * 1024, `1e5 calls retained ${out.retained} bytes`);
  assert.ok(out.finite);
});
