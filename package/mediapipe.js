// fourier-hand-flow: fromMediaPipe() — MediaPipe HandLandmarker results (tasks-vision or the
// legacy solution) as the package's per-frame hands, placed in the camera frame like the tracker.
// Like frames.js it reads caller-made objects: index loops (holes are refused, not skipped), lengths
// bounded before looping, bad values shown with shown(), and every number it returns finite.
import { JOINT_COUNT } from './core.js';
import { MAX_HANDS, shown } from './frames.js';

/**
 * Metric joints in the camera frame, as the package's tracker makes them (psi::camera in the Rust
 * core, ported): `world` (63 floats, metres, image orientation) translated by the T that best
 * projects W + T onto `image` (63 floats, pixels) through a pinhole of `hfov` degrees centred on a
 * width × height image (least squares over fx·(Wx+Tx) = (u−cx)·(Wz+Tz) and the same in y), then
 * each joint on its own image ray at depth Wz + Tz. Degenerate: half a metre in front of the camera.
 */
function placeJoints(world, image, width, height, hfov) {
  const f = width / 2 / Math.tan((hfov * Math.PI) / 360);
  const cx = width / 2;
  const cy = height / 2;
  const a = [0, 0, 0, 0, 0, 0, 0, 0, 0];
  const b = [0, 0, 0];
  for (let i = 0; i < JOINT_COUNT; i++) {
    const [wx, wy, wz] = [world[3 * i], world[3 * i + 1], world[3 * i + 2]];
    const du = image[3 * i] - cx;
    const dv = image[3 * i + 1] - cy;
    for (const [row, rhs] of [[[f, 0, -du], du * wz - f * wx], [[0, f, -dv], dv * wz - f * wy]]) {
      for (let r = 0; r < 3; r++) {
        for (let c = 0; c < 3; c++) a[3 * r + c] += row[r] * row[c];
        b[r] += row[r] * rhs;
      }
    }
  }
  const det3 = (m) => m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
  const det = det3(a);
  let t = null;
  if (Math.abs(det) >= 1e-12) {
    // Cramer's rule
    t = [0, 1, 2].map((k) => det3(a.map((v, i) => (i % 3 === k ? b[(i / 3) | 0] : v))) / det);
    if (!(t.every(Number.isFinite) && t[2] > 0)) t = null;
  }
  const out = new Float32Array(3 * JOINT_COUNT);
  if (t) {
    for (let i = 0; i < JOINT_COUNT; i++) {
      const z = Math.max(world[3 * i + 2] + t[2], 0.01);
      out.set([((image[3 * i] - cx) / f) * z, ((image[3 * i + 1] - cy) / f) * z, z], 3 * i);
    }
    if (out.every(Number.isFinite)) return out;
    // a nearly singular system: T so far out that the joints overflow float32, as degenerate
  }
  for (let i = 0; i < JOINT_COUNT; i++) out.set([world[3 * i], world[3 * i + 1], world[3 * i + 2] + 0.5], 3 * i);
  return out;
}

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
 * centre); MediaPipe's handedness label (which assumes a mirrored selfie image) is swapped unless
 * `mirrored`. Throws a TypeError naming the first malformed field.
 */
export function fromMediaPipe(results, { width, height, time, mirrored = false, hfov = 60 } = {}) {
  if (!results || typeof results !== 'object') throw new TypeError('fromMediaPipe: results must be a HandLandmarkerResult object');
  if (!(Number.isFinite(width) && width > 0 && Number.isFinite(height) && height > 0)) {
    throw new TypeError('fromMediaPipe: pass the image size, fromMediaPipe(results, { width, height }) (pixels)');
  }
  if (!(Number.isFinite(hfov) && hfov > 1 && hfov < 179)) throw new RangeError(`fromMediaPipe: hfov must be in (1, 179) degrees, got ${shown(hfov)}`);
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
    const j = placeJoints(w, px, width, height, hfov);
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
