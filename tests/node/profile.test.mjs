// ModelBench.profile (issue #14: where Ψ's time goes in tract-wasm; bench/profile_psi.mjs and
// bench/profile.sh use it): every node of the optimised plan that ran, in plan order, with shapes
// and a mean time per run, the same nodes on every call, and bad iteration counts refused with an
// Error. Needs www/pkg (scripts/build-wasm.sh) and models/psi.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const { initSync, ModelBench } = await import(path.join(repo, 'www/pkg/wasm/simd/fourier_hand_flow.js'));
initSync({ module: fs.readFileSync(path.join(repo, 'www/pkg/wasm/simd/fourier_hand_flow_bg.wasm')) });

test('the landmark model profile lists its plan node by node', () => {
  const m = new ModelBench(fs.readFileSync(path.join(repo, 'models/psi/hand_landmark_lite.onnx')), 224, 4);
  try {
    const nodes = JSON.parse(m.profile(2));
    assert.ok(nodes.length > 50, `${nodes.length} nodes`);
    for (let i = 1; i < nodes.length; i++) assert.ok(nodes[i].id > nodes[i - 1].id, 'plan order');
    for (const n of nodes) {
      assert.equal(typeof n.op, 'string');
      assert.ok(Number.isFinite(n.ms) && n.ms >= 0, `${n.op}: ${n.ms}`);
    }
    const total = nodes.reduce((s, n) => s + n.ms, 0);
    assert.ok(total > 0.5, `a landmark run takes more than 0.5 ms (profiled ${total} ms)`);
    // the model's work is convolutions: depthwise ones (channels-last in wasm, tract's choice where
    // it has a SIMD depthwise routine) and 1×1 ones as matrix products
    const dw = nodes.filter((n) => n.op === 'DepthWiseConv');
    assert.equal(dw.length, 16);
    // [.., H, W, C] with square images: H = W in front of the channels
    assert.ok(dw.every((n) => n.input_shape.length >= 3 && n.input_shape.at(-3) === n.input_shape.at(-2)), JSON.stringify(dw.map((n) => n.input_shape)));
    assert.ok(nodes.some((n) => n.op === 'OptMatMul'));
    const again = JSON.parse(m.profile(1));
    assert.deepEqual(again.map((n) => n.id), nodes.map((n) => n.id), 'the same nodes on every call');
    for (const bad of [0, 10_001]) assert.throws(() => m.profile(bad), (e) => e instanceof Error && /1\.\.=10000 iterations/.test(e.message));
    assert.ok(Number.isFinite(m.run()), 'the model still runs after a refused call');
  } finally {
    m.free();
  }
});
