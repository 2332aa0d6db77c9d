// fourier-hand-flow in three.js: a HandFlow fitted to a joints clip, drawn two ways side by side.
//   left:  a BufferGeometry per hand (the template's uv + index), positions and normals replaced every
//          frame from flow.mesh(t) (includes shape flow when the flow has it);
//   right: a SkinnedMesh per hand (the template in its rest pose with its skin weights), 20 bones
//          whose matrices come from flow.boneMatrices(t); with shape flow (?method=full) its rest
//          positions + flow.bindDisplacements(t) every frame, so it is the same hand.
// Joints and meshes are in the camera frame (x right, y down, z forward): a group rotated 180°
// about x turns that into three.js's y-up frame, so a camera at the origin looking down −z sees
// what the source camera saw. ?joints=URL loads another per-frame joints JSON; ?method=learned;
// ?simd=0 forces the non-SIMD core build.
// window.__example is for tests.
import * as THREE from 'three';
import { init, fit, template, BONE_COUNT } from 'fourier-hand-flow';

const COLOURS = { right: 0xf0a35e, left: 0x6fb7ff };
const BACKGROUND = 0x20242a;
const params = new URLSearchParams(location.search);
const status = document.getElementById('status');
const example = (window.__example = { ready: false, error: null, frames: 0 });

/** The template of a side as a BufferGeometry: rest positions, normals, uvs, index (+ skin). */
function templateGeometry(side, { skinned }) {
  const t = template(side);
  const g = new THREE.BufferGeometry();
  const position = new THREE.BufferAttribute(new Float32Array(t.positions), 3);
  const normal = new THREE.BufferAttribute(new Float32Array(t.normals), 3);
  position.setUsage(THREE.DynamicDrawUsage); // skinned too: the shape flow moves its rest positions
  if (!skinned) normal.setUsage(THREE.DynamicDrawUsage);
  g.setAttribute('position', position);
  g.setAttribute('normal', normal);
  g.setAttribute('uv', new THREE.BufferAttribute(t.uvs, 2));
  g.setIndex(new THREE.BufferAttribute(t.indices, 1));
  if (skinned) {
    g.setAttribute('skinIndex', new THREE.Uint16BufferAttribute(t.skinIndices, 4));
    g.setAttribute('skinWeight', new THREE.BufferAttribute(t.skinWeights, 4));
  }
  return g;
}

function material(side) {
  return new THREE.MeshStandardMaterial({ color: COLOURS[side], roughness: 0.55, metalness: 0.0 });
}

/** A hand whose vertices are replaced every frame. */
function geometryHand(side) {
  const mesh = new THREE.Mesh(templateGeometry(side, { skinned: false }), material(side));
  mesh.frustumCulled = false;
  return {
    mesh,
    update(flow, t, track) {
      const m = flow.mesh(t, track);
      mesh.visible = !!m;
      if (!m) return;
      const { position, normal } = mesh.geometry.attributes;
      position.array.set(m.positions);
      normal.array.set(m.normals);
      position.needsUpdate = true;
      normal.needsUpdate = true;
    },
  };
}

/** A SkinnedMesh: identity bind matrix and bone inverses, bone b's matrix = boneMatrices[b]. */
function skinnedHand(side) {
  const bones = Array.from({ length: BONE_COUNT }, (_, b) => {
    const bone = new THREE.Bone();
    bone.name = `bone${b}`;
    bone.matrixAutoUpdate = false;
    return bone;
  });
  const geometry = templateGeometry(side, { skinned: true });
  const rest = Float32Array.from(geometry.attributes.position.array);
  const mesh = new THREE.SkinnedMesh(geometry, material(side));
  mesh.frustumCulled = false;
  for (const b of bones) mesh.add(b); // flat: every bone's matrix is absolute in the mesh's frame
  mesh.bind(new THREE.Skeleton(bones, bones.map(() => new THREE.Matrix4())), new THREE.Matrix4());
  return {
    mesh,
    update(flow, t, track) {
      const m = flow.boneMatrices(t, track);
      mesh.visible = !!m;
      if (!m) return;
      bones.forEach((bone, b) => {
        bone.matrix.fromArray(m, 16 * b);
        bone.matrixWorldNeedsUpdate = true;
      });
      if (flow.hasShapeFlow) {
        // the shape flow, moved into bind space: added to the rest pose, skinned by three.js
        const d = flow.bindDisplacements(t, track);
        const p = geometry.attributes.position;
        for (let i = 0; i < rest.length; i++) p.array[i] = rest[i] + d[i];
        p.needsUpdate = true;
      }
    },
  };
}

function lights(scene) {
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.4));
  const key = new THREE.DirectionalLight(0xffffff, 2.2);
  key.position.set(0.3, 0.5, 0.8);
  scene.add(key);
}

async function main() {
  const info = await init({ simd: params.has('simd') ? params.get('simd') === '1' : undefined }); // ?simd=0: the core build
  const url = params.get('joints') ?? new URL('../../www/sample/joints.json', import.meta.url).href;
  const res = await fetch(url);
  if (!res.ok) throw new Error(`could not load ${url}: HTTP ${res.status}`);
  const method = /** @type {import('fourier-hand-flow').FitMethod} */ (params.get('method') ?? 'lpf'); // checked by fit
  const flow = await fit(await res.json(), { method });

  const canvas = /** @type {HTMLCanvasElement} */ (document.getElementById('view'));
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(devicePixelRatio, 2));
  renderer.setScissorTest(true);
  const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 10);
  const views = [];
  for (const make of [geometryHand, skinnedHand]) {
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(BACKGROUND);
    lights(scene);
    const cameraFrame = new THREE.Group();
    cameraFrame.rotation.x = Math.PI; // (x, y, z) ↦ (x, −y, −z)
    scene.add(cameraFrame);
    const hands = flow.tracks.map(({ track, handedness }) => ({ track, hand: make(handedness) }));
    for (const { hand } of hands) cameraFrame.add(hand.mesh);
    views.push({ scene, hands });
  }

  // aim at the hands: the mean middle-finger knuckle (joint 9) over the clip, from the camera at the origin
  const centre = new THREE.Vector3();
  let n = 0;
  for (let i = 0; i <= 20; i++) {
    const t = flow.startTime + ((flow.endTime - flow.startTime) * i) / 20;
    for (const { joints } of flow.sample(t)) {
      centre.add(new THREE.Vector3(joints[27], -joints[28], -joints[29]));
      n++;
    }
  }
  if (n) camera.lookAt(centre.divideScalar(n));

  let time = flow.startTime;
  let playing = true;
  let start = performance.now();
  example.frames = 0;

  function render() {
    const w = canvas.clientWidth;
    const h = canvas.clientHeight;
    if (canvas.width !== Math.round(w * renderer.getPixelRatio()) || canvas.height !== Math.round(h * renderer.getPixelRatio())) renderer.setSize(w, h, false);
    camera.aspect = w / 2 / h;
    camera.updateProjectionMatrix();
    views.forEach((v, i) => {
      for (const { track, hand } of v.hands) hand.update(flow, time, track);
      renderer.setViewport((i * w) / 2, 0, w / 2, h);
      renderer.setScissor((i * w) / 2, 0, w / 2, h);
      renderer.render(v.scene, camera);
    });
    example.frames++;
    status.textContent = `t ${time.toFixed(3)} s · ${flow.method} · ${flow.trackCount} hand(s) · ${info.build} wasm build`;
  }

  function loop(now) {
    requestAnimationFrame(loop);
    if (playing) {
      const span = flow.endTime - flow.startTime;
      time = flow.startTime + (((now - start) / 1000) % span);
    }
    render();
  }

  /** The largest distance between the two variants' world-space vertices (three.js CPU skinning). */
  function agreement() {
    let worst = 0;
    const a = new THREE.Vector3();
    const b = new THREE.Vector3();
    for (const v of views) v.scene.updateMatrixWorld(true);
    views[1].hands.forEach(({ hand }, k) => {
      const plain = views[0].hands[k].hand.mesh;
      const skinned = hand.mesh;
      if (!plain.visible || !skinned.visible) return;
      skinned.skeleton.update();
      const count = plain.geometry.attributes.position.count;
      for (let i = 0; i < count; i++) {
        plain.getVertexPosition(i, a).applyMatrix4(plain.matrixWorld);
        skinned.getVertexPosition(i, b).applyMatrix4(skinned.matrixWorld);
        worst = Math.max(worst, a.distanceTo(b));
      }
    });
    return worst;
  }

  Object.assign(example, {
    THREE,
    info,
    flow,
    renderer,
    get time() {
      return time;
    },
    /** Stops playback at t and renders it. */
    setTime(t) {
      playing = false;
      time = t;
      render();
    },
    play() {
      playing = true;
      start = performance.now() - (time - flow.startTime) * 1000;
    },
    agreement,
    ready: true,
  });
  requestAnimationFrame(loop);
}

main().catch((e) => {
  example.error = e instanceof Error ? e.message : String(e);
  status.textContent = `error: ${example.error}`;
  console.error(e);
});
