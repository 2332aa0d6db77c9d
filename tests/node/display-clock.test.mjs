// package/clock.js's DisplayClock (the demo's live hand): the shown capture time advances on every
// call between results, stays within newest + lead, never goes back, and its delay settles at the
// results' spacing + latency less the lead. Simulated times, no wall clock.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { DisplayClock } from '../../package/clock.js';

/** Results every `period` s with `latency`, animation frames every 1/60 s: the shown times. */
function run({ period, latency, lead, seconds = 6, jitter = 0 }) {
  const clock = new DisplayClock();
  const shown = [];
  let next = 0; // capture time of the next result
  let k = 0;
  for (let now = 0; now < seconds; now += 1 / 60) {
    while (next + latency <= now) {
      clock.arrived(next, next + latency);
      k++;
      next = k * period + jitter * Math.sin(7 * k);
    }
    const s = clock.shown(now, lead);
    if (s !== null) shown.push({ now, s });
  }
  return { clock, shown };
}

test('between results the shown time moves on every frame, within the lead, never back', () => {
  // Ψ at 5 results/s with 190 ms latency and a 150 ms lead: the case that stood still before
  const { clock, shown } = run({ period: 0.2, latency: 0.19, lead: 0.15 });
  const late = shown.filter((x) => x.now > 3);
  let held = 0;
  for (let i = 1; i < late.length; i++) {
    assert.ok(late[i].s >= late[i - 1].s, 'never back');
    if (late[i].s === late[i - 1].s) held++;
  }
  assert.ok(held <= 0.05 * late.length, `${held} of ${late.length} frames held`);
  // delay → spacing + latency − lead + the ease margin (50 ms) = 0.29 s
  assert.ok(Math.abs(clock.target - 0.29) < 1e-9, `target ${clock.target}`);
  const delays = late.map((x) => x.now - x.s);
  const mean = delays.reduce((a, b) => a + b, 0) / delays.length;
  assert.ok(Math.abs(mean - 0.29) < 0.02, `mean delay ${mean}`);
  for (const x of late) assert.ok(x.now - x.s >= 0.15 - 1e-9, 'never past newest + lead (the newest capture is at least latency old)');
});

test('a lead beyond spacing + latency + the ease margin shows real time; lead 0 only fitted times', () => {
  const fast = run({ period: 1 / 30, latency: 0.05, lead: 0.2 });
  assert.equal(fast.clock.target, 0);
  const last = fast.shown[fast.shown.length - 1];
  assert.ok(Math.abs(last.s - last.now) < 1e-6, `shown at now (${last.now - last.s} s behind)`);
  const none = run({ period: 0.1, latency: 0.08, lead: 0 });
  assert.ok(Math.abs(none.clock.target - 0.23) < 1e-9 && Math.abs(none.clock.delay - 0.23) < 0.02, `delay ${none.clock.delay}`);
});

test('the delay moves at most the slew, so the clock never jumps', () => {
  // latency grows from 50 to 300 ms halfway: the clock slows to 0.9× real time, not a jump back;
  // never faster than 1.25× (catching up)
  const clock = new DisplayClock();
  let prev = null;
  let k = 0;
  for (let now = 0, next = 0; now < 8; now += 1 / 60) {
    const latency = now < 4 ? 0.05 : 0.3;
    while (next + latency <= now) {
      clock.arrived(next, next + latency);
      next = ++k * 0.1;
    }
    const s = clock.shown(now, 0.05);
    if (prev !== null && s !== null) {
      const rate = (s - prev) * 60;
      assert.ok(rate >= -1e-9 && rate <= 1.25 + 1e-6, `clock rate ${rate} at ${now.toFixed(2)} s`);
    }
    prev = s;
  }
  assert.ok(Math.abs(clock.delay - 0.4) < 0.02, `delay ${clock.delay}`);
  clock.reset();
  assert.equal(clock.shown(9, 0.05), null);
});

test('late results (a heavy tail of Ψ latencies): the clock eases into newest + lead, never stops dead', () => {
  // one frame in flight, latency 200–350 ms with one in six 300–700 ms later, animation frames every
  // 40–70 ms (a loaded machine): a fixed pseudo-random sequence
  let seed = 7;
  const rnd = () => ((seed = (seed * 1664525 + 1013904223) >>> 0) / 4294967296);
  const lead = 0.15;
  const clocks = { eased: new DisplayClock(), hard: new DisplayClock({ rank: 1, ease: 0, maxDelay: 1 }) };
  const count = { eased: { frames: 0, stopped: 0, late: 0 }, hard: { frames: 0, stopped: 0, late: 0 } };
  let pending = null;
  let newest = null;
  for (let now = 0; now < 30; now += 0.04 + 0.03 * rnd()) {
    if (pending && pending.arrived <= now) {
      for (const c of Object.values(clocks)) c.arrived(pending.captured, pending.arrived);
      newest = pending.captured;
      pending = null;
    }
    if (!pending) {
      const latency = 0.2 + 0.15 * rnd() + (rnd() < 1 / 6 ? 0.3 + 0.4 * rnd() : 0);
      pending = { captured: now, arrived: now + latency };
    }
    for (const [name, c] of Object.entries(clocks)) {
      const s = c.shown(now, lead);
      if (s === null || now < 5) continue;
      assert.ok(s <= newest + lead + 1e-9 && s <= now + 1e-9, `${name}: never past newest + lead, nor now`);
      const n = count[name];
      n.frames++;
      if (c.step === 0) n.stopped++;
      if (c.late) n.late++;
      // a frame that moved at under ¼ real time was held back by a late result, nothing else
      assert.ok(c.step >= 0.25 || c.late, `${name}: a slow frame (${c.step}× real time) at ${now.toFixed(2)} s without a late result`);
    }
  }
  assert.equal(count.eased.stopped, 0, `eased: ${count.eased.stopped} of ${count.eased.frames} frames stood still`);
  assert.ok(count.hard.stopped > 0, 'the hard stop at newest + lead (second-largest span, no ease) stands still on some frames');
  assert.ok(count.eased.late < 0.15 * count.eased.frames, `eased: ${count.eased.late} of ${count.eased.frames} frames held back`);
  assert.ok(clocks.eased.delay <= 1.5 + 1e-9, `delay ${clocks.eased.delay} within maxDelay`);
});
