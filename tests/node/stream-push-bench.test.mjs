// A smoke of `node bench/stream_push.mjs --profile` (issue #14: what a live stream's push costs per
// method, and where a learned push's time goes): one line per method with its push times, then the
// learned pushes' profile lines. No time is asserted (machines differ 3–5×). Needs pkg/ built.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFile } from 'node:child_process';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');

test('node bench/stream_push.mjs --profile: push times for LPF and learned, and the learned pushes\' profile', { timeout: 180_000 }, async () => {
  const stdout = await new Promise((resolve, reject) => {
    execFile('node', [path.join(repo, 'bench/stream_push.mjs'), '--profile'], { cwd: repo, maxBuffer: 1 << 20 }, (err, out, errOut) =>
      err ? reject(new Error(`${err.message}\n${errOut}`)) : resolve(out),
    );
  });
  const lines = stdout.trim().split('\n');
  const rows = lines.filter((l) => l.startsWith('method='));
  assert.deepEqual(rows.map((l) => l.split(' ')[0]), ['method=lpf', 'method=learned'], stdout);
  for (const row of rows) {
    const m = row.match(/^method=\w+ push_ms_median=(\d+\.\d+) push_ms_p90=(\d+\.\d+) pushes=(\d+)$/);
    assert.ok(m, row);
    const [median, p90, pushes] = m.slice(1).map(Number);
    assert.ok(median > 0 && p90 >= median, row);
    assert.equal(pushes, 151, 'the sample\'s 241 frames less the first 3 s');
  }
  // the profile: 15 functions by self time, after the learned line
  const prof = lines.slice(lines.indexOf(rows[1]) + 1);
  assert.equal(prof.length, 15, stdout);
  for (const l of prof) assert.match(l, /^\s+\d+\.\d ms\s+\d+\.\d %  \S/);
});
