// The simulated live pipeline of tests/node/stream.test.mjs and bench/stream_noise.mjs: a synthetic 30 fps
// stream (`fhf synth` at 120 fps: noisy joints like Ψ's, every 4th frame fed, the noise-free truth at every
// display time); a frame captured at c reaches the stream at c + PSI_LATENCY (Ψ in its worker), push() refits
// the window (measured wall time), and a 60 Hz display samples stream.joints(d − lag) at each vsync d.
// Needs pkg/ (scripts/build-package.sh) and a built fhf (FHF_BIN, else target/{release,debug}/fhf).
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { fhfBinary } from './fhf-bin.mjs';

export const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const { createStream } = await import(pathToFileURL(path.join(repo, 'pkg/index.js')).href);

/** Ψ's latency from capture to joints (s): about one lite-model frame in the worker. */
export const PSI_LATENCY = 0.05;
export const FEED_FPS = 30;
export const TRUTH_FPS = 120;
export const DISPLAY_HZ = 60;
export const SECONDS = 8; // of stream time
export const WARMUP = 2.5; // the first window fills up


/** The clip: `fhf synth --seconds 16 --fps 120 --seed 4` (or `seed`), its observed (noisy) joints and its truth. */
export function loadClip(seed = 4) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'fhf-stream-'));
  try {
    const obs = path.join(dir, 'observed.json');
    const tru = path.join(dir, 'truth.json');
    // 16 s: enough for the clip played at twice its speed for 8 s of stream
    execFileSync(fhfBinary(), ['synth', '--seconds', '16', '--fps', String(TRUTH_FPS), '--seed', String(seed), '--out', obs, '--truth', tru], { stdio: 'ignore' });
    return { observed: JSON.parse(fs.readFileSync(obs, 'utf8')), truth: JSON.parse(fs.readFileSync(tru, 'utf8')) };
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
}

export const right = (frame) => frame?.hands.find((h) => h.handedness === 'right');

/** Mean joint distance between 63 floats and 21 × [x, y, z]. */
function mpjpe(p, want) {
  let e = 0;
  for (let k = 0; k < 21; k++) e += Math.hypot(p[3 * k] - want[k][0], p[3 * k + 1] - want[k][1], p[3 * k + 2] - want[k][2]);
  return e / 21;
}

/** The observed clip with its errors scaled by `k` about the truth (k = 0: the truth, 1: as observed). */
function scaledNoise(clip, k) {
  if (k === 1) return clip.observed;
  return {
    ...clip.observed,
    frames: clip.observed.frames.map((f, i) => ({
      ...f,
      hands: f.hands.map((h) => {
        const t = clip.truth.frames[i].hands.find((g) => g.handedness === h.handedness);
        return t ? { ...h, joints: h.joints.map((p, j) => p.map((v, a) => t.joints[j][a] + k * (v - t.joints[j][a]))) } : h;
      }),
    })),
  };
}

/**
 * Runs the simulated pipeline once. `input`: 'noisy' (Ψ-like noise) or 'clean' joints; `noise`: a factor on the
 * noisy input's errors (1 as synthesised); `speed`: the clip played that many times faster (stream time t shows
 * clip time speed·t); `lag`: the display samples that many seconds in the past (inside the window, not its edge);
 * `stride`: the LPF fit's (createStream's option; default "auto", chosen on every refit).
 */
export async function run(clip, { lead, method = 'lpf', window = 2, input = 'noisy', noise = 1, speed = 1, lag = 0, stride }) {
  const stream = await createStream({ window, lead, method, stride });
  const source = input === 'clean' ? clip.truth : scaledNoise(clip, noise);
  const rate = TRUTH_FPS * speed; // clip frames per stream second
  const feed = [];
  for (let i = 0; i <= SECONDS * rate; i += rate / FEED_FPS) feed.push({ capture: i / rate, hands: source.frames[Math.round(i)].hands });
  let next = 0;
  const errs = [];
  const ages = [];
  const pushMs = [];
  const sampleMs = [];
  const e2e = [];
  let waiting = [];
  for (let j = 0; j <= SECONDS * DISPLAY_HZ; j++) {
    const d = j / DISPLAY_HZ;
    // frames whose joints have arrived (capture + Ψ latency); push() refits (measured)
    while (next < feed.length && feed[next].capture + PSI_LATENCY <= d) {
      const f = feed[next++];
      const t0 = performance.now();
      stream.push({ time: f.capture, hands: f.hands });
      const ms = performance.now() - t0;
      pushMs.push(ms);
      waiting.push({ capture: f.capture, ready: f.capture + PSI_LATENCY + ms / 1000 });
    }
    const t1 = performance.now();
    const joints = stream.joints(d - lag, 'right');
    sampleMs.push(performance.now() - t1);
    // end to end: capture → the first vsync whose mesh comes from a fit with this frame
    waiting = waiting.filter((w) => {
      if (w.ready > d) return true;
      e2e.push(d - w.capture);
      return false;
    });
    const want = right(clip.truth.frames[Math.round((d - lag) * rate)]);
    if (d < WARMUP || !joints || !want) continue;
    errs.push(mpjpe(joints, want.joints));
    ages.push(d - stream.evalTime(d));
  }
  stream.free();
  const mean = (a) => a.reduce((x, y) => x + y, 0) / a.length;
  const pct = (a, p) => [...a].sort((x, y) => x - y)[Math.min(a.length - 1, Math.floor(p * a.length))];
  return { lead, method, input, noise, speed, lag, stride, mpjpe: mean(errs), p90: pct(errs, 0.9), age: mean(ages), pushMs: mean(pushMs), pushP90: pct(pushMs, 0.9), sampleMs: mean(sampleMs), e2e: mean(e2e), displays: errs.length };
}
