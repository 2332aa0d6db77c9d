// Writes www/index.html's module preloads: one <link rel="modulepreload"> for every module of the demo's
// static import graph (www/main.js, its src/ modules and the package in www/pkg through the page's
// import map), between the markers `<!-- modulepreload: … -->` and `<!-- /modulepreload -->`. With
// them the browser fetches the whole graph at once instead of level by level (the graph is five
// imports deep), so the package's init() — and the wasm's streaming compile — starts sooner.
//   node scripts/preload-modules.mjs           rewrite the block
//   node scripts/preload-modules.mjs --check   exit 1 (and say what differs) if the block is stale
// Needs www/pkg/ built (scripts/build-wasm.sh): the package's modules are read there, as served.
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const www = path.join(repo, 'www');
const html = path.join(www, 'index.html');
const BEGIN = '<!-- modulepreload: scripts/preload-modules.mjs writes these (the static import graph of main.js) -->';
const END = '<!-- /modulepreload -->';

/** The page's import map: bare specifier → page-relative path. */
function importMap(text) {
  const m = text.match(/<script type="importmap">([\s\S]*?)<\/script>/);
  if (!m) throw new Error('www/index.html has no import map');
  return JSON.parse(m[1]).imports;
}

/** Static import / export-from specifiers of an ES module (dynamic import() is not preloaded). */
export function staticImports(source) {
  const out = [];
  const re = /(?:^|[\n;])\s*(?:import|export)\s*(?:[\w*{}\s,$]+?\s*from\s*)?['"]([^'"]+)['"]/g;
  for (const m of source.matchAll(re)) out.push(m[1]);
  return out;
}

/** Every module reachable from main.js by static imports, page-relative, breadth first. */
export function moduleGraph(root = www) {
  const map = importMap(fs.readFileSync(path.join(root, 'index.html'), 'utf8'));
  const order = [];
  const seen = new Set(['main.js']);
  const queue = ['main.js'];
  while (queue.length) {
    const rel = queue.shift();
    const file = path.join(root, rel);
    if (!fs.existsSync(file)) throw new Error(`${rel} (imported by the demo) is missing: build www/pkg first (bash scripts/build-wasm.sh)`);
    for (const spec of staticImports(fs.readFileSync(file, 'utf8'))) {
      let target;
      if (spec in map) target = map[spec];
      else if (spec.startsWith('.')) target = path.posix.join(path.posix.dirname(rel), spec);
      else throw new Error(`${rel} imports "${spec}", which the import map does not name`);
      target = path.posix.normalize(target.replace(/^\.\//, ''));
      if (seen.has(target)) continue;
      seen.add(target);
      order.push(target);
      queue.push(target);
    }
  }
  return order;
}

export function preloadBlock(modules) {
  return [BEGIN, ...modules.map((m) => `  <link rel="modulepreload" href="${m}">`), `  ${END}`].join('\n');
}

function main() {
  const check = process.argv.includes('--check');
  const text = fs.readFileSync(html, 'utf8');
  const a = text.indexOf(BEGIN);
  const b = text.indexOf(END);
  if (a < 0 || b < a) throw new Error(`www/index.html lacks the markers ${BEGIN} … ${END}`);
  const block = preloadBlock(moduleGraph());
  const next = text.slice(0, a) + block + text.slice(b + END.length);
  if (next === text) return;
  if (check) {
    const had = new Set([...text.slice(a, b).matchAll(/href="([^"]+)"/g)].map((m) => m[1]));
    const want = moduleGraph();
    const missing = want.filter((m) => !had.has(m));
    const extra = [...had].filter((m) => !want.includes(m));
    console.error(`www/index.html's module preloads are stale (missing: ${missing.join(', ') || 'none'}; not imported: ${extra.join(', ') || 'none'}; or out of order): run node scripts/preload-modules.mjs`);
    process.exit(1);
  }
  fs.writeFileSync(html, next);
  console.log(`[preload-modules] ${moduleGraph().length} module preloads written to www/index.html`);
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) main();
