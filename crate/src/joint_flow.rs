//! The learned joint flow network in tract: refines a window's LPF coefficients from its 17
//! samples (graph convolution over the skeleton, temporal convolution, MLP), as the paper's
//! joint flow network does. Trained by `models/joint_flow/train.py`; ONNX inputs `joints`
//! [1, 17, 21, 3], `weights` [1, 17], `init` [1, 21, 39]; output `coeffs` [1, 21, 39].
//! This, `shape_flow` and `psi::models` are the only modules that use tract.
//!
//! By default the network refines the hand's articulation only: its change to the 21 joints'
//! centroid trajectory is taken back out, so the global translation (depth included) is the
//! translation-equivariant WLS fit's ([`Translation::Fit`]). Measured on the out-of-distribution
//! suite and the real-pixel clips (README, "Learned joint flow"), the network's own translation
//! carries a depth prior from its training depths that moves hands it was not trained on;
//! [`Translation::Network`] keeps it (for the comparison rows of `fhf eval --ood`). Keeping only the
//! fit's mean position and the network's centroid motion was measured too and lost (real pixels
//! 9.88 px against 7.88 px for the fit's whole centroid trajectory, 10.31 px for the network's).

use crate::error::{Error, Result};
use crate::flow::WindowRefiner;
use crate::fourier::FourierFlow;
use crate::skeleton::NUM_JOINTS;
use std::io::Cursor;
use std::sync::Arc;
use tract_onnx::prelude::*;

/// Whose global translation a refined window keeps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Translation {
    /// The WLS fit's: the network's change to the joints' centroid (every coefficient, so the
    /// centroid's whole trajectory) is removed; root-relative poses are the network's.
    #[default]
    Fit,
    /// The network's own output, as trained.
    Network,
}

/// The joint flow network.
pub struct JointFlowNet {
    plan: Arc<TypedRunnableModel>,
    window: usize,
    per_point: usize,
    translation: Translation,
}

impl std::fmt::Debug for JointFlowNet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "JointFlowNet(T = {}, {} coefficients per joint, translation {:?})", self.window, self.per_point, self.translation)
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
        Ok(JointFlowNet { plan, window, per_point, translation: Translation::default() })
    }

    /// The same network, keeping `translation`'s global translation.
    #[must_use]
    pub fn with_translation(mut self, translation: Translation) -> Self {
        self.translation = translation;
        self
    }
}

/// Removes from `out` its change to the points' centroid against `init`, per coefficient (both
/// point-major, `per_point` coefficients a point): the centroid trajectory becomes `init`'s.
fn keep_centroid(out: &mut [f32], init: &[f32], per_point: usize) {
    let points = out.len() / per_point;
    let shift: Vec<f32> = (0..per_point).map(|k| (0..points).map(|p| out[p * per_point + k] - init[p * per_point + k]).sum::<f32>() / points as f32).collect();
    for (i, v) in out.iter_mut().enumerate() {
        *v -= shift[i % per_point];
    }
}

impl WindowRefiner for JointFlowNet {
    fn refine(&self, samples: &[f32], weights: &[f32], init: &FourierFlow) -> Result<FourierFlow> {
        if samples.len() != self.window * NUM_JOINTS * 3 || weights.len() != self.window || init.coeffs().len() != NUM_JOINTS * self.per_point {
            return Err(Error::Argument("joint flow network inputs of the wrong size".into()));
        }
        let err = |e: TractError| Error::Fit(format!("joint flow network failed: {e:#}"));
        let j = Tensor::from_shape(&[1, self.window, NUM_JOINTS, 3], samples).map_err(err)?;
        let w = Tensor::from_shape(&[1, self.window], weights).map_err(err)?;
        let c = Tensor::from_shape(&[1, NUM_JOINTS, self.per_point], init.coeffs()).map_err(err)?;
        let out = self.plan.run(tvec!(j.into_tvalue(), w.into_tvalue(), c.into_tvalue())).map_err(err)?;
        let mut coeffs: Vec<f32> = out[0].to_plain_array_view::<f32>().map_err(err)?.iter().copied().collect();
        if coeffs.len() != init.coeffs().len() {
            return Err(Error::Fit(format!("joint flow network: {} output coefficients, {} expected", coeffs.len(), init.coeffs().len())));
        }
        match self.translation {
            Translation::Fit => keep_centroid(&mut coeffs, init.coeffs(), self.per_point),
            Translation::Network => {}
        }
        FourierFlow::from_coeffs(init.basis(), coeffs)
    }
}

#[cfg(test)]
mod tests {
    use super::keep_centroid;

    #[test]
    fn keep_centroid_restores_the_init_centroid_and_keeps_relative_coefficients() {
        let per_point = 5;
        let points = 4;
        let init: Vec<f32> = (0..points * per_point).map(|i| (i as f32 * 0.37).sin()).collect();
        let mut out: Vec<f32> = init.iter().enumerate().map(|(i, v)| v + 0.1 * (i as f32 * 1.3).cos() + 0.25).collect();
        let before = out.clone();
        keep_centroid(&mut out, &init, per_point);
        for k in 0..per_point {
            let c = |v: &[f32]| (0..points).map(|p| v[p * per_point + k]).sum::<f32>() / points as f32;
            assert!((c(&out) - c(&init)).abs() < 1e-6, "centroid coefficient {k}");
            for p in 1..points {
                let rel = |v: &[f32]| v[p * per_point + k] - v[k];
                assert!((rel(&out) - rel(&before)).abs() < 1e-6, "point {p} relative to point 0, coefficient {k}");
            }
        }
    }
}
