// The upload source: a video (decoded frame by frame) or a set of photos, tracked by Ψ, fitted and
// played back over the video pane (the frame shown, its landmarks and the mesh overlay).
import { FALLBACK_FPS, IMAGE_FPS, IMAGE_HOLD, newUpload, state, ui } from '../state.js';
import { messageOf, nextFrame, notify, taskHide, taskShow } from '../status.js';
import { fitJointsDoc } from '../methods.js';
import { applyView, clearCanvases, draw, useFlow } from '../view.js';
import { compareFit } from '../compare.js';
import { refreshHud, setControlsEnabled } from '../playback.js';
import { Cancelled, getTracker, modelVariant } from '../psi.js';
import { clear2d, drawLandmarks, jointsFrame, layoutMedia, setMediaSize } from '../media.js';

const isVideo = (f) => f.type.startsWith('video/') || /\.(mp4|m4v|webm|mkv|mov|ogv|avi)$/i.test(f.name);
const isImage = (f) => f.type.startsWith('image/') || /\.(jpe?g|png|webp|gif|bmp|avif)$/i.test(f.name);
export const isJson = (f) => /json/.test(f.type) || /\.json$/i.test(f.name);

export async function trackFiles(fileList, session) {
  const files = [...fileList];
  const videos = files.filter(isVideo);
  const images = files.filter((f) => !isVideo(f) && isImage(f));
  const old = state.upload;
  if (old.url) URL.revokeObjectURL(old.url);
  closeStills(old.result);
  const up = (state.upload = newUpload());
  up.files = files;
  if (videos.length > 1 || (videos.length && images.length)) {
    up.status = 'error';
    ui.mediaEmpty.hidden = false;
    notify('Choose one video, or any number of images (not both at once).');
    return;
  }
  if (!videos.length && !images.length) {
    up.status = 'error';
    ui.mediaEmpty.hidden = false;
    notify(`${files.map((f) => f.name).join(', ') || 'That'}: not a video or an image.`);
    return;
  }
  up.kind = videos.length ? 'video' : 'images';
  up.name = videos.length ? videos[0].name : images.length === 1 ? images[0].name : `${images.length} images`;
  up.variant = modelVariant('upload');
  ui.sourceName.textContent = up.name;
  try {
    up.status = 'models';
    const tracker = await getTracker(up.variant, up.kind === 'images', session, (text, f) => session === state.session && taskShow(text, f));
    if (session !== state.session) return;
    up.result = up.kind === 'video' ? await trackVideo(videos[0], tracker, session) : await trackImages(images, tracker, session);
    if (session !== state.session) return;
    await showUploadResult(session);
  } catch (e) {
    if (session !== state.session || e instanceof Cancelled) return;
    up.status = 'error';
    up.error = messageOf(e);
    taskHide();
    if (!up.result) ui.mediaEmpty.hidden = false;
    notify(`${up.name}: ${up.error}`);
  }
}

export function seekVideoTo(t) {
  const v = ui.video;
  if (v.readyState >= 1 && Math.abs(v.currentTime - t) > 1e-3) v.currentTime = t;
}

/** Seeks and waits until the frame is there. */
function seekAndWait(v, t) {
  return new Promise((resolve, reject) => {
    const done = () => {
      cleanup();
      resolve();
    };
    const fail = () => {
      cleanup();
      reject(new Error(`the video cannot be decoded at ${t.toFixed(3)} s`));
    };
    const timer = setTimeout(fail, 15000);
    const cleanup = () => {
      clearTimeout(timer);
      v.removeEventListener('seeked', done);
      v.removeEventListener('error', fail);
    };
    v.addEventListener('seeked', done);
    v.addEventListener('error', fail);
    v.currentTime = t;
  });
}

/** The video's frame rate: the shortest gap between presented frames while it plays muted. */
async function estimateFps(v) {
  if (!('requestVideoFrameCallback' in v)) return null;
  const times = [];
  await new Promise((resolve) => {
    let handle = 0;
    let finished = false;
    const finish = () => {
      if (finished) return;
      finished = true;
      clearTimeout(timer);
      v.cancelVideoFrameCallback(handle);
      v.removeEventListener('ended', finish);
      v.pause();
      resolve();
    };
    const onFrame = (_now, md) => {
      times.push(md.mediaTime);
      if (times.length >= 13) finish();
      else handle = v.requestVideoFrameCallback(onFrame);
    };
    const timer = setTimeout(finish, 2000);
    v.addEventListener('ended', finish);
    handle = v.requestVideoFrameCallback(onFrame);
    v.playbackRate = 1;
    v.play().catch(finish);
  });
  let gap = Infinity;
  for (let i = 1; i < times.length; i++) {
    const d = times[i] - times[i - 1];
    if (d > 1e-3) gap = Math.min(gap, d);
  }
  const fps = 1 / gap;
  if (!(fps >= 1 && fps <= 240)) return null;
  return Math.abs(fps - Math.round(fps)) < 0.02 ? Math.round(fps) : Math.round(fps * 1000) / 1000;
}

/** Frame i's Ψ result into the upload's count and hand list; its hands. */
function counted(up, hands, r, i) {
  up.modelMs = r.ms;
  hands.push(r.hands);
  if (r.hands.length) up.handFrames++;
  up.done = i + 1;
  return r.hands;
}

async function trackVideo(file, tracker, session) {
  const up = state.upload;
  const v = ui.video;
  up.status = 'reading';
  taskShow(`Reading ${file.name}…`, 0);
  ui.still.hidden = true;
  ui.video.hidden = false;
  up.url = URL.createObjectURL(file);
  v.pause();
  v.srcObject = null;
  v.muted = true;
  v.loop = false;
  await new Promise((resolve, reject) => {
    const ok = () => {
      v.removeEventListener('error', bad);
      resolve();
    };
    const bad = () => {
      v.removeEventListener('loadeddata', ok);
      reject(new Error(`the browser cannot play this video (${v.error?.message || 'unsupported format or codec'})`));
    };
    const timer = setTimeout(() => {
      v.removeEventListener('loadeddata', ok);
      v.removeEventListener('error', bad);
      reject(new Error('the video did not load within 30 s'));
    }, 30_000);
    v.addEventListener('loadeddata', () => clearTimeout(timer), { once: true });
    v.addEventListener('error', () => clearTimeout(timer), { once: true });
    v.addEventListener('loadeddata', ok, { once: true });
    v.addEventListener('error', bad, { once: true });
    v.src = up.url;
  });
  if (session !== state.session) return null;
  if (!v.videoWidth) throw new Error('the file has no video track');
  let duration = v.duration;
  if (!Number.isFinite(duration)) {
    // e.g. MediaRecorder WebM without a duration: seek to the end to learn it
    await seekAndWait(v, 1e9);
    duration = v.duration;
    if (!Number.isFinite(duration)) duration = v.currentTime;
  }
  setMediaSize(v.videoWidth, v.videoHeight);
  ui.mediaFrame.hidden = false;
  layoutMedia();
  const measured = await estimateFps(v);
  if (session !== state.session) return null;
  const fps = Math.min(60, measured ?? FALLBACK_FPS);
  const total = Math.max(1, Math.floor(duration * fps + 1e-3));
  up.fps = fps;
  up.fpsMeasured = measured;
  up.total = total;
  up.status = 'tracking';
  await tracker.reset();
  const hands = [];
  let size = null;
  let error = null;
  for (let i = 0; i < total; i++) {
    if (session !== state.session) return null;
    if (up.cancel) break;
    let r;
    try {
      // the middle of frame i: the frame whose timestamp is i / fps
      await seekAndWait(v, Math.min((i + 0.5) / fps, Math.max(0, duration - 1e-3)));
      if (session !== state.session) return null;
      r = await tracker.process(v, { time: i / fps });
      size = { w: r.width, h: r.height }; // the size Ψ saw (at most MAX_SIDE a side)
    } catch (e) {
      // a frame that cannot be decoded (or a crashed tracker) ends the tracking, as Cancel does:
      // the frames tracked so far are kept, fitted and shown, with the error
      if (session !== state.session || e instanceof Cancelled || !hands.length) throw e;
      error = messageOf(e);
      break;
    }
    if (session !== state.session) return null;
    const found = counted(up, hands, r, i);
    drawLandmarks(found, size.w, size.h);
    taskShow(`Tracking hands: frame ${i + 1} / ${total} · ${up.variant} model · ${up.modelMs.toFixed(0)} ms/frame`, (i + 1) / total, { cancel: true });
    refreshHud();
  }
  return { kind: 'video', fps, hold: 1, hands, width: size?.w ?? v.videoWidth, height: size?.h ?? v.videoHeight, duration, cancelled: up.cancel, error };
}

/** The photos of an upload that the page holds (their bitmaps) let go. */
export function closeStills(result) {
  for (const still of result?.stills ?? []) still.bitmap.close();
}

/**
 * A photo decoded for the page: its bitmap at the size Ψ sees (tracker.sizeFor: at most MAX_SIDE a
 * side), the full-resolution decode closed at once (a 12 MP photo holds 48 MB until it is).
 */
async function decodeStill(file, tracker) {
  const full = await createImageBitmap(file, { imageOrientation: 'from-image' });
  const { width: w, height: h } = tracker.sizeFor(full.width, full.height);
  if (w === full.width && h === full.height) return { bitmap: full, width: w, height: h, name: file.name };
  try {
    const bitmap = await createImageBitmap(full, { resizeWidth: w, resizeHeight: h, resizeQuality: 'high' });
    return { bitmap, width: w, height: h, name: file.name };
  } finally {
    full.close();
  }
}

async function trackImages(files, tracker, session) {
  const up = state.upload;
  up.status = 'tracking';
  up.total = files.length;
  up.fps = IMAGE_FPS;
  ui.video.hidden = true;
  ui.still.hidden = false;
  ui.mediaFrame.hidden = false;
  const stills = [];
  const hands = [];
  const skipped = [];
  let error = null;
  let kept = false; // the stills went into the result; else (abandoned, or an error) they are closed below
  try {
    for (let i = 0; i < files.length; i++) {
      if (session !== state.session) return null;
      if (up.cancel) break;
      taskShow(`Tracking hands: image ${i + 1} / ${files.length} · ${up.variant} model`, i / files.length, { cancel: true });
      let still;
      try {
        still = await decodeStill(files[i], tracker);
      } catch {
        skipped.push(files[i].name);
        up.done = i + 1;
        continue;
      }
      if (session !== state.session) {
        still.bitmap.close();
        return null;
      }
      let r;
      try {
        r = await tracker.process(still.bitmap, { time: i });
      } catch (e) {
        still.bitmap.close();
        // a crashed tracker ends the tracking, as Cancel does: the photos tracked so far are kept
        if (session !== state.session || e instanceof Cancelled || !hands.length) throw e;
        error = messageOf(e);
        break;
      }
      stills.push(still);
      if (session !== state.session) return null;
      const found = counted(up, hands, r, i);
      setMediaSize(still.width, still.height);
      paintStill(still);
      drawLandmarks(found, still.width, still.height);
      taskShow(`Tracking hands: image ${i + 1} / ${files.length} · ${up.variant} model · ${up.modelMs.toFixed(0)} ms`, (i + 1) / files.length, { cancel: true });
      refreshHud();
      await nextFrame();
    }
    if (skipped.length) notify(`Not decodable as images, skipped: ${skipped.join(', ')}`);
    if (!stills.length && !up.cancel) throw new Error('none of the files could be decoded as an image');
    kept = true;
    return { kind: 'images', fps: IMAGE_FPS, hold: IMAGE_HOLD, hands, stills, skipped, cancelled: up.cancel, error };
  } finally {
    if (!kept) closeStills({ stills });
  }
}

function paintStill(still) {
  const c = ui.still;
  const g = c.getContext('2d');
  g.drawImage(still.bitmap, 0, 0, c.width, c.height);
}

/**
 * Why fewer frames were tracked than the upload has, or '': Cancel, or an error (a frame that cannot
 * be decoded, a crashed tracker) that ended the tracking but kept the frames before it.
 */
function stoppedNote(r, up) {
  const of = `${r.hands.length} of ${up.total} ${r.kind === 'video' ? 'frames' : 'images'}`;
  if (r.error) return `Tracking stopped after ${of} (${r.error})`;
  if (r.cancelled) return `Stopped after ${of}`;
  return '';
}

/** Fits the tracked upload and shows it (also when coming back to Upload). */
export async function showUploadResult(session) {
  const up = state.upload;
  const r = up.result;
  if (!r.hands.length) {
    // cancelled before the first frame
    up.status = 'cancelled';
    up.result = null;
    taskHide();
    ui.mediaFrame.hidden = true;
    ui.mediaEmpty.hidden = false;
    notify(`Stopped before any ${r.kind === 'video' ? 'frame' : 'image'} of ${up.name} was tracked.`);
    return;
  }
  ui.mediaEmpty.hidden = true;
  ui.mediaFrame.hidden = false;
  ui.video.hidden = r.kind !== 'video';
  ui.still.hidden = r.kind === 'video';
  if (r.kind === 'video') {
    if (!ui.video.src && up.url) ui.video.src = up.url;
    setMediaSize(r.width, r.height);
  } else {
    setMediaSize(r.stills[0].width, r.stills[0].height);
  }
  layoutMedia();
  const what = r.kind === 'video' ? `${r.hands.length} frames` : `${r.hands.length} image${r.hands.length === 1 ? '' : 's'}`;
  const stopped = stoppedNote(r, up);
  up.error = r.error ?? null;
  if (!up.handFrames) {
    up.status = 'no-hands';
    taskHide();
    clearCanvases();
    if (r.kind === 'video') seekVideoTo(0);
    else paintStill(r.stills[0]);
    clear2d();
    notify(`${stopped ? `${stopped}. ` : ''}No hands found in ${up.name} (${what}, ${up.variant} model). Try a brighter, closer, less occluded hand, or the other model.`);
    return;
  }
  up.status = 'fitting';
  taskShow(`Fitting Fourier windows to ${what}…`, 1);
  await nextFrame();
  if (session !== state.session) return;
  // the joints clip: each tracked frame (photo) held for r.hold frames at r.fps · r.hold
  const fitFps = r.fps * r.hold;
  let frames = r.hands.flatMap((hands) => Array(r.hold).fill(jointsFrame(hands)));
  if (frames.length === 1) frames = [frames[0], frames[0]]; // a one-frame video
  up.fitDoc = { fps: fitFps, frames }; // what the plot shows as raw
  const t0 = performance.now();
  let flow;
  const method = state.method;
  try {
    flow = await fitJointsDoc({ fps: fitFps, frames }, method);
    // the learned fits run in a worker: a source or method chosen meanwhile wins over this fit
    if (session !== state.session || state.method !== method) {
      flow.free();
      return;
    }
  } catch (e) {
    // e.g. each hand in one frame only: show the tracked frames without a flow
    up.status = 'error';
    up.error = messageOf(e);
    taskHide();
    clearCanvases();
    if (r.kind === 'video') seekVideoTo(0);
    else paintStill(r.stills[0]);
    drawLandmarks(r.hands[0], r.kind === 'video' ? r.width : r.stills[0].width, r.kind === 'video' ? r.height : r.stills[0].height);
    notify(`${up.name}: hands were found (${up.handFrames} of ${what}) but no flow could be fitted: ${up.error}`);
    return;
  }
  up.fitMs = performance.now() - t0;
  state.overlay?.setFlow(flow);
  useFlow(flow, up.name, { start: 0, end: (frames.length - 1) / fitFps });
  up.status = 'done';
  compareFit(up.fitDoc);
  taskHide();
  setControlsEnabled(true);
  if (stopped) notify(`${stopped}: showing those.`);
  applyView();
  draw();
}

/** Index of the tracked frame shown at t. */
export function frameIndex(t) {
  const r = state.upload.result;
  if (!r) return -1;
  return Math.max(0, Math.min(r.hands.length - 1, Math.floor(t * r.fps + 1e-6)));
}

/** The upload at state.t: the photo (for images), the detected landmarks and the mesh overlay. */
export function drawUploadFrame() {
  const up = state.upload;
  const r = up.result;
  const i = frameIndex(state.shownT);
  if (r.kind === 'images') {
    const still = r.stills[i];
    setMediaSize(still.width, still.height);
    if (up.shownStill !== i) {
      paintStill(still);
      up.shownStill = i;
    }
    drawLandmarks(r.hands[i], still.width, still.height);
  } else {
    drawLandmarks(r.hands[i], r.width, r.height);
  }
  state.overlay?.draw(state.shownT);
}
