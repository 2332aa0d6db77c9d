// Typed errors at the JS boundary: every bad input to the wasm API is a plain JS `Error` with a
// clear message, never a wasm panic (`RuntimeError: unreachable`), and the objects made before the
// error (and the module) keep working afterwards. Covers corrupt/truncated model bytes (HandTracker,
// JointFlow, ShapeFlow), wrong RGBA buffers and frame sizes, NaN/null joints, malformed joints and
// HandFlow JSON and binary flows, bad fit options and sample arguments, truncated/corrupt template bytes.
// Needs www/pkg (scripts/build-wasm.sh), models/ and ffmpeg (decodes a test photo).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { decodeRgba } from './photo.mjs';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const pkg = path.join(repo, 'www/pkg');
const wasm = await import(path.join(pkg, 'wasm/simd/fourier_hand_flow.js'));
const { initSync, HandTracker, HandFlow, HandTemplate, JointFlow, ShapeFlow } = wasm;

const read = (p) => new Uint8Array(fs.readFileSync(path.join(repo, p)));
const psiModel = (name) => read(`models/psi/${name}.onnx`);
const sampleText = fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8');

const owned = [];
const keep = (o) => (owned.push(o), o);
let exports;
let photo;
let flow; // fitted before any error; must keep working after all of them
let tracker; // the same

/** Runs `fn`, which must throw a plain Error (not a wasm trap) whose message matches `re`. */
function throwsClean(what, fn, re) {
  let err;
  try {
    const made = fn();
    made?.free?.();
  } catch (e) {
    err = e;
  }
  assert.ok(err !== undefined, `${what}: did not throw`);
  assert.ok(!(err instanceof WebAssembly.RuntimeError), `${what}: wasm panic (${err})`);
  assert.equal(err?.constructor, Error, `${what}: threw ${err?.constructor?.name}: ${err}`);
  assert.ok(err.message.length > 10, `${what}: message too short: ${err.message}`);
  assert.match(err.message, re, `${what}: ${err.message}`);
  return err.message;
}

const messages = [];
const note = (what, msg) => messages.push(`${what}: ${msg.slice(0, 150)}`);

before(() => {
  exports = initSync({ module: fs.readFileSync(path.join(pkg, 'wasm/simd/fourier_hand_flow_bg.wasm')) });
  photo = decodeRgba(path.join(repo, 'tests/data/photos/halfcurl.jpg'));
  flow = keep(HandFlow.fitJoints(sampleText));
  tracker = keep(new HandTracker(psiModel('palm_detection_lite'), psiModel('hand_landmark_lite'), true));
});

after(() => {
  // the objects made before the errors still work
  assert.equal(flow.jointPositions(0.5, 0).length, 63, 'the flow fitted before the errors still samples');
  const { width, height, rgba } = photo;
  assert.equal(JSON.parse(tracker.processRgba(width, height, rgba)).hands.length, 1, 'the tracker still finds the hand');
  for (const o of owned) o.free();
  console.log(`# ${messages.length} error messages, e.g.:\n# ` + messages.filter((_, i) => i % 4 === 0).join('\n# '));
});

/** Truncations and corruptions of model bytes that must all be refused. */
function badModels(good) {
  const flipped = good.slice();
  for (let i = 8; i < flipped.length; i += 97) flipped[i] ^= 0xff; // dense corruption across the file
  return [
    ['empty', new Uint8Array(0)],
    ['one byte', new Uint8Array([8])],
    ['garbage', new Uint8Array(4096).fill(7)],
    ['an empty graph', new Uint8Array([0x08, 0x07, 0x3a, 0x00])], // ir_version 7, graph {}: a valid ModelProto without inputs
    ['first 16 bytes', good.subarray(0, 16)],
    ['10 %', good.subarray(0, Math.floor(good.length * 0.1))],
    ['half', good.subarray(0, good.length >> 1)],
    ['all but the last byte', good.subarray(0, good.length - 1)],
    ['corrupted bytes', flipped],
  ];
}

test('HandTracker: corrupt, truncated, empty and swapped model bytes are Errors', () => {
  const palm = psiModel('palm_detection_lite');
  const lm = psiModel('hand_landmark_lite');
  for (const [what, bytes] of badModels(palm)) {
    note(`palm ${what}`, throwsClean(`palm model ${what}`, () => new HandTracker(bytes, lm), /model/i));
  }
  for (const [what, bytes] of badModels(lm)) {
    note(`landmark ${what}`, throwsClean(`landmark model ${what}`, () => new HandTracker(palm, bytes, false, false, 2), /model/i));
  }
  throwsClean('swapped models', () => new HandTracker(lm, palm), /model/i);
  throwsClean('the joint flow network as the palm model', () => new HandTracker(read('models/joint_flow/joint_flow.onnx'), lm), /model/i);
  // and a good one loads afterwards
  keep(new HandTracker(palm, lm, true, true, 9));
});

test('JointFlow: corrupt, truncated and wrong model bytes are Errors', () => {
  const good = read('models/joint_flow/joint_flow.onnx');
  for (const [what, bytes] of badModels(good)) {
    note(`joint flow ${what}`, throwsClean(`joint flow ${what}`, () => new JointFlow(bytes), /joint flow network/i));
  }
  throwsClean('a Ψ model as the joint flow network', () => new JointFlow(psiModel('hand_landmark_lite')), /joint flow network/i);
  const net = keep(new JointFlow(good));
  const learned = keep(HandFlow.fitLearned(sampleText, net));
  assert.equal(learned.method, 'learned', 'the network loaded after the errors works');
});

test('ShapeFlow: corrupt, truncated and wrong model bytes are Errors', { skip: !ShapeFlow || !fs.existsSync(path.join(repo, 'models/shape_flow/shape_flow.onnx')) && 'no shape flow model' }, () => {
  const good = read('models/shape_flow/shape_flow.onnx');
  for (const [what, bytes] of badModels(good)) {
    note(`shape flow ${what}`, throwsClean(`shape flow ${what}`, () => new ShapeFlow(bytes), /shape flow network/i));
  }
  throwsClean('the joint flow network as the shape flow network', () => new ShapeFlow(read('models/joint_flow/joint_flow.onnx')), /shape flow network/i);
  keep(new ShapeFlow(good));
});

test('processRgba: wrong buffer sizes, zero, tiny and huge frames are Errors; the tracker keeps working', () => {
  const { width, height, rgba } = photo;
  const cases = [
    [640, 480, 640 * 480 * 4 - 1, /needs 1228800 bytes, got 1228799/],
    [640, 480, 640 * 480 * 4 + 4, /needs/],
    [640, 480, 640 * 480 * 3, /needs/], // RGB, not RGBA
    [480, 640, 0, /needs/],
    [0, 480, 0, /empty/],
    [640, 0, 0, /empty/],
    [0, 0, 0, /empty/],
    [4, 4, 64, /too small/],
    [7, 100, 2800, /too small/],
    [65536, 16384, 0, /too large/], // 2³² bytes: wraps to 0 in a 32-bit size
    [4294967295, 4294967295, 16, /too large/],
    [8192, 8192, 16, /too large/],
  ];
  for (const [w, h, n, re] of cases) {
    note(`${w}×${h} with ${n} bytes`, throwsClean(`${w}×${h} with ${n} bytes`, () => tracker.processRgba(w, h, new Uint8Array(n)), re));
  }
  // -1 from JS is 2³²−1 for a u32
  throwsClean('negative width', () => tracker.processRgba(-1, 10, new Uint8Array(40)), /too large/);
  // the smallest frame and a very thin one are fine (no hand)
  assert.deepEqual(JSON.parse(tracker.processRgba(8, 8, new Uint8Array(256))).hands, []);
  assert.deepEqual(JSON.parse(tracker.processRgba(8, 4000, new Uint8Array(8 * 4000 * 4).fill(200))).hands, []);
  assert.equal(JSON.parse(tracker.processRgba(width, height, rgba)).hands.length, 1, 'still finds the hand');
});

/** A per-frame joints document of `frames` frames holding the sample's first right hand. */
function jointsDoc(frames = 4, edit = () => {}) {
  const sample = JSON.parse(sampleText);
  const hand = sample.frames[0].hands.find((h) => h.handedness === 'right');
  const doc = { fps: 30, frames: Array.from({ length: frames }, () => ({ hands: [structuredClone(hand)] })) };
  edit(doc);
  return doc;
}

test('fitJoints: NaN and Infinity joints are Errors naming the frame, hand and joint', () => {
  // Decision: a non-finite joint is refused (not silently dropped): JSON.stringify writes NaN and
  // ±Infinity as null, so the message names null and where it is; a frame without a usable hand
  // should list no hand.
  for (const bad of [NaN, Infinity, -Infinity, undefined]) {
    const text = JSON.stringify(jointsDoc(4, (d) => (d.frames[2].hands[0].joints[5][1] = bad)));
    const msg = throwsClean(`joint ${bad}`, () => HandFlow.fitJoints(text), /frame 2, hand 0, joint 5/);
    assert.match(msg, /null/, msg);
    note(`joint ${bad}`, msg);
  }
  const nanScore = JSON.stringify(jointsDoc(4, (d) => (d.frames[1].hands[0].score = NaN)));
  note('score NaN', throwsClean('score NaN', () => HandFlow.fitJoints(nanScore), /frame 1, hand 0.*score is null/));
  // NaN written by a non-JSON writer is not JSON at all
  const literal = JSON.stringify(jointsDoc(2)).replace(/\[\[[-0-9.e]+,/, '[[NaN,');
  note('NaN literal', throwsClean('NaN literal', () => HandFlow.fitJoints(literal), /malformed per-frame joints JSON/));
  const huge = JSON.stringify(jointsDoc(2)).replace(/\[\[[-0-9.e]+,/, '[[1e400,');
  throwsClean('1e400', () => HandFlow.fitJoints(huge), /malformed|finite/);
  throwsClean('10 km', () => HandFlow.fitJoints(JSON.stringify(jointsDoc(3, (d) => (d.frames[0].hands[0].joints[0][0] = 1e5)))), /frame 0, hand 0, joint 0.*finite metres/);
  // the empty-hands way of saying "no hand here" is fine
  const gaps = JSON.stringify(jointsDoc(6, (d) => (d.frames[2].hands = [])));
  const f = keep(HandFlow.fitJoints(gaps));
  assert.equal(f.trackCount, 1);
});

test('malformed joints and landmark JSON objects are Errors', () => {
  const j21 = Array.from({ length: 21 }, (_, k) => [0.01 * k, 0.02 * (k % 5), 0.5]);
  const hand = (o = {}) => ({ handedness: 'right', score: 0.9, joints: j21, ...o });
  const doc = (o = {}, frames = [{ hands: [hand()] }, { hands: [hand()] }]) => JSON.stringify({ fps: 30, frames, ...o });
  const cases = [
    ['empty text', '', /malformed per-frame joints JSON/],
    ['truncated', doc().slice(0, 100), /malformed/],
    ['an array', '[]', /malformed/],
    ['an empty object', '{}', /malformed.*fps/],
    ['no frames', JSON.stringify({ fps: 30 }), /malformed.*frames/],
    ['fps a string', doc({ fps: '30' }), /malformed/],
    ['fps 0', doc({ fps: 0 }), /fps/],
    ['fps negative', doc({ fps: -30 }), /fps/],
    ['fps 1e-308', doc({ fps: 1e-308 }), /fps/],
    ['fps 1e6', doc({ fps: 1e6 }), /fps/],
    ['frames an object', doc({ frames: {} }), /malformed/],
    ['zero frames', doc({ frames: [] }), /too few frames/],
    ['one frame', doc({}, [{ hands: [hand()] }]), /too few frames/],
    ['no hands at all', doc({}, [{ hands: [] }, { hands: [] }]), /too few frames/],
    ['hands missing', doc({}, [{}, {}]), /malformed.*hands/],
    ['hands an object', doc({}, [{ hands: hand() }]), /malformed/],
    ['joints missing', doc({}, [{ hands: [{ handedness: 'left' }] }]), /malformed.*joints/],
    ['20 joints', doc({}, [{ hands: [hand({ joints: j21.slice(1) })] }]), /20 joints given, 21 expected/],
    ['22 joints', doc({}, [{ hands: [hand({ joints: [...j21, [0, 0, 0]] })] }]), /22 joints given/],
    ['a joint of 2 coordinates', doc({}, [{ hands: [hand({ joints: [[0, 0], ...j21.slice(1)] })] }]), /joint 0: 2 coordinates given, 3 expected/],
    ['a joint as an object', doc({}, [{ hands: [hand({ joints: [{ x: 0, y: 0, z: 0 }, ...j21.slice(1)] })] }]), /malformed/],
    ['a string coordinate', doc({}, [{ hands: [hand({ joints: [['0', 0, 0], ...j21.slice(1)] })] }]), /malformed/],
    ['handedness "up"', doc({}, [{ hands: [hand({ handedness: 'up' })] }]), /handedness must be "left" or "right", got "up"/],
    ['handedness missing', doc({}, [{ hands: [{ score: 1, joints: j21 }] }]), /malformed.*handedness/],
    ['score 1.5', doc({}, [{ hands: [hand({ score: 1.5 })] }]), /score must lie in \[0, 1\], got 1.5/],
    ['score -0.1', doc({}, [{ hands: [hand({ score: -0.1 })] }]), /score must lie/],
    ['deep nesting', '['.repeat(100000), /malformed|recursion/],
    ['a deep joint', doc({}, [{ hands: [hand({ joints: [JSON.parse('['.repeat(50) + ']'.repeat(50)), ...j21.slice(1)] })] }]), /malformed/],
  ];
  for (const [what, text, re] of cases) note(what, throwsClean(what, () => HandFlow.fitJoints(text), re));
  // the tracker's own output (extra fields: handedness_score, image_landmarks) is accepted as is
  const { width, height, rgba } = photo;
  const { hands } = JSON.parse(tracker.processRgba(width, height, rgba));
  const f = keep(HandFlow.fitJoints(JSON.stringify({ fps: 30, frames: [{ hands }, { hands }, { hands }] })));
  assert.equal(f.trackCount, 1, 'the tracker output fits');
});

test('fit options and sample arguments out of range are Errors (or empty), never panics', () => {
  const text = JSON.stringify(jointsDoc(10));
  for (const [stride, harmonics, re] of [
    [0, 6, /stride/],
    [3, 0, /harmonics must be/],
    [3, 17, /harmonics must be/],
    [4294967295, 6, /stride/],
    [252645136, 6, /stride/], // 17 × this wraps to 16 in a 32-bit usize
    [6000, 6, /stride/],
  ]) {
    note(`stride ${stride} harmonics ${harmonics}`, throwsClean(`stride ${stride}, harmonics ${harmonics}`, () => HandFlow.fitJoints(text, stride, harmonics), re));
  }
  throwsClean('trackHandedness(5)', () => flow.trackHandedness(5), /no track 5/);
  for (const t of [NaN, Infinity, -Infinity, 1e300, -1e300]) {
    assert.equal(flow.jointPositions(t, 0).length, 0, `jointPositions(${t})`);
    assert.equal(flow.meshPositions(t, 0).length, 0, `meshPositions(${t})`);
    assert.deepEqual(JSON.parse(flow.sampleJoints(t)).hands, [], `sampleJoints(${t})`);
  }
  assert.equal(flow.jointPositions(0.5, 99).length, 0);
  assert.equal(flow.meshNormals(0.5, -1).length, 0);
});

test('HandFlow.fromJson: malformed, truncated and out-of-range documents are Errors', () => {
  const good = flow.toJson();
  const doc = JSON.parse(good);
  const edit = (fn) => {
    const d = structuredClone(doc);
    fn(d);
    return JSON.stringify(d);
  };
  const w0 = (d) => d.tracks[0].segments[0].windows[0];
  const cases = [
    ['empty', '', /malformed HandFlow JSON/],
    ['truncated', good.slice(0, good.length >> 1), /malformed HandFlow JSON/],
    ['the joints document instead', sampleText, /malformed HandFlow JSON/],
    ['another format', edit((d) => (d.format = 'x')), /format/],
    ['version 2', edit((d) => (d.version = 2)), /unsupported HandFlow version 2/],
    ['fps 0', edit((d) => (d.fps = 0)), /fps/],
    ['harmonics 0', edit((d) => (d.harmonics = 0)), /harmonics/],
    ['harmonics 99', edit((d) => (d.harmonics = 99)), /harmonics/],
    ['extrapolation -1', edit((d) => (d.extrapolation = -1)), /extrapolation/],
    ['scale 0', edit((d) => (d.tracks[0].scale = 0)), /track 0.*scale/],
    ['handedness "up"', edit((d) => (d.tracks[0].handedness = 'up')), /malformed/],
    ['no windows', edit((d) => (d.tracks[0].segments[0].windows = [])), /at least one window/],
    ['t_end < t_start', edit((d) => (d.tracks[0].segments[0].t_end = -5)), /t_start ≤ t_end/],
    ['a coefficient short', edit((d) => w0(d).joints.pop()), /coefficients/],
    ['a NaN coefficient', edit((d) => (w0(d).joints[3] = NaN)), /malformed/],
    ['span 0', edit((d) => (w0(d).span = 0)), /span 1e-6 to 1e12 s/],
    ['vertices not a multiple', edit((d) => (w0(d).vertices = [1, 2, 3])), /multiple/],
    ['windows unsorted', edit((d) => (d.tracks[0].segments[0].windows.reverse())), /sorted/],
  ];
  for (const [what, text, re] of cases) note(`fromJson ${what}`, throwsClean(`fromJson ${what}`, () => HandFlow.fromJson(text), re));
  const back = keep(HandFlow.fromJson(good));
  assert.equal(back.trackCount, flow.trackCount, 'a good document still reads');
});

test('HandFlow.fromBytes and takeShapeFlow: damaged binary flows and wrong flows are Errors', () => {
  const good = flow.toBytes();
  const withByte = (i, v) => {
    const b = good.slice();
    b[i] = v;
    return b;
  };
  const cases = [
    ['empty', new Uint8Array(0), /magic "FHFB"/],
    ['JSON bytes', new TextEncoder().encode(flow.toJson()), /magic "FHFB"/],
    ['version 2', withByte(4, 2), /unsupported HandFlow version 2/],
    ['header length past the end', withByte(11, 0x7f), /the header needs/],
    ['a header byte changed', withByte(14, 0x7b), /malformed binary HandFlow header/],
    ['truncated', good.slice(0, good.length - 3), /coefficients after the header/],
    ['a NaN coefficient', (() => { const b = good.slice(); new DataView(b.buffer).setFloat32(b.length - 4, NaN, true); return b; })(), /coefficient/],
  ];
  for (const [what, bytes, re] of cases) note(`fromBytes ${what}`, throwsClean(`fromBytes ${what}`, () => HandFlow.fromBytes(bytes), re));
  assert.equal(keep(HandFlow.fromBytes(good)).toJson(), flow.toJson(), 'a good binary flow reads back as it was');
  // flow is an LPF fit: it has no network windows to give a shape flow
  note('takeShapeFlow on LPF', throwsClean('takeShapeFlow on LPF', () => keep(HandFlow.fromJson(flow.toJson())).takeShapeFlow(flow, 0), /taken by a learned fit, not a lpf one/));
});

test('HandTemplate: truncated and corrupt template bytes are Errors', () => {
  const good = read('models/template/hand_template.fhft');
  const tmpl = keep(new HandTemplate(good));
  assert.equal(tmpl.vertexCount, 1360);
  assert.equal(tmpl.triangleCount, 2314);
  assert.deepEqual(tmpl.toBytes(), good, 'round trip');
  const withByte = (i, v) => {
    const b = good.slice();
    b[i] = v;
    return b;
  };
  const u32At = (i, v) => {
    const b = good.slice();
    new DataView(b.buffer).setUint32(i, v, true);
    return b;
  };
  const cases = [
    ['empty', new Uint8Array(0), /truncated: magic/],
    ['3 bytes', good.subarray(0, 3), /truncated/],
    ['header only', good.subarray(0, 16), /truncated: joint/],
    ['half', good.subarray(0, good.length >> 1), /truncated/],
    ['all but the last byte', good.subarray(0, good.length - 1), /truncated: triangles/],
    ['a trailing byte', new Uint8Array([...good, 0]), /1 trailing bytes/],
    ['bad magic', withByte(0, 0x58), /bad magic/],
    ['version 2', u32At(4, 2), /version 2/],
    ['zero vertices', u32At(8, 0), /implausible sizes/],
    ['2³² − 1 triangles', u32At(12, 0xffffffff), /implausible sizes/],
    ['a NaN joint', u32At(16, 0x7fc00000), /joint 0 is not finite/],
    ['a triangle index past the end', u32At(good.length - 4, 5000), /indexes past/],
    ['a pinky of bone 200', withByte(16 + 4 * (63 + 1360 * 8), 200), /names a bone/],
  ];
  for (const [what, bytes, re] of cases) note(`template ${what}`, throwsClean(`template ${what}`, () => new HandTemplate(bytes), re));
  throwsClean('builtin("up")', () => HandTemplate.builtin('up'), /left.*right/);
  throwsClean('a left template toBytes', () => keep(HandTemplate.builtin('left')).toBytes(), /right hand/);
  assert.equal(keep(HandTemplate.builtin('right')).vertexCount, 1360);
  assert.equal(tmpl.vertexCount, 1360, 'the template parsed before the errors still works');
});

test('no error above grew the wasm memory out of bounds or broke the module', () => {
  const mem = exports.memory.buffer.byteLength;
  assert.ok(mem < 1 << 30, `wasm memory ${mem} bytes`);
  const f = keep(HandFlow.fitJoints(sampleText));
  assert.equal(f.trackCount, 2);
  console.log(`# wasm memory after the error cases: ${(mem / 2 ** 20).toFixed(1)} MiB`);
});
