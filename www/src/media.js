// The video pane: the mesh overlay's renderer, the pane's layout (sized to the frames), the 2D
// landmarks drawn over the frames, grabbing a frame's pixels, and hands as per-frame joints.
import { BONES, glScale, HAND_COLOURS, HFOV_DEG, state, ui } from './state.js';
import { messageOf, notify } from './status.js';
import { createRenderer } from './core.js';
import { applyTexture } from './texture.js';
import { redrawLive } from './sources/webcam.js';

export function ensureOverlay() {
  if (state.overlay) return state.overlay;
  try {
    state.overlay = createRenderer(ui.overlayMesh);
    state.overlay.showJoints = false;
    state.overlay.setCameraOverlay(HFOV_DEG);
    applyTexture(state.overlay);
    if (window.__fhf) window.__fhf.overlay = state.overlay;
  } catch (e) {
    notify(`The mesh overlay is unavailable: ${messageOf(e)}`);
  }
  return state.overlay;
}

/** Sizes the video pane's frame (and its overlay canvases) to the frames' aspect ratio. */
export function layoutMedia() {
  const { w, h } = state.mediaSize;
  if (!w || !h) return;
  const cw = ui.media.clientWidth;
  const ch = ui.media.clientHeight;
  if (!cw || !ch) return;
  const s = Math.min(cw / w, ch / h);
  const fw = Math.max(1, Math.floor(w * s));
  const fh = Math.max(1, Math.floor(h * s));
  ui.mediaFrame.style.width = `${fw}px`;
  ui.mediaFrame.style.height = `${fh}px`;
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  const bw = Math.max(1, Math.round(fw * dpr));
  const bh = Math.max(1, Math.round(fh * dpr));
  for (const c of [ui.overlayMesh, ui.overlay2d, ui.still]) {
    // the mesh overlay is WebGL: its buffer at glScale() (the 2D canvases at full size)
    const k = c === ui.overlayMesh ? glScale() : 1;
    const [bufW, bufH] = [Math.max(1, Math.round(bw * k)), Math.max(1, Math.round(bh * k))];
    if (c.width !== bufW || c.height !== bufH) {
      c.width = bufW;
      c.height = bufH;
    }
  }
  state.upload.shownStill = -1;
  state.dirty = true;
  if (state.source === 'webcam') redrawLive();
}

export function setMediaSize(w, h) {
  if (state.mediaSize.w !== w || state.mediaSize.h !== h) {
    state.mediaSize = { w, h };
    layoutMedia();
  }
}

export function clear2d() {
  const c = ui.overlay2d;
  c.getContext('2d').clearRect(0, 0, c.width, c.height);
}

/** The 21 image landmarks and bones of each hand (pixel coordinates of a w × h frame). */
export function drawLandmarks(hands, w, h) {
  const c = ui.overlay2d;
  const g = c.getContext('2d');
  g.clearRect(0, 0, c.width, c.height);
  if (!ui.showLandmarks.checked || !hands?.length || !w || !h) return;
  const sx = c.width / w;
  const sy = c.height / h;
  const lw = Math.max(1.5, c.width / 300);
  g.lineCap = 'round';
  for (const hand of hands) {
    const p = hand.imageLandmarks;
    const colour = HAND_COLOURS[hand.handedness] ?? '#fff';
    g.lineWidth = lw;
    g.strokeStyle = colour;
    g.beginPath();
    for (const [a, b] of BONES) {
      g.moveTo(p[a][0] * sx, p[a][1] * sy);
      g.lineTo(p[b][0] * sx, p[b][1] * sy);
    }
    g.stroke();
    g.fillStyle = '#ffffff';
    for (const q of p) {
      g.beginPath();
      g.arc(q[0] * sx, q[1] * sy, lw * 1.4, 0, 2 * Math.PI);
      g.fill();
      g.stroke();
    }
  }
}

/** The frames' hands in per-frame joints JSON form. */
export const jointsFrame = (hands) => ({ hands: hands.map((h) => ({ handedness: h.handedness, score: h.score, joints: h.joints })) });
