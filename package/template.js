// fourier-hand-flow: the canonical hand mesh (rest pose, uvs, triangles, skin) from the core.
import { BONE_COUNT, ready, wasm } from './core.js';

const templates = new Map();

/**
 * The canonical hand mesh for a side: positions and normals (rest pose, metres, camera frame),
 * uvs, triangle indices, and the skin (4 bone indices and weights per vertex) that
 * `HandFlow.boneMatrices` drives. Cached; do not modify the arrays.
 */
export function template(side = 'right') {
  ready('template');
  if (side !== 'left' && side !== 'right') throw new TypeError(`template: side must be "left" or "right", got ${JSON.stringify(side)}`);
  if (!templates.has(side)) {
    templates.set(side, Object.freeze({
      side,
      vertexCount: wasm.templateVertexCount(),
      boneCount: BONE_COUNT,
      positions: wasm.templatePositions(side),
      normals: wasm.templateNormals(side),
      uvs: wasm.templateUvs(),
      indices: wasm.templateTriangles(side),
      skinIndices: Uint16Array.from(wasm.templateSkinIndices()),
      skinWeights: wasm.templateSkinWeights(),
    }));
  }
  return templates.get(side);
}
