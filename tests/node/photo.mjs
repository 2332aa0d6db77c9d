// A photo decoded to raw RGBA by ffmpeg (Node has no image decoder), for the Node tests of Ψ.
import { execFileSync } from 'node:child_process';

/**
 * `file` as {width, height, data, rgba}: `data` and `rgba` are the same bytes (ImageData-like for the
 * package's tracker, the raw buffer for the wasm API's processRgba). Throws when ffmpeg gives less
 * than a whole frame.
 */
export function decodeRgba(file) {
  const probe = execFileSync('ffprobe', ['-v', 'error', '-select_streams', 'v:0', '-show_entries', 'stream=width,height', '-of', 'csv=p=0', file], { encoding: 'utf8' });
  const [width, height] = probe.trim().split(',').map(Number);
  const out = execFileSync('ffmpeg', ['-v', 'error', '-i', file, '-f', 'rawvideo', '-pix_fmt', 'rgba', '-'], { maxBuffer: 1 << 28 });
  if (out.length !== width * height * 4) throw new Error(`ffmpeg gave ${out.length} bytes for a ${width}×${height} RGBA frame of ${file}`);
  const rgba = new Uint8Array(out.buffer, out.byteOffset, out.length);
  return { width, height, data: rgba, rgba };
}
