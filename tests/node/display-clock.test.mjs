// package/clock.js's DisplayClock (the demo's live hand): the shown capture time advances on every
// call between results, stays within newest + lead, never goes back, and its delay settles at the
// results' spacing + latency less the lead plus a margin that adapts to how unevenly they come.
// Simulated times, no wall clock.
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
  // delay → spacing + latency − lead + the margin (results evenly spaced: its least, one 60 Hz frame)
  const want = 0.2 + 0.19 - 0.15 + 1 / 60;
  assert.ok(Math.abs(clock.margin - 1 / 60) < 1e-9 && Math.abs(clock.target - want) < 1e-9, `margin ${clock.margin}, target ${clock.target}`);
  const delays = late.map((x) => x.now - x.s);
  const mean = delays.reduce((a, b) => a + b, 0) / delays.length;
  assert.ok(Math.abs(mean - want) < 0.02, `mean delay ${mean}`);
  for (const x of late) assert.ok(x.now - x.s >= 0.15 - 1e-9, 'never past newest + lead (the newest capture is at least latency old)');
});

test('a lead beyond spacing + latency + the margin shows real time; lead 0 only fitted times', () => {
  const fast = run({ period: 1 / 30, latency: 0.05, lead: 0.2 });
  assert.equal(fast.clock.target, 0);
  const last = fast.shown[fast.shown.length - 1];
  assert.ok(Math.abs(last.s - last.now) < 1e-6, `shown at now (${last.now - last.s} s behind)`);
  const none = run({ period: 0.1, latency: 0.08, lead: 0 });
  const want = 0.1 + 0.08 + 1 / 60;
  assert.ok(Math.abs(none.clock.target - want) < 1e-9 && Math.abs(none.clock.delay - want) < 0.02, `delay ${none.clock.delay}`);
});

test('the margin follows how unevenly results come: one 60 Hz frame when even, up to ease (50 ms) when not', () => {
  const clock = new DisplayClock();
  assert.equal(clock.margin, 0.05, 'ease before any span is known');
  // spans (spacing + latency) of 100 ms, then one in three 30 ms longer: largest − median 30 ms
  for (let k = 0; k < 12; k++) clock.arrived(k * 0.05, k * 0.05 + 0.05);
  assert.ok(Math.abs(clock.margin - 1 / 60) < 1e-9, `even: ${clock.margin}`);
  for (let k = 12; k < 24; k++) clock.arrived(k * 0.05, k * 0.05 + 0.05 + (k % 3 === 0 ? 0.03 : 0));
  assert.ok(Math.abs(clock.margin - 0.03) < 1e-9, `uneven: ${clock.margin}`);
  for (let k = 24; k < 36; k++) clock.arrived(k * 0.05, k * 0.05 + 0.05 + (k % 6 === 0 ? 0.15 : 0));
  assert.equal(clock.margin, 0.05, 'one in six 150 ms later: at most ease');
  // half of them 200 ms later: the largest span is the common case, which the delay covers already
  for (let k = 36; k < 48; k++) clock.arrived(k * 0.05, k * 0.05 + 0.05 + (k % 2 === 0 ? 0.2 : 0));
  assert.ok(Math.abs(clock.margin - 1 / 60) < 1e-9, `bimodal: ${clock.margin}`);
  // the old fixed margin: minEase = ease
  const fixed = new DisplayClock({ minEase: 0.05 });
  for (let k = 0; k < 12; k++) fixed.arrived(k * 0.05, k * 0.05 + 0.05);
  assert.equal(fixed.margin, 0.05);
  clock.reset();
  assert.equal(clock.margin, 0.05, 'reset: ease again');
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
  // spacing 0.1 + latency 0.3 − lead 0.05 + the margin (even results: one 60 Hz frame)
  assert.ok(Math.abs(clock.delay - (0.35 + 1 / 60)) < 0.02, `delay ${clock.delay}`);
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
