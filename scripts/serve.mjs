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

function send(res, status, body, headers = {}) {
  res.writeHead(status, { 'Content-Type': 'text/plain; charset=utf-8', ...headers });
  res.end(body);
}

/** Request handler serving files under `root`. */
export function handler(root = ROOT) {
  return (req, res) => {
    if (req.method !== 'GET' && req.method !== 'HEAD') {
      return send(res, 405, 'method not allowed\n', { Allow: 'GET, HEAD' });
    }
    let rel;
    try {
      rel = decodeURIComponent(new URL(req.url, 'http://localhost').pathname);
    } catch {
      return send(res, 400, 'bad request\n');
    }
    let file = path.join(root, path.normalize(rel));
    if (file !== root && !file.startsWith(root + path.sep)) {
      return send(res, 403, 'forbidden\n');
    }
    fs.stat(file, (err, st) => {
      if (!err && st.isDirectory()) {
        file = path.join(file, 'index.html');
        return fs.stat(file, (err2, st2) => (err2 ? send(res, 404, 'not found\n') : stream(file, st2)));
      }
      if (err || !st.isFile()) return send(res, 404, 'not found\n');
      stream(file, st);
    });
    function stream(f, st) {
      res.writeHead(200, {
        'Content-Type': MIME[path.extname(f).toLowerCase()] ?? 'application/octet-stream',
        'Content-Length': st.size,
        'Cache-Control': 'no-cache',
      });
      if (req.method === 'HEAD') return res.end();
      fs.createReadStream(f).on('error', () => res.destroy()).pipe(res);
    }
  };
}

/**
 * Serves www/ on 127.0.0.1:`port` (0 picks a free port) and returns the http.Server.
 * `server.ready` resolves (to the server) once it listens; its URL is then
 * `http://127.0.0.1:${server.address().port}/`.
 */
export function serve(port = 8080, { root = ROOT, host = '127.0.0.1' } = {}) {
  const server = http.createServer(handler(root));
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
  const port = Number(process.argv[2] ?? process.env.PORT ?? 8080);
  const server = await serve(port).ready;
  console.log(`[serve] ${ROOT} at http://127.0.0.1:${server.address().port}/`);
}
