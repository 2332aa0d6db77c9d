//! Ψ, the per-frame hand estimator: MediaPipe's palm detection and 21-landmark models
//! (Apache-2.0, converted to ONNX by `models/psi/convert.sh`) running in tract, natively and in
//! wasm, from bytes.
//!
//! * [`palm`]: anchors, decoding, weighted NMS (pure math);
//! * [`roi`]: rotated ROIs, crops (imageproc bilinear warp) and projection back to the image;
//! * [`camera`]: metric joints in the camera frame from world + image landmarks (`crate::camera`,
//!   re-exported: it needs no tract);
//! * [`models`]: the tract plans, and [`layout`]: the ops that let tract move the palm models'
//!   channel axis (the only modules that use tract);
//! * [`tracker`]: the per-frame pipeline with tracking.

pub use crate::camera;
pub mod layout;
pub mod models;
pub mod palm;
pub mod roi;
pub mod tracker;

pub use tracker::{HandLandmarks, HandTracker, ModelVariant, TrackerOptions};

use thiserror::Error;

/// Errors of the estimator layer.
#[derive(Debug, Error)]
pub enum PsiError {
    /// Model bytes that tract cannot load (corrupt, truncated, other shapes).
    #[error("cannot load the {name} model: {reason}")]
    Model {
        /// Which model.
        name: &'static str,
        /// tract's explanation.
        reason: String,
    },
    /// A model failed while running.
    #[error("the {name} model failed: {reason}")]
    Inference {
        /// Which model.
        name: &'static str,
        /// tract's explanation.
        reason: String,
    },
    /// A frame or buffer of the wrong size or kind.
    #[error("invalid frame: {0}")]
    Input(String),
    /// An image file that cannot be decoded.
    #[error("cannot decode image: {0}")]
    Image(String),
}
