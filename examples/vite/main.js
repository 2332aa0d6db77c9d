// fourier-hand-flow in a Vite app: the package imported by name like any npm dependency, no plugin.
// init() picks the wasm build, fit() turns a per-frame joints document into a HandFlow that is
// sampled at any time, and createTracker() runs Ψ (MediaPipe's hand models in wasm) in its module
// worker on one photo. Vite sees the package's `new URL('./…', import.meta.url)` files, its
// `new Worker(new URL('./worker.js', import.meta.url), { type: 'module' })` and its dynamic imports,
// and copies them into dist/assets/.
//
// To run it: install fourier-hand-flow and vite, put a joints document (e.g. the repository's
// www/sample/joints.json) and a photo of a hand (e.g. tests/data/photos/halfcurl.jpg) into public/
// as joints.json and hand.jpg, then `npx vite build && npx vite preview` (or `npx vite`: see
// vite.config.js). tests/browser/vite.test.mjs does that with the packed tarball.
// ?joints=URL and ?photo=URL load other files; ?simd=0 forces the non-SIMD core build (no tracker).
// window.__vite is for tests: {ready, error, info}.
import { init, fit, createTracker, JOINT_COUNT } from 'fourier-hand-flow';

const params = new URLSearchParams(location.search);
const status = document.getElementById('status');
const state = (window.__vite = { ready: false, error: null, info: null });
const base = import.meta.env.BASE_URL; // where public/ ends up

function show(line) {
  status.textContent = status.textContent === 'loading…' ? line : `${status.textContent}\n${line}`;
}

async function load(url, what) {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`could not load the ${what} ${url}: HTTP ${res.status}`);
  return res;
}

async function main() {
  const info = {};
  const build = await init({ simd: params.has('simd') ? params.get('simd') === '1' : undefined });
  info.init = build;
  show(`init: the ${build.build} build (wasm SIMD ${build.simdSupported ? 'supported' : 'not supported'}), tracker ${build.tracker}`);

  // an LPF fit of a joints document, sampled at a few times
  const doc = await (await load(params.get('joints') ?? `${base}joints.json`, 'joints document')).json();
  const t0 = performance.now();
  const flow = await fit(doc, { method: 'lpf' });
  const samples = [0.1, 0.5, 0.9].map((f) => {
    const t = flow.startTime + f * (flow.endTime - flow.startTime);
    const hands = flow.sample(t);
    return { t, hands: hands.map((h) => ({ track: h.track, handedness: h.handedness, joints: Array.from(h.joints) })) };
  });
  info.fit = {
    method: flow.method,
    frames: doc.frames.length,
    trackCount: flow.trackCount,
    tracks: flow.tracks,
    startTime: flow.startTime,
    endTime: flow.endTime,
    ms: performance.now() - t0,
    samples,
    mesh: flow.mesh(samples[1].t, flow.tracks[0]?.track ?? 0)?.positions.length ?? null,
  };
  show(`fit: ${flow.trackCount} tracks over ${flow.startTime.toFixed(2)}–${flow.endTime.toFixed(2)} s from ${doc.frames.length} frames (${info.fit.ms.toFixed(0)} ms); ${samples[1].hands.length} hands × ${JOINT_COUNT} joints at t = ${samples[1].t.toFixed(2)} s`);
  flow.free();

  // Ψ on one photo, in the tracker's module worker
  if (build.tracker) {
    const img = new Image();
    img.src = params.get('photo') ?? `${base}hand.jpg`;
    await img.decode();
    const tracker = await createTracker({ model: 'lite', staticMode: true });
    try {
      const frame = await tracker.process(img, { time: 0 });
      info.tracker = {
        inWorker: tracker.inWorker,
        width: frame.width,
        height: frame.height,
        ms: frame.ms,
        hands: frame.hands.map((h) => ({ handedness: h.handedness, score: h.score, wrist: h.imageLandmarks[0], joints: h.joints.length })),
      };
      show(`tracker (${tracker.inWorker ? 'in its worker' : 'on the main thread'}): ${frame.hands.length} hand(s) in the ${frame.width}×${frame.height} photo (${frame.ms.toFixed(0)} ms): ${frame.hands.map((h) => `${h.handedness} ${h.score.toFixed(2)}`).join(', ')}`);
    } finally {
      tracker.close();
    }
  } else {
    info.tracker = { error: await createTracker().then(() => null, (e) => e.message) };
    show(`tracker: not in the ${build.build} build`);
  }
  state.info = info;
  state.ready = true;
}

main().catch((e) => {
  console.error(e);
  state.error = String(e?.stack ?? e);
  show(`error: ${e?.message ?? e}`);
});
