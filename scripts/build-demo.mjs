// The demo as one bundle for hosting: www/ (its modules and the package's copy in www/pkg, which
// scripts/build-wasm.sh makes) bundled by Vite (a devDependency; Rolldown underneath) into
// dist/demo/: index.html, one module for the page, one for the Ψ worker, the wasm and the models
// under assets/ with content hashes, sample/ and textures/ copied as they are. The source page
// (www/, what `npm start` serves and the tests drive) loads ~30 modules; over HTTP/1.1 on a 2-core
// machine that made its first frame up to 1.1–1.3× the single-file page's before "One front end"
// (BENCHMARKS.md); the bundle loads as few files as that page did. Same code, same package: the
// bundler only joins the modules.
//   node scripts/build-demo.mjs [OUT]          (default dist/demo; then node scripts/serve.mjs 8080 --root OUT)
// The demo runs the package's SIMD build only (www/pkg has no other), so the core build's import is
// left out of the bundle (a page without WebAssembly SIMD gets the demo's message, as from www/).
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { build, createLogger } from 'vite';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const www = path.join(repo, 'www');

/** The source page's import map, module preloads and preloads of www/pkg files are the bundle's business. */
function sourcePageTagsOut() {
  return {
    name: 'fhf-source-page-tags-out',
    transformIndexHtml: {
      order: 'pre',
      handler(html) {
        // the preloads go (and come back under the bundle's names, wasmPreload), the comments on them too
        const out = html
          .replace(/\s*<!--[^>]*?(import map|modulepreload|preload-modules|preloads|www\/pkg)[\s\S]*?-->/g, '')
          .replace(/\s*<script type="importmap">[\s\S]*?<\/script>/, '')
          .replace(/\s*<link rel="(module)?preload"[^>]*>/g, '');
        if (/<script type="importmap">|rel="modulepreload"|href="pkg\//.test(out)) throw new Error('build-demo: www/index.html has a tag of the source page this build does not know');
        return out;
      },
    },
  };
}

/** The wasm (and its JS bindings) preloaded as the source page does, under their hashed names, and the sample. */
function wasmPreload() {
  return {
    name: 'fhf-wasm-preload',
    transformIndexHtml: {
      order: 'post',
      handler(html, ctx) {
        const files = Object.keys(ctx.bundle ?? {});
        const wasm = files.filter((f) => /fourier_hand_flow_bg-[^/]*\.wasm$/.test(f));
        const glue = files.filter((f) => /\/fourier_hand_flow-[^/]*\.js$/.test(f));
        if (wasm.length !== 1 || glue.length !== 1) throw new Error(`build-demo: expected one wasm and one JS binding in the bundle, got ${wasm.length} and ${glue.length}`);
        const at = html.indexOf('<script type="module"');
        if (at < 0) throw new Error('build-demo: the bundled page has no module script');
        // what the first frame needs, as the source page preloads it: the wasm, its bindings, the sample
        const links = `<link rel="preload" href="./${wasm[0]}" as="fetch" type="application/wasm" crossorigin>\n  <link rel="modulepreload" href="./${glue[0]}">\n  <link rel="preload" href="sample/joints.json" as="fetch" type="application/json" crossorigin>\n  `;
        return html.slice(0, at) + links + html.slice(at);
      },
    },
  };
}

/** Files the page fetches by path at run time (the sample clip, the default texture). */
function copyRuntimeFiles(out) {
  return {
    name: 'fhf-copy-runtime-files',
    closeBundle() {
      for (const dir of ['sample', 'textures']) fs.cpSync(path.join(www, dir), path.join(out, dir), { recursive: true });
    },
  };
}

/** Vite's logger without its one expected warning: the core build's wasm URL, left out on purpose (above). */
function logger() {
  const base = createLogger('warn');
  const expected = (msg) => /wasm\/core\/fourier_hand_flow_bg\.wasm/.test(String(msg));
  return { ...base, warn: (msg, o) => expected(msg) || base.warn(msg, o), warnOnce: (msg, o) => expected(msg) || base.warnOnce(msg, o) };
}

export async function buildDemo(out = path.join(repo, 'dist/demo')) {
  const pkg = path.join(www, 'pkg');
  for (const f of ['index.js', 'wasm/simd/fourier_hand_flow.js', 'wasm/simd/fourier_hand_flow_bg.wasm', 'models/hand_landmark_lite.onnx']) {
    if (!fs.existsSync(path.join(pkg, f))) throw new Error(`build-demo: www/pkg/${f} is missing (bash scripts/build-wasm.sh makes www/pkg)`);
  }
  if (!fs.existsSync(path.join(www, 'sample/joints.json'))) throw new Error('build-demo: www/sample/joints.json is missing (npm start makes it)');
  await build({
    configFile: false,
    root: www,
    base: './',
    publicDir: false,
    logLevel: 'warn',
    customLogger: logger(),
    resolve: { alias: { 'fourier-hand-flow': path.join(pkg, 'index.js'), 'wasm-feature-detect': path.join(pkg, 'vendor/wasm-feature-detect/index.js') } },
    plugins: [sourcePageTagsOut(), wasmPreload(), copyRuntimeFiles(out)],
    build: {
      outDir: out,
      emptyOutDir: true,
      target: 'es2022',
      modulePreload: false,
      assetsInlineLimit: 0,
      rollupOptions: { external: (id) => /[\\/]wasm[\\/]core[\\/]fourier_hand_flow\.js$/.test(id) },
    },
    worker: { format: 'es' },
  });
  return out;
}

if (process.argv[1] && import.meta.url === pathToFileURL(path.resolve(process.argv[1])).href) {
  const out = await buildDemo(process.argv[2] ? path.resolve(process.argv[2]) : undefined);
  console.log(`[build-demo] wrote ${path.relative(repo, out) || out} (node scripts/serve.mjs 8080 --root ${path.relative(repo, out) || out})`);
}
