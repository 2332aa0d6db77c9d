// Texture transfer: one texture on the template's UVs for both hands, in every renderer (decoding,
// loading, switching on and off).
import { MAX_TEXTURE_SIDE, state, ui } from './state.js';
import { messageOf } from './status.js';
import { redrawLive } from './sources/webcam.js';

/**
 * Decodes an image (a Blob or File the browser can decode) to RGBA, rows top first (what
 * Renderer.setTexture takes: UV (u, v) is pixel (u·width, v·height) from the top-left), scaled
 * down to fit `maxSide`. Throws a readable error for files that are not images.
 */
export async function decodeImage(blob, maxSide = MAX_TEXTURE_SIDE) {
  let bitmap;
  try {
    bitmap = await createImageBitmap(blob, { premultiplyAlpha: 'none', colorSpaceConversion: 'none' });
  } catch (e) {
    throw new Error(`not an image this browser can decode (${messageOf(e)})`);
  }
  try {
    if (!bitmap.width || !bitmap.height) throw new Error('the image is empty');
    const k = Math.min(1, maxSide / Math.max(bitmap.width, bitmap.height));
    const width = Math.max(1, Math.round(bitmap.width * k));
    const height = Math.max(1, Math.round(bitmap.height * k));
    let canvas;
    if (typeof OffscreenCanvas === 'function') {
      canvas = new OffscreenCanvas(width, height);
    } else {
      canvas = document.createElement('canvas');
      canvas.width = width;
      canvas.height = height;
    }
    const g = canvas.getContext('2d', { willReadFrequently: true });
    g.drawImage(bitmap, 0, 0, width, height);
    return { width, height, rgba: g.getImageData(0, 0, width, height).data };
  } finally {
    bitmap.close();
  }
}

/** Gives a renderer the current texture and the toggle's state. */
export function applyTexture(renderer) {
  if (!renderer) return;
  const tex = state.texture;
  if (tex) renderer.setTexture(tex.width, tex.height, tex.rgba);
  renderer.setTextureEnabled(ui.texture.checked);
}

/** Makes a decoded image the texture of both renderers; throws (keeping the old one) if refused. */
function useTexture(tex) {
  const t0 = performance.now();
  state.renderer.setTexture(tex.width, tex.height, tex.rgba); // validates: throws first
  for (const r of [state.overlay, ...(state.compare.panes ?? []).map((p) => p.renderer)]) {
    try {
      r?.setTexture(tex.width, tex.height, tex.rgba);
    } catch (e) {
      console.warn(e);
    }
  }
  state.texture = { ...tex, uploadMs: performance.now() - t0 };
  ui.texture.title = `${tex.name}: ${tex.width}×${tex.height}`;
  redrawAll();
}

/** Redraws what shows the hands now (after a texture change). */
export function redrawAll() {
  state.dirty = true;
  if (state.source === 'webcam') redrawLive();
}

/** Switches the texture on or off for both hands in both views (persists across sources). */
export function setTextureOn(on) {
  ui.texture.checked = on;
  state.renderer?.setTextureEnabled(on);
  state.overlay?.setTextureEnabled(on);
  for (const pane of state.compare.panes ?? []) pane.renderer.setTextureEnabled(on);
  redrawAll();
}

/** Loads an image (URL fetch, or a file the user picked) as the texture; `name` for messages. */
export async function loadTexture(blob, name) {
  const t0 = performance.now();
  const maxSide = Math.min(MAX_TEXTURE_SIDE, state.renderer?.maxTextureSize ?? MAX_TEXTURE_SIDE);
  const img = await decodeImage(blob, maxSide);
  useTexture({ name, ...img, decodeMs: performance.now() - t0 });
  return state.texture;
}
