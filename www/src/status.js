// Status and small helpers: the page's loading / ready / error state, the loading overlay's and the
// task bar's progress, errors and notices, fetchOk (downloads with progress are the package's),
// ?trace spans (traced), and clamp01 / messageOf / nextFrame / mb.
import { state, TRACE, ui } from './state.js';

export function setState(s) {
  document.body.dataset.state = s;
}

export function progress(text, fraction) {
  performance.mark('fhf:progress', { detail: text }); // the loading steps, timed (tests, bench/demo_load.mjs)
  ui.loadingText.textContent = text;
  ui.loadingBar.style.width = `${Math.round(clamp01(fraction) * 100)}%`;
}

const clamp01 = (x) => Math.max(0, Math.min(1, x));
export const messageOf = (e) => (e instanceof Error ? e.message : String(e));

/** Shows an error in the page. `fatal` errors leave the page in state "error". */
export function showError(err, { fatal = true } = {}) {
  console.error(err);
  ui.errorText.textContent = messageOf(err);
  ui.error.hidden = false;
  ui.errorDismiss.hidden = fatal;
  ui.loading.hidden = true;
  if (fatal) setState('error');
}

ui.errorDismiss.addEventListener('click', () => {
  ui.error.hidden = true;
});

/** A message over the stage that does not block it (camera denied, no hands found...). */
export function notify(message) {
  state.notice = message;
  ui.noticeText.textContent = message;
  ui.notice.hidden = false;
}

export function clearNotice() {
  state.notice = '';
  ui.notice.hidden = true;
}
ui.noticeDismiss.addEventListener('click', clearNotice);

window.addEventListener('error', (e) => {
  if (document.body.dataset.state === 'loading') showError(e.error ?? e.message);
});
window.addEventListener('unhandledrejection', (e) => {
  if (document.body.dataset.state === 'loading') showError(e.reason);
});

/** Starts a fetch; throws with the URL and status on HTTP errors. */
export async function fetchOk(url) {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`could not load ${url}: HTTP ${res.status} ${res.statusText}`);
  return res;
}

/** Runs `fn`; under ?trace, as a performance.measure span called `name`. */
export function traced(name, fn) {
  if (!TRACE) return fn();
  const t0 = performance.now();
  try {
    return fn();
  } finally {
    performance.measure(name, { start: t0 });
  }
}

export const nextFrame = () => new Promise((r) => requestAnimationFrame(() => r()));
export const mb = (bytes) => (bytes / 1e6).toFixed(1);

export function taskShow(text, fraction, { cancel = false } = {}) {
  const pct = Math.round(clamp01(fraction) * 100);
  ui.task.hidden = false;
  ui.taskText.textContent = text;
  ui.taskBar.style.width = `${pct}%`;
  ui.taskProgress.setAttribute('aria-valuenow', String(pct));
  ui.taskCancel.hidden = !cancel;
}

export function taskHide() {
  ui.task.hidden = true;
}
