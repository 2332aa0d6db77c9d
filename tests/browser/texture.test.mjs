// Texture transfer in the demo page (headless Chromium, SwiftShader WebGL2): the bundled UV checker
// paints both hands; the colour drawn at a template vertex is the checker's colour at that vertex's
// UV at two different times (the texture follows the hands: correspondence); the toggle persists
// across sources; a user image becomes the texture; bad images and sizes give errors and the page
// keeps drawing. Needs www/pkg (scripts/build-wasm.sh), www/sample/joints.json, /usr/bin/chromium.
import { test, before, after, beforeEach } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serve } from '../../scripts/serve.mjs';
import { encodePng, cellHue, CELLS } from '../../scripts/make-texture.mjs';
import { repo, results, CHROMIUM, CHROMIUM_ARGS as ARGS, watchPage, openDemo } from './fixtures.mjs';

let server;
let browser;
let page;
const problems = [];
let loadProblems = [];

// In-page helpers (window.__tex): pixel hues of the 3D view, and the per-vertex colour check.
const HELPERS = `(() => {
  const hue = (r, g, b) => {
    const mx = Math.max(r, g, b), mn = Math.min(r, g, b), c = mx - mn;
    if (c === 0) return { h: 0, c };
    let h = mx === r ? ((g - b) / c) % 6 : mx === g ? (b - r) / c + 2 : (r - g) / c + 4;
    h *= 60;
    if (h < 0) h += 360;
    return { h, c };
  };
  const hueDiff = (a, b) => { const d = Math.abs(a - b) % 360; return Math.min(d, 360 - d); };
  const read = () => {
    const gl = document.getElementById('view').getContext('webgl2');
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    return { w, h, px };
  };
  /** Draws at t; hue histogram (8 bins of 45° centred on 0°, 45°, …) of saturated hand pixels. */
  const hues = (t) => {
    if (!Number.isFinite(t)) throw new Error('hues(t): t must be a number, got ' + t);
    window.__fhf.setTime(t);
    const hands = window.__fhf.draw();
    const { w, h, px } = read();
    const bins = new Array(8).fill(0);
    let fg = 0, saturated = 0, hash = 2166136261;
    for (let i = 0; i < px.length; i += 4) {
      hash = Math.imul(hash ^ (px[i] ^ (px[i + 1] << 8) ^ (px[i + 2] << 16)), 16777619) >>> 0;
      const d = Math.abs(px[i] - px[0]) + Math.abs(px[i + 1] - px[1]) + Math.abs(px[i + 2] - px[2]);
      if (d <= 24) continue;
      fg++;
      const { h: hh, c } = hue(px[i], px[i + 1], px[i + 2]);
      if (c < 40) continue;
      saturated++;
      bins[Math.round(hh / 45) % 8]++;
    }
    return { hands, width: w, height: h, fg, saturated, bins, hash };
  };
  /** Solves VP · (eye, 1) = (0, 0, ·, 0): the camera centre. */
  const eyeOf = (m) => {
    const r = [0, 1, 3].map((k) => [m[k], m[4 + k], m[8 + k], -m[12 + k]]);
    const det3 = (a, b, c) => a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    const col = (i) => r.map((row) => row.map((v, k) => (k === i ? row[3] : v)));
    const D = det3(...r);
    return [0, 1, 2].map((i) => det3(...col(i)) / D);
  };
  /**
   * Draws at t and, for every template vertex of every track that is visible (faces the camera,
   * not behind another surface in a software depth buffer of both hands' triangles), lies well
   * inside a checker cell (margin in cells) and lands on a uniformly coloured 3×3 pixel block,
   * returns its index, the drawn hue and the hue of its checker cell (also of the v-flipped cell,
   * a control). Positions: the GPU path (capturePositions), projected with viewProjection().
   */
  const vertexColours = (t, margin, cellHues) => {
    if (!Number.isFinite(t)) throw new Error('vertexColours(t): t must be a number, got ' + t);
    const cellHue = (i, j) => cellHues[j * ${CELLS} + i];
    const { renderer, flow, wasm } = window.__fhf;
    window.__fhf.setTime(t);
    window.__fhf.draw();
    const { w, h, px } = read();
    const vp = renderer.viewProjection();
    const eye = eyeOf(vp);
    const uv = wasm.templateUvs();
    const project = (p) => {
      const c = [0, 1, 2, 3].map((r) => vp[r] * p[0] + vp[4 + r] * p[1] + vp[8 + r] * p[2] + vp[12 + r]);
      return [(c[0] / c[3] * 0.5 + 0.5) * w, (c[1] / c[3] * 0.5 + 0.5) * h, c[3]]; // pixels (rows bottom-up), depth
    };
    const hands = [];
    for (let track = 0; track < flow.trackCount; track++) {
      const pos = renderer.capturePositions(window.__fhf.state.t, track);
      if (!pos) continue;
      const screen = Array.from({ length: pos.length / 3 }, (_, v) => project([pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]]));
      hands.push({ track, pos, screen, nrm: flow.normals(window.__fhf.state.t, track), tris: wasm.templateTriangles(flow.handedness(track)) });
    }
    // depth buffer (nearest surface's camera depth per pixel centre), 1/depth interpolated on screen
    const zbuf = new Float32Array(w * h).fill(Infinity);
    for (const { screen, tris } of hands) {
      for (let k = 0; k < tris.length; k += 3) {
        const [a, b, c] = [screen[tris[k]], screen[tris[k + 1]], screen[tris[k + 2]]];
        const area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if (!area || a[2] <= 0 || b[2] <= 0 || c[2] <= 0) continue;
        const x0 = Math.max(0, Math.floor(Math.min(a[0], b[0], c[0]))), x1 = Math.min(w - 1, Math.ceil(Math.max(a[0], b[0], c[0])));
        const y0 = Math.max(0, Math.floor(Math.min(a[1], b[1], c[1]))), y1 = Math.min(h - 1, Math.ceil(Math.max(a[1], b[1], c[1])));
        for (let y = y0; y <= y1; y++) for (let x = x0; x <= x1; x++) {
          const px_ = x + 0.5, py_ = y + 0.5;
          const l1 = ((b[0] - px_) * (c[1] - py_) - (b[1] - py_) * (c[0] - px_)) / area;
          const l2 = ((c[0] - px_) * (a[1] - py_) - (c[1] - py_) * (a[0] - px_)) / area;
          const l3 = 1 - l1 - l2;
          if (l1 < 0 || l2 < 0 || l3 < 0) continue;
          const z = 1 / (l1 / a[2] + l2 / b[2] + l3 / c[2]);
          if (z < zbuf[y * w + x]) zbuf[y * w + x] = z;
        }
      }
    }
    const out = [];
    let considered = 0;
    let hidden = 0;
    for (const { track, pos, screen, nrm } of hands) {
      for (let v = 0; v < pos.length / 3; v++) {
        const u = uv[2 * v] * ${CELLS}, vv = uv[2 * v + 1] * ${CELLS};
        if (Math.abs(u - Math.round(u)) < margin || Math.abs(vv - Math.round(vv)) < margin) continue;
        const p = [pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]];
        const e = [eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]];
        const n = [nrm[3 * v], nrm[3 * v + 1], nrm[3 * v + 2]];
        const facing = (e[0] * n[0] + e[1] * n[1] + e[2] * n[2]) / Math.hypot(...e) / Math.hypot(...n);
        if (!(facing > 0.3)) continue; // outward normals (left hands too): the back side is hidden
        const x = Math.floor(screen[v][0]), y = Math.floor(screen[v][1]);
        if (x < 1 || y < 1 || x >= w - 1 || y >= h - 1) continue;
        considered++;
        // hidden when any pixel of its 3×3 block shows a surface 2 mm or more in front of it
        let occluded = false;
        for (let dy = -1; dy <= 1; dy++) for (let dx = -1; dx <= 1; dx++) occluded ||= zbuf[(y + dy) * w + x + dx] < screen[v][2] - 0.002;
        if (occluded) {
          hidden++;
          continue;
        }
        const block = [];
        for (let dy = -1; dy <= 1; dy++) for (let dx = -1; dx <= 1; dx++) {
          const at = 4 * ((y + dy) * w + x + dx);
          block.push(hue(px[at], px[at + 1], px[at + 2]));
        }
        if (block.some((b) => b.c < 25)) continue;
        const ref = block[4].h;
        if (block.some((b) => hueDiff(b.h, ref) > 12)) continue;
        const i = Math.floor(u), j = Math.floor(vv);
        out.push({ track, v, hue: ref, want: cellHue(i, j), flipped: cellHue(i, ${CELLS} - 1 - j), x, y });
      }
    }
    return { samples: out, considered, hidden };
  };
  window.__tex = { hue, hueDiff, read, hues, vertexColours };
})()`;

before(async () => {
  fs.mkdirSync(results, { recursive: true });
  server = await serve(0).ready;
  browser = await chromium.launch({ executablePath: CHROMIUM, args: ARGS });
  page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
  watchPage(page, problems);
  await openDemo(page, server, problems, { screenshot: 'texture-error' });
  await page.evaluate(HELPERS);
  loadProblems = problems.splice(0);
});

beforeEach(() => {
  problems.length = 0;
});

after(async () => {
  await browser?.close();
  await new Promise((r) => (server ? server.close(r) : r()));
});

const times = async () => {
  const { start, end } = await page.evaluate(() => ({ start: window.__fhf.flow.startTime, end: window.__fhf.flow.endTime }));
  return [start + 0.3 * (end - start), start + 0.7 * (end - start)];
};
const CELL_HUES = Array.from({ length: CELLS * CELLS }, (_, k) => cellHue(k % CELLS, Math.floor(k / CELLS)));
const chooseSource = (name) => page.click(`.segmented label:has-text("${name}")`);
const binsUsed = (bins, total, share = 0.02) => bins.filter((b) => b > share * total).length;

test('the UV checker paints both hands, and each vertex keeps its UV colour over time', { timeout: 180_000 }, async () => {
  assert.deepEqual(loadProblems, [], 'no errors while loading');
  const info = await page.evaluate(() => {
    const { texture, renderer } = window.__fhf;
    return {
      name: texture?.name,
      size: Array.from(renderer.textureSize),
      max: renderer.maxTextureSize,
      enabled: renderer.textureEnabled,
      checked: document.getElementById('texture').checked,
      decodeMs: texture?.decodeMs,
      uploadMs: texture?.uploadMs,
      // the decoded checker at cell centres: its hue is cellHue(column, row), rows top first
      centres: Array.from({ length: 64 }, (_, k) => {
        const i = k % 8, j = Math.floor(k / 8);
        const at = 4 * ((j * 64 + 40) * texture.width + i * 64 + 40);
        return window.__tex.hue(texture.rgba[at], texture.rgba[at + 1], texture.rgba[at + 2]).h;
      }),
    };
  });
  const png = fs.statSync(path.join(repo, 'www/textures/uv-checker.png')).size;
  console.log(`# default texture ${info.name}: ${info.size.join('×')} (${png} bytes PNG), decode ${info.decodeMs.toFixed(1)} ms, upload + mipmaps ${info.uploadMs.toFixed(1)} ms; MAX_TEXTURE_SIZE ${info.max}`);
  assert.equal(info.name, 'textures/uv-checker.png');
  assert.deepEqual(info.size, [512, 512]);
  assert.ok(png < 100_000, `the PNG is ${png} bytes`);
  assert.equal(info.enabled, false, 'off by default');
  assert.equal(info.checked, false);
  for (let k = 0; k < 64; k++) {
    const want = cellHue(k % 8, Math.floor(k / 8));
    const d = Math.min(Math.abs(info.centres[k] - want), 360 - Math.abs(info.centres[k] - want));
    assert.ok(d < 3, `cell ${k}: decoded hue ${info.centres[k]}, the script paints ${want}`);
  }

  await page.uncheck('#show-joints'); // the joints overlay is drawn over the mesh
  const [t1, t2] = await times();

  // (a) the picture: skin tone only without, the checker's hues with the texture
  const plain = await page.evaluate((t) => window.__tex.hues(t), t1);
  await page.check('#texture');
  assert.equal(await page.evaluate(() => window.__fhf.renderer.textureEnabled), true);
  const textured = await page.evaluate((t) => window.__tex.hues(t), t1);
  console.log(`# t ${t1.toFixed(2)} s: hue bins of saturated hand pixels without texture [${plain.bins}], with [${textured.bins}]`);
  assert.equal(textured.hands, 2);
  assert.notEqual(textured.hash, plain.hash, 'the texture changes the picture');
  assert.ok(Math.abs(textured.fg - plain.fg) < 0.05 * plain.fg, `same silhouette: ${textured.fg} vs ${plain.fg} hand pixels`);
  assert.ok(binsUsed(plain.bins, plain.saturated) <= 2, `untextured: skin hues only [${plain.bins}]`);
  assert.ok(binsUsed(textured.bins, textured.saturated) >= 6, `textured: the checker's hues [${textured.bins}]`);
  await page.locator('#view').screenshot({ path: path.join(results, 'texture.png') });

  // (b) correspondence: at both times, the hue drawn at a visible vertex is its UV cell's hue
  const margin = 0.2; // cells: keeps filtering (mipmaps) inside the cell
  const hueDiff = (a, b) => Math.min(Math.abs(a - b) % 360, 360 - (Math.abs(a - b) % 360));
  const TOL = 20; // neighbouring cells differ by ≥ 45°
  const runs = [];
  for (const t of [t1, t2]) {
    const { samples, considered, hidden } = await page.evaluate(([tt, m, hues]) => window.__tex.vertexColours(tt, m, hues), [t, margin, CELL_HUES]);
    const match = samples.filter((s) => hueDiff(s.hue, s.want) <= TOL).length / samples.length;
    const flipped = samples.filter((s) => hueDiff(s.hue, s.flipped) <= TOL).length / samples.length;
    const tracks = new Set(samples.map((s) => s.track)).size;
    runs.push({ t, samples, considered, hidden, match, flipped, tracks });
    console.log(
      `# t ${t.toFixed(2)} s: ${samples.length} vertices checked on ${tracks} hands (${considered} facing the camera inside cells, ${hidden} of them hidden): ` +
        `${(100 * match).toFixed(1)} % show their UV cell's hue; with v flipped ${(100 * flipped).toFixed(1)} %`,
    );
    assert.equal(tracks, 2, 'both hands sampled');
    assert.ok(samples.length >= 100, `only ${samples.length} vertices could be checked`);
    assert.ok(match >= 0.95, `${(100 * match).toFixed(1)} % of the vertices show their UV's colour`);
    assert.ok(flipped <= 0.1, `the v-flipped UVs should not match (${(100 * flipped).toFixed(1)} %)`);
  }
  // the same vertices at both times: the same colour although the hand moved
  const at2 = new Map(runs[1].samples.map((s) => [`${s.track}:${s.v}`, s]));
  const both = runs[0].samples.filter((s) => at2.has(`${s.track}:${s.v}`));
  const same = both.filter((s) => hueDiff(s.hue, at2.get(`${s.track}:${s.v}`).hue) <= TOL).length / both.length;
  const moved = both.map((s) => Math.hypot(s.x - at2.get(`${s.track}:${s.v}`).x, s.y - at2.get(`${s.track}:${s.v}`).y)).sort((a, b) => a - b);
  console.log(
    `# ${both.length} vertices checked at both times: ${(100 * same).toFixed(1)} % the same hue; ` +
      `they moved ${moved[Math.floor(moved.length / 2)].toFixed(1)} px (median) on screen between t ${t1.toFixed(2)} and ${t2.toFixed(2)} s`,
  );
  assert.ok(both.length >= 50, `${both.length} vertices visible at both times`);
  assert.ok(same >= 0.95, `${(100 * same).toFixed(1)} % keep their colour`);
  assert.ok(moved[Math.floor(moved.length / 2)] > 5, 'the hands moved between the two times');
  assert.deepEqual(problems, []);
});

test('the texture toggle persists across sources and applies to the overlay renderer', { timeout: 120_000 }, async () => {
  const [t1] = await times();
  await page.check('#texture');
  const before = await page.evaluate((t) => window.__tex.hues(t), t1);
  await chooseSource('Upload');
  await page.waitForFunction(() => document.body.dataset.source === 'upload' && window.__fhf.overlay);
  const overlay = await page.evaluate(() => ({ enabled: window.__fhf.overlay.textureEnabled, size: Array.from(window.__fhf.overlay.textureSize) }));
  assert.deepEqual(overlay, { enabled: true, size: [512, 512] }, 'the video overlay renderer has the texture on');
  await chooseSource('Sample');
  await page.waitForFunction(() => document.body.dataset.source === 'sample' && window.__fhf.flow);
  assert.equal(await page.isChecked('#texture'), true);
  const back = await page.evaluate((t) => window.__tex.hues(t), t1);
  assert.equal(back.hash, before.hash, 'the same textured picture after Upload → Sample');

  // off: back to the skin tone, in both renderers
  await page.uncheck('#texture');
  const off = await page.evaluate((t) => ({ ...window.__tex.hues(t), overlay: window.__fhf.overlay.textureEnabled }), t1);
  assert.equal(off.overlay, false);
  assert.ok(binsUsed(off.bins, off.saturated) <= 2, `skin hues only [${off.bins}]`);
  assert.deepEqual(problems, []);
});

test('a user image becomes the texture; bad images and sizes are refused and the page keeps drawing', { timeout: 120_000 }, async () => {
  const [t1] = await times();
  // a 16×16 image: red on the left half of the UV square (u < ½), blue on the right
  const w = 16;
  const rgba = new Uint8Array(w * w * 4);
  for (let k = 0; k < w * w; k++) rgba.set(k % w < w / 2 ? [220, 30, 30, 255] : [30, 60, 220, 255], 4 * k);
  await page.setInputFiles('#texture-file', { name: 'halves.png', mimeType: 'image/png', buffer: encodePng(w, w, rgba) });
  await page.waitForFunction(() => window.__fhf.texture?.name === 'halves.png');
  assert.equal(await page.isChecked('#texture'), true, 'loading a texture switches it on');
  const halves = await page.evaluate((t) => ({ ...window.__tex.hues(t), size: Array.from(window.__fhf.renderer.textureSize) }), t1);
  assert.deepEqual(halves.size, [16, 16]);
  const redBlue = halves.bins[0] + halves.bins[5]; // ~0° and ~225–240°
  console.log(`# halves.png: hue bins [${halves.bins}]`);
  assert.ok(redBlue > 0.9 * halves.saturated, `red and blue only: [${halves.bins}]`);
  assert.ok(halves.bins[0] > 0.05 * halves.saturated && halves.bins[5] > 0.05 * halves.saturated, 'both halves show');

  // a file that is no image: a message, the page stays ready and keeps the texture
  await page.setInputFiles('#texture-file', { name: 'broken.png', mimeType: 'image/png', buffer: Buffer.from('this is not a PNG') });
  await page.waitForSelector('#error', { state: 'visible' });
  assert.match(await page.textContent('#error-text'), /broken\.png: could not use it as a texture: not an image/);
  assert.equal(await page.evaluate(() => document.body.dataset.state), 'ready');
  await page.click('#error-dismiss');
  const after = await page.evaluate((t) => ({ ...window.__tex.hues(t), name: window.__fhf.texture.name }), t1);
  assert.equal(after.hands, 2, 'still drawing both hands');
  assert.equal(after.name, 'halves.png');
  assert.equal(after.hash, halves.hash, 'the previous texture is kept');
  assert.ok(problems.length <= 1 && problems.every((p) => /broken\.png/.test(p)), problems.join('\n'));
  problems.length = 0;

  // the renderer's typed errors
  const errors = await page.evaluate(() => {
    const r = window.__fhf.renderer;
    const msg = (f) => {
      try {
        f();
        return null;
      } catch (e) {
        return e.message;
      }
    };
    const max = r.maxTextureSize;
    return {
      zero: msg(() => r.setTexture(0, 4, new Uint8Array(0))),
      length: msg(() => r.setTexture(2, 2, new Uint8Array(15))),
      large: msg(() => r.setTexture(max + 1, 1, new Uint8Array((max + 1) * 4))),
      clamped: msg(() => r.setTexture(1, 1, new Uint8ClampedArray([10, 20, 30, 255]))),
      size: Array.from(r.textureSize),
      max,
    };
  });
  // the package's HandRenderer checks sizes and lengths first (naming the call); the GPU limit is the core's
  assert.match(errors.zero, /HandRenderer\.setTexture: width and height must be positive integers, got 0 × 4/);
  assert.match(errors.length, /HandRenderer\.setTexture: 2 × 2 RGBA needs 16 bytes, got 15/);
  assert.match(errors.large, new RegExp(`${errors.max + 1}×1 is larger than this GPU's MAX_TEXTURE_SIZE ${errors.max}`));
  assert.equal(errors.clamped, null, 'ImageData.data (Uint8ClampedArray) is accepted');
  assert.deepEqual(errors.size, [1, 1]);

  // back to the checker, off
  await page.evaluate(async () => window.__fhf.loadTexture(await (await fetch('textures/uv-checker.png')).blob(), 'textures/uv-checker.png'));
  await page.uncheck('#texture');
  await page.check('#show-joints');
  assert.equal(await page.evaluate(() => window.__fhf.pixelStats().hands), 2);
  assert.deepEqual(problems, []);
});
