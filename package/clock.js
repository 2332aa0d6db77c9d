// fourier-hand-flow: DisplayClock — which capture time a live page draws on each animation frame
// between a tracker's results (pure arithmetic on times: no DOM, no wasm).

/**
 * The live display clock: which capture time to show at each animation frame, so that a hand
 * tracked at a few results a second still moves on every frame. The shown time advances with real
 * time at 1 − `slew` … 1 + `catchUp` (so it never jumps and never goes back), steering to `target`
 * behind `now`: the recent results' capture spacing + latency (the `rank`-th largest of the last
 * `spans`, 0 = the largest) less the lead plus a margin, capped at `maxDelay`, so that it is the
 * margin short of newest frame + `lead` (the flow's Fourier extrapolation, never passed; nor is
 * `now`) just as the next result is due. A result later than that: the clock slows into newest +
 * lead, the gap shrinking with the margin as time constant (never a dead stop; `late` says so).
 * The margin adapts to how much those spans vary, as a jitter buffer does: their largest less
 * their median, between `minEase` (one 60 Hz frame: steady results, a small delay) and `ease`
 * (50 ms: results that come unevenly keep the old fixed margin); `ease` until two spans are known.
 * Times in seconds, on any one clock.
 */
export class DisplayClock {
  #spans = [];
  #span = 0;
  #margin = null; // null: no spans yet (the margin is then `ease`)
  #prevCaptured = null;
  #newest = null;
  #shown = null;
  #at = null;
  /** Seconds the shown time is behind `now` (after the last shown()), and the delay it steers to. */
  delay = 0;
  target = 0;
  /**
   * After the last shown(): how fast the shown time moved over that frame (× real time), and
   * whether it was held back by a late result (within `ease` of newest + lead, which it never passes).
   */
  step = 1;
  late = false;
  /** The margin in force (s): see the class comment. */
  get margin() {
    const { ease, minEase } = this.opts;
    return this.#margin === null ? ease : Math.min(ease, Math.max(minEase, this.#margin));
  }

  constructor({ spans = 6, rank = 0, slew = 0.1, catchUp = 0.25, settle = 0.5, maxDelay = 1.5, ease = 0.05, minEase = 1 / 60 } = {}) {
    this.opts = { spans, rank, slew, catchUp, settle, maxDelay, ease, minEase };
  }

  /** A result arrived at `arrived` for the frame captured at `captured` (s). */
  arrived(captured, arrived) {
    if (this.#prevCaptured !== null) {
      this.#spans.push(captured - this.#prevCaptured + (arrived - captured));
      if (this.#spans.length > this.opts.spans) this.#spans.shift();
      const sorted = [...this.#spans].sort((a, b) => b - a);
      this.#span = sorted[Math.min(this.opts.rank, sorted.length - 1)];
      // how unevenly results come: the largest span less the median (upper one of an even count)
      if (sorted.length >= 2) this.#margin = sorted[0] - sorted[Math.floor((sorted.length - 1) / 2)];
    }
    this.#prevCaptured = captured;
    this.#newest = captured;
  }

  /** The capture time to show at `now` with `lead` (s); null before the first result. */
  shown(now, lead) {
    if (this.#newest === null) return null;
    const { slew, catchUp, settle, maxDelay } = this.opts;
    const ease = this.margin;
    // `ease` of margin: on time, the shown time reaches newest + lead − ease as the next result is due
    this.target = Math.min(maxDelay, Math.max(0, this.#span - lead + ease));
    const bound = this.#newest + lead; // the flow's extrapolation horizon, never passed
    const limit = Math.min(now, bound); // nor is real time
    const before = this.#shown;
    const dt = this.#at === null ? 0 : Math.max(0, now - this.#at);
    if (this.#shown === null || this.#spans.length === 0) {
      // nothing to steer from: start at the target
      this.#shown = Math.max(this.#shown ?? -Infinity, Math.min(now - this.target, limit));
    } else {
      // proportional steering, clamped: behind the target → up to catchUp faster than real time
      // (a delay left from a slow start goes in a few seconds), ahead → up to slew slower
      const rate = 1 + Math.max(-slew, Math.min(catchUp, (now - this.target - this.#shown) / settle));
      let next = this.#shown + rate * dt;
      const gap = bound - this.#shown;
      if (ease > 0 && gap > 0 && next > bound - ease) {
        // a late result: within `ease` of the horizon the gap shrinks exponentially (time constant
        // ease / rate), so the hand slows into it rather than stopping dead (integrated exactly)
        const toZone = Math.max(0, (gap - ease) / rate);
        next = bound - Math.min(gap, ease) * Math.exp((-rate * (dt - toZone)) / ease);
      }
      this.#shown = Math.max(this.#shown, Math.min(next, limit));
    }
    this.#at = now;
    this.delay = now - this.#shown;
    this.step = dt > 0 && before !== null ? (this.#shown - before) / dt : 1;
    this.late = bound - this.#shown <= ease + 1e-9 && bound < now;
    return this.#shown;
  }

  /** Forgets the results (a new stream). */
  reset() {
    this.#spans = [];
    this.#span = 0;
    this.#margin = null;
    this.#prevCaptured = this.#newest = this.#shown = this.#at = null;
    this.delay = this.target = 0;
    this.step = 1;
    this.late = false;
  }
}
