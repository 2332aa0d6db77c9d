//! The ONNX models in tract: the only module that touches tract.
//!
//! Models are loaded from bytes (native, Node and browser share this path), optimised once and
//! kept as runnable plans. Inputs are NHWC float tensors; outputs are taken by position (tf2onnx
//! renames them).
//!
//! A model file is the user's to choose, so its outputs are checked before anything indexes them:
//! [`OnnxModel::with_output_sizes`] refuses at load a model whose outputs are not f32 or do not
//! hold the expected number of values (from the optimised plan's output facts, or, where a shape
//! is only known at run time, from one run on a zero input), and [`OnnxModel::run`] checks the
//! sizes again on every run. A wrong model is a [`PsiError`], never a panic (in wasm a trap).
//!
//! [`OnnxModel::profile`] times every node of the optimised plan (issue #14: where Ψ's time goes
//! in tract, natively and in wasm; `bash bench/profile.sh` writes it to `bench/PROFILE.md`).

use super::PsiError;
use std::io::Cursor;
use std::sync::Arc;
use tract_onnx::prelude::*;
use tract_onnx::tract_core::internal::SimpleState;

pub(crate) type Plan = Arc<TypedRunnableModel>;

/// One optimised model.
pub struct OnnxModel {
    name: &'static str,
    plan: Plan,
    side: usize,
    outputs: usize,
    /// Values each output must hold (`None`: any, only the output count is checked).
    sizes: Option<Vec<usize>>,
}

impl std::fmt::Debug for OnnxModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "OnnxModel({}, {}×{}, {} outputs)", self.name, self.side, self.side, self.outputs)
    }
}

impl OnnxModel {
    /// Loads and optimises a model whose single input is `[1, side, side, 3]` f32 and that has
    /// `outputs` f32 outputs of any size. Corrupt or truncated bytes and other shapes are a
    /// [`PsiError::Model`]. Callers that index the outputs want [`OnnxModel::with_output_sizes`].
    pub fn from_bytes(name: &'static str, bytes: &[u8], side: usize, outputs: usize) -> Result<Self, PsiError> {
        Self::load(name, bytes, side, outputs, None, None)
    }

    /// [`OnnxModel::from_bytes`] for a model whose output `i` holds exactly `sizes[i]` f32 values
    /// (any shape of that volume): another model (a wrong file, two files swapped) is a
    /// [`PsiError::Model`] at load, and every [`OnnxModel::run`] checks the sizes again.
    pub fn with_output_sizes(name: &'static str, bytes: &[u8], side: usize, sizes: &[usize]) -> Result<Self, PsiError> {
        Self::load(name, bytes, side, sizes.len(), Some(sizes.to_vec()), None)
    }

    /// [`OnnxModel::from_bytes`] with the outputs chosen by ONNX tensor (or node) name, in that order, instead
    /// of the model's own: an intermediate feature map read in the same run as the model's heads
    /// (`fhf hint-probe`, issue #11's image hints). A name the graph lacks is a [`PsiError::Model`].
    pub fn with_named_outputs(name: &'static str, bytes: &[u8], side: usize, names: &[&str]) -> Result<Self, PsiError> {
        Self::load(name, bytes, side, names.len(), None, Some(names))
    }

    /// The concrete shape of each output (empty where tract knows it only at run time).
    #[must_use]
    pub fn output_shapes(&self) -> Vec<Vec<usize>> {
        (0..self.outputs)
            .map(|i| self.plan.model().output_fact(i).ok().and_then(|f| f.shape.as_concrete().map(<[usize]>::to_vec)).unwrap_or_default())
            .collect()
    }

    fn load(name: &'static str, bytes: &[u8], side: usize, outputs: usize, sizes: Option<Vec<usize>>, named: Option<&[&str]>) -> Result<Self, PsiError> {
        let err = |e: TractError| PsiError::Model { name, reason: format!("{e:#}") };
        let mut model = tract_onnx::onnx().model_for_read(&mut Cursor::new(bytes)).map_err(err)?;
        if let Some(names) = named {
            model.select_outputs_by_name(names).map_err(err)?;
        }
        // tract indexes its inputs unchecked when a fact is set: a model without one would panic
        if model.inputs.len() != 1 {
            return Err(PsiError::Model { name, reason: format!("{} inputs, 1 expected", model.inputs.len()) });
        }
        let model = model.with_input_fact(0, f32::fact([1, side, side, 3]).into()).map_err(err)?;
        // decluttered, with MaxPool, Pad and Resize made movable (layout.rs: so that tract can run
        // the palm models' depthwise convolutions channels-last where it has the kernel for it).
        // Those models are decluttered twice on purpose: the wrappers are put into the decluttered
        // graph, and the axis move itself is tract's `ChangeAxes`, the last pass of declutter, which
        // `into_optimized` runs again (declutter, then codegen) now that nothing blocks it.
        let mut typed = model.into_typed().map_err(err)?;
        if super::layout::needs_wrappers(&typed) {
            typed = typed.into_decluttered().map_err(err)?;
            super::layout::make_movable(&mut typed).map_err(err)?;
        }
        let plan = typed.into_optimized().map_err(err)?.into_runnable().map_err(err)?;
        let got = plan.model().outputs.len();
        if got != outputs {
            return Err(PsiError::Model { name, reason: format!("{got} outputs, {outputs} expected (is it another model?)") });
        }
        let mut unknown = false;
        for i in 0..got {
            let fact = plan.model().output_fact(i).map_err(err)?;
            if fact.datum_type != f32::datum_type() {
                return Err(PsiError::Model { name, reason: format!("output {i} is {:?}, f32 expected (is it another model?)", fact.datum_type) });
            }
            match (fact.shape.as_concrete(), &sizes) {
                (Some(shape), Some(sizes)) if shape.iter().product::<usize>() != sizes[i] => {
                    return Err(PsiError::Model {
                        name,
                        reason: format!(
                            "output {i} has shape {shape:?} ({} values), {} values expected (is it another model?)",
                            shape.iter().product::<usize>(),
                            sizes[i]
                        ),
                    });
                }
                (None, _) => unknown = true,
                _ => {}
            }
        }
        let model = OnnxModel { name, plan, side, outputs, sizes };
        // a shape tract could not resolve at load: one run on zeros tells, before a caller relies on it
        if unknown && model.sizes.is_some() {
            model.run(vec![0.0; side * side * 3]).map_err(|e| PsiError::Model { name, reason: e.to_string() })?;
        }
        Ok(model)
    }

    /// Input side in pixels.
    #[must_use]
    pub fn side(&self) -> usize {
        self.side
    }

    /// Runs on an NHWC tensor of `side × side × 3` floats; returns each output flattened, as many
    /// as the model was loaded with, each of its checked size (else a [`PsiError::Inference`]).
    pub fn run(&self, input: Vec<f32>) -> Result<Vec<Vec<f32>>, PsiError> {
        let want = self.side * self.side * 3;
        if input.len() != want {
            return Err(PsiError::Input(format!("{} input floats for {}, {want} expected", input.len(), self.name)));
        }
        let err = |e: TractError| PsiError::Inference { name: self.name, reason: format!("{e:#}") };
        let tensor = Tensor::from_shape(&[1, self.side, self.side, 3], &input).map_err(err)?;
        let out = self.plan.run(tvec!(tensor.into_tvalue())).map_err(err)?;
        let out: Vec<Vec<f32>> =
            out.iter().map(|t| Ok(t.to_plain_array_view::<f32>().map_err(err)?.iter().copied().collect())).collect::<Result<_, PsiError>>()?;
        check_outputs(self.name, &out, self.outputs, self.sizes.as_deref())?;
        Ok(out)
    }
}

/// One node of an optimised plan and its mean time per run ([`OnnxModel::profile`]).
#[derive(Debug, Clone, serde::Serialize)]
pub struct NodeTime {
    /// The node's id in the optimised plan.
    pub id: usize,
    /// tract's operator name after optimisation (`DepthWiseConv`, `OptMatMul`, …).
    pub op: String,
    /// The node's name (the ONNX node it came from, with tract's suffixes).
    pub name: String,
    /// The shape of its first input and of its first output (empty when not concrete).
    pub input_shape: Vec<usize>,
    pub output_shape: Vec<usize>,
    /// Mean milliseconds per run.
    pub ms: f64,
}

impl OnnxModel {
    /// Runs the plan `iterations` times (after one untimed warm-up run) on a `side × side × 3`
    /// input of 0.5, timing each node's evaluation with `now` (a clock in milliseconds:
    /// `Instant` natively, `performance.now()` in wasm); returns every node that ran, in plan
    /// order, with its mean time per run. The clock calls add a little to each node, so the sum
    /// is slightly above a plain [`OnnxModel::run`].
    pub fn profile(&self, iterations: usize, now: impl FnMut() -> f64) -> Result<Vec<NodeTime>, PsiError> {
        let input = vec![0.5f32; self.side * self.side * 3];
        let inputs = || Ok(tvec!(Tensor::from_shape(&[1, self.side, self.side, 3], &input)?.into_tvalue()));
        profile_plan(&self.plan, inputs, iterations, now).map_err(|e| PsiError::Inference { name: self.name, reason: format!("{e:#}") })
    }
}

/// Runs `plan` `iterations` times (after one untimed warm-up run) on the inputs `inputs()` makes,
/// timing each node's evaluation with `now` (milliseconds); every node that ran, in plan order,
/// with its mean time per run ([`OnnxModel::profile`]; the learned flows' networks use it too:
/// `crate::joint_flow::JointFlowNet::profile`).
pub(crate) fn profile_plan(
    plan: &Plan,
    mut inputs: impl FnMut() -> TractResult<TVec<TValue>>,
    iterations: usize,
    mut now: impl FnMut() -> f64,
) -> TractResult<Vec<NodeTime>> {
    let model = plan.model();
    let mut state = SimpleState::new(plan)?;
    let mut ms = vec![0.0; model.nodes.len()];
    let mut ran = vec![false; model.nodes.len()];
    for it in 0..=iterations.max(1) {
        state.run_plan_with_eval(inputs()?, |ctx, op_state, node, inputs| {
            let t0 = now();
            let out = tract_onnx::tract_core::plan::eval(ctx, op_state, node, inputs);
            if it > 0 {
                ms[node.id] += now() - t0;
                ran[node.id] = true;
            }
            out
        })?;
    }
    let concrete = |shape: &ShapeFact| shape.as_concrete().map(<[usize]>::to_vec).unwrap_or_default();
    let mut nodes = Vec::new();
    for node in model.nodes.iter().filter(|n| ran[n.id]) {
        let input_shape = match node.inputs.first() {
            Some(&outlet) => concrete(&model.outlet_fact(outlet)?.shape),
            None => Vec::new(),
        };
        nodes.push(NodeTime {
            id: node.id,
            op: node.op().name().to_string(),
            name: node.name.clone(),
            input_shape,
            output_shape: node.outputs.first().map(|o| concrete(&o.fact.shape)).unwrap_or_default(),
            ms: ms[node.id] / iterations.max(1) as f64,
        });
    }
    Ok(nodes)
}

/// The run-time check of [`OnnxModel::run`]: `outputs` outputs, output `i` of `sizes[i]` values.
fn check_outputs(name: &'static str, out: &[Vec<f32>], outputs: usize, sizes: Option<&[usize]>) -> Result<(), PsiError> {
    if out.len() != outputs {
        return Err(PsiError::Inference { name, reason: format!("{} outputs, {outputs} expected", out.len()) });
    }
    if let Some(sizes) = sizes {
        if let Some((i, (o, want))) = out.iter().zip(sizes).enumerate().find(|(_, (o, want))| o.len() != **want) {
            return Err(PsiError::Inference { name, reason: format!("output {i} holds {} values, {want} expected (is it another model?)", o.len()) });
        }
    }
    Ok(())
}

/// The number of inputs and outputs of an ONNX model, without planning it: lets a caller check the
/// model before setting input facts, which tract does by unchecked indexing (a panic, in wasm an
/// abort, for a model with fewer inputs). Unreadable bytes are a [`PsiError::Model`].
pub fn onnx_io_counts(name: &'static str, bytes: &[u8]) -> Result<(usize, usize), PsiError> {
    let model = tract_onnx::onnx().model_for_read(&mut Cursor::new(bytes)).map_err(|e| PsiError::Model { name, reason: format!("{e:#}") })?;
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

    // issue #16: the run-time half of the output check (the load-time half, with ONNX models of
    // the wrong output shapes, is in tests/psi.rs)
    crate::core_test!(outputs_of_the_wrong_count_or_size_are_inference_errors, {
        let out = vec![vec![0.0; 63], vec![0.5], vec![0.5], vec![0.0; 63]];
        assert!(check_outputs("hand landmark", &out, 4, Some(&[63, 1, 1, 63])).is_ok());
        assert!(check_outputs("bench", &out, 4, None).is_ok());
        let e = check_outputs("hand landmark", &out, 4, Some(&[63, 1, 1, 62])).unwrap_err();
        assert!(matches!(&e, PsiError::Inference { name: "hand landmark", reason } if reason.contains("output 3 holds 63 values, 62 expected")), "{e}");
        assert!(matches!(check_outputs("x", &out[..3], 4, None), Err(PsiError::Inference { .. })));
        assert!(matches!(check_outputs("x", &out, 3, Some(&[63, 1, 1])), Err(PsiError::Inference { .. })));
    });

    // issue #14: the profile covers the plan's work. A fake clock that advances 1 ms per call makes
    // every timed node exactly 1 ms, so the rows are the nodes evaluated per run, each once.
    #[cfg(not(target_arch = "wasm32"))]
    #[test]
    fn the_profile_times_each_evaluated_node_once_per_run() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/psi");
        let bytes = std::fs::read(root.join("hand_landmark_lite.onnx")).unwrap();
        let m = OnnxModel::from_bytes("hand landmark", &bytes, 224, 4).unwrap();
        let mut clock = 0.0;
        let nodes = m
            .profile(3, || {
                clock += 0.5;
                clock
            })
            .unwrap();
        assert!(nodes.iter().any(|n| n.op == "DepthWiseConv"), "{:?}", nodes.iter().map(|n| &n.op).collect::<Vec<_>>());
        assert!(nodes.iter().all(|n| (n.ms - 0.5).abs() < 1e-9), "each node: one 0.5 ms tick per run");
        assert!(nodes.len() > 50, "{} nodes", nodes.len());
        assert!(nodes.windows(2).all(|w| w[0].id < w[1].id), "plan order");
        let conv = nodes.iter().find(|n| n.op == "DepthWiseConv").unwrap();
        assert_eq!(conv.input_shape.len(), 4, "{conv:?}");
    }
}
