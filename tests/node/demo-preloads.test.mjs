// www/index.html preloads the demo's whole static module graph (scripts/preload-modules.mjs writes
// the links): the list must be the graph as it is now, or the page loads level by level again.
// The browser side (each module fetched once, nothing loaded that is not preloaded) is in
// tests/browser/demo.test.mjs.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { moduleGraph, preloadBlock, staticImports } from '../../scripts/preload-modules.mjs';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');

test('staticImports: import and export-from forms, multi-line, not dynamic import() or comments', () => {
  const src = [
    "import { a,\n  b as c } from './a.js';",
    "import * as ns from \"fourier-hand-flow\";",
    "export * as fhf from './b.js';",
    "export { x } from './c.js'; import './side-effect.js';",
    "import d from './d.js'",
    '// this module imports the package (from here)',
    "const m = await import('./lazy.js');",
  ].join('\n');
  assert.deepEqual(staticImports(src), ['./a.js', 'fourier-hand-flow', './b.js', './c.js', './side-effect.js', './d.js']);
});

test("www/index.html preloads exactly main.js's static module graph", () => {
  const html = fs.readFileSync(path.join(repo, 'www/index.html'), 'utf8');
  const graph = moduleGraph();
  assert.ok(graph.includes('pkg/index.js') && graph.includes('src/core.js') && graph.includes('pkg/shared.js'), graph.join(', '));
  assert.ok(html.includes(preloadBlock(graph)), 'the preload block is stale: run node scripts/preload-modules.mjs');
});
