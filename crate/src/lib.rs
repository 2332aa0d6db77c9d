//! # FourierHandFlow
//!
//! A 4D hand representation whose joint and vertex trajectories are Fourier series
//! (Lee et al., *FourierHandFlow*). Per-frame 3D joints from an estimator become a [`HandFlow`]:
//! per hand, overlapping windows of Fourier coefficients that can be sampled at any time t,
//! posed into bone transforms ([`skeleton`]) and skinned onto a canonical hand ([`template`],
//! [`skinning`]).
//!
//! ```
//! use fourier_hand_flow::{HandFlow, FitOptions, HandTemplate, Handedness};
//! use fourier_hand_flow::synth::{synthesize, SynthOptions};
//!
//! let clip = synthesize(&SynthOptions { seconds: 2.0, ..SynthOptions::default() }).observed;
//! let flow = HandFlow::fit_lpf(&clip, &FitOptions::default()).unwrap();
//! let hand = &flow.sample(0.55)[0]; // between two frames: continuous
//! let template = HandTemplate::builtin(Handedness::Right);
//! let mut positions = vec![0.0; 3 * template.vertex_count()];
//! flow.mesh(&template, hand, &mut positions, None).unwrap();
//! ```
//!
//! Layers: the math (`fourier`, `skeleton`, `skinning`, `flow`) knows nothing of the web; the
//! learned networks' interfaces (`joint_flow`, `shape_flow`) are always there, their tract
//! networks with feature `tract` only; the WebGL2 renderer and the wasm-bindgen API live in `web`
//! (wasm32 only); the CLI is `src/bin/fhf/`.

pub mod association;
pub mod camera;
#[cfg(all(feature = "tract", not(target_arch = "wasm32")))]
pub mod dataset;
pub mod error;
pub mod flow;
pub mod flow_binary;
pub mod flow_json;
pub mod fourier;
#[cfg(not(target_arch = "wasm32"))]
pub mod gltf_export;
pub mod joint_flow;
pub mod joints_json;
#[cfg(feature = "tract")]
pub mod psi;
pub mod shape_flow;
pub mod shape_transfer;
pub mod skeleton;
pub mod skinning;
pub mod synth;
pub mod template;
#[cfg(not(target_arch = "wasm32"))]
pub mod template_convert;
#[doc(hidden)]
pub mod testing;
pub mod texture;
#[cfg(all(target_arch = "wasm32", target_feature = "simd128", feature = "tract"))]
pub mod wasm_matmul;
#[cfg(target_arch = "wasm32")]
pub mod web;
pub mod window_choice;
pub mod xr_joints;

pub use error::{Error, Result};
pub use flow::{FitOptions, HandFlow, Method};
pub use joints_json::JointSequence;
pub use template::{HandTemplate, Handedness};
