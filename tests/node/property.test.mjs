// Property tests of the package's two document readers, fromMediaPipe (package/mediapipe.js) and
// jointsDocument (package/frames.js, what fit() and streams place frames with), on random
// documents from a seeded PRNG: valid documents (tasks-vision and legacy MediaPipe results; frames
// with and without times, nested / flat / typed joints, frames sharing a slot) mutated at random
// places into garbage (NaN, ±Infinity, ±1e308, subnormals, wrong types, Symbols, BigInts,
// null-prototype objects, nested nulls, holes, sparse arrays of length 2³² − 1, dense arrays of a
// million entries) plus extreme frame rates and times. Every call must either return a
// well-formed result (finite numbers, 21 joints of 3, a bounded grid, no holes; what
// fromMediaPipe returns is accepted by jointsDocument) or throw an Error whose message names the
// function and is not one of the engine's own (a TypeError from deep inside: "Cannot read
// properties of undefined", "Cannot convert a Symbol value to a string", ...). Nothing is timed;
// a call that hangs fails the test through its timeout.
//   FHF_PROPERTY_CASES (2000 per reader), FHF_PROPERTY_SEED (a fixed default: reproducible)
// Needs pkg/ (only its JS: these readers need no wasm).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const url = (p) => pathToFileURL(path.join(repo, 'pkg', p)).href;
// fromMediaPipe places joints with the core's camera model (wasm.placeJoints): init() first
const { init, fromMediaPipe } = await import(url('index.js'));
await init();
const { jointsDocument, MAX_SLOTS, MIN_FPS, MAX_FPS } = await import(url('frames.js'));

const CASES = Number(process.env.FHF_PROPERTY_CASES ?? 2000);
const SEED = Number(process.env.FHF_PROPERTY_SEED ?? 0x5eed1e55);

/** mulberry32: a small seeded PRNG, uniform in [0, 1). */
function prng(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

function tools(rand) {
  const int = (n) => Math.floor(rand() * n);
  const pick = (xs) => xs[int(xs.length)];
  const chance = (p) => rand() < p;
  const sparse = (n) => {
    const a = [];
    a.length = n;
    return a;
  };
  /** Something that should not be where it lands. */
  const garbage = (depth = 0) => {
    const leaves = [
      () => NaN, () => Infinity, () => -Infinity, () => -0, () => 0, () => 1e308, () => -1e308, () => 5e-324, () => 2 ** 53 + 1,
      () => (rand() - 0.5) * 10 ** int(12), () => null, () => undefined, () => true, () => '', () => 'left', () => 'Left', () => 'Right',
      () => '30', () => 'NaN', () => Symbol('garbage'), () => 10n, () => Object.create(null), () => ({}), () => [], () => [null],
      () => new Date(0), () => new Float32Array(63).fill(NaN), () => new Uint8Array(5), () => function notData() {},
      () => sparse(pick([3, 21, 63, 2 ** 32 - 1])), () => ({ length: 3, 0: 1, 1: 2, 2: 3 }), () => ({ x: 1, y: 2, z: 3 }),
      () => ({ valueOf: () => 1 }), () => ({ toString: () => 'left' }),
    ];
    if (depth < 2 && chance(0.2)) return Array.from({ length: int(4) }, () => garbage(depth + 1));
    if (depth < 2 && chance(0.1)) return { [pick(['x', 'hands', 'joints', 'time', 'score', 'categoryName'])]: garbage(depth + 1) };
    return pick(leaves)();
  };
  /** A random place in `root` (object keys, array indices), replaced, deleted, holed or made huge. */
  const mutate = (root) => {
    let parent = null;
    let key = null;
    let node = root;
    for (let d = 0; d < 8 && node && typeof node === 'object' && !ArrayBuffer.isView(node); d++) {
      const keys = Object.keys(node);
      if (!keys.length || (parent && chance(0.25))) break;
      parent = node;
      key = pick(keys);
      node = node[key];
    }
    if (!parent) return garbage();
    const what = rand();
    if (what < 0.6) parent[key] = garbage();
    else if (what < 0.75) delete parent[key]; // a hole in an array, a missing field in an object
    else if (what < 0.85 && Array.isArray(parent[key])) parent[key].length = pick([0, 1, 20, 22, 62, 64, 2 ** 32 - 1]);
    else if (what < 0.9) parent[key] = [parent[key]]; // wrapped once more
    else if (typeof parent[key] === 'number') parent[key] = pick([NaN, Infinity, -Infinity, 1e308, -1e308, 1e-300, parent[key] * 1e300]);
    else parent[key] = null;
    return root;
  };
  return { int, pick, chance, sparse, garbage, mutate };
}

// ---------------------------------------------------------------------------------------------
// well-formed results

const finite3 = (p) => Array.isArray(p) && p.length === 3 && p.every((v) => typeof v === 'number' && Number.isFinite(v));
const joints21 = (j) => Array.isArray(j) && j.length === 21 && Object.keys(j).length === 21 && j.every(finite3);

function checkHandOut(h, where, { mediapipe = false } = {}) {
  assert.ok(h && typeof h === 'object', `${where}: a hand object`);
  assert.ok(h.handedness === 'left' || h.handedness === 'right', `${where}: handedness ${String(h.handedness)}`);
  assert.ok(typeof h.score === 'number' && h.score >= 0 && h.score <= 1, `${where}: score ${String(h.score)}`);
  assert.ok(joints21(h.joints), `${where}: joints are 21 × 3 finite numbers`);
  if (mediapipe) {
    assert.equal(h.handednessScore, h.score);
    assert.ok(joints21(h.imageLandmarks), `${where}: imageLandmarks are 21 × 3 finite numbers`);
  }
}

function checkDocument(out, frames) {
  const { doc, timeOffset, merged } = out;
  assert.ok(Number.isFinite(doc.fps) && doc.fps >= MIN_FPS && doc.fps <= MAX_FPS, `fps ${doc.fps}`);
  assert.ok(Array.isArray(doc.frames) && doc.frames.length <= MAX_SLOTS, `${doc.frames.length} slots`);
  assert.ok(Number.isFinite(timeOffset), `timeOffset ${timeOffset}`);
  const n = Array.isArray(frames) ? frames.length : frames.frames.length;
  assert.ok(Number.isInteger(merged) && merged >= 0 && merged <= n, `merged ${merged} of ${n}`);
  assert.equal(Object.keys(doc.frames).length, doc.frames.length, 'no holes in the grid');
  doc.frames.forEach((f, i) => {
    assert.ok(f && Array.isArray(f.hands) && Object.keys(f.hands).length === f.hands.length, `slot ${i}: {hands: [...]}, no holes`);
    f.hands.forEach((h, k) => checkHandOut(h, `slot ${i}, hand ${k}`));
  });
}

function checkMediaPipe(out, results, time) {
  const n = [results.landmarks, results.multiHandLandmarks].find(Array.isArray)?.length ?? 0;
  assert.ok(out && Array.isArray(out.hands) && out.hands.length <= n && Object.keys(out.hands).length === out.hands.length, 'hands: one per input hand, no holes');
  out.hands.forEach((h, k) => checkHandOut(h, `hand ${k}`, { mediapipe: true }));
  if ('time' in out) assert.ok(Number.isFinite(out.time) && out.time === time, `time ${String(out.time)}`);
  // what fromMediaPipe returns is a frame the fit takes
  checkDocument(jointsDocument([out], 30), [out]);
}

/** The engine's own errors: a reader that lets garbage reach them is not checking its input. */
const ENGINE = /Cannot read prop|Cannot set prop|is not a function|is not iterable|is not a constructor|Cannot convert|Cannot mix BigInt|Do not know how to serialize|undefined is not|null is not|Invalid array length|Maximum call stack|out of memory|Invalid typed array length/i;

/** Runs `fn` on `input`; a failure description, or null when it behaved. */
function judge(fn, input, prefix, check) {
  let out;
  try {
    out = fn();
  } catch (e) {
    if (!(e instanceof Error)) return `threw a non-Error ${String(e)}`;
    if (ENGINE.test(e.message) || !e.message.startsWith(prefix)) return `threw ${e.constructor.name}: ${e.message}`;
    return null;
  }
  try {
    check(out, input);
  } catch (e) {
    return `returned a malformed result: ${e.message}`;
  }
  return null;
}

/** A short description of an input, for the failure report (Symbols and BigInts included). */
function describe(v, depth = 0) {
  if (typeof v === 'symbol' || typeof v === 'bigint' || typeof v === 'function') return String(v);
  if (v === null || typeof v !== 'object') return typeof v === 'string' ? JSON.stringify(v) : String(v);
  if (depth > 3) return '…';
  if (ArrayBuffer.isView(v)) return `${v.constructor.name}(${v.length})`;
  if (Array.isArray(v)) {
    const shown = Object.keys(v).length;
    return shown < v.length && v.length > 8 ? `[sparse length ${v.length}, ${shown} set]` : `[${Array.from({ length: Math.min(v.length, 4) }, (_, i) => (i in v ? describe(v[i], depth + 1) : '<hole>')).join(', ')}${v.length > 4 ? `, … (${v.length})` : ''}]`;
  }
  const keys = Object.keys(v).slice(0, 6);
  return `{${keys.map((k) => `${k}: ${describe(v[k], depth + 1)}`).join(', ')}}`;
}

// ---------------------------------------------------------------------------------------------
// valid documents

function validLandmarks(t, metres) {
  return Array.from({ length: 21 }, () => {
    const p = metres ? { x: (t.int(200) - 100) / 2000, y: (t.int(200) - 100) / 2000, z: (t.int(200) - 100) / 4000 } : { x: 0.3 + t.int(400) / 1000, y: 0.3 + t.int(400) / 1000, z: (t.int(100) - 50) / 1000 };
    if (t.chance(0.05)) delete p.z;
    return p;
  });
}

function validMediaPipe(t) {
  const n = t.int(4);
  const cat = () => ({ categoryName: t.pick(['Left', 'Right']), score: t.int(1001) / 1000, index: t.int(2) });
  if (t.chance(0.3)) {
    return {
      multiHandLandmarks: Array.from({ length: n }, () => validLandmarks(t, false)),
      multiHandWorldLandmarks: Array.from({ length: n }, () => validLandmarks(t, true)),
      multiHandedness: Array.from({ length: n }, () => ({ label: t.pick(['Left', 'Right']), score: t.int(1001) / 1000 })),
    };
  }
  return {
    landmarks: Array.from({ length: n }, () => validLandmarks(t, false)),
    worldLandmarks: Array.from({ length: n }, () => validLandmarks(t, true)),
    [t.chance(0.9) ? 'handedness' : 'handednesses']: Array.from({ length: n }, () => [cat()]),
  };
}

function validJoints(t) {
  const flat = Array.from({ length: 63 }, (_, i) => (i % 3 === 2 ? 0.4 + t.int(100) / 1000 : (t.int(200) - 100) / 1000));
  switch (t.int(4)) {
    case 0: return new Float32Array(flat);
    case 1: return flat;
    case 2: return new Float64Array(flat);
    default: return Array.from({ length: 21 }, (_, i) => flat.slice(3 * i, 3 * i + 3));
  }
}

function validFrames(t) {
  const n = t.int(t.chance(0.1) ? 400 : 12);
  const timed = t.chance(0.6);
  const fps = t.pick([30, 60, 15, 1, 29.97, 1000]);
  let time = t.pick([0, 12.5, -3, 1e6, 1e9]);
  const frames = [];
  for (let i = 0; i < n; i++) {
    const hands = Array.from({ length: t.int(3) }, () => {
      const h = { handedness: t.pick(['left', 'right', 'Left', 'RIGHT']), joints: validJoints(t) };
      if (t.chance(0.7)) h.score = t.int(1001) / 1000;
      return h;
    });
    const f = { hands };
    if (timed) {
      f.time = time;
      time += t.chance(0.1) ? 0 : t.chance(0.1) ? (1 + t.int(5)) / fps : 1 / fps; // shared slots and gaps
    }
    frames.push(f);
  }
  const asDoc = t.chance(0.3);
  const fpsArg = t.chance(timed ? 0.5 : 0.9) ? t.pick([fps, fps, 30, MIN_FPS, MAX_FPS, MIN_FPS * 0.999, MAX_FPS * 1.001, 0, -30, NaN, Infinity, 1e308, 5e-324, '30']) : undefined;
  return asDoc ? { input: { fps: fpsArg, frames }, fps: undefined } : { input: frames, fps: fpsArg };
}

/** Hand-picked extremes next to the random ones: huge, sparse and overflowing inputs. */
function extremeFrames(t) {
  const hand = () => ({ handedness: 'left', joints: validJoints(t) });
  const cases = [
    () => ({ input: Array.from({ length: 200_000 }, () => ({ hands: [] })), fps: 30 }),
    () => ({ input: Array.from({ length: MAX_SLOTS + 1 }, () => ({ hands: [] })), fps: 30 }),
    () => ({ input: t.sparse(2 ** 32 - 1), fps: 30 }),
    () => ({ input: Object.assign(t.sparse(2 ** 32 - 1), { 0: { time: 0, hands: [] } }), fps: undefined }),
    () => ({ input: [{ hands: t.sparse(2 ** 32 - 1) }], fps: 30 }),
    () => ({ input: [{ time: 0, hands: [hand()] }, { time: 1e308, hands: [hand()] }], fps: undefined }),
    () => ({ input: [{ time: -1e308, hands: [hand()] }, { time: 1e308, hands: [] }], fps: 30 }),
    () => ({ input: [{ time: 0, hands: [hand()] }, { time: 5e-324, hands: [hand()] }], fps: undefined }),
    () => ({ input: [{ time: 0, hands: [hand()] }, { time: 1e-300, hands: [hand()] }], fps: undefined }),
    () => ({ input: [{ time: 1e15, hands: [hand()] }, { time: 1e15 + 0.125, hands: [hand()] }], fps: undefined }),
    () => ({ input: Array.from({ length: 50_000 }, (_, i) => ({ time: i * 1e-6, hands: [hand(), hand()] })), fps: 30 }),
    () => ({ input: [{ time: 0, hands: [hand()] }, { time: 3.6e6, hands: [hand()] }], fps: 30 }),
    () => ({ input: [{ time: 0, hands: Array.from({ length: 100_000 }, hand) }], fps: 30 }),
    () => ({ input: [{ hands: [{ handedness: 'left', joints: t.sparse(63) }] }], fps: 30 }),
    () => ({ input: [{ hands: [{ handedness: 'left', joints: Object.assign(t.sparse(21), { 0: [0, 0, 1] }) }] }], fps: 30 }),
    () => ({ input: [{ hands: [{ handedness: 'left', joints: new Float32Array(63).fill(3.5e38 * 10) }] }], fps: 30 }),
    () => ({ input: { fps: 30, frames: { length: 3 } }, fps: undefined }),
  ];
  return cases.map((c) => c());
}

function extremeMediaPipe(t) {
  const one = () => validMediaPipe(t);
  const withHands = () => {
    let r;
    do r = one();
    while (!(r.landmarks ?? r.multiHandLandmarks).length);
    return r;
  };
  const list = (r) => r.landmarks ?? r.multiHandLandmarks;
  const world = (r) => r.worldLandmarks ?? r.multiHandWorldLandmarks;
  const cases = [
    () => ({ results: { landmarks: t.sparse(2 ** 32 - 1), worldLandmarks: t.sparse(2 ** 32 - 1), handedness: t.sparse(2 ** 32 - 1) } }),
    () => {
      const r = withHands();
      list(r)[0] = Object.assign(t.sparse(21), { 0: { x: 0.5, y: 0.5 } });
      return { results: r };
    },
    () => {
      const r = withHands();
      world(r)[0].forEach((p) => (p.x = 1e300));
      return { results: r };
    },
    () => {
      const r = withHands();
      list(r)[0].forEach((p) => (p.x = 1e300));
      return { results: r };
    },
    () => ({ results: withHands(), width: 1e308, height: 1e308 }),
    () => ({ results: withHands(), width: 5e-324, height: 5e-324 }),
    () => ({ results: withHands(), time: NaN }),
    () => ({ results: withHands(), time: Infinity }),
    () => ({ results: withHands(), time: '1.5' }),
    () => ({ results: withHands(), time: Symbol('t') }),
    () => ({ results: withHands(), hfov: 178.999999 }),
    () => ({ results: withHands(), hfov: 1.0000001 }),
    () => {
      const r = withHands();
      const n = 100_000;
      const lm = list(r)[0];
      const w = world(r)[0];
      const sides = ['handedness', 'handednesses', 'multiHandedness'].find((k) => r[k]);
      const side = r[sides][0];
      if (r.landmarks) Object.assign(r, { landmarks: Array(n).fill(lm), worldLandmarks: Array(n).fill(w), [sides]: Array(n).fill(side) });
      else Object.assign(r, { multiHandLandmarks: Array(n).fill(lm), multiHandWorldLandmarks: Array(n).fill(w), [sides]: Array(n).fill(side) });
      return { results: r };
    },
    () => {
      const r = withHands();
      list(r)[0] = Array(1_000_000).fill({ x: 0.5, y: 0.5, z: 0 });
      return { results: r };
    },
    () => {
      // every landmark on one point: the placement is degenerate (half a metre in front)
      const r = withHands();
      list(r)[0].forEach((p) => Object.assign(p, { x: 0.5, y: 0.5, z: 0 }));
      world(r)[0].forEach((p) => Object.assign(p, { x: 0, y: 0, z: 0 }));
      return { results: r };
    },
  ];
  return cases.map((c) => c());
}

// ---------------------------------------------------------------------------------------------

function report(name, failures, cases) {
  if (failures.length) {
    console.log(`# ${name}: ${failures.length} of ${cases} inputs misbehaved; the first:\n${failures.slice(0, 8).map((f) => `#   ${f}`).join('\n')}`);
  } else {
    console.log(`# ${name}: ${cases} inputs, each a well-formed result or an Error naming the reader`);
  }
  assert.deepEqual(failures.slice(0, 8), []);
}

test('fromMediaPipe: random and garbage results give well-formed frames or a clear Error', { timeout: 300_000 }, () => {
  const t = tools(prng(SEED));
  const failures = [];
  let returned = 0;
  const run = ({ results, ...opts }, label) => {
    const options = { width: 640, height: 480, ...opts };
    const why = judge(() => fromMediaPipe(results, options), results, 'fromMediaPipe:', (out) => checkMediaPipe(out, results, options.time));
    if (why) failures.push(`${label}: ${why} — options ${describe(options)}, results ${describe(results)}`.slice(0, 600));
  };
  for (const [i, c] of extremeMediaPipe(t).entries()) run(c, `extreme ${i}`);
  for (let i = 0; i < CASES; i++) {
    const results = validMediaPipe(t);
    const options = {};
    if (t.chance(0.3)) options.time = t.chance(0.7) ? t.int(1e6) / 1000 : t.garbage();
    if (t.chance(0.1)) options.mirrored = t.garbage();
    if (t.chance(0.15)) options.hfov = t.chance(0.5) ? t.pick([1, 2, 60, 120, 178, 179]) : t.garbage();
    if (t.chance(0.15)) options.width = t.garbage();
    if (t.chance(0.15)) options.height = t.pick([1, 1e4, 1e308, t.garbage()]);
    let mutated = results;
    for (let k = t.chance(0.3) ? 0 : 1 + t.int(3); k > 0; k--) mutated = t.mutate(mutated);
    const before = failures.length;
    run({ results: mutated, ...options }, `case ${i}`);
    if (failures.length === before) {
      try {
        fromMediaPipe(mutated, { width: 640, height: 480, ...options });
        returned++;
      } catch {
        // counted above
      }
    }
  }
  console.log(`# fromMediaPipe: ${returned} of ${CASES} random inputs returned frames (the others threw clear Errors)`);
  assert.ok(returned > CASES / 10, 'the generator still makes valid results');
  report('fromMediaPipe', failures, CASES);
});

test('jointsDocument: random and garbage frames give a well-formed grid or a clear Error', { timeout: 300_000 }, () => {
  const t = tools(prng(SEED ^ 0x9e3779b9));
  const failures = [];
  let returned = 0;
  const run = ({ input, fps }, label) => {
    let ok = false;
    const why = judge(() => jointsDocument(input, fps), input, 'fit:', (out) => {
      checkDocument(out, input);
      ok = true;
    });
    if (why) failures.push(`${label}: ${why} — fps ${describe(fps)}, frames ${describe(input)}`.slice(0, 600));
    return ok;
  };
  for (const [i, c] of extremeFrames(t).entries()) run(c, `extreme ${i}`);
  for (let i = 0; i < CASES; i++) {
    const c = validFrames(t);
    for (let k = t.chance(0.3) ? 0 : 1 + t.int(3); k > 0; k--) c.input = t.mutate(c.input);
    if (run(c, `case ${i}`)) returned++;
  }
  console.log(`# jointsDocument: ${returned} of ${CASES} random inputs returned a grid (the others threw clear Errors)`);
  assert.ok(returned > CASES / 10, 'the generator still makes valid frames');
  report('jointsDocument', failures, CASES);
});
