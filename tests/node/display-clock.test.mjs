// package/shared.js's DisplayClock (the demo's live hand): the shown capture time advances on every
// call between results, stays within newest + lead, never goes back, and its delay settles at the
// results' spacing + latency less the lead. Simulated times, no wall clock.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { DisplayClock } from '../../package/shared.js';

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
  // delay → spacing + latency − lead = 0.24 s (the target; the delay itself swings by the holds)
  assert.ok(Math.abs(clock.target - 0.24) < 1e-9, `target ${clock.target}`);
  const delays = late.map((x) => x.now - x.s);
  const mean = delays.reduce((a, b) => a + b, 0) / delays.length;
  assert.ok(Math.abs(mean - 0.24) < 0.02, `mean delay ${mean}`);
  for (const x of late) assert.ok(x.now - x.s >= 0.15 - 1e-9, 'never past newest + lead (the newest capture is at least latency old)');
});

test('a lead beyond spacing + latency shows real time; lead 0 only fitted times', () => {
  const fast = run({ period: 1 / 30, latency: 0.05, lead: 0.1 });
  assert.equal(fast.clock.target, 0);
  const last = fast.shown[fast.shown.length - 1];
  assert.ok(Math.abs(last.s - last.now) < 1e-6, `shown at now (${last.now - last.s} s behind)`);
  const none = run({ period: 0.1, latency: 0.08, lead: 0 });
  assert.ok(Math.abs(none.clock.target - 0.18) < 1e-9 && Math.abs(none.clock.delay - 0.18) < 0.02, `delay ${none.clock.delay}`);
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
  assert.ok(Math.abs(clock.delay - 0.35) < 0.02, `delay ${clock.delay}`);
  clock.reset();
  assert.equal(clock.shown(9, 0.05), null);
});
