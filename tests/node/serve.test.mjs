// scripts/serve.mjs, the dev server the demo, the browser tests and the benchmarks use: bad paths,
// symlinks out of the root, foreign Host headers and methods get clear answers, and the server
// keeps serving after each (a NUL byte used to kill it).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { serve } from '../../scripts/serve.mjs';

let dir;
let server;
let port;

/** A raw request (the path as written, any Host header): {status, headers, body}. */
function request(rawPath, { method = 'GET', host } = {}) {
  return new Promise((resolve, reject) => {
    const req = http.request({ host: '127.0.0.1', port, method, path: rawPath, headers: { host: host ?? `127.0.0.1:${port}` } }, (res) => {
      let body = '';
      res.setEncoding('utf8');
      res.on('data', (c) => (body += c));
      res.on('end', () => resolve({ status: res.statusCode, headers: res.headers, body }));
    });
    req.on('error', reject);
    req.end();
  });
}

before(async () => {
  dir = fs.mkdtempSync(path.join(os.tmpdir(), 'fhf-serve-'));
  const root = path.join(dir, 'root');
  fs.mkdirSync(path.join(root, 'sub'), { recursive: true });
  fs.writeFileSync(path.join(root, 'index.html'), '<!doctype html><title>root</title>');
  fs.writeFileSync(path.join(root, 'sub', 'index.html'), 'sub');
  fs.writeFileSync(path.join(root, 'a.txt'), 'a');
  fs.writeFileSync(path.join(dir, 'secret.txt'), 'secret');
  fs.symlinkSync(path.join(dir, 'secret.txt'), path.join(root, 'out.txt'));
  fs.symlinkSync(dir, path.join(root, 'outdir'));
  fs.symlinkSync(path.join(root, 'a.txt'), path.join(root, 'in.txt'));
  server = await serve(0, { root }).ready;
  port = server.address().port;
});

after(() => {
  server?.close();
  fs.rmSync(dir, { recursive: true, force: true });
});

test('files, directories and HEAD; nosniff on every answer', async () => {
  const index = await request('/');
  assert.equal(index.status, 200);
  assert.match(index.headers['content-type'], /text\/html/);
  assert.equal(index.headers['x-content-type-options'], 'nosniff');
  assert.equal((await request('/sub/')).body, 'sub');
  assert.equal((await request('/in.txt')).body, 'a', 'a symlink inside the root is served');
  const head = await request('/a.txt', { method: 'HEAD' });
  assert.equal(head.status, 200);
  assert.equal(head.headers['content-length'], '1');
  assert.equal(head.body, '');
  const missing = await request('/nope.js');
  assert.equal(missing.status, 404);
  assert.equal(missing.headers['x-content-type-options'], 'nosniff');
});

test('a NUL byte is 400 and the server keeps serving', async () => {
  for (const p of ['/%00', '/a.txt%00.html', '/sub/%00/x']) {
    const r = await request(p);
    assert.equal(r.status, 400, `${p}: ${r.status} ${r.body}`);
  }
  assert.equal((await request('/a.txt')).status, 200, 'still serving');
});

test('nothing outside the root: dot-dot paths and symlinks that leave it', async () => {
  for (const p of ['/../secret.txt', '/%2e%2e/secret.txt', '/sub/../../secret.txt', '/out.txt', '/outdir/secret.txt', '/outdir/']) {
    const r = await request(p);
    assert.ok(r.status === 403 || r.status === 404, `${p}: ${r.status}`);
    assert.notEqual(r.body, 'secret', `${p} leaked the file outside the root`);
  }
  assert.equal((await request('/out.txt')).status, 403, 'a symlink out of the root is refused');
});

test('only loopback Host names (DNS rebinding), only GET and HEAD', async () => {
  for (const host of [`localhost:${port}`, `127.0.0.1:${port}`, `[::1]:${port}`, `app.localhost:${port}`]) {
    assert.equal((await request('/a.txt', { host })).status, 200, host);
  }
  for (const host of [`evil.example:${port}`, `127.0.0.2.nip.io:${port}`, 'attacker.example']) {
    const r = await request('/a.txt', { host });
    assert.equal(r.status, 403, `${host}: ${r.status}`);
  }
  const post = await request('/a.txt', { method: 'POST' });
  assert.equal(post.status, 405);
  assert.equal(post.headers.allow, 'GET, HEAD');
});

test('the command line serves --root on --host and prints the URL; a flag without its value is an error', async () => {
  const script = path.resolve(path.dirname(new URL(import.meta.url).pathname), '../../scripts/serve.mjs');
  const child = spawn(process.execPath, [script, '0', '--root', path.join(dir, 'root'), '--host', '127.0.0.1'], { stdio: ['ignore', 'pipe', 'pipe'] });
  try {
    const url = await new Promise((resolve, reject) => {
      let out = '';
      child.stdout.on('data', (c) => {
        out += c;
        const m = /at (http:\/\/127\.0\.0\.1:\d+\/)\n/.exec(out);
        if (m) resolve(m[1]);
      });
      child.once('exit', (code) => reject(new Error(`serve.mjs exited (${code}) before it printed its URL: ${out}`)));
    });
    const r = await fetch(`${url}a.txt`);
    assert.equal(r.status, 200);
    assert.equal(await r.text(), 'a');
  } finally {
    child.kill();
  }
  const bad = spawnSync(process.execPath, [script, '0', '--root'], { encoding: 'utf8' });
  assert.notEqual(bad.status, 0);
  assert.match(bad.stderr, /--root takes a value/);
});
