// A stream whose refits run in a worker of their own (createStream's `refit: "worker"`;
// package/flow_worker.js, worker.js's 'refit' message) in headless Chromium (the package from pkg/,
// through the import map of tests/browser/pages/renderer.html): fed a frame at a time and waited for,
// its flows are the inline stream's, bit for bit (the same stride scores, the same fits), for "lpf" and
// "learned"; pushed at the camera's pace without waiting, push() only sends (its time on the page's
// thread printed against the inline refit's, not asserted: the time is the machine's), the answers
// arrive in order through onRefit, `fittedTo` a refit behind at most, and after refitIdle() the flow
// fits the newest frame; a "full" stream with both workers keeps its shape flow; reset() drops an
// answer under way; the options' errors. Needs pkg/, www/sample/joints.json, /usr/bin/chromium.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { inPage, servedSuite } from './fixtures.mjs';

const served = servedSuite({ needs: ['pkg/index.js', 'www/sample/joints.json'] });

const PAGE = () => `${served.base}/tests/browser/pages/renderer.html`;

test('refit "worker": the inline stream\'s flows, bit for bit; push() only sends; answers in order; full keeps its shape flow', { timeout: 300_000 }, async () => {
  const { result: r, problems } = await inPage(served.browser, PAGE(), async () => {
    const { init, createStream } = await import('fourier-hand-flow');
    await init();
    const sample = await (await fetch('/www/sample/joints.json')).json();
    const frames = sample.frames.map((f, i) => ({ time: 1000 + i / sample.fps, hands: f.hands }));
    const out = {};
    /** The stream's joints at the newest frame and a lead past it, every hand, as one array. */
    const joints = (s) => {
      const xs = [];
      for (const dt of [-0.3, 0, 0.03]) for (const h of s.flow.sample(s.lastFrameTime + dt)) xs.push(...h.joints);
      return xs;
    };
    for (const method of ['lpf', 'learned']) {
      const refits = [];
      const [worker, inline] = await Promise.all([createStream({ method, refit: 'worker', onRefit: (s) => refits.push(s.fittedTo) }), createStream({ method })]);
      let same = true;
      let differ = 0;
      for (const f of frames.slice(0, 70)) {
        inline.push(f);
        worker.push(f);
        await worker.refitIdle();
        if (!worker.flow !== !inline.flow) same = false;
        else if (worker.flow) {
          const a = joints(worker);
          const b = joints(inline);
          if (a.length !== b.length || a.some((x, i) => x !== b[i])) {
            same = false;
            differ = Math.max(differ, ...a.map((x, i) => Math.abs(x - b[i])));
          }
          if (worker.fittedTo !== worker.lastFrameTime) same = false;
        }
      }
      // at the camera's pace, not waiting: push() only sends the window (or has it wait)
      const pushMs = [];
      const inlineMs = [];
      const lags = [];
      const seen = refits.length;
      for (const f of frames.slice(70, 110)) {
        const t0 = performance.now();
        worker.push(f);
        pushMs.push(performance.now() - t0);
        inline.push(f);
        inlineMs.push(inline.fitMs);
        if (worker.fittedTo !== null) lags.push(Math.round((worker.lastFrameTime - worker.fittedTo) * sample.fps));
        await new Promise((res) => setTimeout(res, 1000 / 30));
      }
      await worker.refitIdle();
      const later = refits.slice(seen);
      const median = (xs) => xs.slice().sort((a, b) => a - b)[xs.length >> 1];
      out[method] = {
        inWorker: worker.refitInWorker,
        same,
        differ,
        pushMs: median(pushMs),
        inlineMs: median(inlineMs),
        refitMs: worker.refitMs,
        maxLag: Math.max(...lags),
        answers: later.length,
        ordered: later.every((t, i) => i === 0 || t > later[i - 1]),
        fittedAtEnd: worker.fittedTo === worker.lastFrameTime,
        endSame: joints(worker).every((x, i) => Math.abs(x - joints(inline)[i]) < 0.01),
        error: worker.refitError ?? worker.fitError,
      };
      // reset() with a refit under way: its answer is dropped
      worker.push(frames[110]);
      worker.reset();
      await worker.refitIdle();
      out[method].afterReset = worker.flow;
      worker.free();
      inline.free();
    }
    // full: the joint refits in one worker, the shape flow in another
    const full = await createStream({ method: 'full', refit: 'worker' });
    for (const f of frames.slice(0, 60)) full.push(f);
    await full.refitIdle();
    await full.shapeIdle();
    full.refit();
    await full.refitIdle();
    out.full = { method: full.flow?.method, inWorker: full.refitInWorker, shapeInWorker: full.shapeInWorker, error: full.refitError ?? full.fitError ?? full.shapeError };
    full.free();
    const errors = {};
    for (const [key, opts] of [
      ['raw', { method: 'raw', refit: 'worker' }],
      ['stride', { stride: 3, refit: 'worker' }],
      ['inlineShape', { method: 'full', shape: 'inline', refit: 'worker' }],
      ['bad', { refit: 'thread' }],
      ['onRefit', { onRefit: 'yes' }],
    ]) {
      try {
        (await createStream(opts)).free();
        errors[key] = 'accepted';
      } catch (e) {
        errors[key] = `${e.name}: ${e.message}`;
      }
    }
    out.errors = errors;
    return out;
  });
  for (const m of ['lpf', 'learned']) {
    const x = r[m];
    console.log(`# refit "worker", ${m}: push() ${x.pushMs.toFixed(2)} ms on the page's thread against the inline refit's ${x.inlineMs.toFixed(2)} ms; the worker's refit ${x.refitMs.toFixed(1)} ms; ${x.answers} answers to 40 pushes, the flow at most ${x.maxLag} frames behind`);
    assert.equal(x.inWorker, true, m);
    assert.ok(x.same, `${m}: fed a frame at a time, the worker's flows are the inline stream's (at most ${x.differ} apart)`);
    assert.ok(x.answers >= 1 && x.ordered, `${m}: ${x.answers} answers, in order`);
    assert.ok(x.maxLag <= 2 * 40, `${m}: lag ${x.maxLag} frames`);
    assert.ok(x.fittedAtEnd, `${m}: after refitIdle() the flow fits the newest frame`);
    assert.ok(x.endSame, `${m}: and is, within 1 cm, the inline stream's (its stride scores saw fewer frames)`);
    assert.equal(x.error, null);
    assert.equal(x.afterReset, null, `${m}: reset() dropped the answer under way`);
  }
  assert.deepEqual(r.full, { method: 'full', inWorker: true, shapeInWorker: true, error: null });
  assert.match(r.errors.raw, /^TypeError: createStream: refit "worker" is for the methods "lpf", "learned" and "full"/);
  assert.match(r.errors.stride, /^TypeError: createStream: refit "worker" takes stride "auto", got 3/);
  assert.match(r.errors.inlineShape, /^TypeError: createStream: a "full" stream refits in a worker with its shape flow in a worker too/);
  assert.match(r.errors.bad, /^TypeError: createStream: refit must be "worker" or "inline", got "thread"/);
  assert.match(r.errors.onRefit, /^TypeError: createStream: onRefit must be a function, got string/);
  assert.deepEqual(problems, []);
});
