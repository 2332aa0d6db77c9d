// Types of fourier-hand-flow/three (three.js is an optional peer dependency: only this entry needs it).
import type { Group, Material, PerspectiveCamera, SkinnedMesh, Texture } from 'three';
import type { HandFlow, HandStream, Handedness } from './index.js';

/** Default hand colours per side (sRGB hex). */
export const HAND_COLOURS: Readonly<Record<Handedness, number>>;

export interface HandObjectOptions {
  /** A texture on the template's UVs for both hands (null: the colours). */
  texture?: Texture | null;
  /** Your own materials, used as given (not disposed by dispose()); default: MeshStandardMaterial per side. */
  materials?: Record<Handedness, Material>;
  /** Colours of the default materials. */
  colours?: Record<Handedness, number>;
}

/**
 * Both hands of a HandFlow (or a HandStream's current flow) as a three.js Object3D, in three.js's
 * y-up frame: a skinned hand per track, posed from the flow's bone matrices, the shape flow added to
 * the rest pose where the flow has it. With the camera at the origin looking down −z
 * ({@link trackerCamera}) the scene shows what the tracking camera saw.
 * @example
 * const hands = new HandObject();
 * scene.add(hands);
 * renderer.setAnimationLoop(() => { hands.update(stream, performance.now() / 1000); renderer.render(scene, camera); });
 */
export class HandObject extends Group {
  constructor(options?: HandObjectOptions);
  /** The absolute time the hands were last posed at (null before update, or when nothing was posed). */
  time: number | null;
  /** The skinned meshes, one per track of the last flow (visible where the hand is present). */
  readonly meshes: SkinnedMesh[];
  /**
   * A texture on the template's UVs for both hands (null: the colours); applies to the package's own materials.
   * @throws TypeError when it is not a THREE.Texture or null
   */
  setTexture(texture: Texture | null): void;
  /**
   * Poses the hands at absolute time t (s, the frames' clock); a HandStream is sampled at
   * `stream.evalTime(t)` (t is then "now": the stream's lead applies); null hides every hand.
   * @param flowOrStream - what to draw
   * @param t - absolute time in seconds
   * @returns how many hands are shown
   * @throws TypeError on a non-finite t or something that is not a HandFlow, a HandStream or null
   */
  update(flowOrStream: HandFlow | HandStream | null, t: number): number;
  /** Frees the geometries (and the package's own materials) and leaves the parent. */
  dispose(): void;
  [Symbol.dispose](): void;
}

export interface TrackerCameraOptions {
  /** The tracked frames' width and height in pixels. */
  width: number;
  height: number;
  /** Horizontal field of view in degrees (60, the tracker's default), centred principal point. */
  hfov?: number;
  /** Pinhole intrinsics in pixels instead of hfov. */
  intrinsics?: { fx: number; fy: number; cx: number; cy: number };
  near?: number;
  far?: number;
}

/**
 * A PerspectiveCamera at the origin looking down −z with the tracker's pinhole (its
 * updateProjectionMatrix keeps it), for drawing a {@link HandObject} over the tracked video.
 * @returns the camera; `userData.intrinsics` holds {fx, fy, cx, cy, width, height}
 * @throws RangeError on a non-positive size, an hfov outside (1, 179) or bad intrinsics
 * @example const camera = trackerCamera({ width: video.videoWidth, height: video.videoHeight });
 */
export function trackerCamera(options: TrackerCameraOptions): PerspectiveCamera;
