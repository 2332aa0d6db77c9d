// models/MANIFEST.json describes the files in models/ as they are: every entry's file exists and
// has the recorded sha256 (and size, where one is recorded), and every ONNX model under models/
// that the package ships has an entry. A model retrained or reconverted without its entry
// regenerated (models/learned_manifest.py, models/psi/manifest.py) fails here.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import crypto from 'node:crypto';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const models = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../../models');
const manifest = JSON.parse(fs.readFileSync(path.join(models, 'MANIFEST.json'), 'utf8'));

test('every MANIFEST entry matches its file (sha256, size)', () => {
  assert.ok(Array.isArray(manifest.assets) && manifest.assets.length > 0, 'MANIFEST.json has assets');
  for (const a of manifest.assets) {
    const file = path.join(models, a.file);
    assert.ok(fs.existsSync(file), `${a.file}: listed in MANIFEST.json but not in models/`);
    const bytes = fs.readFileSync(file);
    assert.equal(crypto.createHash('sha256').update(bytes).digest('hex'), a.sha256, `${a.file}: sha256 differs from MANIFEST.json`);
    if (a.bytes !== undefined) assert.equal(bytes.length, a.bytes, `${a.file}: size differs from MANIFEST.json`);
  }
});

test('the shipped ONNX models all have a MANIFEST entry', () => {
  const listed = new Set(manifest.assets.map((a) => a.file));
  const shipped = ['psi/palm_detection_full.onnx', 'psi/palm_detection_lite.onnx', 'psi/hand_landmark_full.onnx', 'psi/hand_landmark_lite.onnx', 'joint_flow/joint_flow.onnx', 'shape_flow/shape_flow.onnx'];
  for (const f of shipped) assert.ok(listed.has(f), `${f} has no entry in MANIFEST.json`);
});
