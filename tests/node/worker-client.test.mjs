// package/shared.js's WorkerClient (the npm package's tracker worker and the demo's Ψ worker talk
// through it), against a stand-in worker: answers by id, a failed worker rejects what is pending and
// what comes later (no call hangs), close() terminates and rejects; a refused call closes what it
// meant to transfer (ImageBitmaps), a crashed worker (its wasm trapped) refuses every later call,
// a messageerror (no id to answer) rejects what is pending instead of leaving it waiting.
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
    onmessageerror: null,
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

/** An ImageBitmap stand-in: counts close() calls. */
const fakeBitmap = () => ({ closed: 0, close() { this.closed++; } });

test('a refused call closes what it meant to transfer: after close(), after a failure, when postMessage throws', async () => {
  // closed: before, the bitmap of a frame sent to a closed tracker kept its pixels until GC
  const w = fakeWorker();
  const c = new WorkerClient(w, options);
  c.close(new Error('closed'));
  const b1 = fakeBitmap();
  const buf = new ArrayBuffer(8);
  await assert.rejects(c.call({ type: 'frame', bitmap: b1 }, [b1, buf]), { message: 'used after close()' });
  assert.equal(b1.closed, 1, 'the bitmap is closed');
  assert.equal(buf.byteLength, 8, 'an ArrayBuffer is left alone');
  // failed
  const w2 = fakeWorker();
  const c2 = new WorkerClient(w2, options);
  w2.onerror({});
  const b2 = fakeBitmap();
  await assert.rejects(c2.call({ type: 'frame', bitmap: b2 }, [b2]), /worker failed/);
  assert.equal(b2.closed, 1);
  // postMessage throws (a DataCloneError): the call rejects with it, is not left pending, and the bitmap is closed
  const w3 = fakeWorker();
  w3.postMessage = () => {
    throw new DOMException('could not be cloned', 'DataCloneError');
  };
  const c3 = new WorkerClient(w3, options);
  const b3 = fakeBitmap();
  await assert.rejects(c3.call({ type: 'frame', bitmap: b3 }, [b3]), { name: 'DataCloneError' });
  assert.equal(c3.pending, 0, 'nothing left pending');
  assert.equal(b3.closed, 1);
});

test("an answer flagged crashed rejects that call and the pending ones, and later calls are refused without a post", async () => {
  const w = fakeWorker();
  const c = new WorkerClient(w, options);
  assert.equal(c.failed, null);
  const a = c.call({ type: 'frame' });
  const b = c.call({ type: 'frame' });
  const crash = 'the tracker crashed (RuntimeError: unreachable) and cannot be used again: close it and create a new one';
  w.onmessage({ data: { id: 1, ok: false, error: crash, crashed: true } });
  await assert.rejects(a, { message: crash });
  await assert.rejects(b, { message: crash }, 'the pending call too');
  assert.equal(c.pending, 0);
  const bitmap = fakeBitmap();
  await assert.rejects(c.call({ type: 'frame', bitmap }, [bitmap]), { message: crash });
  await assert.rejects(c.call({ type: 'reset' }), { message: crash });
  assert.equal(w.posted.length, 2, 'nothing is posted to a crashed worker');
  assert.equal(bitmap.closed, 1);
  assert.equal(c.failed?.message, crash);
  // close() still terminates it
  c.close(new Error('closed'));
  assert.equal(w.terminated, true);
});

test('a messageerror (an answer, or a request in the worker, that cannot be deserialized) rejects what is pending; later calls go on', async () => {
  const w = fakeWorker();
  const c = new WorkerClient(w, options);
  assert.equal(typeof w.onmessageerror, 'function', 'the client listens for messageerror');
  const a = c.call({ type: 'frame' });
  const b = c.call({ type: 'frame' });
  w.onmessageerror({ data: null }); // before, nothing listened: both calls waited for ever
  await assert.rejects(a, /worker failed: an answer from the worker could not be deserialized \(messageerror\)/);
  await assert.rejects(b, /messageerror/);
  assert.equal(c.pending, 0);
  const d = c.call({ type: 'frame' });
  w.answer(3, true, 'fine');
  assert.equal(await d, 'fine', 'the worker is still used');
  // the worker's own report (its onmessageerror posts one, without an id)
  const e = c.call({ type: 'frame' });
  w.onmessage({ data: { ok: false, messageError: true, error: 'a request could not be deserialized in the worker (messageerror)' } });
  await assert.rejects(e, /worker failed: a request sent to the worker could not be deserialized \(messageerror\)/);
  assert.equal(c.pending, 0);
});
