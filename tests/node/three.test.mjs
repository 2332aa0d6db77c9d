// fourier-hand-flow/three in Node (three.js runs its CPU skinning without WebGL): HandObject's
// skinned hands, posed by update(flow, t), put every vertex where flow.positions(t) does (in
// three.js's y-up frame), shape flow included; a HandStream is drawn at its evalTime; absent hands
// hide; trackerCamera projects a point where the tracker's pinhole does. Needs pkg/ (scripts/build-package.sh).
import { test, before } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import * as THREE from 'three';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const pkg = path.join(repo, 'pkg');
const { init, fit, createStream } = await import(pathToFileURL(path.join(pkg, 'index.js')).href);
const { HandObject, trackerCamera, HAND_COLOURS } = await import(pathToFileURL(path.join(pkg, 'three.js')).href);
const sample = JSON.parse(fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8'));
const hasShape = fs.existsSync(path.join(pkg, 'models/shape_flow.onnx'));

before(async () => {
  await init();
});

/** The largest distance between the HandObject's skinned vertices (world) and flow.positions(t) turned y-up. */
function worst(hands, flow, t) {
  const scene = new THREE.Scene();
  scene.add(hands);
  scene.updateMatrixWorld(true);
  const v = new THREE.Vector3();
  let err = 0;
  let compared = 0;
  flow.tracks.forEach(({ track }, i) => {
    const mesh = hands.meshes[i];
    const want = flow.positions(t, track);
    assert.equal(mesh.visible, !!want, `track ${track} shown where the flow has it`);
    if (!want) return;
    mesh.skeleton.update();
    for (let k = 0; k < want.length / 3; k++) {
      mesh.getVertexPosition(k, v).applyMatrix4(mesh.matrixWorld);
      err = Math.max(err, Math.hypot(v.x - want[3 * k], v.y + want[3 * k + 1], v.z + want[3 * k + 2]));
      compared++;
    }
  });
  scene.remove(hands);
  return { err, compared };
}

test('HandObject: each hand where flow.positions puts it, in the y-up frame', async () => {
  const flow = await fit(sample, { method: 'lpf' });
  const hands = new HandObject();
  for (const t of [flow.startTime + 0.3, (flow.startTime + flow.endTime) / 2, flow.endTime - 0.1]) {
    const shown = hands.update(flow, t);
    assert.equal(shown, flow.sample(t).length, `hands shown at ${t}`);
    const { err, compared } = worst(hands, flow, t);
    assert.ok(compared >= 1360, `${compared} vertices compared`);
    assert.ok(err < 1e-5, `skinned in three.js vs flow.positions: ${err} m at t=${t}`);
  }
  assert.deepEqual(hands.meshes.map((m) => m.name), flow.tracks.map((t) => `${t.handedness} hand`));
  assert.equal(hands.update(flow, flow.endTime + 5), 0, 'absent after the flow: hidden');
  assert.ok(hands.meshes.every((m) => !m.visible));
  assert.equal(hands.update(null, 0), 0);
  assert.equal(hands.meshes.length, 0, 'null: no hands');
  assert.throws(() => hands.update(flow, NaN), /finite number/);
  assert.throws(() => hands.update({}, 1), /HandFlow, a HandStream or null/);
  hands.dispose();
  flow.free();
});

test('HandObject: the shape flow too (rest pose + bindDisplacements, skinned by three.js)', { skip: !hasShape && 'no shape flow model in pkg/' }, async () => {
  const flow = await fit(sample, { method: 'full' });
  assert.equal(flow.hasShapeFlow, true);
  const hands = new HandObject();
  const t = (flow.startTime + flow.endTime) / 2;
  hands.update(flow, t);
  const { err } = worst(hands, flow, t);
  assert.ok(err < 1e-5, `full: ${err} m`);
  // back to a flow without shape flow: the rest pose is restored
  const lpf = await fit(sample, { method: 'lpf' });
  hands.update(lpf, t);
  assert.ok(worst(hands, lpf, t).err < 1e-5, 'lpf after full');
  hands.dispose();
  flow.free();
  lpf.free();
});

test('HandObject: a HandStream is drawn at its evalTime; texture; dispose', async () => {
  const stream = await createStream({ window: 1, lead: 0.03 });
  const times = sample.frames.map((f, i) => f.time ?? i / (sample.fps ?? 30));
  stream.pushAll(sample.frames.slice(0, 40).map((f, i) => ({ time: 100 + times[i], hands: f.hands })));
  const hands = new HandObject({ texture: new THREE.Texture() });
  const now = 1000;
  assert.ok(hands.update(stream, now) >= 1);
  assert.equal(hands.time, stream.evalTime(now));
  assert.ok(worst(hands, stream.flow, stream.evalTime(now)).err < 1e-5);
  assert.ok(hands.meshes[0].material.map instanceof THREE.Texture);
  hands.setTexture(null);
  assert.equal(hands.meshes[0].material.map, null);
  assert.equal(hands.meshes[0].material.color.getHex(), 0xffffff);
  assert.throws(() => hands.setTexture('checker.png'), /THREE.Texture or null/);
  const scoped = new HandObject({ colours: HAND_COLOURS }); // `using scoped = …` where the runtime has it
  scoped.update(stream, now);
  assert.ok(scoped.meshes.length >= 1);
  scoped[Symbol.dispose]();
  assert.equal(scoped.meshes.length, 0, 'Symbol.dispose frees it');
  hands.dispose();
  assert.equal(hands.meshes.length, 0);
  stream.free();
});

test('trackerCamera: projects where the pinhole does (fov or intrinsics, off-centre too)', () => {
  const p = [0.05, -0.03, 0.5]; // camera frame: x right, y down, z forward
  for (const opts of [{ width: 640, height: 480 }, { width: 1280, height: 720, hfov: 75 }, { width: 640, height: 480, intrinsics: { fx: 600, fy: 610, cx: 300, cy: 260 } }]) {
    const cam = trackerCamera(opts);
    cam.updateMatrixWorld();
    const k = cam.userData.intrinsics;
    const ndc = new THREE.Vector3(p[0], -p[1], -p[2]).project(cam);
    const u = ((ndc.x + 1) / 2) * opts.width;
    const v = ((1 - ndc.y) / 2) * opts.height;
    const want = [(k.fx * p[0]) / p[2] + k.cx, (k.fy * p[1]) / p[2] + k.cy];
    assert.ok(Math.hypot(u - want[0], v - want[1]) < 1e-3, `${JSON.stringify(opts)}: (${u}, ${v}) vs (${want})`);
    cam.near = 0.05;
    cam.updateProjectionMatrix(); // stays the pinhole's
    const again = new THREE.Vector3(p[0], -p[1], -p[2]).project(cam);
    assert.ok(Math.abs(again.x - ndc.x) < 1e-6 && Math.abs(again.y - ndc.y) < 1e-6);
  }
  assert.ok(Math.abs(trackerCamera({ width: 640, height: 480 }).userData.intrinsics.fx - 320 / Math.tan(Math.PI / 6)) < 1e-9, '60° default');
  assert.throws(() => trackerCamera({ width: 0, height: 480 }), /positive pixels/);
  assert.throws(() => trackerCamera({ width: 640, height: 480, hfov: 200 }), /hfov/);
  assert.throws(() => trackerCamera({ width: 640, height: 480, intrinsics: { fx: -1, fy: 1, cx: 0, cy: 0 } }), /fx/);
});
