// fourier-hand-flow: webcam → tracker (Ψ in its worker) → stream (refitted live, sampled one frame
// ahead of the newest) → a three.js hand over the video. The part between the markers is the README's
// quick start, line for line (tests/browser/webcam-three.test.mjs checks that and runs this page with
// Chromium's fake camera); the rest is a status line and window.__example for the test.
// quick start begins
import * as THREE from 'three';
import { init, createTracker, createStream } from 'fourier-hand-flow';
import { HandObject, trackerCamera } from 'fourier-hand-flow/three';

await init();
const video = document.querySelector('video');
video.srcObject = await navigator.mediaDevices.getUserMedia({ video: true });
await video.play();
const [tracker, stream] = await Promise.all([createTracker({ model: 'lite' }), createStream({ lead: 1 / 30 })]);
const hands = new HandObject();
const scene = new THREE.Scene().add(hands, new THREE.HemisphereLight(0xffffff, 0x445566, 2.5));
const camera = trackerCamera({ width: video.videoWidth, height: video.videoHeight });
const renderer = new THREE.WebGLRenderer({ canvas: document.querySelector('canvas'), alpha: true });
renderer.setSize(video.videoWidth, video.videoHeight, false);
(async () => { for (;;) stream.push(await tracker.process(video)); })(); // the newest frame each time
renderer.setAnimationLoop(() => {
  hands.update(stream, performance.now() / 1000); // the stream at min(now, newest frame + lead)
  renderer.render(scene, camera);
});
// quick start ends

const status = document.getElementById('status');
window.__example = { THREE, tracker, stream, hands, scene, camera, renderer, video };
setInterval(() => {
  const shown = hands.meshes.filter((m) => m.visible).length;
  status.textContent = `${stream.frames.length} frames in the window · ${shown} hand(s) drawn · fit ${stream.fitMs.toFixed(1)} ms${stream.fitError ? ` · ${stream.fitError}` : ''}`;
}, 250);
