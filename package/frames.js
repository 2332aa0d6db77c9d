// fourier-hand-flow: per-frame hands in — validation (typed errors naming the field) and the
// core's joints document on a uniform time grid. Everything here reads caller-made objects, so it
// loops by index (a hole in an array is an undefined entry, refused, never skipped), bounds every
// length before looping (a sparse array of length 2³² − 1 costs nothing to make) and shows bad
// values with shown() (a Symbol or a null-prototype object in a template string throws).
import { JOINT_COUNT } from './core.js';

const SIDES = new Set(['left', 'right']);

/** At most this many hands in one frame (the fit keeps the best-scored one per side anyway). */
export const MAX_HANDS = 64;

/** A value as an error message shows it; never throws (Symbols, BigInts, null-prototype objects). */
export function shown(v) {
  switch (typeof v) {
    case 'string':
      return JSON.stringify(v.length > 40 ? `${v.slice(0, 40)}…` : v);
    case 'bigint':
      return `${v}n`;
    case 'function':
      return 'a function';
    case 'object':
      if (v === null) return 'null';
      if (Array.isArray(v)) return `an array of ${v.length}`;
      if (ArrayBuffer.isView(v)) return `a typed array of ${v.length ?? v.byteLength}`;
      return 'an object';
    default:
      return String(v); // numbers, booleans, undefined, Symbols
  }
}

function checkJoints(j, at) {
  if (j instanceof Float32Array || j instanceof Float64Array || (Array.isArray(j) && j.length === 3 * JOINT_COUNT && typeof j[0] === 'number')) {
    if (j.length !== 3 * JOINT_COUNT) throw new TypeError(`${at}: joints needs ${3 * JOINT_COUNT} numbers, got ${j.length}`);
    const out = [];
    for (let i = 0; i < JOINT_COUNT; i++) {
      const p = [j[3 * i], j[3 * i + 1], j[3 * i + 2]];
      if (!p.every(Number.isFinite)) throw new TypeError(`${at}: joint ${i} is not finite`);
      out.push(p);
    }
    return out;
  }
  if (!Array.isArray(j) || j.length !== JOINT_COUNT) throw new TypeError(`${at}: joints must be ${JOINT_COUNT} × [x, y, z] (or ${3 * JOINT_COUNT} numbers), got ${Array.isArray(j) ? `${j.length} entries` : shown(j)}`);
  const out = [];
  for (let i = 0; i < JOINT_COUNT; i++) {
    const p = j[i];
    if (!(p?.length === 3) || ![p[0], p[1], p[2]].every(Number.isFinite)) throw new TypeError(`${at}: joint ${i} must be [x, y, z] of finite numbers`);
    out.push([+p[0], +p[1], +p[2]]);
  }
  return out;
}

export function checkHand(h, at) {
  if (!h || typeof h !== 'object') throw new TypeError(`${at}: a hand must be an object {handedness, score, joints}`);
  const side = typeof h.handedness === 'string' ? h.handedness.toLowerCase() : h.handedness;
  if (!SIDES.has(side)) throw new TypeError(`${at}: handedness must be "left" or "right", got ${shown(h.handedness)}`);
  const score = h.score ?? 1;
  if (!(Number.isFinite(score) && score >= 0 && score <= 1)) throw new TypeError(`${at}: score must be in [0, 1], got ${shown(h.score)}`);
  return { handedness: side, score, joints: checkJoints(h.joints, at) };
}

/** A frame's hands, each checked (`at`: "what: frame i"); at most MAX_HANDS. */
export function checkHands(hands, at) {
  if (!Array.isArray(hands)) throw new TypeError(`${at} must be {hands: [...]}, got hands ${shown(hands)}`);
  if (hands.length > MAX_HANDS) throw new RangeError(`${at} has ${hands.length} hands, more than ${MAX_HANDS}`);
  const out = [];
  for (let k = 0; k < hands.length; k++) out.push(checkHand(hands[k], `${at}, hand ${k}`));
  return out;
}

export function medianStep(times) {
  const d = [];
  for (let i = 1; i < times.length; i++) if (times[i] > times[i - 1]) d.push(times[i] - times[i - 1]);
  if (!d.length) return NaN;
  d.sort((a, b) => a - b);
  return d[d.length >> 1];
}

/** The core's frame-rate range (joints_json.rs MIN_FPS / MAX_FPS). */
export const MIN_FPS = 0.001;
export const MAX_FPS = 10_000;
/** At most this many grid slots (frames and the gaps between them) in one fit: 9.3 h at 30 fps. */
export const MAX_SLOTS = 1_000_000;

/**
 * Frames (each `{time?, hands}`) → the core's joints document on a uniform grid at `fps`, the
 * absolute time of its frame 0, and how many frames were merged into a slot another frame already
 * had (`merged`). Frames with times are placed on a grid anchored at the newest one, t_n: slot
 * S − 1 − round((t_n − time)·fps), so the newest frame keeps its own time (missing slots stay empty
 * and are bridged by the fit); without times frame i is at i / fps. Two frames in one slot keep,
 * per side, the hand with the higher score (as the core does for two hands of one side in a frame).
 */
export function jointsDocument(frames, fps, what = 'fit') {
  if (frames && !Array.isArray(frames) && Array.isArray(frames.frames)) {
    fps ??= frames.fps;
    frames = frames.frames;
  }
  if (!Array.isArray(frames)) throw new TypeError(`${what}: frames must be an array of {time, hands} (or a joints document {fps, frames})`);
  const n = frames.length;
  if (n > MAX_SLOTS) throw new RangeError(`${what}: ${n} frames, more than ${MAX_SLOTS} in one fit; fit shorter pieces`);
  let timed = n > 0;
  let anyTime = false;
  for (let i = 0; i < n; i++) {
    const time = frames[i]?.time;
    if (!Number.isFinite(time)) timed = false;
    if (time !== undefined) anyTime = true;
  }
  if (!timed && anyTime) throw new TypeError(`${what}: give every frame a finite time (seconds), or none and an fps`);
  if (timed) {
    for (let i = 1; i < n; i++) {
      if (!(frames[i].time >= frames[i - 1].time)) throw new TypeError(`${what}: frame times must not decrease (frame ${i}: ${frames[i].time} after ${frames[i - 1].time})`);
    }
  }
  if (fps === undefined) {
    if (!timed) throw new TypeError(`${what}: frames without times need { fps }`);
    fps = 1 / medianStep(Array.from({ length: n }, (_, i) => frames[i].time));
    if (!Number.isFinite(fps)) throw new TypeError(`${what}: cannot tell the frame rate from the frame times; pass { fps }`);
  }
  if (!(Number.isFinite(fps) && fps >= MIN_FPS && fps <= MAX_FPS)) {
    throw new RangeError(`${what}: fps must be ${MIN_FPS} to ${MAX_FPS} frames per second, got ${shown(fps)}${timed ? ' (from the frame times)' : ''}`);
  }
  // the grid is anchored at the newest frame, which lands on its own time exactly (a stream samples
  // `lead` past it); the others are rounded to the nearest slot before it
  const tEnd = timed ? frames[n - 1].time : 0;
  const slots = timed ? Math.round((tEnd - frames[0].time) * fps) + 1 : n;
  if (!(slots <= MAX_SLOTS)) {
    throw new RangeError(`${what}: ${n} frames over ${timed ? (tEnd - frames[0].time).toFixed(3) : '?'} s at ${fps} fps make ${slots} grid slots, more than ${MAX_SLOTS}; fit shorter pieces or pass a lower { fps }`);
  }
  const out = Array.from({ length: slots }, () => null);
  let merged = 0;
  for (let i = 0; i < n; i++) {
    const f = frames[i];
    if (!f || typeof f !== 'object') throw new TypeError(`${what}: frame ${i} must be {hands: [...]}, got ${shown(f)}`);
    const slot = timed ? slots - 1 - Math.round((tEnd - f.time) * fps) : i;
    const hands = checkHands(f.hands, `${what}: frame ${i}`);
    if (out[slot] === null) {
      out[slot] = { hands };
      continue;
    }
    merged++;
    const bySide = new Map();
    for (const h of [...out[slot].hands, ...hands]) {
      const had = bySide.get(h.handedness);
      if (!had || h.score > had.score) bySide.set(h.handedness, h);
    }
    out[slot] = { hands: [...bySide.values()] };
  }
  for (let i = 0; i < slots; i++) out[i] ??= { hands: [] };
  return { doc: { fps, frames: out }, timeOffset: timed ? tEnd - (slots - 1) / fps : 0, merged };
}
