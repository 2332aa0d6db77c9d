// fourier-hand-flow: Ψ on a pool of trackers — createTracker({ workers: n }), and the one worker of a
// plain createTracker() in a browser (n = 1: `latest` and the answers' order live here). Frames alternate
// between n module workers, each with its own HandTracker (models, wasm instance), so n frames run
// at once on n cores; results come back in the order the frames were given. Before a frame goes to
// a worker, the worker is told the newest hands any worker found, if they are newer than its own
// (HandTracker.predict: the ROI of those joints replaces its own older one, and a hand it lost is
// looked for there before the palm model), so a hand one worker found is tracked by all without
// another palm run. Where there are no workers (Node, `worker: false`) the n trackers take turns on
// the calling thread: the same results and order, no parallelism (what the Node tests exercise).
//
// With options.deferSearch (the default; workers only) a frame on which a worker's tracker wants to
// look for another hand is answered from the landmark model alone, and the pool then asks that
// worker for the palm search ('search'), counting it busy meanwhile, so the frame's answer does not
// wait for the palm model and no frame waits behind a search while another worker is idle.
//
// Members (tracker.js: Tracker, WorkerTracker) have capture(source, time) → [message, transfer]
// (the frame's pixels, taken now) and send(message, transfer) → Promise<result>, besides the
// Tracker interface's options, sizeFor, intrinsics, pending, crashed, reset and close.

/** The hands of a result as HandTracker.predict takes them: 63 floats per hand (at most 4). */
function jointsOf(hands) {
  const out = new Float32Array(63 * Math.min(hands.length, 4));
  hands.slice(0, 4).forEach((h, i) => out.set(h.joints.flat(), 63 * i));
  return out;
}

export class PoolTracker {
  #members;
  #busy; // per member: frames sent to it and not answered
  #seen; // per member: the capture time of the newest frame it answered
  #next = 0; // where the search for an idle member starts (round robin)
  #newest = null; // {time, joints: Float32Array | null} of the newest answered frame
  #order = Promise.resolve(); // settles after the last given frame's answer was passed on
  #waiting = null; // the `latest` frame waiting for a member
  #dropped = 0;
  #searches = 0;
  #searching = 0; // deferred searches under way (in #busy too)
  #closed = false;

  /** @internal createTracker({ workers }) makes it. */
  constructor(members) {
    this.#members = members;
    this.#busy = members.map(() => 0);
    this.#seen = members.map(() => -Infinity);
  }

  get inWorker() { return this.#members[0].inWorker; }
  /** How many frames Ψ runs at once: the number of trackers in the pool. */
  get workers() { return this.#members.length; }
  get options() { return this.#members[0].options; }
  sizeFor(width, height) { return this.#members[0].sizeFor(width, height); }
  intrinsics(width, height) { return this.#members[0].intrinsics(width, height); }
  /** Frames sent to the trackers and not answered yet (a `latest` frame waiting for one not counted). */
  get pending() { return this.#busy.reduce((a, b) => a + b, 0) - this.#searching; }
  /** The first member's crash (or worker failure): the pool is then unusable as a whole. */
  get crashed() {
    for (const m of this.#members) if (m.crashed) return m.crashed;
    return null;
  }
  get dropped() { return this.#dropped; }
  /** Palm searches run after their frame's answer (options.deferSearch), not in a result's runs. */
  get searches() { return this.#searches; }

  /**
   * Ψ on a frame, captured now and answered in order. `latest`: the newest frame wins — it goes to
   * an idle member at once; while every member is busy, one frame waits, and a newer `latest`
   * frame takes its place (the replaced call resolves to null). Without `latest`, a frame queues
   * on the member with the fewest frames.
   */
  async process(source, { time, latest = false, predict } = {}) {
    const refused = this.#refusal();
    if (refused) throw refused;
    const [msg, transfer] = await this.#members[0].capture(source, time, predict);
    return new Promise((resolve, reject) => {
      const job = { msg, transfer, resolve, reject };
      let k = this.#idle();
      if (k < 0 && latest) {
        this.#drop();
        this.#waiting = job;
        return;
      }
      const w = this.#waiting;
      if (w) {
        // a frame without `latest` after a waiting one: the waiting one goes first (answers in the order given)
        this.#waiting = null;
        this.#send(k < 0 ? this.#leastBusy() : k, w);
        k = this.#idle();
      }
      this.#send(k < 0 ? this.#leastBusy() : k, job);
    });
  }

  #refusal() {
    if (this.#closed) return new Error('tracker: used after close()');
    return this.crashed;
  }

  #idle() {
    const n = this.#members.length;
    for (let i = 0; i < n; i++) {
      const k = (this.#next + i) % n;
      if (this.#busy[k] === 0) return k;
    }
    return -1;
  }

  #leastBusy() {
    return this.#busy.indexOf(Math.min(...this.#busy));
  }

  #send(k, job) {
    this.#next = (k + 1) % this.#members.length;
    // the caller's own prediction wins (a job is sent once, so a predict here is the caller's)
    const newest = this.#newest;
    if (!job.msg.predict && newest?.joints && newest.time > this.#seen[k]) job.msg.predict = newest.joints;
    this.#busy[k]++;
    let searchDue = false;
    // the worker's searchDue is the pool's to act on: the caller gets the frame as the inline tracker gives it
    const answer = this.#members[k].send(job.msg, job.transfer).then((r) => {
      if (!r || !('searchDue' in r)) return r;
      searchDue = !!r.searchDue;
      const frame = { ...r };
      delete frame.searchDue;
      return frame;
    });
    // passed on in the order given: after the previous frame's answer (or failure)
    const ordered = this.#order.then(() => answer);
    this.#order = ordered.then(
      () => {},
      () => {},
    );
    const settle = (r) => {
      if (r) {
        this.#seen[k] = Math.max(this.#seen[k], r.time);
        if (!this.#newest || r.time > this.#newest.time) this.#newest = { time: r.time, joints: r.hands.length ? jointsOf(r.hands) : null };
      }
      if (searchDue && !this.#closed) {
        // the frame's deferred palm search, while the member still counts as busy (a frame sent to
        // it now would wait behind the search)
        const done = () => {
          this.#searching--;
          this.#freed(k);
        };
        this.#searches++;
        this.#searching++;
        this.#members[k].search().then(done, done);
        return;
      }
      this.#freed(k);
    };
    answer.then(settle, () => settle(null));
    ordered.then(job.resolve, job.reject);
  }

  /** Member k finished a frame or a search: the waiting `latest` frame goes to it once it is idle. */
  #freed(k) {
    this.#busy[k]--;
    if (this.#waiting && this.#busy[k] === 0) {
      const refused = this.#refusal();
      if (refused) this.#rejectWaiting(refused);
      else {
        const w = this.#waiting;
        this.#waiting = null;
        this.#send(k, w);
      }
    }
  }

  /** The waiting frame is replaced: its bitmap closed, its call resolved with null. */
  #drop() {
    const w = this.#waiting;
    if (!w) return;
    this.#waiting = null;
    this.#dropped++;
    w.msg.bitmap?.close();
    w.resolve(null);
  }

  /** The waiting frame is refused: its bitmap closed, its call rejected with `error`. */
  #rejectWaiting(error) {
    const w = this.#waiting;
    if (!w) return;
    this.#waiting = null;
    w.msg.bitmap?.close();
    w.reject(error);
  }

  /** Forget tracked hands in every member (after a seek or a cut). */
  async reset() {
    this.#newest = null;
    this.#seen.fill(-Infinity);
    await Promise.all(this.#members.map((m) => m.reset()));
  }

  close() {
    this.#closed = true;
    this.#rejectWaiting(new Error('tracker: closed'));
    for (const m of this.#members) m.close();
  }

  /** `using x = …` frees it at the end of the block (explicit resource management). */
  [Symbol.dispose]() {
    this.close();
  }
}
