// A tiny static file server for www/ (no dependencies), bound to 127.0.0.1.
//   import { serve } from './scripts/serve.mjs'; const server = await serve(0);
//   node scripts/serve.mjs [port]        (or PORT=8080 node scripts/serve.mjs)
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

export const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', 'www');

const MIME = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.json': 'application/json; charset=utf-8',
  '.wasm': 'application/wasm',
  '.svg': 'image/svg+xml',
  '.png': 'image/png',
  '.jpg': 'image/jpeg',
  '.ico': 'image/x-icon',
  '.txt': 'text/plain; charset=utf-8',
  '.ts': 'text/plain; charset=utf-8',
  '.map': 'application/json; charset=utf-8',
};

/** Headers on every answer: no MIME sniffing (a .txt is never run as script). */
const COMMON = { 'X-Content-Type-Options': 'nosniff' };

function send(res, status, body, headers = {}) {
  if (res.headersSent) return res.destroy();
  res.writeHead(status, { 'Content-Type': 'text/plain; charset=utf-8', ...COMMON, ...headers });
  res.end(body);
}

/** Host names a loopback dev server answers to (DNS rebinding: another name pointing here is refused). */
function loopbackHost(header, extra) {
  if (typeof header !== 'string' || header === '') return false;
  let name;
  try {
    name = new URL(`http://${header}`).hostname.toLowerCase();
  } catch {
    return false;
  }
  return name === 'localhost' || name.endsWith('.localhost') || name === '127.0.0.1' || name === '[::1]' || extra.has(name);
}

/**
 * Request handler serving files under `root`: GET and HEAD only; paths with a NUL byte are 400;
 * a path (or a symlink in it) that resolves outside the root is 403; a Host header that is not a
 * loopback name (or one of `hosts`) is 403; any other failure answers 500 and the server goes on.
 */
export function handler(root = ROOT, { hosts = [] } = {}) {
  const extra = new Set(hosts.map((h) => h.toLowerCase()));
  let realRoot = null;
  const rootReal = () => (realRoot ??= fs.promises.realpath(root));
  return async (req, res) => {
    try {
      if (!loopbackHost(req.headers.host, extra)) return send(res, 403, 'forbidden host\n');
      if (req.method !== 'GET' && req.method !== 'HEAD') {
        return send(res, 405, 'method not allowed\n', { Allow: 'GET, HEAD' });
      }
      let rel;
      try {
        rel = decodeURIComponent(new URL(req.url, 'http://localhost').pathname);
      } catch {
        return send(res, 400, 'bad request\n');
      }
      if (rel.includes('\0')) return send(res, 400, 'bad request\n');
      const base = await rootReal();
      let file = path.join(base, path.normalize(rel));
      if (file !== base && !file.startsWith(base + path.sep)) return send(res, 403, 'forbidden\n');
      let real;
      try {
        real = await fs.promises.realpath(file);
      } catch {
        return send(res, 404, 'not found\n');
      }
      // a symlink inside the root may point out of it
      const inside = (p) => p === base || p.startsWith(base + path.sep);
      if (!inside(real)) return send(res, 403, 'forbidden\n');
      let st = await fs.promises.stat(real);
      if (st.isDirectory()) {
        try {
          real = await fs.promises.realpath(path.join(real, 'index.html'));
          st = await fs.promises.stat(real);
        } catch {
          return send(res, 404, 'not found\n');
        }
        if (!inside(real)) return send(res, 403, 'forbidden\n');
      }
      if (!st.isFile()) return send(res, 404, 'not found\n');
      res.writeHead(200, {
        'Content-Type': MIME[path.extname(real).toLowerCase()] ?? 'application/octet-stream',
        'Content-Length': st.size,
        'Cache-Control': 'no-cache',
        ...COMMON,
      });
      if (req.method === 'HEAD') return res.end();
      fs.createReadStream(real).on('error', () => res.destroy()).pipe(res);
    } catch (e) {
      send(res, 500, `server error: ${e?.message ?? e}\n`);
    }
  };
}

/**
 * Serves www/ on 127.0.0.1:`port` (0 picks a free port) and returns the http.Server.
 * `server.ready` resolves (to the server) once it listens; its URL is then
 * `http://127.0.0.1:${server.address().port}/`.
 */
export function serve(port = 8080, { root = ROOT, host = '127.0.0.1' } = {}) {
  const server = http.createServer(handler(root, { hosts: [host] }));
  server.ready = new Promise((resolve, reject) => {
    server.once('error', reject);
    server.once('listening', () => {
      server.off('error', reject);
      resolve(server);
    });
  });
  server.listen(port, host);
  return server;
}

if (process.argv[1] && import.meta.url === pathToFileURL(path.resolve(process.argv[1])).href) {
  // node scripts/serve.mjs [port] [--root DIR] [--host ADDRESS]   (bench/netem.sh serves from a network namespace)
  const args = process.argv.slice(2);
  const option = (name) => {
    const i = args.indexOf(name);
    if (i < 0) return undefined;
    if (i + 1 >= args.length) throw new Error(`${name} takes a value`);
    return args.splice(i, 2)[1];
  };
  const root = path.resolve(option('--root') ?? ROOT);
  const host = option('--host') ?? '127.0.0.1';
  const port = Number(args[0] ?? process.env.PORT ?? 8080);
  const server = await serve(port, { root, host }).ready;
  const shown = host.includes(':') ? `[${host}]` : host;
  console.log(`[serve] ${root} at http://${shown}:${server.address().port}/`);
}
