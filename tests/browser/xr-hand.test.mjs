// fillJointPoses drives WebXR hand content as it is: three.js's own XRHandMeshModel (the WebXR generic
// hand, models/template/generic-hand/, 25 joint bones) is given a "controller" whose joints are the
// package's 25 poses, as a WebXR session's XRHand would be, in headless Chromium; its skinned mesh
// (three.js's CPU skinning of the glb's own weights) lands on the package's mesh for the same hand at
// the same t (flow.positions: the template from the same glb, skinned by the flow's 20 bones).
// (A 180° twist of every joint about its bone, i.e. +Y flipped, gives mean 4.1–4.7 mm and p95 11–12 mm here: the
// bounds below fail it.) Needs pkg/ (scripts/build-package.sh), www/sample/joints.json, node_modules/three, Chromium.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { watchPage, servedSuite } from './fixtures.mjs';

const served = servedSuite({ needs: ['pkg/index.js'] });

test("XRHandMeshModel driven by fillJointPoses lands on the package's mesh (both hands)", { timeout: 180_000 }, async () => {
  const page = await served.browser.newPage();
  const problems = [];
  watchPage(page, problems);
  await page.goto(`${served.base}/tests/browser/pages/xr-hand.html`);
  const rows = await page.evaluate(async () => {
    const THREE = await import('three');
    const { XRHandMeshModel } = await import('three/addons/webxr/XRHandMeshModel.js');
    const { init, fit, XR_JOINT_NAMES } = await import('fourier-hand-flow');
    await init();
    const flow = await fit(await (await fetch('/www/sample/joints.json')).json());
    const poses = new Float32Array(400);
    const radii = new Float32Array(25);
    const m = new THREE.Matrix4();
    const v = new THREE.Vector3();
    const out = [];
    for (const { track, handedness } of flow.tracks) {
      // a WebXR session's hand as three.js's WebXRController gives it: joints by name, each an Object3D
      // posed by its XRJointPose (here: the package's), visible while tracked
      const controller = { joints: Object.fromEntries(XR_JOINT_NAMES.map((n) => [n, Object.assign(new THREE.Group(), { visible: false })])) };
      const handModel = new THREE.Group();
      const model = await new Promise((resolve) => {
        const made = new XRHandMeshModel(handModel, controller, '/models/template/generic-hand/', handedness, null, () => resolve(made));
      });
      const mesh = handModel.getObjectByProperty('type', 'SkinnedMesh');
      for (const f of [0.2, 0.5, 0.8]) {
        const t = flow.startTime + f * (flow.endTime - flow.startTime);
        if (!flow.fillJointPoses(t, track, poses, radii)) continue;
        XR_JOINT_NAMES.forEach((name, j) => {
          const joint = controller.joints[name];
          m.fromArray(poses, 16 * j).decompose(joint.position, joint.quaternion, joint.scale);
          joint.visible = true;
        });
        model.updateMesh();
        handModel.updateMatrixWorld(true);
        mesh.skeleton.update();
        const ours = flow.positions(t, track);
        const n = mesh.geometry.attributes.position.count;
        const xr = new Float32Array(3 * n);
        for (let i = 0; i < n; i++) {
          mesh.getVertexPosition(i, v).applyMatrix4(mesh.matrixWorld);
          xr[3 * i] = v.x;
          xr[3 * i + 1] = v.y;
          xr[3 * i + 2] = v.z;
        }
        // each XR vertex to the nearest vertex of our mesh (the two meshes need not share vertex order)
        const nn = [];
        for (let i = 0; i < n; i++) {
          let best = Infinity;
          for (let k = 0; k < ours.length; k += 3) {
            const d = (xr[3 * i] - ours[k]) ** 2 + (xr[3 * i + 1] - ours[k + 1]) ** 2 + (xr[3 * i + 2] - ours[k + 2]) ** 2;
            if (d < best) best = d;
          }
          nn.push(Math.sqrt(best));
        }
        nn.sort((a, b) => a - b);
        // the size of the hand, for scale: our mesh's bounding-box diagonal
        const lo = [Infinity, Infinity, Infinity];
        const hi = [-Infinity, -Infinity, -Infinity];
        for (let k = 0; k < ours.length; k += 3) for (let d = 0; d < 3; d++) { lo[d] = Math.min(lo[d], ours[k + d]); hi[d] = Math.max(hi[d], ours[k + d]); }
        out.push({
          track, handedness, t, xrVertices: n, ourVertices: ours.length / 3,
          mean: nn.reduce((a, b) => a + b, 0) / n, p95: nn[Math.floor(0.95 * n)], max: nn[n - 1],
          size: Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]),
          wristRadius: radii[0], tipRadius: radii[9],
        });
      }
    }
    return out;
  });
  for (const r of rows) console.log(`# XRHandMeshModel ${r.handedness} at t=${r.t.toFixed(2)}: ${r.xrVertices} vertices, to our mesh mean ${(1000 * r.mean).toFixed(1)} mm, p95 ${(1000 * r.p95).toFixed(1)} mm, max ${(1000 * r.max).toFixed(1)} mm (hand ${(1000 * r.size).toFixed(0)} mm)`);
  assert.ok(rows.length >= 4 && new Set(rows.map((r) => r.handedness)).size === 2, `both hands at several t (${rows.length} rows)`);
  for (const r of rows) {
    assert.ok(r.mean < 0.0035, `${r.handedness} t=${r.t}: mean ${r.mean} m from our mesh`);
    assert.ok(r.p95 < 0.007, `${r.handedness} t=${r.t}: p95 ${r.p95} m`);
  }
  assert.deepEqual(problems, []);
  await page.close();
});
