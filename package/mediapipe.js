// fourier-hand-flow: fromMediaPipe() — MediaPipe HandLandmarker results (tasks-vision or the
// legacy solution) as the package's per-frame hands, placed in the camera frame like the tracker.
// The placement is the Rust core's (crate/src/camera.rs, `wasm.placeJoints`, in both wasm builds),
// the same code the tracker runs, so fromMediaPipe needs init() first.
// Like frames.js it reads caller-made objects: index loops (holes are refused, not skipped), lengths
// bounded before looping, bad values shown with shown(), and every number it returns finite.
import { JOINT_COUNT, ready, wasm } from './core.js';
import { MAX_HANDS, shown } from './frames.js';

/** The largest image side (px) fromMediaPipe takes: whole numbers up to 2²⁴ are exact in float32. */
const MAX_SIDE = 1 << 24;

function checkLandmarks(list, at, n = JOINT_COUNT) {
  if (!Array.isArray(list) || list.length !== n) throw new TypeError(`${at} must be ${n} landmarks {x, y, z}, got ${Array.isArray(list) ? list.length : typeof list}`);
  for (let i = 0; i < n; i++) {
    const p = list[i];
    if (!p || !Number.isFinite(p.x) || !Number.isFinite(p.y) || !(p.z === undefined || Number.isFinite(p.z))) throw new TypeError(`${at}[${i}] must be {x, y, z} of finite numbers`);
  }
  return list;
}

/**
 * Per-frame hands from a MediaPipe HandLandmarker result ({landmarks, worldLandmarks, handedness}
 * of @mediapipe/tasks-vision; the legacy @mediapipe/hands {multiHandLandmarks,
 * multiHandWorldLandmarks, multiHandedness} too). `width`, `height`: the image's size in pixels
 * (needed for the camera model). The world landmarks are placed in the camera frame like the
 * package's own tracker does it (60° horizontal field of view by default, principal point at the
 * centre; the Rust core's camera model, degenerate systems half a metre in front of the camera);
 * MediaPipe's handedness label (which assumes a mirrored selfie image) is swapped unless
 * `mirrored`. Throws a TypeError naming the first malformed field.
 */
export function fromMediaPipe(results, { width, height, time, mirrored = false, hfov = 60 } = {}) {
  ready('fromMediaPipe');
  if (!results || typeof results !== 'object') throw new TypeError('fromMediaPipe: results must be a HandLandmarkerResult object');
  if (!(Number.isFinite(width) && width > 0 && Number.isFinite(height) && height > 0)) {
    throw new TypeError('fromMediaPipe: pass the image size, fromMediaPipe(results, { width, height }) (pixels)');
  }
  if (!(Number.isInteger(width) && Number.isInteger(height) && width <= MAX_SIDE && height <= MAX_SIDE)) {
    throw new RangeError(`fromMediaPipe: the image size must be whole pixels, at most ${MAX_SIDE} a side, got ${shown(width)} × ${shown(height)}`);
  }
  // the core takes float32 degrees: 178.999999 is 179 there
  if (!(Number.isFinite(hfov) && Math.fround(hfov) > 1 && Math.fround(hfov) < 179)) throw new RangeError(`fromMediaPipe: hfov must be in (1, 179) degrees, got ${shown(hfov)}`);
  if (time !== undefined && !Number.isFinite(time)) throw new TypeError(`fromMediaPipe: time must be a finite number of seconds, got ${shown(time)}`);
  const legacy = results.multiHandLandmarks !== undefined;
  const image = legacy ? results.multiHandLandmarks : results.landmarks;
  const world = legacy ? results.multiHandWorldLandmarks : results.worldLandmarks;
  const sides = legacy ? results.multiHandedness : (results.handedness ?? results.handednesses);
  const names = legacy ? ['multiHandLandmarks', 'multiHandWorldLandmarks', 'multiHandedness'] : ['landmarks', 'worldLandmarks', 'handedness'];
  [image, world, sides].forEach((a, k) => {
    if (!Array.isArray(a)) throw new TypeError(`fromMediaPipe: results.${names[k]} must be an array (one entry per hand), got ${a === undefined ? 'undefined' : typeof a}`);
  });
  if (image.length !== world.length || image.length !== sides.length) {
    throw new TypeError(`fromMediaPipe: results.${names[0]}, ${names[1]} and ${names[2]} must have one entry per hand (got ${image.length}, ${world.length}, ${sides.length})`);
  }
  if (image.length > MAX_HANDS) throw new RangeError(`fromMediaPipe: results.${names[0]} has ${image.length} hands, more than ${MAX_HANDS}`);
  const hands = Array.from({ length: image.length }, (_, h) => {
    const lm = image[h];
    checkLandmarks(lm, `fromMediaPipe: results.${names[0]}[${h}]`);
    checkLandmarks(world[h], `fromMediaPipe: results.${names[1]}[${h}]`);
    const cat = legacy ? sides[h] : Array.isArray(sides[h]) ? sides[h][0] : sides[h];
    const label = cat?.categoryName ?? cat?.label ?? cat?.displayName;
    if (label !== 'Left' && label !== 'Right') throw new TypeError(`fromMediaPipe: results.${names[2]}[${h}] must carry a category "Left" or "Right", got ${shown(label)}`);
    const score = cat.score ?? 1;
    if (!(Number.isFinite(score) && score >= 0 && score <= 1)) throw new TypeError(`fromMediaPipe: results.${names[2]}[${h}] score must be in [0, 1], got ${shown(cat.score)}`);
    const px = new Float32Array(3 * JOINT_COUNT);
    const w = new Float32Array(3 * JOINT_COUNT);
    for (let i = 0; i < JOINT_COUNT; i++) {
      px.set([lm[i].x * width, lm[i].y * height, (lm[i].z ?? 0) * width], 3 * i);
      w.set([world[h][i].x, world[h][i].y, world[h][i].z ?? 0], 3 * i);
    }
    // finite doubles past float32's range (1e300 m, or pixels of a 1e308-pixel image) are Infinity here
    if (!px.every(Number.isFinite)) throw new RangeError(`fromMediaPipe: results.${names[0]}[${h}] × the image size (${width} × ${height}) is beyond float32 pixels`);
    if (!w.every(Number.isFinite)) throw new RangeError(`fromMediaPipe: results.${names[1]}[${h}] is beyond float32 metres`);
    let j;
    try {
      j = wasm.placeJoints(w, px, width, height, hfov);
    } catch (e) {
      throw new RangeError(`fromMediaPipe: results.${names[1]}[${h}] could not be placed: ${e.message}`);
    }
    if (!j.every(Number.isFinite)) throw new RangeError(`fromMediaPipe: results.${names[1]}[${h}] cannot be placed in front of the camera (beyond float32 metres)`);
    // MediaPipe labels a mirrored (selfie) image: the real hand of a raw frame is the other one
    const seen = label.toLowerCase();
    const handedness = mirrored ? seen : seen === 'left' ? 'right' : 'left';
    return {
      handedness,
      score,
      handednessScore: score,
      joints: Array.from({ length: JOINT_COUNT }, (_, i) => [j[3 * i], j[3 * i + 1], j[3 * i + 2]]),
      imageLandmarks: Array.from({ length: JOINT_COUNT }, (_, i) => [px[3 * i], px[3 * i + 1], px[3 * i + 2]]),
    };
  });
  const frame = { hands };
  if (time !== undefined) frame.time = time;
  return frame;
}
