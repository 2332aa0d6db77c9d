// A "full" stream in headless Chromium (the package from pkg/, through the import map of
// tests/browser/pages/renderer.html), where its shape flow runs in a worker (createStream's
// `shape: "worker"`, the browser default; package/flow_worker.js): after the worker has fitted the
// window, a refit takes its shape flow and draws the mesh an inline "full" stream draws for the same
// frames (the displacement resampled in the same windows); later pushes keep the shape flow, `shapeAge`
// behind (a window goes to the worker every `shapeInterval`, 0.5 s of frames); push() costs what a "learned" push does (printed, not asserted: the time is the machine's);
// free() stops the worker; a bad `shape` is a TypeError. And fit()'s learned and full fits, which run in a worker
// of their own in browsers: the flow fitSync gives, bit for bit, with the page's thread free meanwhile (the
// longest gap between 5 ms timer ticks, against the inline fit's). Needs pkg/, www/sample/joints.json, /usr/bin/chromium.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { inPage, servedSuite } from './fixtures.mjs';

const served = servedSuite({ needs: ['pkg/index.js', 'www/sample/joints.json'] });

const PAGE = () => `${served.base}/tests/browser/pages/renderer.html`;

test('a full stream shapes in its worker and draws the inline full stream\'s mesh', { timeout: 300_000 }, async () => {
  const { result: r, problems } = await inPage(served.browser, PAGE(), async () => {
    const { init, createStream } = await import('fourier-hand-flow');
    await init();
    const sample = await (await fetch('/www/sample/joints.json')).json();
    // the sample's frames on a clock of their own (1000 s on), as a tracker's capture times are
    const frames = sample.frames.map((f, i) => ({ time: 1000 + i / sample.fps, hands: f.hands }));
    const [worker, inline, learned] = await Promise.all([
      createStream({ method: 'full' }),
      createStream({ method: 'full', shape: 'inline' }),
      createStream({ method: 'learned' }),
    ]);
    const out = { inWorker: worker.shapeInWorker, inlineInWorker: inline.shapeInWorker };
    const first = frames.slice(0, 60);
    for (const s of [worker, inline, learned]) s.pushAll(first);
    out.beforeAnswer = worker.flow.method;
    await worker.shapeIdle();
    worker.refit(); // takes the answer for these frames (and offers them again)
    out.afterAnswer = worker.flow.method;
    out.fits = worker.shapeFits;
    out.shapeMs = worker.shapeMs;
    out.age = worker.shapeAge;
    // the meshes at the newest frames and a lead past them, right hand
    const worst = (a, b) => {
      let w = 0;
      for (const dt of [-0.5, -0.2, 0, 0.03]) {
        const t = first[59].time + dt;
        const p = a.mesh(t, 'right').positions;
        const q = b.mesh(t, 'right').positions;
        for (let i = 0; i < p.length; i++) w = Math.max(w, Math.abs(p[i] - q[i]));
      }
      return w;
    };
    out.workerVsInline = worst(worker.flow, inline.flow);
    out.learnedVsInline = worst(learned.flow, inline.flow);
    // pushes one at a time at the camera's pace, not waiting for the worker: every flow keeps a
    // shape flow; the inline full stream's pushes after (they hold this thread while they run)
    const push = { worker: [], learned: [], inline: [] };
    const methods = [];
    const later = frames.slice(60, 75);
    for (const f of later) {
      for (const [name, s] of [['worker', worker], ['learned', learned]]) {
        s.push(f);
        push[name].push(s.fitMs);
      }
      methods.push(worker.flow.method);
      await new Promise((res) => setTimeout(res, 33));
    }
    out.ageAfter = worker.shapeAge;
    for (const f of later) {
      inline.push(f);
      push.inline.push(inline.fitMs);
    }
    out.methods = methods;
    const median = (xs) => xs.slice().sort((a, b) => a - b)[xs.length >> 1];
    out.pushMs = { worker: median(push.worker), learned: median(push.learned), inline: median(push.inline) };
    out.error = worker.shapeError;
    worker.free();
    await worker.shapeIdle();
    out.afterFree = worker.flow;
    for (const [key, opts] of [['badShape', { method: 'lpf', shape: 'worker' }], ['badInterval', { method: 'full', shapeInterval: -1 }]]) {
      try {
        await createStream(opts);
      } catch (e) {
        out[key] = `${e.name}: ${e.message}`;
      }
    }
    inline.free();
    learned.free();
    return out;
  });
  console.log(`# full stream, shape flow in a worker: the worker's fit of the 2 s window (two hands, both networks) ${r.shapeMs.toFixed(1)} ms;`);
  console.log(`# push() median ms: worker-shaped ${r.pushMs.worker.toFixed(1)}, learned ${r.pushMs.learned.toFixed(1)}, inline full ${r.pushMs.inline.toFixed(1)}`);
  console.log(`# mesh off the inline full stream's: worker-shaped ${(1000 * r.workerVsInline).toFixed(3)} mm, learned (no shape flow) ${(1000 * r.learnedVsInline).toFixed(3)} mm; shape age after 15 pushes ${r.ageAfter?.toFixed(3)} s`);
  assert.equal(r.inWorker, true);
  assert.equal(r.inlineInWorker, false);
  assert.equal(r.beforeAnswer, 'learned', 'until the worker answers the flow is the joint fit');
  assert.equal(r.afterAnswer, 'full');
  assert.ok(r.fits >= 1 && r.shapeMs > 0, `fits ${r.fits}, ${r.shapeMs} ms`);
  assert.equal(r.age, 0, 'the answer was for these very frames');
  assert.ok(r.learnedVsInline > 1e-3, `the shape flow moves the mesh (${r.learnedVsInline} m): the test tells them apart`);
  assert.ok(r.workerVsInline < 0.05 * r.learnedVsInline, `worker-shaped ${r.workerVsInline} m off the inline full stream's mesh`);
  assert.deepEqual(r.methods, Array(15).fill('full'), 'every later refit keeps a shape flow');
  assert.ok(r.ageAfter > 0, 'the shape flow is behind the newest frames');
  assert.equal(r.error, null);
  assert.equal(r.afterFree, null);
  assert.match(r.badShape, /TypeError: createStream: shape is for the method "full"/);
  assert.match(r.badInterval, /RangeError: createStream: shapeInterval must be a number of seconds ≥ 0/);
  assert.deepEqual(problems, []);
});

test('fit() runs the learned and full fits in a worker: the flow fitSync gives, and the page\'s thread stays free', { timeout: 300_000 }, async () => {
  const { result: r, problems } = await inPage(served.browser, PAGE(), async () => {
    const { init, fit, fitSync, loadFlowModels } = await import('fourier-hand-flow');
    await init();
    await loadFlowModels();
    const text = await (await fetch('/www/sample/joints.json')).text();
    /** The longest gap between 5 ms timer ticks while `run` is under way (how long this thread was held). */
    const longestGap = async (run) => {
      let last = performance.now();
      let gap = 0;
      const tick = setInterval(() => {
        const now = performance.now();
        gap = Math.max(gap, now - last);
        last = now;
      }, 5);
      await new Promise((res) => setTimeout(res, 20));
      const t0 = performance.now();
      const flow = await run();
      const ms = performance.now() - t0;
      await new Promise((res) => setTimeout(res, 20));
      clearInterval(tick);
      return { flow, ms, gap };
    };
    const out = {};
    for (const method of ['learned', 'full']) {
      const inline = await longestGap(async () => fitSync(text, { method }));
      const worker = await longestGap(() => fit(text, { method }));
      const here = await fit(text, { method, worker: false });
      out[method] = {
        same: worker.flow.raw.toJson() === inline.flow.raw.toJson() && here.raw.toJson() === inline.flow.raw.toJson(),
        method: worker.flow.method,
        inlineMs: inline.ms,
        inlineGap: inline.gap,
        workerMs: worker.ms,
        workerGap: worker.gap,
      };
      for (const f of [inline.flow, worker.flow, here]) f.free();
    }
    // a bad document is the Error it is on this thread
    const errors = [];
    for (const worker of [true, false]) {
      try {
        await fit('{"fps": 30, "frames": [{"hands": [{"handedness": "up", "joints": []}]}]}', { method: 'full', worker });
      } catch (e) {
        errors.push(`${e.name}: ${e.message}`);
      }
    }
    out.errors = errors;
    return out;
  });
  for (const m of ['learned', 'full']) {
    const x = r[m];
    console.log(`# fit(sample, ${m}): on the page's thread ${x.inlineMs.toFixed(0)} ms (held it ${x.inlineGap.toFixed(0)} ms), in the worker ${x.workerMs.toFixed(0)} ms (longest gap ${x.workerGap.toFixed(0)} ms)`);
    assert.ok(x.same, `${m}: the worker's flow is the calling thread's, bit for bit`);
    assert.equal(x.method, m);
    assert.ok(x.inlineGap > 100, `${m}: the inline fit held the thread ${x.inlineGap} ms (the test tells them apart)`);
    assert.ok(x.workerGap < 0.25 * x.inlineGap, `${m}: with the worker the thread was held ${x.workerGap} ms at most (inline ${x.inlineGap} ms)`);
  }
  assert.equal(r.errors.length, 2);
  assert.equal(r.errors[0], r.errors[1], 'the same Error either way');
  assert.deepEqual(problems, []);
});
