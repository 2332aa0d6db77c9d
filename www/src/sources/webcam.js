// The webcam source: the camera (start, stop, lost, denied), Ψ on each new frame (the package's
// tracker), the last ~2 s refitted live (the package's HandStream, at the frames' capture times),
// and the live flow drawn at the display clock's time.
import { createStream, MAX_LEAD } from '../core.js';
import { liveDraw, LIVE_DRAW_MIN_MS, LIVE_REFIT, LIVE_SECONDS, LIVE_SHAPE_INTERVAL, newLive, state, ui } from '../state.js';
import { messageOf, notify, taskHide, taskShow, traced } from '../status.js';
import { netsFor } from '../methods.js';
import { clearCanvases, resizeCanvas } from '../view.js';
import { compareDraw, compareDrop, compareFit } from '../compare.js';
import { Cancelled, getTracker, modelVariant } from '../psi.js';
import { drawLandmarks, layoutMedia, setMediaSize } from '../media.js';

function cameraMessage(e) {
  const name = e?.name ?? '';
  if (name === 'NotAllowedError' || name === 'SecurityError' || name === 'PermissionDeniedError') {
    return 'Camera access was denied. Allow the camera for this page (the camera icon in the address bar), then choose Webcam again — or use Sample or Upload.';
  }
  if (name === 'NotFoundError' || name === 'DevicesNotFoundError' || name === 'OverconstrainedError') {
    return 'No camera was found. Connect one and choose Webcam again — or use Sample or Upload.';
  }
  if (name === 'NotReadableError' || name === 'TrackStartError' || name === 'AbortError') {
    return 'The camera could not be started: another application may be using it. Close it and choose Webcam again — or use Sample or Upload.';
  }
  return `The webcam could not be started: ${messageOf(e)}`;
}

/** Whether the live view draws only with the camera's frames: `mode` "video" (liveDraw() in
 * state.js) on a video with frame callbacks; "display" draws on every animation frame. Sets and
 * returns `live.drawPaced` (startWebcam and the page's test hook `setLiveDraw`). */
export function setDrawPaced(live, mode) {
  live.drawPaced = mode === 'video' && live.hasRvfc;
  return live.drawPaced;
}

export async function startWebcam(session) {
  const live = (state.live = newLive());
  live.status = 'starting';
  ui.sourceName.textContent = 'webcam';
  ui.still.hidden = true;
  ui.video.hidden = false;
  ui.mediaFrame.classList.add('mirrored'); // a selfie view; the frames given to Ψ stay raw
  if (!navigator.mediaDevices?.getUserMedia) {
    failWebcam('This browser gives the page no camera (getUserMedia needs https or localhost) — use Sample or Upload.', 'error');
    return;
  }
  const variant = modelVariant('webcam');
  live.variant = variant;
  const trackerP = getTracker(variant, false, session, (text, f) => {
    if (session === state.session && live.status === 'starting') taskShow(text, f);
  }, { live: true });
  trackerP.catch(() => {}); // awaited below
  try {
    taskShow('Asking for the camera…', 0);
    const stream = await navigator.mediaDevices.getUserMedia({
      video: { width: { ideal: 640 }, height: { ideal: 480 }, facingMode: 'user' },
      audio: false,
    });
    if (session !== state.session) {
      stream.getTracks().forEach((t) => t.stop());
      return;
    }
    live.stream = stream;
    live.onEnded = () => cameraLost(session);
    for (const track of stream.getVideoTracks()) track.addEventListener('ended', live.onEnded);
    const v = ui.video;
    v.removeAttribute('src');
    v.srcObject = stream;
    v.muted = true;
    await v.play();
    if (!v.videoWidth) await once(v, 'resize', 3000);
    if (session !== state.session) return;
    setMediaSize(v.videoWidth, v.videoHeight);
    ui.mediaFrame.hidden = false;
    layoutMedia();
    const tracker = await trackerP;
    if (session !== state.session) return;
    await netsFor(liveMethod());
    const hands = await liveStream(liveMethod());
    if (session !== state.session) {
      hands.free();
      return;
    }
    live.hands = hands;
    taskHide();
    await tracker.reset();
    live.tracker = tracker;
    live.inWorker = tracker.inWorker;
    live.running = true;
    live.status = 'running';
    live.hasRvfc = 'requestVideoFrameCallback' in v;
    live.lastStep = performance.now(); // (the first frame waits up to 250 ms for its frame callback)
    setDrawPaced(live, liveDraw());
    if (live.hasRvfc) {
      const onFrame = (_now, meta) => {
        if (session !== state.session || !live.running) return;
        live.framesSeen++;
        // the camera's capture time of the frame the video now shows (performance.now()'s clock)
        live.frameCaptured = Number.isFinite(meta?.captureTime) ? meta.captureTime : null;
        // the compositor's count: frames presented between two callbacks never reached Ψ
        if (Number.isInteger(meta?.presentedFrames)) live.framesPresented = meta.presentedFrames;
        v.requestVideoFrameCallback(onFrame);
      };
      v.requestVideoFrameCallback(onFrame);
    }
  } catch (e) {
    if (session !== state.session || e instanceof Cancelled) return;
    const isCamera = e instanceof DOMException || e?.name === 'OverconstrainedError';
    failWebcam(isCamera ? cameraMessage(e) : `The webcam could not be started: ${messageOf(e)}`, e?.name === 'NotAllowedError' ? 'denied' : 'error');
  }
}

/** Resolves on `event` (or after `ms`). */
function once(target, event, ms) {
  return new Promise((resolve) => {
    const done = () => {
      clearTimeout(timer);
      target.removeEventListener(event, done);
      resolve();
    };
    const timer = setTimeout(done, ms);
    target.addEventListener(event, done);
  });
}

function failWebcam(message, status) {
  stopWebcam();
  state.live.status = status;
  state.live.error = message;
  taskHide();
  ui.mediaFrame.hidden = true;
  ui.mediaStatus.textContent = 'No camera.';
  ui.mediaStatus.hidden = false;
  clearCanvases();
  notify(message);
}

function cameraLost(session) {
  if (session !== state.session || state.source !== 'webcam') return;
  failWebcam('The camera stopped: it was disconnected, or the system or another application took it. Choose Webcam to try again — or use Sample or Upload.', 'ended');
}

export function stopWebcam() {
  const live = state.live;
  live.running = false;
  // the live flows are the stream's: state.flow is let go (and freed) with it
  if (live.hands) {
    if (state.flow === live.hands.flow) state.flow = null;
    live.hands.free();
    live.hands = null;
  }
  if (live.stream) {
    for (const track of live.stream.getTracks()) {
      if (live.onEnded) track.removeEventListener('ended', live.onEnded);
      track.stop();
    }
    live.stream = null;
  }
  if (ui.video.srcObject) {
    ui.video.pause();
    ui.video.srcObject = null;
  }
}

/**
 * Called every animation frame in webcam mode: sends a new camera frame to Ψ when a worker is free
 * (at most tracker.workers frames in flight: a worker never queues stale frames; a pool answers in
 * capture order) and draws the live flow at the display's
 * rate, `lead` past the newest tracked frame at most (Fourier extrapolation hides Ψ's latency).
 */
export function liveTick(now) {
  const live = state.live;
  if (!live.running) return;
  const track = live.stream?.getVideoTracks()[0];
  if (!track || track.readyState === 'ended') {
    cameraLost(state.session);
    return;
  }
  const v = ui.video;
  const fresh = !live.hasRvfc || live.framesSeen !== live.framesDone;
  // before the first video frame callback, the frame the video shows every 250 ms (a video that
  // reports no frames still reaches Ψ); after it, only new frames, each at its capture time
  const stale = !fresh && live.framesSeen === 0 && now - live.lastStep >= 250;
  if (live.inFlight < (live.tracker?.workers ?? 1) && (fresh || stale) && v.readyState >= 2 && v.videoWidth) {
    if (fresh) live.framesSent++;
    live.framesDone = live.framesSeen;
    live.lastStep = now;
    // a new frame at the camera's capture time where the video frame callback gave one; one without
    // (or sent before the first callback) at the time it is sent; never at or before the frame sent
    // last (the stream takes increasing times only)
    const sentAt = performance.now();
    const at = fresh && live.frameCaptured !== null ? Math.min(live.frameCaptured, sentAt) : sentAt;
    const captured = Math.max(at, live.lastCaptured + 1);
    live.lastCaptured = captured;
    traced('live:step', () => liveStep(v, captured, state.session));
  }
  // paced by the video (liveDraw() "video"): drawn in the rendering steps that present a new camera
  // frame (its video frame callback ran before this one), or after 100 ms without one; the other
  // animation frames are not the live view's (neither drawn nor counted)
  if (live.drawPaced) {
    if (live.framesSeen === live.drawnFrame && now - live.drawnTick < 100) return;
    if (now - live.drawnTick < LIVE_DRAW_MIN_MS) return;
    live.drawnFrame = live.framesSeen;
    live.drawnTick = now;
  }
  const drawn = live.draws;
  const counted = live.flowOk && !!state.flow;
  drawLive(now);
  if (counted) {
    live.ticks++;
    live.interval.ticks++;
    if (live.clock.step >= 0.25) live.moving++;
    else if (live.clock.late) live.late++;
  }
  if (live.draws !== drawn) live.interval.draws++;
}

/**
 * Tracks the camera frame the video shows (in the worker), captured at `captured` (performance.now()
 * ms); its result is fitted and drawn when it arrives.
 */
function liveStep(v, captured, session) {
  const live = state.live;
  live.inFlight++;
  // how long after its capture the frame was sent (the bench's send_delay_ms)
  live.sendDelays.push(performance.now() - captured);
  if (live.sendDelays.length > 512) live.sendDelays.splice(0, 256);
  live.tracker
    .process(v, { time: captured / 1000 })
    .then((r) => {
      if (session !== state.session || !live.running) return;
      traced('live:result', () => liveResult(live, r, captured));
    })
    .catch((e) => {
      if (session !== state.session || !live.running || e instanceof Cancelled) return;
      live.inFlight--;
      failWebcam(`The hand estimator failed: ${messageOf(e)}`, 'error');
    });
}

/** A Ψ result: counted, buffered, fitted; drawn from the next animation frame on. */
function liveResult(live, r, captured) {
  live.inFlight--;
  const arrived = performance.now();
  live.intervals.push(live.interval);
  if (live.intervals.length > 256) live.intervals.shift();
  live.interval = { ticks: 0, draws: 0 };
  live.modelMs = r.ms;
  live.latencyMs = arrived - captured;
  live.last = { width: r.width, height: r.height, hands: r.hands, runs: r.runs, modelMs: r.ms };
  live.frames++;
  live.palmRuns += r.runs?.[0] ?? 0;
  live.maxHands = Math.max(live.maxHands, r.hands.length);
  if (r.hands.length) {
    live.framesWithHands++;
    live.lastWithHands = live.last;
  }
  setMediaSize(r.width, r.height);
  live.newest = { time: captured / 1000, hands: r.hands };
  traced('live:refit', refitLive);
  traced('live:landmarks', () => drawLandmarks(live.last.hands, live.last.width, live.last.height));
  live.dirty = true;
}

/**
 * The fitting method live: the switch's. A "full" stream runs its shape flow network in a worker of
 * its own (the package's createStream, `shape: "worker"`): the joint flow is refitted here on every
 * frame, the shape flow follows as fast as the worker fits windows.
 */
const liveMethod = () => state.method;

/**
 * The live stream of `method` (createStream; `?refit=worker` refits in a worker, `?shapeinterval=S`
 * sets a full stream's shapeInterval): each refit's flow is drawn from liveRefitted, inside push()
 * inline, as the worker answers otherwise.
 */
function liveStream(method) {
  const shaping = method === 'full' && LIVE_SHAPE_INTERVAL !== undefined ? { shapeInterval: LIVE_SHAPE_INTERVAL } : {};
  return createStream({ window: LIVE_SECONDS, lead: MAX_LEAD, method, refit: method === 'raw' ? undefined : LIVE_REFIT, onRefit: liveRefitted, ...shaping });
}

/**
 * The newest Ψ result into the stream, which keeps the last ~2 s and refits them (at their capture
 * times: the flow's clock is performance.now() / 1000).
 */
function refitLive() {
  const live = state.live;
  const stream = live.hands;
  if (!stream || !live.newest) return;
  const frame = live.newest;
  live.newest = null;
  try {
    stream.push(frame);
  } catch (e) {
    live.fitError = messageOf(e);
    return;
  }
  live.buffer = stream.frames;
  const buf = live.buffer;
  const n = buf.length;
  const span = n >= 2 ? buf[n - 1].time - buf[0].time : 0;
  live.fps = span > 0 ? (n - 1) / span : 0;
}

/**
 * A refit's flow (or none) to draw: the display clock learns that the frames up to the flow's newest
 * (`fittedTo`, at `live.t`) are in, now.
 */
function liveRefitted(stream) {
  const live = state.live;
  if (stream !== live.hands) return; // a stream being replaced (setLiveMethod's pushAll)
  live.fitMs = stream.refitInWorker ? stream.refitMs : stream.fitMs;
  live.shapeMs = stream.shapeMs;
  live.fitError = stream.fitError;
  const flow = stream.flow;
  if (flow) {
    live.t = stream.fittedTo;
    live.capturedAt = 1000 * live.t;
    live.clock.arrived(live.t, performance.now() / 1000);
  }
  live.flowOk = !!flow;
  if (!flow) {
    // the stream let its flow go: nothing to draw until a hand is seen in two frames; the display
    // clock starts afresh then (the frames without a flow do not reach it: a span over the gap
    // would hold the hand back for its next results)
    live.clock.reset();
    state.flow = null;
    if (window.__fhf) window.__fhf.flow = null;
    clearCanvases();
    compareDrop();
    return;
  }
  state.renderer.setFlow(flow);
  state.overlay?.setFlow(flow);
  state.flow = flow; // the stream's: freed by its next refit, never here
  if (window.__fhf) window.__fhf.flow = flow;
  state.t = live.t;
  if (state.compare.on) compareFit(liveDoc());
}

/** The method switch while live: a stream of the new method, with the frames so far. */
export async function setLiveMethod() {
  const live = state.live;
  if (!live.hands) return;
  const session = state.session;
  const method = liveMethod();
  if (live.hands.method === method) return;
  const next = await liveStream(method);
  if (session !== state.session || !live.hands) {
    next.free();
    return;
  }
  // the new stream starts from the frames so far (refitted once, with the newest)
  const frames = live.hands.frames;
  const old = live.hands;
  live.hands = next;
  if (state.flow === old.flow) state.flow = null;
  old.free();
  if (!frames.length) return;
  // one refit for the window (pushAll), then the newest through the usual path
  live.hands = null; // (its flow not drawn before the newest is in)
  next.pushAll(frames.slice(0, -1));
  live.hands = next;
  live.newest = frames[frames.length - 1];
  refitLive();
}

/** Draws the live flow at the display clock's time (every animation frame while it moves). */
function drawLive(now = performance.now()) {
  const live = state.live;
  if (!live.flowOk || !state.flow) return;
  // the flow's clock is the capture time (s): the display clock's time is drawn as it is; raw has no
  // model to extrapolate with, so it holds the newest frame's joints until the next one
  const shown = live.clock.shown(now / 1000, state.lead);
  const t = Math.max(state.flow.startTime, live.hands?.method === 'raw' ? Math.min(shown, state.flow.endTime) : shown);
  if (t === live.shownT && !live.dirty && !state.dirty) return;
  resizeCanvas();
  const t0 = performance.now();
  state.hands = traced('live:draw', () => compareDraw(t) ?? state.renderer.draw(t));
  state.drawMs = performance.now() - t0;
  traced('live:overlay', () => state.overlay?.draw(t));
  live.shownT = t;
  live.draws++;
  // end-to-end latency of this draw: the newest frame's age (capture → drawn), and how far the
  // drawn time is behind now once the lead is taken off (bench/browser_bench.mjs reads these)
  const age = now - live.capturedAt;
  live.lag.push([age, age - 1000 * (t - live.t)]);
  if (live.lag.length > 4000) live.lag.splice(0, 2000);
  live.dirty = false;
  state.dirty = false;
  state.t = t;
}

export function redrawLive() {
  const live = state.live;
  if (live.last) drawLandmarks(live.last.hands, live.last.width, live.last.height);
  if (!live.flowOk || !state.flow) {
    clearCanvases();
    return;
  }
  live.dirty = true;
  drawLive();
}

/** The live window's frames (timed: [{time, hands}]), as the stream fitted them. */
export const liveDoc = () => state.live.buffer;
