// fourier-hand-flow/three: a ready three.js hand. HandObject is an Object3D holding a skinned hand
// per track of a HandFlow (or of a HandStream's current flow), posed by update(flowOrStream, t) —
// bone matrices from the flow, the shape flow added to the rest pose when the flow has it — in
// three.js's y-up frame; trackerCamera() is a PerspectiveCamera with the tracker's intrinsics, so a
// scene drawn with it over the video lands the hand on the hand.
//
// Frames: the flow's joints and meshes are in the tracking camera's frame (OpenCV: x right, y down,
// z forward, metres). HandObject turns that into three.js's (x right, y up, z towards the viewer) by
// a half turn about x inside it, so with the camera at the origin looking down −z (trackerCamera's
// pose) the scene shows what the tracking camera saw. Move or scale the HandObject as any Object3D.
//
// three is an optional peer dependency: only this entry imports it.
import * as THREE from 'three';
import { BONE_COUNT, ready } from './core.js';
import { template } from './template.js';
import { HandStream } from './stream.js';

/** Default colours per side (sRGB). */
export const HAND_COLOURS = Object.freeze({ right: 0xf0a35e, left: 0x6fb7ff });

function templateGeometry(side) {
  const t = template(side);
  const g = new THREE.BufferGeometry();
  const position = new THREE.BufferAttribute(new Float32Array(t.positions), 3);
  position.setUsage(THREE.DynamicDrawUsage); // the shape flow moves the rest positions
  g.setAttribute('position', position);
  g.setAttribute('normal', new THREE.BufferAttribute(new Float32Array(t.normals), 3));
  g.setAttribute('uv', new THREE.BufferAttribute(new Float32Array(t.uvs), 2));
  g.setIndex(new THREE.BufferAttribute(new Uint32Array(t.indices), 1));
  g.setAttribute('skinIndex', new THREE.Uint16BufferAttribute(new Uint16Array(t.skinIndices), 4));
  g.setAttribute('skinWeight', new THREE.BufferAttribute(new Float32Array(t.skinWeights), 4));
  return g;
}

/** One track's hand: a SkinnedMesh whose 20 bones take the flow's bone matrices as they are. */
class SkinnedHand {
  constructor(side, material) {
    this.side = side;
    this.geometry = templateGeometry(side);
    this.rest = Float32Array.from(this.geometry.attributes.position.array);
    this.displaced = false;
    this.bones = Array.from({ length: BONE_COUNT }, (_, b) => {
      const bone = new THREE.Bone();
      bone.name = `${side}-bone${b}`;
      bone.matrixAutoUpdate = false;
      return bone;
    });
    this.mesh = new THREE.SkinnedMesh(this.geometry, material);
    this.mesh.name = `${side} hand`;
    this.mesh.frustumCulled = false; // the bones move it far from the template's bounds
    // flat bones, identity bind matrix and inverses: bone b's matrix is the flow's, in the mesh's frame
    for (const bone of this.bones) this.mesh.add(bone);
    this.mesh.bind(new THREE.Skeleton(this.bones, this.bones.map(() => new THREE.Matrix4())), new THREE.Matrix4());
  }

  /** Poses the hand at t; false (hidden) when the flow has no hand on this track at t. */
  pose(flow, t, track) {
    const m = flow.boneMatrices(t, track);
    this.mesh.visible = !!m;
    if (!m) return false;
    for (let b = 0; b < BONE_COUNT; b++) {
      this.bones[b].matrix.fromArray(m, 16 * b);
      this.bones[b].matrixWorldNeedsUpdate = true;
    }
    const p = this.geometry.attributes.position;
    if (flow.hasShapeFlow) {
      const d = flow.bindDisplacements(t, track);
      for (let i = 0; i < this.rest.length; i++) p.array[i] = this.rest[i] + d[i];
      p.needsUpdate = true;
      this.displaced = true;
    } else if (this.displaced) {
      p.array.set(this.rest);
      p.needsUpdate = true;
      this.displaced = false;
    }
    return true;
  }

  dispose() {
    this.geometry.dispose();
    this.mesh.skeleton.dispose();
    this.mesh.removeFromParent();
  }
}

/**
 * Both hands of a flow as a three.js Object3D. `update(flowOrStream, t)` poses a skinned hand per
 * track at absolute time t (a HandStream is sampled at stream.evalTime(t): t is then "now", and
 * the stream's lead applies); hands absent at t are hidden. Options: `texture` (a THREE.Texture on
 * the template's UVs, both hands), `materials` ({left, right}: your own materials, used as given),
 * `colours` ({left, right}).
 */
export class HandObject extends THREE.Group {
  #frame = new THREE.Group();
  #hands = [];
  #materials;
  #own;
  #texture;
  /** The absolute time the hands were last posed at (null before update or for an empty stream). */
  time = null;

  constructor({ texture = null, materials, colours = HAND_COLOURS } = {}) {
    super();
    ready('HandObject');
    this.name = 'fourier-hand-flow hands';
    this.#frame.name = 'camera frame (x right, y down, z forward)';
    this.#frame.rotation.x = Math.PI; // (x, y, z) ↦ (x, −y, −z)
    this.add(this.#frame);
    this.#own = !materials;
    this.#materials = materials ?? {
      left: new THREE.MeshStandardMaterial({ color: colours.left, roughness: 0.55, metalness: 0 }),
      right: new THREE.MeshStandardMaterial({ color: colours.right, roughness: 0.55, metalness: 0 }),
    };
    if (!this.#materials.left || !this.#materials.right) throw new TypeError('HandObject: materials must be {left, right}');
    this.#texture = null;
    this.setTexture(texture);
  }

  /** The skinned meshes, one per track of the last flow (visible where the hand is present). */
  get meshes() { return this.#hands.map((h) => h.mesh); }

  /** A texture on the template's UVs for both hands (null: the colours); on the package's own materials. */
  setTexture(texture) {
    if (texture !== null && !(texture instanceof THREE.Texture)) throw new TypeError('HandObject.setTexture: a THREE.Texture or null');
    this.#texture = texture;
    if (!this.#own) return;
    for (const m of Object.values(this.#materials)) {
      m.map = texture;
      if (texture) m.color.set(0xffffff);
      m.needsUpdate = true;
    }
  }

  /**
   * Poses the hands at absolute time t (seconds, the frames' clock). flowOrStream: a HandFlow, a
   * HandStream (sampled at evalTime(t)), or null (hides every hand). Returns how many are shown.
   */
  update(flowOrStream, t) {
    if (typeof t !== 'number' || !Number.isFinite(t)) throw new TypeError(`HandObject.update: t must be a finite number of seconds, got ${t}`);
    let flow = flowOrStream;
    let time = t;
    if (flowOrStream instanceof HandStream) {
      flow = flowOrStream.flow;
      time = flowOrStream.evalTime(t);
    } else if (flowOrStream !== null && (typeof flowOrStream !== 'object' || typeof flowOrStream.boneMatrices !== 'function')) {
      throw new TypeError('HandObject.update: a HandFlow, a HandStream or null');
    }
    const tracks = flow && time !== null ? flow.tracks : [];
    // one hand per track, of its side (kept while the sides stay, rebuilt where one changes)
    while (this.#hands.length > tracks.length) this.#hands.pop().dispose();
    tracks.forEach(({ handedness }, i) => {
      if (this.#hands[i]?.side === handedness) return;
      this.#hands[i]?.dispose();
      const hand = new SkinnedHand(handedness, this.#materials[handedness]);
      this.#frame.add(hand.mesh);
      this.#hands[i] = hand;
    });
    this.time = tracks.length ? time : null;
    let shown = 0;
    tracks.forEach(({ track }, i) => {
      if (this.#hands[i].pose(flow, time, track)) shown++;
    });
    return shown;
  }

  /** Frees the geometries (and the package's own materials); the object is empty afterwards. */
  dispose() {
    for (const h of this.#hands) h.dispose();
    this.#hands = [];
    if (this.#own) for (const m of Object.values(this.#materials)) m.dispose();
    this.removeFromParent();
  }

  [Symbol.dispose]() {
    this.dispose();
  }
}

/**
 * A PerspectiveCamera at the origin looking down −z with the tracker's camera model, for drawing a
 * HandObject over the video it was tracked in: `{width, height, hfov}` (degrees, the tracker's
 * default 60°, centred principal point) or `{width, height, intrinsics: {fx, fy, cx, cy}}` (pixels;
 * an off-centre principal point shifts the frustum). Keep its aspect at width / height (the canvas
 * shows the video uncropped); a mirrored (selfie) view mirrors the canvas, not the camera.
 */
export function trackerCamera({ width, height, hfov = 60, intrinsics, near = 0.01, far = 10 } = {}) {
  if (!(Number.isFinite(width) && width > 0 && Number.isFinite(height) && height > 0)) throw new RangeError(`trackerCamera: width and height must be positive pixels, got ${width}×${height}`);
  let k = intrinsics;
  if (!k) {
    if (!(Number.isFinite(hfov) && hfov > 1 && hfov < 179)) throw new RangeError(`trackerCamera: hfov must be in (1, 179) degrees, got ${hfov}`);
    const f = width / 2 / Math.tan((hfov * Math.PI) / 360);
    k = { fx: f, fy: f, cx: width / 2, cy: height / 2 };
  }
  for (const key of ['fx', 'fy', 'cx', 'cy']) if (!Number.isFinite(k[key]) || ((key === 'fx' || key === 'fy') && !(k[key] > 0))) throw new RangeError(`trackerCamera: intrinsics.${key} must be a ${key[0] === 'f' ? 'positive ' : ''}number of pixels, got ${k[key]}`);
  const camera = new THREE.PerspectiveCamera((2 * Math.atan(height / 2 / k.fy) * 180) / Math.PI, width / height, near, far);
  camera.name = 'tracker camera';
  // the pinhole's frustum at the near plane: pixel (u, v) ↦ x = (u − cx)/fx, y = (cy − v)/fy (y up)
  camera.updateProjectionMatrix = function updateProjectionMatrix() {
    const n = this.near;
    const left = (-k.cx / k.fx) * n;
    const right = ((width - k.cx) / k.fx) * n;
    const top = (k.cy / k.fy) * n;
    const bottom = (-(height - k.cy) / k.fy) * n;
    this.projectionMatrix.makePerspective(left, right, top, bottom, n, this.far, this.coordinateSystem);
    this.projectionMatrixInverse.copy(this.projectionMatrix).invert();
  };
  camera.updateProjectionMatrix();
  camera.userData.intrinsics = { ...k, width, height };
  return camera;
}
