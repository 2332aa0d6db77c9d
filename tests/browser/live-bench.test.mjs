// The live benchmark command runs (issue #14: `node bench/live.mjs`, which bash bench/run.sh runs as
// its live part): a smoke of it with one timed run per model and 2 s live, checking its output
// lines — one per Ψ model, tract-wasm beside onnxruntime-web, then the live line — and that the
// live demo tracked frames from the fake camera. No rate is asserted (machines differ 3–5×): the
// numbers are the benchmark's, this only keeps the command working. And the same live run with the
// stream refitting in its worker (the demo's ?refit=worker, createStream's `refit: "worker"`).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFile } from 'node:child_process';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const num = String.raw`(\d+(?:\.\d+)?)`;

test('node bench/live.mjs prints a line per Ψ model and the live line', { timeout: 300_000 }, async () => {
  const stdout = await new Promise((resolve, reject) => {
    execFile('node', [path.join(repo, 'bench/live.mjs'), '1', '2'], { cwd: repo, maxBuffer: 1 << 20 }, (err, out, errOut) =>
      err ? reject(new Error(`${err.message}\n${errOut}`)) : resolve(out),
    );
  });
  const lines = stdout.trim().split('\n');
  const models = ['palm_detection_full', 'palm_detection_lite', 'hand_landmark_full', 'hand_landmark_lite'];
  assert.equal(lines.length, models.length + 1, stdout);
  models.forEach((name, i) => {
    const m = lines[i].match(new RegExp(`^model=${name} tract_wasm_ms=${num} ort_web_ms=${num} ratio=${num}$`));
    assert.ok(m, lines[i]);
    const [tract, ort, ratio] = m.slice(1).map(Number);
    assert.ok(tract > 0 && ort > 0, lines[i]);
    assert.ok(Math.abs(ratio - tract / ort) < 0.01 + 0.01 * ratio, lines[i]);
  });
  const live = lines.at(-1).match(new RegExp(`^tracked_fps=${num} psi_ms=${num} latency_ms=(-?\\d+(?:\\.\\d+)?)$`));
  assert.ok(live, lines.at(-1));
  const [fps, psi] = live.slice(1).map(Number);
  assert.ok(fps > 0, `the live demo tracked frames: ${lines.at(-1)}`);
  assert.ok(psi > 0, lines.at(-1));
});

test('node bench/live.mjs --methods learned --refit worker: the demo live with the stream refitting in its worker (?refit=worker)', { timeout: 300_000 }, async () => {
  const stdout = await new Promise((resolve, reject) => {
    execFile('node', [path.join(repo, 'bench/live.mjs'), '1', '2', '--methods', 'learned', '--refit', 'worker'], { cwd: repo, maxBuffer: 1 << 20 }, (err, out, errOut) =>
      err ? reject(new Error(`${err.message}\n${errOut}`)) : resolve(out),
    );
  });
  // (live.mjs throws when the demo's stream did not refit in a worker or ran another method)
  const row = stdout.split('\n').find((l) => l.includes(' round=1 '));
  const m = row?.match(new RegExp(`^method=learned refit=worker workers=\\d+ round=1 tracked_fps=${num} .* fit_ms=${num} palm_runs_per_100=${num} send_delay_ms=${num} camera_fps=${num} seen_share=${num} sent_share=${num}$`));
  assert.ok(m, stdout);
  assert.ok(Number(m[1]) > 0, `the live demo tracked frames: ${row}`);
  assert.ok(Number(m[2]) > 0, `the worker's refits were timed: ${row}`);
  // the camera's frames: how long after capture they were sent, presented by the video, then the shares
  // seen by a frame callback and sent to Ψ
  const [sendDelay, camera, seen, sent] = [m[4], m[5], m[6], m[7]].map(Number);
  assert.ok(sendDelay >= 0, `frames sent after their capture: ${row}`);
  // (a frame seen just before the counted window may be sent in it: sent can pass seen by one frame)
  assert.ok(camera > 0 && sent > 0 && sent <= seen + 0.1 && seen <= 1 + 1e-9, `camera frames ${row}`);
});
