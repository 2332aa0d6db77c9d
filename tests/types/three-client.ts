// A typed client of fourier-hand-flow/three (pkg/three.d.ts with @types/three): checked by
// `tsc -p tests/types` under --strict; never run.
import * as THREE from 'three';
import { createStream, createTracker, init } from '../../pkg/index.js';
import { HAND_COLOURS, HandObject, trackerCamera } from '../../pkg/three.js';

export async function webcamHand(video: HTMLVideoElement, canvas: HTMLCanvasElement): Promise<() => void> {
  await init();
  const tracker = await createTracker({ model: 'lite', hfov: 70 });
  await createTracker({ intrinsics: { fx: 900, fy: 900, cx: 640, cy: 360, width: 1280, height: 720 } });
  const stream = await createStream({ lead: 1 / 30 });
  const renderer = new THREE.WebGLRenderer({ canvas, alpha: true });
  const scene = new THREE.Scene();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.5));
  const camera: THREE.PerspectiveCamera = trackerCamera({ width: video.videoWidth, height: video.videoHeight, intrinsics: tracker.intrinsics(video.videoWidth, video.videoHeight) });
  const hands = new HandObject({ colours: { ...HAND_COLOURS, left: 0x33aaff } });
  scene.add(hands);
  let running = true;
  (async () => {
    while (running) stream.push(await tracker.process(video));
  })();
  renderer.setAnimationLoop(() => {
    const shown: number = hands.update(stream, performance.now() / 1000);
    if (shown && hands.time !== null) hands.meshes[0]?.visible;
    renderer.render(scene, camera);
  });
  const texture: THREE.Texture | null = null;
  hands.setTexture(texture);
  const k = trackerCamera({ width: 640, height: 480, intrinsics: { fx: 600, fy: 600, cx: 320, cy: 240 }, near: 0.05 });
  k.updateProjectionMatrix();
  return () => {
    running = false;
    renderer.setAnimationLoop(null);
    hands[Symbol.dispose]();
    tracker.close();
  };
}
