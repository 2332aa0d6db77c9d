// createStream in Node through the simulated pipeline of ./stream-sim.mjs (a 30 fps synthetic stream,
// Ψ's latency simulated, push() timed for real, a 60 Hz display). Reported: end-to-end latency (capture → first
// display of a mesh with that frame), the age of the displayed pose, and its error against the true pose at
// display time with lead 0 and with lead.
import { test, before } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { repo, loadClip, run as simulate, PSI_LATENCY, WARMUP } from './stream-sim.mjs';

const { init, createStream, MAX_LEAD } = await import(pathToFileURL(path.join(repo, 'pkg/index.js')).href);
const LEADS = [0, 1 / 30, 0.05, 0.066, 0.1];

let clip;
let observed;

before(async () => {
  await init();
  clip = loadClip();
  observed = clip.observed;
});

const run = (opts) => simulate(clip, opts);

test('stream: lead against the pipeline latency (displayed pose vs the true pose at display time)', { timeout: 600_000 }, async () => {
  const scenarios = [
    { input: 'noisy', speed: 1 },
    { input: 'noisy', speed: 2 },
    { input: 'clean', speed: 1 },
  ];
  const rows = [];
  for (const sc of scenarios) for (const lead of LEADS) rows.push(await run({ ...sc, lead }));
  for (const lead of [0, 1 / 30, 0.05]) rows.push(await run({ input: 'noisy', speed: 1, lead, method: 'learned' }));
  const mm = (x) => (1000 * x).toFixed(1);
  console.log(`# 30 fps stream from fhf synth (seed 4), Ψ latency ${PSI_LATENCY * 1000} ms (simulated), 60 Hz display, window 2 s, after ${WARMUP} s; MPJPE of the right hand`);
  console.log('# input  speed  method   lead ms  MPJPE mm  p90 mm  pose age ms  push (refit) ms mean/p90  sample ms  capture→display ms');
  for (const r of rows) {
    console.log(`# ${r.input.padEnd(6)} ${String(r.speed).padStart(4)}×  ${r.method.padEnd(7)} ${(r.lead * 1000).toFixed(0).padStart(7)}  ${mm(r.mpjpe).padStart(8)}  ${mm(r.p90).padStart(6)}  ${(r.age * 1000).toFixed(1).padStart(11)}  ${r.pushMs.toFixed(2).padStart(10)} / ${r.pushP90.toFixed(2).padEnd(6)}  ${r.sampleMs.toFixed(3).padStart(9)}  ${(r.e2e * 1000).toFixed(1).padStart(6)}`);
  }
  const at = (input, speed, lead, method = 'lpf') => rows.find((r) => r.input === input && r.speed === speed && r.lead === lead && r.method === method);
  assert.ok(rows.every((r) => r.displays > 300 && Number.isFinite(r.mpjpe)), 'enough displays compared');
  assert.ok(at('clean', 1, 0.05).age < at('clean', 1, 0).age - 0.04, 'lead 50 ms shows a pose ~50 ms younger');
  // the Fourier extrapolation hides latency: clearly on clean joints, ...
  assert.ok(at('clean', 1, 0.05).mpjpe < 0.75 * at('clean', 1, 0).mpjpe, `clean: lead 50 ms ${mm(at('clean', 1, 0.05).mpjpe)} mm vs lead 0 ${mm(at('clean', 1, 0).mpjpe)} mm`);
  // ... by about a frame on fast noisy motion, while extrapolating a noisy window's edge further costs accuracy
  assert.ok(at('noisy', 2, 1 / 30).mpjpe < at('noisy', 2, 0).mpjpe, 'noisy, 2×: one frame of lead helps');
  assert.ok(at('noisy', 1, 1 / 30).mpjpe < 1.25 * at('noisy', 1, 0).mpjpe, 'noisy, 1×: one frame of lead costs little');
});

test('stream: pushAll is the pushes with one refit, and all or nothing', async () => {
  const frames = Array.from({ length: 50 }, (_, i) => ({ time: 20 + i / 30, hands: observed.frames[2 * i].hands }));
  const one = await createStream({ window: 1, lead: 0.02 });
  const all = await createStream({ window: 1, lead: 0.02 });
  for (const f of frames) one.push(f);
  let refits = 0;
  const refit = all.refit.bind(all);
  all.refit = () => (refits++, refit());
  all.pushAll(frames.slice(0, 20));
  all.pushAll(frames.slice(20));
  assert.equal(refits, 2, 'one refit per pushAll');
  assert.deepEqual(all.frames.map((f) => f.time), one.frames.map((f) => f.time), 'the same window kept');
  for (const t of [20.6, 21.2, all.evalTime()]) {
    const a = all.joints(t, 'right');
    const b = one.joints(t, 'right');
    assert.ok(a && b && a.every((v, k) => Math.abs(v - b[k]) < 1e-6), `same flow at ${t}`);
  }
  // a bad frame anywhere: nothing is added, the flow stays
  const before = all.frames.length;
  const flow = all.flow;
  const next = all.lastFrameTime + 1 / 30;
  assert.throws(() => all.pushAll([{ time: next, hands: [] }, { time: next, hands: [] }]), /pushAll: frame 1: frame times must increase/);
  assert.throws(() => all.pushAll([{ time: next, hands: [{ joints: [1, 2] }] }]), /pushAll: frame 0/);
  assert.throws(() => all.pushAll({ time: next, hands: [] }), /must be an array/);
  assert.equal(all.frames.length, before);
  assert.equal(all.flow, flow, 'the flow is untouched');
  assert.equal(all.pushAll([]), flow, 'nothing to add: no refit');
  one.free();
  all.free();
});

test('stream: raw shows the newest frame as it is, no lead', async () => {
  const s = await createStream({ window: 1, lead: 0.05, method: 'raw' });
  assert.equal(s.method, 'raw');
  const frames = Array.from({ length: 20 }, (_, i) => ({ time: 5 + i / 30, hands: observed.frames[3 * i].hands }));
  s.pushAll(frames);
  const last = frames[frames.length - 1];
  assert.equal(s.evalTime(), last.time, 'raw: no lead');
  assert.equal(s.evalTime(last.time + 1), last.time);
  const got = s.joints(undefined, last.hands[0].handedness);
  const want = last.hands[0].joints.flat();
  assert.ok(got && got.every((v, k) => Math.abs(v - want[k]) < 1e-5), 'the newest frame\'s joints');
  s.free();
});

test('stream: frames, window, lead and evalTime', async () => {
  const s = await createStream({ window: 1, lead: 0.05 });
  assert.equal(s.flow, null);
  assert.equal(s.evalTime(3), null);
  assert.deepEqual(s.sample(3), { time: null, hands: [] });
  const hands = (i) => observed.frames[4 * i].hands;
  s.push({ time: 10, hands: hands(0) });
  assert.equal(s.flow, null, 'one frame: no flow yet');
  s.push({ time: 10 + 1 / 30, hands: hands(1) });
  assert.ok(s.flow, `two frames fit (${s.fitError})`);
  for (let i = 2; i < 60; i++) s.push({ time: 10 + i / 30, hands: hands(i) });
  const last = 10 + 59 / 30;
  assert.equal(s.lastFrameTime, last);
  assert.ok(s.frames[0].time >= last - 1 - 1e-9 && s.frames.length <= 31, `window keeps ${s.frames.length} frames`);
  assert.equal(s.evalTime(last - 0.5), last - 0.5, 'before the newest frame + lead: now itself');
  assert.equal(s.evalTime(last + 1), last + 0.05, 'capped at newest + lead');
  assert.equal(s.evalTime(), last + 0.05);
  assert.equal(s.sample(last + 1).hands.length, 1);
  assert.ok(s.positions(last + 1, 'right')?.length === 3 * 1360);
  assert.equal(s.boneMatrices(last + 1, 'right').length, 320);
  assert.equal(s.joints(last + 1, 'left'), null);
  assert.throws(() => s.push({ time: last, hands: [] }), /must increase/);
  assert.throws(() => s.push({ hands: [] }), /finite time/);
  assert.throws(() => (s.lead = 1), new RegExp(`\\[0, ${MAX_LEAD}\\]`));
  await assert.rejects(createStream({ lead: -1 }), /lead must be in/);
  await assert.rejects(createStream({ method: 'fourier' }), /method must be "raw", "lpf", "learned" or "full"/);
  // `shape` is method "full"'s, and Node has no module workers: its full streams shape inline
  await assert.rejects(createStream({ method: 'lpf', shape: 'inline' }), /shape is for the method "full"/);
  await assert.rejects(createStream({ method: 'full', shape: 'gpu' }), /shape must be "worker" or "inline"/);
  await assert.rejects(createStream({ method: 'full', shape: 'worker' }), /shape "worker" needs module workers/);
  await assert.rejects(createStream({ method: 'full', shapeInterval: 1 }), /shapeInterval is for a full stream that shapes in a worker/);
  // `refit: "worker"` needs module workers too; inline, onRefit is called inside push() after each refit
  await assert.rejects(createStream({ refit: 'worker' }), /refit "worker" needs module workers/);
  await assert.rejects(createStream({ refit: 'gpu' }), /refit must be "worker" or "inline"/);
  await assert.rejects(createStream({ onRefit: 1 }), /onRefit must be a function, got number/);
  const seen = [];
  const told = await createStream({ refit: 'inline', onRefit: (x) => seen.push([x.flow !== null, x.fittedTo]) });
  assert.equal(told.refitInWorker, false);
  const t0 = last + 5;
  told.push({ time: t0, hands: s.frames.at(-1).hands });
  told.push({ time: t0 + 1 / 30, hands: s.frames.at(-1).hands });
  assert.deepEqual(seen, [[false, null], [true, t0 + 1 / 30]], 'one call per refit, the second with its flow, fitted to the newest frame');
  await told.refitIdle();
  told.free();
  const full = await createStream({ method: 'full' });
  assert.equal(full.shapeInWorker, false);
  assert.equal(full.shapeAge, null);
  await full.shapeIdle();
  full.free();
  // frames without hands: the flow ends, sampling goes null after the extrapolation
  for (let i = 1; i <= 40; i++) s.push({ time: last + i / 30, hands: [] });
  assert.equal(s.joints(last + 40 / 30, 'right'), null);
  s.reset();
  assert.equal(s.flow, null);
  assert.equal(s.lastFrameTime, null);
});

test('stream: a learned or full stream keeps a whole network window at a low frame rate', async () => {
  // 12 fps: the stride nearest 0.1 s is 2, so a network window is 32 frames, 2.67 s, longer than the 2 s asked
  const { wasm } = await import(pathToFileURL(path.join(repo, 'pkg/index.js')).href);
  const need = wasm.learnedWindowSeconds(12);
  assert.ok(Math.abs(need - 32 / 12) < 1e-9, `${need} s`);
  const sample = JSON.parse((await import('node:fs')).readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8'));
  const frames = sample.frames.slice(0, 48).map((f, i) => ({ time: 100 + i / 12, hands: f.hands }));
  const [lpf, full] = await Promise.all([createStream({ window: 2 }), createStream({ window: 2, method: 'full' })]);
  lpf.pushAll(frames);
  full.pushAll(frames);
  const kept = (s) => s.frames[s.frames.length - 1].time - s.frames[0].time;
  assert.ok(Math.abs(kept(lpf) - 2) < 1 / 12, `LPF keeps its 2 s (${kept(lpf)})`);
  // at most the window for a rate 10 % either side (the fit's rate is the median step) and a frame and a half
  const most = Math.max(...[0.9, 1, 1.1].map((k) => wasm.learnedWindowSeconds(12 * k))) + 1.5 / 12;
  assert.ok(kept(full) >= need && kept(full) <= most, `full keeps one network window (${kept(full)} s, ${need} needed, ${most} at most)`);
  assert.equal(full.flow.method, 'full');
  assert.ok(full.flow.hasShapeFlow, 'the shape flow network refined a window');
  lpf.free();
  full.free();
});
