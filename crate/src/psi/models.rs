//! The ONNX models in tract: the only module that touches tract.
//!
//! Models are loaded from bytes (native, Node and browser share this path), optimised once and
//! kept as runnable plans. Inputs are NHWC float tensors; outputs are taken by position (tf2onnx
//! renames them).

use super::PsiError;
use std::io::Cursor;
use std::sync::Arc;
use tract_onnx::prelude::*;

type Plan = Arc<TypedRunnableModel>;

/// One optimised model.
pub struct OnnxModel {
    name: &'static str,
    plan: Plan,
    side: usize,
    outputs: usize,
}

impl std::fmt::Debug for OnnxModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "OnnxModel({}, {}×{}, {} outputs)", self.name, self.side, self.side, self.outputs)
    }
}

impl OnnxModel {
    /// Loads and optimises a model whose single input is `[1, side, side, 3]` f32 and that has
    /// `outputs` outputs. Corrupt or truncated bytes and other shapes are a [`PsiError::Model`].
    pub fn from_bytes(name: &'static str, bytes: &[u8], side: usize, outputs: usize) -> Result<Self, PsiError> {
        let err = |e: TractError| PsiError::Model { name, reason: format!("{e:#}") };
        let model = tract_onnx::onnx().model_for_read(&mut Cursor::new(bytes)).map_err(err)?;
        // tract indexes its inputs unchecked when a fact is set: a model without one would panic
        if model.inputs.len() != 1 {
            return Err(PsiError::Model { name, reason: format!("{} inputs, 1 expected", model.inputs.len()) });
        }
        let model = model.with_input_fact(0, f32::fact([1, side, side, 3]).into()).map_err(err)?;
        let plan = model.into_optimized().map_err(err)?.into_runnable().map_err(err)?;
        let got = plan.model().outputs.len();
        if got != outputs {
            return Err(PsiError::Model { name, reason: format!("{got} outputs, {outputs} expected") });
        }
        Ok(OnnxModel { name, plan, side, outputs })
    }

    /// Input side in pixels.
    #[must_use]
    pub fn side(&self) -> usize {
        self.side
    }

    /// Runs on an NHWC tensor of `side × side × 3` floats; returns each output flattened.
    pub fn run(&self, input: Vec<f32>) -> Result<Vec<Vec<f32>>, PsiError> {
        let want = self.side * self.side * 3;
        if input.len() != want {
            return Err(PsiError::Input(format!("{} input floats for {}, {want} expected", input.len(), self.name)));
        }
        let err = |e: TractError| PsiError::Inference { name: self.name, reason: format!("{e:#}") };
        let tensor = Tensor::from_shape(&[1, self.side, self.side, 3], &input).map_err(err)?;
        let out = self.plan.run(tvec!(tensor.into_tvalue())).map_err(err)?;
        out.iter().map(|t| Ok(t.to_plain_array_view::<f32>().map_err(err)?.iter().copied().collect())).collect()
    }
}

/// The number of inputs and outputs of an ONNX model, without planning it: lets a caller check the
/// model before setting input facts, which tract does by unchecked indexing (a panic, in wasm an
/// abort, for a model with fewer inputs). Unreadable bytes are a [`PsiError::Model`].
pub fn onnx_io_counts(name: &'static str, bytes: &[u8]) -> Result<(usize, usize), PsiError> {
    let model = tract_onnx::onnx()
        .model_for_read(&mut Cursor::new(bytes))
        .map_err(|e| PsiError::Model { name, reason: format!("{e:#}") })?;
    Ok((model.inputs.len(), model.outputs.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    // tests/node/errors.test.mjs found it: a valid ModelProto whose graph has no input made tract
    // index its inputs out of bounds (a panic; in wasm `RuntimeError: unreachable`)
    crate::core_test!(a_model_without_inputs_is_an_error, {
        let empty_graph = [0x08, 0x07, 0x3a, 0x00]; // ir_version 7, graph {}
        let e = OnnxModel::from_bytes("palm detection", &empty_graph, 192, 2).unwrap_err().to_string();
        assert!(e.contains("0 inputs, 1 expected"), "{e}");
        assert_eq!(onnx_io_counts("x", &empty_graph).unwrap(), (0, 0));
        assert!(matches!(onnx_io_counts("x", &[0xff; 16]), Err(PsiError::Model { .. })));
    });
}
