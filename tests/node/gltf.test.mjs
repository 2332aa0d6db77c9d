// `fhf export` in Node: GLBs written by the fhf binary pass the Khronos glTF validator and load in
// three.js's GLTFLoader as skinned, animated hands that match `fhf sample --what mesh`.
// Needs a built fhf: FHF_BIN, else the newer of target/release/fhf and target/debug/fhf (scripts/test.sh
// runs this after `cargo test`, which builds target/debug/fhf). GLTFLoader.parse needs no browser shims
// here (the GLBs have no textures, the only part of the loader that wants `self`/`createImageBitmap`).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import validator from 'gltf-validator';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { fhfBinary } from './fhf-bin.mjs';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const NUM_BONES = 20;
const VERTICES = 1360; // the shipped template (crate/src/template.rs tests the same count)


const fhf = (...args) => execFileSync(fhfBinary(), args, { encoding: 'utf8', maxBuffer: 1 << 28, stdio: ['ignore', 'pipe', 'pipe'] });

/** Key times from start to end at fps, end always last (as crate/src/gltf_export.rs). */
const keyCount = (span, fps) => {
  const n = Math.floor(span * fps + 1e-6);
  return n + 1 + (span - n / fps > 1e-6 / fps ? 1 : 0);
};

let dir;
let flow;
let span;
const glbs = {};

before(() => {
  dir = fs.mkdtempSync(path.join(os.tmpdir(), 'fhf-gltf-'));
  const joints = path.join(dir, 'joints.json');
  const plain = path.join(dir, 'flow.json');
  fhf('synth', '--seconds', '4', '--two-hands', '--out', joints);
  fhf('fit', '--joints', joints, '--method', 'lpf', '--out', plain);
  flow = JSON.parse(fs.readFileSync(plain, 'utf8'));
  const start = Math.min(...flow.tracks.map((t) => t.segments[0].t_start));
  const end = Math.max(...flow.tracks.map((t) => t.segments.at(-1).t_end));
  span = end - start;
  // the same flow with random shape flow (±1 mm per coefficient), as tests/browser does
  const per = 2 * flow.harmonics + 1;
  let seed = 12345;
  const rand = () => {
    seed = (Math.imul(seed, 1664525) + 1013904223) >>> 0;
    return seed / 2 ** 32;
  };
  const shapedDoc = structuredClone(flow);
  for (const tr of shapedDoc.tracks) for (const s of tr.segments) for (const w of s.windows) {
    w.vertices = Array.from({ length: VERTICES * 3 * per }, () => (2 * rand() - 1) * 1e-3);
  }
  const shaped = path.join(dir, 'shaped.json');
  fs.writeFileSync(shaped, JSON.stringify(shapedDoc));
  for (const [name, f] of [['plain', plain], ['shaped', shaped]]) {
    const out = path.join(dir, `${name}.glb`);
    fhf('export', '--flow', f, '--out', out, '--fps', '60');
    glbs[name] = { flow: f, bytes: fs.readFileSync(out), start };
  }
});

after(() => {
  if (dir) fs.rmSync(dir, { recursive: true, force: true });
});

for (const name of ['plain', 'shaped']) {
  test(`Khronos glTF validator: 0 errors (${name})`, async (t) => {
    const report = await validator.validateBytes(new Uint8Array(glbs[name].bytes), { maxIssues: 100 });
    const { numErrors, numWarnings, numInfos, messages } = report.issues;
    t.diagnostic(`${name}: ${glbs[name].bytes.length} bytes, ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos`);
    const errors = messages.filter((m) => m.severity === 0);
    assert.equal(numErrors, 0, JSON.stringify(errors.slice(0, 5)));
  });

  test(`three.js GLTFLoader: skinned meshes, skeletons, one clip, poses match fhf sample (${name})`, async (t) => {
    const { bytes, flow: flowPath } = glbs[name];
    const ab = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
    const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(ab, '', resolve, reject));
    const meshes = [];
    gltf.scene.traverse((o) => o.isSkinnedMesh && meshes.push(o));
    assert.equal(meshes.length, flow.tracks.length);
    const morphs = name === 'shaped' ? keyCount(span, 30) : 0; // default --morph-fps: min(60, 30)
    for (const m of meshes) {
      assert.equal(m.geometry.attributes.position.count, VERTICES);
      assert.equal(m.skeleton.bones.length, NUM_BONES);
      assert.equal(m.morphTargetInfluences?.length ?? 0, morphs, m.name);
    }
    assert.equal(gltf.animations.length, 1);
    const clip = gltf.animations[0];
    assert.ok(Math.abs(clip.duration - span) < 1e-4, `clip ${clip.duration} s, flow ${span} s`);

    // play the clip at t and skin in three.js (morph targets included) against the CPU mesh
    const mixer = new THREE.AnimationMixer(gltf.scene);
    mixer.clipAction(clip).play();
    let worst = 0;
    // at keys that are also morph frames: the loader's reading, not the interpolation between morph frames
    for (const tt of [0.5, 1.0, 2.0, 3.5]) {
      mixer.setTime(tt);
      gltf.scene.updateMatrixWorld(true);
      const want = JSON.parse(fhf('sample', '--flow', flowPath, '--t', String(glbs[name].start + tt), '--what', 'mesh'));
      for (const hand of want.hands) {
        const m = meshes.find((x) => x.name.startsWith(hand.handedness));
        assert.ok(m, `a mesh for the ${hand.handedness} hand`);
        const v = new THREE.Vector3();
        for (let i = 0; i < VERTICES; i += 7) {
          m.getVertexPosition(i, v).applyMatrix4(m.matrixWorld);
          // glTF axes: the camera frame rotated 180° about x
          const p = hand.positions.slice(3 * i, 3 * i + 3);
          worst = Math.max(worst, Math.hypot(v.x - p[0], v.y + p[1], v.z + p[2]));
        }
      }
    }
    t.diagnostic(`${name}: max |three.js − fhf sample| = ${worst.toExponential(2)} m`);
    assert.ok(worst < 1e-4, `${worst} m`);
  });
}
