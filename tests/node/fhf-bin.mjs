// The fhf binary the Node tests and benches run: FHF_BIN, else the newest of target/{release,debug}/fhf.
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');

export function fhfBinary() {
  if (process.env.FHF_BIN) return process.env.FHF_BIN;
  const found = ['release', 'debug']
    .map((p) => path.join(repo, 'target', p, 'fhf'))
    .filter((p) => fs.existsSync(p))
    .sort((a, b) => fs.statSync(b).mtimeMs - fs.statSync(a).mtimeMs);
  if (!found.length) throw new Error('no fhf binary: run `cargo build --bin fhf` first (or set FHF_BIN)');
  return found[0];
}
