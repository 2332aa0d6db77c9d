//! WebXR joint poses for JS without allocation: `HandFlow.fillJointPoses(t, track)` writes the 25
//! poses and radii ([`crate::xr_joints`]) into one scratch buffer in wasm memory, which the
//! package copies into the caller's `Float32Array`s through a cached view (`xrScratchPtr`,
//! `wasmMemory`).
//!
//! The call returns a plain `u32` status rather than a `Result`: wasm-bindgen returns a `Result`
//! as a multi-value that its glue receives as a fresh JS array, an allocation per call. The
//! scratch buffer is one per module instance, not one per flow: wasm is single-threaded and the
//! package copies it out before it returns, so flows never see each other's values, and the
//! buffer's address never changes (only a grown memory's `ArrayBuffer` does).

use super::JsHandFlow;
use crate::xr_joints::{XR_JOINT_COUNT, XR_POSE_FLOATS};
use std::cell::RefCell;
use wasm_bindgen::prelude::*;

/// Floats of the scratch buffer: 400 pose floats, then 25 radii.
const SCRATCH_FLOATS: usize = XR_POSE_FLOATS + XR_JOINT_COUNT;

thread_local! {
    static SCRATCH: RefCell<[f32; SCRATCH_FLOATS]> = const { RefCell::new([0.0; SCRATCH_FLOATS]) };
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

/// `fillJointPoses` status: the hand is absent at t (nothing written).
const ABSENT: u32 = 0;
/// `fillJointPoses` status: the poses and radii are in the scratch buffer.
const WRITTEN: u32 = 1;
/// `fillJointPoses` status: the hand's joints admit no frames (`jointPosesError` says why).
const FAILED: u32 = 2;

/// Byte address in wasm memory of the scratch buffer `fillJointPoses` writes: 400 floats of
/// poses (25 column-major 4×4 matrices, WebXR joint order) then 25 radii (metres). Constant for
/// the module instance.
#[wasm_bindgen(js_name = xrScratchPtr)]
#[must_use]
pub fn xr_scratch_ptr() -> usize {
    SCRATCH.with(|s| s.as_ptr() as usize)
}

/// The module's `WebAssembly.Memory` (its `buffer` is replaced when the memory grows).
#[wasm_bindgen(js_name = wasmMemory)]
#[must_use]
pub fn wasm_memory() -> JsValue {
    wasm_bindgen::memory()
}

#[wasm_bindgen(js_class = HandFlow)]
impl JsHandFlow {
    /// Writes the WebXR Hand Input poses of a track at t into the scratch buffer (`xrScratchPtr`):
    /// 25 column-major 4×4 matrices in WebXR joint order (position = the joint, -Z along its bone
    /// towards the fingertip, +Y out of the back of the hand; camera frame, metres), then the 25
    /// radii. Returns 1 when written, 0 when the hand is absent at t (as `jointPositions` is
    /// empty), 2 when its joints are degenerate (`jointPosesError` has the message).
    #[wasm_bindgen(js_name = fillJointPoses)]
    pub fn fill_joint_poses(&self, t: f64, track: usize) -> u32 {
        let Some(hand) = self.inner.sample_track(track, t) else { return ABSENT };
        let result = SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            let (poses, radii) = s.split_at_mut(XR_POSE_FLOATS);
            self.inner.xr_joint_poses(&hand, poses, Some(radii))
        });
        match result {
            Ok(()) => WRITTEN,
            Err(e) => {
                LAST_ERROR.with(|m| *m.borrow_mut() = e.to_string());
                FAILED
            }
        }
    }

    /// Why the last `fillJointPoses` returned 2.
    #[wasm_bindgen(js_name = jointPosesError)]
    #[must_use]
    pub fn joint_poses_error(&self) -> String {
        LAST_ERROR.with(|m| m.borrow().clone())
    }
}
