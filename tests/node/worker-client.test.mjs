// package/shared.js's WorkerClient (the npm package's tracker worker and the demo's Ψ worker talk
// through it), against a stand-in worker: answers by id, a failed worker rejects what is pending and
// what comes later (no call hangs), close() terminates and rejects.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { WorkerClient } from '../../package/shared.js';

/** A worker stand-in: records posts, answers when told, can fail. */
function fakeWorker() {
  const w = {
    posted: [],
    terminated: false,
    onmessage: null,
    onerror: null,
    postMessage(msg, transfer) {
      this.posted.push({ msg, transfer });
    },
    terminate() {
      this.terminated = true;
    },
    answer(id, ok, value) {
      this.onmessage({ data: ok ? { id, ok, result: value } : { id, ok, error: value } });
    },
  };
  return w;
}

const options = {
  failure: (m) => new Error(`worker failed: ${m || 'its script could not be loaded'}`),
  afterClose: () => new Error('used after close()'),
};

test('answers settle the call of their id, in any order; errors become Errors', async () => {
  const w = fakeWorker();
  const c = new WorkerClient(w, options);
  const buf = new ArrayBuffer(8);
  const a = c.call({ type: 'frame', n: 1 }, [buf]);
  const b = c.call({ type: 'frame', n: 2 });
  assert.equal(c.pending, 2);
  assert.deepEqual(w.posted.map((p) => p.msg), [{ type: 'frame', n: 1, id: 1 }, { type: 'frame', n: 2, id: 2 }]);
  assert.equal(w.posted[0].transfer[0], buf, 'transferables are passed on');
  w.answer(2, false, 'bad frame');
  w.answer(1, true, { hands: [] });
  w.answer(7, true, 'unknown id: ignored');
  assert.deepEqual(await a, { hands: [] });
  await assert.rejects(b, { message: 'bad frame' });
  assert.equal(c.pending, 0);
});

test('a failed worker rejects the pending calls and every later one', async () => {
  const w = fakeWorker();
  const c = new WorkerClient(w, options);
  const a = c.call({ type: 'init' });
  let prevented = false;
  w.onerror({ preventDefault: () => (prevented = true) }); // a script that did not load: no message
  await assert.rejects(a, { message: 'worker failed: its script could not be loaded' });
  await assert.rejects(c.call({ type: 'frame' }), { message: 'worker failed: its script could not be loaded' });
  assert.equal(prevented, true);
  assert.equal(w.posted.length, 1, 'nothing is posted to a dead worker');
});

test('close() terminates the worker, rejects what is pending with its reason and later calls', async () => {
  const w = fakeWorker();
  const c = new WorkerClient(w, options);
  const a = c.call({ type: 'frame' });
  c.close(new Error('closed'));
  c.close(new Error('again')); // idempotent
  assert.equal(w.terminated, true);
  await assert.rejects(a, { message: 'closed' });
  await assert.rejects(c.call({ type: 'frame' }), { message: 'used after close()' });
  w.answer(1, true, 'late'); // an answer after close changes nothing
  assert.equal(c.pending, 0);
});
