//! The learned joint flow network in tract (feature `tract`): refines a window's LPF coefficients
//! from its 17 samples (graph convolution over the skeleton, temporal convolution, MLP), as the
//! paper's joint flow network does, behind [`WindowRefiner`]. Trained by
//! `models/joint_flow/train.py`; ONNX inputs `joints` [1, 17, 21, 3], `weights` [1, 17], `init`
//! [1, 21, 39]; output `coeffs` [1, 21, 39], whose global translation is then the
//! fit's ([`keep_fit_translation`]). This, `shape_flow::network` and `psi::models` are the only modules that
//! use tract.

use super::{keep_fit_translation, WindowRefiner};
use crate::error::{Error, Result};
use crate::fourier::FourierFlow;
use crate::skeleton::NUM_JOINTS;
use std::io::Cursor;
use std::sync::Arc;
use tract_onnx::prelude::*;

/// The joint flow network.
pub struct JointFlowNet {
    plan: Arc<TypedRunnableModel>,
    window: usize,
    per_point: usize,
}

impl std::fmt::Debug for JointFlowNet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "JointFlowNet(T = {}, {} coefficients per joint)", self.window, self.per_point)
    }
}

impl JointFlowNet {
    /// Loads the network from ONNX bytes for windows of `window` samples and `harmonics` N.
    pub fn from_bytes(bytes: &[u8], window: usize, harmonics: usize) -> Result<Self> {
        let err = |e: TractError| Error::Argument(format!("cannot load the joint flow network: {e:#}"));
        let per_point = 3 * (2 * harmonics + 1);
        let model = tract_onnx::onnx().model_for_read(&mut Cursor::new(bytes)).map_err(err)?;
        // tract indexes inputs unchecked when a fact is set: another model would panic
        if model.inputs.len() != 3 || model.outputs.len() != 1 {
            return Err(Error::Argument(format!(
                "cannot load the joint flow network: {} inputs and {} outputs, 3 and 1 expected (is it another model?)",
                model.inputs.len(),
                model.outputs.len()
            )));
        }
        let model = model
            .with_input_fact(0, f32::fact([1, window, NUM_JOINTS, 3]).into())
            .map_err(err)?
            .with_input_fact(1, f32::fact([1, window]).into())
            .map_err(err)?
            .with_input_fact(2, f32::fact([1, NUM_JOINTS, per_point]).into())
            .map_err(err)?;
        let plan = model.into_optimized().map_err(err)?.into_runnable().map_err(err)?;
        Ok(JointFlowNet { plan, window, per_point })
    }

    /// The plan's inputs for a window (`joints`, `weights`, `init`): what [`WindowRefiner::refine`]
    /// runs and [`Self::profile`] times.
    fn inputs(&self, samples: &[f32], weights: &[f32], init: &FourierFlow) -> TractResult<TVec<TValue>> {
        Ok(tvec!(
            Tensor::from_shape(&[1, self.window, NUM_JOINTS, 3], samples)?.into_tvalue(),
            Tensor::from_shape(&[1, self.window], weights)?.into_tvalue(),
            Tensor::from_shape(&[1, NUM_JOINTS, self.per_point], init.coeffs())?.into_tvalue()
        ))
    }

    /// Times every node of the optimised plan over `iterations` runs (after a warm-up) on the
    /// window `samples` / `weights` / `init`, as [`crate::psi::models::OnnxModel::profile`] does for
    /// Ψ (issue #14: where a stream's learned refit goes; `FHF_PROFILE_FLOW=1 cargo bench --bench flow`).
    pub fn profile(
        &self,
        samples: &[f32],
        weights: &[f32],
        init: &FourierFlow,
        iterations: usize,
        now: impl FnMut() -> f64,
    ) -> Result<Vec<crate::psi::models::NodeTime>> {
        crate::psi::models::profile_plan(&self.plan, || self.inputs(samples, weights, init), iterations, now)
            .map_err(|e| Error::Fit(format!("joint flow network failed: {e:#}")))
    }
}

impl WindowRefiner for JointFlowNet {
    fn refine(&self, samples: &[f32], weights: &[f32], init: &FourierFlow) -> Result<FourierFlow> {
        if samples.len() != self.window * NUM_JOINTS * 3 || weights.len() != self.window || init.coeffs().len() != NUM_JOINTS * self.per_point {
            return Err(Error::Argument("joint flow network inputs of the wrong size".into()));
        }
        let err = |e: TractError| Error::Fit(format!("joint flow network failed: {e:#}"));
        let out = self.plan.run(self.inputs(samples, weights, init).map_err(err)?).map_err(err)?;
        let mut coeffs: Vec<f32> = out[0].to_plain_array_view::<f32>().map_err(err)?.iter().copied().collect();
        if coeffs.len() != init.coeffs().len() {
            return Err(Error::Fit(format!("joint flow network: {} output coefficients, {} expected", coeffs.len(), init.coeffs().len())));
        }
        keep_fit_translation(&mut coeffs, init);
        FourierFlow::from_coeffs(init.basis(), coeffs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // issue #14: the flow networks' profile covers the plan's work, as Ψ's does. A fake clock
    // advancing 0.5 ms a call makes every timed node 0.5 ms a run; the shipped joint-major file
    // is matrix products (no Conv, no im2col left: models/joint_flow/model.py's forward_joint_major).
    #[cfg(not(target_arch = "wasm32"))]
    #[test]
    fn the_profile_times_each_node_once_per_run_and_the_shipped_file_is_matrix_products() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/joint_flow/joint_flow.onnx");
        let net = JointFlowNet::from_bytes(&std::fs::read(root).unwrap(), 17, 6).unwrap();
        let init = FourierFlow::zeros(crate::fourier::Basis::new(6), NUM_JOINTS);
        let mut clock = 0.0;
        let nodes = net
            .profile(&vec![0.1; 17 * NUM_JOINTS * 3], &[1.0; 17], &init, 3, || {
                clock += 0.5;
                clock
            })
            .unwrap();
        assert!(nodes.iter().all(|n| (n.ms - 0.5).abs() < 1e-9), "each node: one 0.5 ms tick per run");
        assert!(nodes.iter().filter(|n| n.op == "OptMatMul").count() >= 12, "{:?}", nodes.iter().map(|n| &n.op).collect::<Vec<_>>());
        assert!(!nodes.iter().any(|n| n.op.contains("Im2col") || n.op.contains("Conv")), "{:?}", nodes.iter().map(|n| &n.op).collect::<Vec<_>>());
    }
}
