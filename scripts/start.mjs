// npm start: builds the demo's copy of the package (www/pkg: package/*.js, the SIMD wasm core, the
// models) if it is missing or older than the crate sources, the package's modules or the models,
// makes the sample clip if it is missing, then serves www/ on
// 127.0.0.1:$PORT (default 8080).
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { serve } from './serve.mjs';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const wasm = path.join(repo, 'www/pkg/wasm/simd/fourier_hand_flow_bg.wasm');
const glue = path.join(repo, 'www/pkg/index.js');
const sample = path.join(repo, 'www/sample/joints.json');

/** Newest modification time (ms) of the files under the given paths. */
function newest(paths) {
  let best = 0;
  let which = null;
  const visit = (p) => {
    let st;
    try {
      st = fs.statSync(p);
    } catch {
      return;
    }
    if (st.isDirectory()) {
      for (const e of fs.readdirSync(p)) visit(path.join(p, e));
    } else if (st.mtimeMs > best) {
      best = st.mtimeMs;
      which = p;
    }
  };
  paths.forEach((p) => visit(path.join(repo, p)));
  return { time: best, file: which };
}

function run(cmd, args) {
  console.log(`[start] $ ${cmd} ${args.join(' ')}`);
  const r = spawnSync(cmd, args, { cwd: repo, stdio: 'inherit' });
  if (r.error) throw r.error;
  if (r.status !== 0) {
    console.error(`[start] ${cmd} failed with status ${r.status}`);
    process.exit(r.status ?? 1);
  }
}

const models = path.join(repo, 'www/pkg/models/hand_landmark_lite.onnx'); // copied by build-wasm.sh
const sources = newest(['crate/src', 'crate/Cargo.toml', 'crate/build.rs', 'Cargo.toml', 'Cargo.lock', 'models/template', 'models/psi', 'models/joint_flow/joint_flow.onnx', 'models/shape_flow/shape_flow.onnx', 'package']);
const built = fs.existsSync(wasm) && fs.existsSync(glue) && fs.existsSync(models) ? fs.statSync(wasm).mtimeMs : 0;
if (!built || built < sources.time) {
  console.log(
    built
      ? `[start] www/pkg is older than ${path.relative(repo, sources.file)}: rebuilding the wasm core`
      : '[start] www/pkg is missing: building the wasm core',
  );
  run('bash', ['scripts/ensure-tools.sh', '--wasm']);
  run('bash', ['scripts/build-wasm.sh']);
} else {
  console.log('[start] www/pkg is up to date');
}

if (!fs.existsSync(sample)) {
  console.log('[start] www/sample/joints.json is missing: synthesising it');
  fs.mkdirSync(path.dirname(sample), { recursive: true });
  run('bash', ['scripts/make-sample.sh']);
}

const port = Number(process.env.PORT ?? 8080);
const server = serve(port);
server.on('error', (e) => {
  console.error(`[start] cannot listen on 127.0.0.1:${port}: ${e.message}`);
  process.exit(1);
});
await server.ready;
console.log(`[start] serving www/ at http://127.0.0.1:${server.address().port}/  (Ctrl+C to stop)`);
