// The wasm build's own 4×8 matrix-product kernel (crate/src/wasm_matmul.rs, registered in
// tract-linalg's kernel and dispatch registries): tract's dispatch picks it for f32 products with
// n > 1 and leaves matrix-vector products to tract's GEMV kernels; switched off, tract's 8×8 comes
// back; and every model computes the same with either kernel, bit for bit (the same products in the
// same order): Ψ on a real photo (palm and landmark models, lite and full), the joint and shape flow
// networks on the demo clip. Needs www/pkg (scripts/build-wasm.sh), models/ and ffmpeg.
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { decodeRgba } from './photo.mjs';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const pkg = path.join(repo, 'www/pkg');
const { initSync, ModelBench, HandTracker, HandFlow, JointFlow, ShapeFlow } = await import(path.join(pkg, 'wasm/simd/fourier_hand_flow.js'));
initSync({ module: fs.readFileSync(path.join(pkg, 'wasm/simd/fourier_hand_flow_bg.wasm')) });
const read = (p) => fs.readFileSync(path.join(repo, p));

/** `make()` with the 4×8 kernel on or off; the switch is back on afterwards. */
function loadWith(on, make) {
  ModelBench.setMatmulKernel(on);
  try {
    return make();
  } finally {
    ModelBench.setMatmulKernel(true);
  }
}
after(() => ModelBench.setMatmulKernel(true));

test("tract's dispatch picks the 4×8 kernel for f32 products, tract's own for matrix-vector products and when off", () => {
  for (const [m, k, n] of [[64, 64, 3136], [24, 16, 12544], [672, 112, 49], [3, 5, 2]]) {
    assert.equal(ModelBench.matmulKernel(m, k, n), 'fhf_wasm_f32_4x8', `${m}×${k}×${n}`);
  }
  assert.notEqual(ModelBench.matmulKernel(64, 64, 1), 'fhf_wasm_f32_4x8', 'n = 1 stays with a GEMV kernel');
  loadWith(false, () => assert.equal(ModelBench.matmulKernel(64, 64, 3136), 'wasm_f32_8x8'));
  assert.equal(ModelBench.matmulKernel(64, 64, 3136), 'fhf_wasm_f32_4x8', 'on again');
});

for (const variant of ['lite', 'full']) {
  test(`Ψ (${variant}) finds the same hand, to the bit, with either kernel`, () => {
    const { width, height, rgba } = decodeRgba(path.join(repo, 'tests/data/photos/halfcurl.jpg'));
    const palm = read(`models/psi/palm_detection_${variant}.onnx`);
    const landmark = read(`models/psi/hand_landmark_${variant}.onnx`);
    const results = [false, true].map((on) => {
      const tracker = loadWith(on, () => new HandTracker(palm, landmark, true, false, 2));
      try {
        return JSON.parse(tracker.processRgba(width, height, rgba));
      } finally {
        tracker.free();
      }
    });
    assert.equal(results[1].hands.length, 1, 'the photo has one hand');
    assert.deepEqual(results[1].hands, results[0].hands);
  });
}

test('the joint and shape flow networks give the same flow, to the bit, with either kernel', () => {
  const clip = fs.readFileSync(path.join(repo, 'www/sample/joints.json'), 'utf8');
  const flows = [false, true].map((on) => {
    const [jf, sf] = loadWith(on, () => [new JointFlow(read('models/joint_flow/joint_flow.onnx')), new ShapeFlow(read('models/shape_flow/shape_flow.onnx'))]);
    try {
      const full = HandFlow.fitFull(clip, jf, sf);
      const json = full.toJson();
      full.free();
      return json;
    } finally {
      jf.free();
      sf.free();
    }
  });
  assert.ok(flows[1].includes('"vertices"'), 'the full fit has shape flow windows');
  assert.equal(flows[1], flows[0]);
});
