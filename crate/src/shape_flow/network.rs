//! The learned shape flow network in tract (feature `tract`), behind [`WindowShaper`]: per
//! template vertex, a Fourier displacement flow added to the pose flow (identity and
//! pose-dependent deformation that LBS of the template cannot express), as the paper's shape flow
//! network. Trained by `models/shape_flow/train.py` with the joint flow network frozen. ONNX
//! inputs `query` [V, 23] (canonical position, dense skinning weights), `posed` and `normals`
//! [1, 17, V, 3] (pose flow at the window's samples), `joints` [1, 17, 21, 3] (joint flow at the
//! samples) and `side` `[1]` (1 = left); output `coeffs` [1, V, 39] (displacement, metres). All in
//! the right-hand frame ([`ShapeInputs`]). Batched over all vertices of a window in one run; V is
//! fixed when the network is loaded (any template works).

use super::{ShapeInputs, WindowShaper, QUERY_FEATURES};
use crate::error::{Error, Result};
use crate::fourier::{Basis, FourierFlow};
use crate::skeleton::NUM_JOINTS;
use crate::template::{HandTemplate, Handedness};
use std::io::Cursor;
use std::sync::Arc;
use tract_onnx::prelude::*;

/// The shape flow network, planned for one template's vertices.
pub struct ShapeFlowNet {
    plan: Arc<TypedRunnableModel>,
    query: Tensor,
    window: usize,
    vertices: usize,
    basis: Basis,
}

impl std::fmt::Debug for ShapeFlowNet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ShapeFlowNet(T = {}, V = {}, N = {})", self.window, self.vertices, self.basis.harmonics())
    }
}

impl ShapeFlowNet {
    /// Loads the network from ONNX bytes for the built-in template, windows of `window` samples
    /// and `harmonics` N.
    pub fn from_bytes(bytes: &[u8], window: usize, harmonics: usize) -> Result<Self> {
        Self::for_template(bytes, HandTemplate::builtin_ref(Handedness::Right), window, harmonics)
    }

    /// Loads the network for the vertices of `template` (of either side).
    pub fn for_template(bytes: &[u8], template: &HandTemplate, window: usize, harmonics: usize) -> Result<Self> {
        let err = |e: TractError| Error::Argument(format!("cannot load the shape flow network: {e:#}"));
        let v = template.vertex_count();
        let basis = Basis::new(harmonics);
        let model = tract_onnx::onnx().model_for_read(&mut Cursor::new(bytes)).map_err(err)?;
        // tract indexes inputs unchecked when a fact is set: another model would panic
        if model.inputs.len() != 5 || model.outputs.len() != 1 {
            return Err(Error::Argument(format!(
                "cannot load the shape flow network: {} inputs and {} outputs, 5 and 1 expected (is it another model?)",
                model.inputs.len(),
                model.outputs.len()
            )));
        }
        let model = model
            .with_input_fact(0, f32::fact([v, QUERY_FEATURES]).into())
            .map_err(err)?
            .with_input_fact(1, f32::fact([1, window, v, 3]).into())
            .map_err(err)?
            .with_input_fact(2, f32::fact([1, window, v, 3]).into())
            .map_err(err)?
            .with_input_fact(3, f32::fact([1, window, NUM_JOINTS, 3]).into())
            .map_err(err)?
            .with_input_fact(4, f32::fact([1]).into())
            .map_err(err)?;
        let plan = model.into_optimized().map_err(err)?.into_runnable().map_err(err)?;
        let query = Tensor::from_shape(&[v, QUERY_FEATURES], &ShapeInputs::query_descriptors(template)).map_err(err)?;
        Ok(ShapeFlowNet { plan, query, window, vertices: v, basis })
    }

    /// The plan's inputs for a window (the template's queries, `posed`, `normals`, `joints`, `side`):
    /// what [`WindowShaper::shape`] runs and [`Self::profile`] times.
    fn tensors(&self, inputs: &ShapeInputs) -> TractResult<TVec<TValue>> {
        let (t, v) = (self.window, self.vertices);
        Ok(tvec!(
            self.query.clone().into_tvalue(),
            Tensor::from_shape(&[1, t, v, 3], &inputs.posed)?.into_tvalue(),
            Tensor::from_shape(&[1, t, v, 3], &inputs.normals)?.into_tvalue(),
            Tensor::from_shape(&[1, t, NUM_JOINTS, 3], &inputs.joints)?.into_tvalue(),
            Tensor::from_shape(&[1], &[if inputs.left { 1.0f32 } else { 0.0 }])?.into_tvalue()
        ))
    }

    /// Times every node of the optimised plan over `iterations` runs (after a warm-up) on `inputs`,
    /// as [`crate::psi::models::OnnxModel::profile`] does for Ψ (issue #14:
    /// `FHF_PROFILE_FLOW=1 cargo bench --bench flow`).
    pub fn profile(&self, inputs: &ShapeInputs, iterations: usize, now: impl FnMut() -> f64) -> Result<Vec<crate::psi::models::NodeTime>> {
        crate::psi::models::profile_plan(&self.plan, || self.tensors(inputs), iterations, now)
            .map_err(|e| Error::Fit(format!("shape flow network failed: {e:#}")))
    }
}

impl WindowShaper for ShapeFlowNet {
    fn shape(&self, inputs: &ShapeInputs) -> Result<FourierFlow> {
        let (t, v) = (self.window, self.vertices);
        if inputs.window != t
            || inputs.vertices != v
            || inputs.posed.len() != t * v * 3
            || inputs.normals.len() != t * v * 3
            || inputs.joints.len() != t * NUM_JOINTS * 3
        {
            return Err(Error::Argument(format!("shape flow network inputs of the wrong size (planned for T = {t}, V = {v})")));
        }
        let err = |e: TractError| Error::Fit(format!("shape flow network failed: {e:#}"));
        let out = self.plan.run(self.tensors(inputs).map_err(err)?).map_err(err)?;
        let coeffs: Vec<f32> = out[0].to_plain_array_view::<f32>().map_err(err)?.iter().copied().collect();
        if coeffs.len() != v * self.basis.per_point() {
            return Err(Error::Fit(format!("shape flow network returned {} numbers, expected {}", coeffs.len(), v * self.basis.per_point())));
        }
        FourierFlow::from_coeffs(self.basis, coeffs)
    }
}
