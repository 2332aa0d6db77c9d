// The learned networks through the wasm API in Node: JointFlow and ShapeFlow (tract-wasm) fit the
// bundled sample; the full model's meshes are the pose flow plus a millimetre-scale, smooth
// displacement that survives the JSON round trip; corrupt network bytes are JS Errors.
// Needs www/pkg (scripts/build-wasm.sh copies models/*/…onnx into www/pkg/models).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const pkg = path.join(repo, 'www/pkg');
const { initSync, HandFlow, JointFlow, ShapeFlow, templateVertexCount } = await import(path.join(pkg, 'wasm/simd/fourier_hand_flow.js'));
const clip = fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8');
let jf, sf, learned, full;

before(() => {
  initSync({ module: fs.readFileSync(path.join(pkg, 'wasm/simd/fourier_hand_flow_bg.wasm')) });
  jf = new JointFlow(fs.readFileSync(path.join(pkg, 'models/joint_flow.onnx')));
  sf = new ShapeFlow(fs.readFileSync(path.join(pkg, 'models/shape_flow.onnx')));
  learned = HandFlow.fitLearned(clip, jf);
  full = HandFlow.fitFull(clip, jf, sf);
});

after(() => {
  for (const o of [full, learned, sf, jf]) o?.free();
});

const meanDist = (a, b) => {
  let s = 0;
  for (let i = 0; i < a.length; i += 3) s += Math.hypot(a[i] - b[i], a[i + 1] - b[i + 1], a[i + 2] - b[i + 2]);
  return s / (a.length / 3);
};

test('the full model is the learned pose flow plus a small displacement', () => {
  assert.equal(learned.method, 'learned');
  assert.equal(full.method, 'full');
  assert.equal(learned.hasShapeFlow(), false);
  assert.equal(full.hasShapeFlow(), true);
  const v = templateVertexCount();
  for (let track = 0; track < full.trackCount; track++) {
    for (const t of [1.0, 2.345, 4.5]) {
      const a = full.meshPositions(t, track);
      const b = learned.meshPositions(t, track);
      assert.equal(a.length, 3 * v);
      assert.ok(a.every(Number.isFinite));
      const d = meanDist(a, b) * 1000;
      assert.ok(d > 0.1 && d < 30, `mean displacement ${d.toFixed(2)} mm at t = ${t}, track ${track}`);
      // the joints are the joint flow's either way
      assert.deepEqual(Array.from(full.jointPositions(t, track)), Array.from(learned.jointPositions(t, track)));
    }
  }
});

test('the full model is continuous in t and survives the JSON round trip', () => {
  const copy = HandFlow.fromJson(full.toJson());
  try {
    assert.equal(copy.hasShapeFlow(), true);
    for (const t of [0.8, 3.3333]) {
      assert.deepEqual(Array.from(copy.meshPositions(t, 0)), Array.from(full.meshPositions(t, 0)));
      // 1 ms apart: sub-millimetre apart (no seams or jumps)
      assert.ok(meanDist(full.meshPositions(t, 0), full.meshPositions(t + 1e-3, 0)) < 1e-3);
    }
  } finally {
    copy.free();
  }
});

test('corrupt or truncated network bytes are JS Errors', () => {
  const bytes = fs.readFileSync(path.join(pkg, 'models/shape_flow.onnx'));
  for (const bad of [new Uint8Array(0), bytes.subarray(0, bytes.length >> 1), new Uint8Array(1000).fill(7)]) {
    assert.throws(() => new ShapeFlow(bad), (e) => e instanceof Error && /shape flow network/.test(e.message));
  }
  // the joint flow network is not a shape flow network
  assert.throws(() => new ShapeFlow(fs.readFileSync(path.join(pkg, 'models/joint_flow.onnx'))), Error);
  // and the loaded ones still work
  const again = HandFlow.fitFull(clip, jf, sf);
  assert.equal(again.hasShapeFlow(), true);
  again.free();
});
