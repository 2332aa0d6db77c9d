#!/usr/bin/env node
// Paints the demo's default texture, a UV checker for the template's UV square, and writes it as
// a PNG with node's zlib (no dependencies):
//   node scripts/make-texture.mjs [out.png] [size]      (default www/textures/uv-checker.png 512)
// 8 × 8 cells: column A–H along u, row 1–8 along v (glTF UVs: v = 0 is the image's top row, so
// "A1" is the top-left cell). Each cell has its own hue, (column + 3·row) · 45°, so a neighbour
// in u differs by 45° and one in v by 135°, and a flipped or shifted UV lands on another colour;
// light and dark cells alternate like a checker; dark grid lines at the cell borders, fainter ones
// at half cells; each cell is labelled (e.g. "C5") so that mirroring and rotation show.
// Also a module: encodePng(width, height, rgba) and paintChecker(size) for the tests.
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { fileURLToPath } from 'node:url';

export const CELLS = 8;

/** The hue (degrees) of cell (column i along u, row j along v). */
export const cellHue = (i, j) => ((i + 3 * j) % CELLS) * (360 / CELLS);

/** HSV (h in degrees, s, v in [0, 1]) to 8-bit RGB. */
export function hsv(h, s, v) {
  const f = (n) => {
    const k = (n + h / 60) % 6;
    return Math.round(255 * (v - v * s * Math.max(0, Math.min(k, 4 - k, 1))));
  };
  return [f(5), f(3), f(1)];
}

// 5 × 7 glyphs (rows top to bottom, bit 4 = leftmost column)
const GLYPHS = {
  A: [0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11],
  B: [0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e],
  C: [0x0e, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0e],
  D: [0x1e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1e],
  E: [0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f],
  F: [0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x10],
  G: [0x0e, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0f],
  H: [0x11, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11],
  1: [0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e],
  2: [0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f],
  3: [0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e],
  4: [0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02],
  5: [0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e],
  6: [0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e],
  7: [0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
  8: [0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e],
};

/** The checker as RGBA (rows top first), `size` × `size` pixels (a multiple of 64 keeps lines crisp). */
export function paintChecker(size = 512) {
  const rgba = new Uint8Array(size * size * 4);
  const cell = size / CELLS;
  const line = Math.max(1, Math.round(size / 256)); // 2 px at 512
  const glyphScale = Math.max(1, Math.round(size / 256));
  const put = (x, y, [r, g, b]) => {
    const at = 4 * (y * size + x);
    rgba[at] = r;
    rgba[at + 1] = g;
    rgba[at + 2] = b;
    rgba[at + 3] = 255;
  };
  for (let y = 0; y < size; y++) {
    const j = Math.min(CELLS - 1, Math.floor(y / cell));
    const fy = y - j * cell;
    for (let x = 0; x < size; x++) {
      const i = Math.min(CELLS - 1, Math.floor(x / cell));
      const fx = x - i * cell;
      const light = (i + j) % 2 === 0;
      let rgb = hsv(cellHue(i, j), light ? 0.7 : 0.9, light ? 0.85 : 0.6);
      const border = (f) => f < line / 2 || f >= cell - line / 2;
      const half = (f) => Math.abs(f - cell / 2) < Math.max(1, line / 2);
      if (border(fx) || border(fy)) rgb = [24, 24, 28];
      else if (half(fx) || half(fy)) rgb = rgb.map((c) => Math.round(c * 0.75));
      put(x, y, rgb);
    }
  }
  // labels: column letter + row digit, near each cell's top-left corner
  const margin = Math.round(cell / 10);
  for (let j = 0; j < CELLS; j++) {
    for (let i = 0; i < CELLS; i++) {
      const text = `${'ABCDEFGH'[i]}${j + 1}`;
      let x0 = i * cell + margin;
      const y0 = j * cell + margin;
      for (const ch of text) {
        const g = GLYPHS[ch];
        for (let gy = 0; gy < 7; gy++) {
          for (let gx = 0; gx < 5; gx++) {
            if (!(g[gy] & (0x10 >> gx))) continue;
            for (let sy = 0; sy < glyphScale; sy++) {
              for (let sx = 0; sx < glyphScale; sx++) put(x0 + gx * glyphScale + sx, y0 + gy * glyphScale + sy, [250, 250, 250]);
            }
          }
        }
        x0 += 6 * glyphScale;
      }
    }
  }
  return rgba;
}

/** The axis-aligned box (pixels, [x0, y0, x1, y1)) of each cell's label, for tests avoiding them. */
export function labelBox(i, j, size = 512) {
  const cell = size / CELLS;
  const margin = Math.round(cell / 10);
  const s = Math.max(1, Math.round(size / 256));
  return [i * cell + margin, j * cell + margin, i * cell + margin + 11 * s, j * cell + margin + 7 * s];
}

// zlib.crc32 is Node ≥ 20.15; the table version otherwise
const CRC_TABLE = Array.from({ length: 256 }, (_, n) => {
  let c = n;
  for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});
function crc32(buf) {
  if (zlib.crc32) return zlib.crc32(buf);
  let c = 0xffffffff;
  for (const b of buf) c = CRC_TABLE[(c ^ b) & 255] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

function chunk(type, data) {
  const head = Buffer.alloc(8);
  head.writeUInt32BE(data.length, 0);
  head.write(type, 4, 'latin1');
  const crc = Buffer.alloc(4);
  crc.writeUInt32BE(crc32(Buffer.concat([head.subarray(4), data])) >>> 0, 0);
  return Buffer.concat([head, data, crc]);
}

/** A PNG of RGBA pixels (rows top first); written as RGB when every alpha is 255. */
export function encodePng(width, height, rgba) {
  if (rgba.length !== width * height * 4) throw new Error(`encodePng: ${rgba.length} bytes for ${width}×${height} RGBA`);
  let opaque = true;
  for (let k = 3; k < rgba.length && opaque; k += 4) opaque = rgba[k] === 255;
  const channels = opaque ? 3 : 4;
  const stride = width * channels;
  // filter "Sub" on every row: flat colour areas become zeros, which deflate packs tightly
  const raw = Buffer.alloc(height * (stride + 1));
  for (let y = 0; y < height; y++) {
    const row = y * (stride + 1);
    raw[row] = 1;
    for (let x = 0; x < width; x++) {
      for (let c = 0; c < channels; c++) {
        const v = rgba[4 * (y * width + x) + c];
        const left = x > 0 ? rgba[4 * (y * width + x - 1) + c] : 0;
        raw[row + 1 + x * channels + c] = (v - left) & 255;
      }
    }
  }
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0);
  ihdr.writeUInt32BE(height, 4);
  ihdr[8] = 8; // bit depth
  ihdr[9] = opaque ? 2 : 6; // RGB / RGBA
  ihdr[10] = 0; // deflate
  ihdr[11] = 0; // adaptive filtering
  ihdr[12] = 0; // no interlace
  return Buffer.concat([
    Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]),
    chunk('IHDR', ihdr),
    chunk('IDAT', zlib.deflateSync(raw, { level: 9 })),
    chunk('IEND', Buffer.alloc(0)),
  ]);
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
  const out = path.resolve(process.argv[2] ?? path.join(repo, 'www/textures/uv-checker.png'));
  const size = Number(process.argv[3] ?? 512);
  if (!Number.isInteger(size) || size < 64 || size % CELLS) throw new Error(`size must be a multiple of ${CELLS}, at least 64: ${process.argv[3]}`);
  const png = encodePng(size, size, paintChecker(size));
  fs.mkdirSync(path.dirname(out), { recursive: true });
  fs.writeFileSync(out, png);
  console.log(`[make-texture] wrote ${path.relative(process.cwd(), out)} (${size}×${size}, ${png.length} bytes)`);
}
