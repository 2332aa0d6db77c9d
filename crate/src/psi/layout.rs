//! Lets tract run the palm models channels-last (issue #14). tract moves depthwise convolutions
//! channels-last where it has a SIMD depthwise routine (wasm, aarch64; `Conv::suggested_axis_changes`),
//! but only when that axis move can pass every node of the graph, and three of its operators have no
//! rule for it: `MaxPool` (none), `Pad` (rules to add and remove axes, not to move one) and the core
//! `Resize` (none; its scales are a separate input). `crate/examples/axis_blockers.rs` names them;
//! `bench/palm_layout.py` showed the gain with ONNX-level stand-ins (the depthwise convolutions at
//! 0.53–0.57× their time) and that the stand-ins for `MaxPool` were either slow or blocked.
//!
//! So each of those nodes is wrapped, after declutter, in an op that is the same computation and
//! knows how to move its channel axis: [`MovableMaxPool`] swaps its data format (as `Conv` does),
//! [`MovablePad`] permutes its pads, [`MovableResize`] holds its constant scales and permutes them.
//! At codegen each gives the graph back its own op (with the moved layout), so the plan runs tract's
//! own kernels; where no move is made (x86, or no depthwise convolution) the plan is the same as
//! without the wrappers.

use tract_onnx::prelude::*;
use tract_onnx::tract_core::internal::*;
use tract_onnx::tract_core::ops::array::Pad;
use tract_onnx::tract_core::ops::cnn::MaxPool;
use tract_onnx::tract_core::ops::nn::{DataFormat, Resize};

/// Wraps every `MaxPool`, `Pad` and constant-scale `Resize` of `model` (decluttered) in its movable
/// twin; returns how many nodes were wrapped. A model with no `Pad` and no `Resize` is left as it
/// is: the landmark models, whose one `MaxPool` does not keep them channels-first, so they have
/// nothing to gain (README, "What ships instead": their timing across builds is not settled).
pub fn make_movable(model: &mut TypedModel) -> TractResult<usize> {
    if !needs_wrappers(model) {
        return Ok(0);
    }
    let mut wrapped = 0;
    for id in model.eval_order()? {
        let node = model.node(id);
        let patch = if let Some(op) = node.op_as::<MaxPool>() {
            (op.with_index_outputs.is_none()).then(|| TypedModelPatch::replace_single_op(model, node, &node.inputs, MovableMaxPool(op.clone()))).transpose()?
        } else if let Some(op) = node.op_as::<Pad>() {
            Some(TypedModelPatch::replace_single_op(model, node, &node.inputs, MovablePad(op.clone()))?)
        } else if let Some(op) = node.op_as::<Resize>() {
            MovableResize::patch(model, node, op)?
        } else {
            None
        };
        if let Some(patch) = patch {
            patch.apply(model)?;
            wrapped += 1;
        }
    }
    Ok(wrapped)
}

/// Whether `model` (typed) has a `Pad` or a `Resize` ([`make_movable`] leaves other models alone).
#[must_use]
pub fn needs_wrappers(model: &TypedModel) -> bool {
    model.nodes.iter().any(|n| n.op_is::<Pad>() || n.op_is::<Resize>() || n.op.name().contains("Resize"))
}

/// The format with the channel axis moved to the other end, and that move on a `rank`-axis tensor.
fn swapped(format: DataFormat, rank: usize) -> (DataFormat, AxisOp) {
    match format {
        DataFormat::NCHW => (DataFormat::NHWC, AxisOp::Move(1, rank - 1)),
        DataFormat::NHWC => (DataFormat::NCHW, AxisOp::Move(rank - 1, 1)),
        DataFormat::CHW => (DataFormat::HWC, AxisOp::Move(0, rank - 1)),
        DataFormat::HWC => (DataFormat::CHW, AxisOp::Move(rank - 1, 0)),
    }
}

/// Applies `change` (a move) to a per-axis list, as the axes themselves move.
fn moved<T: Clone>(per_axis: &[T], change: &AxisOp) -> Option<Vec<T>> {
    let AxisOp::Move(from, to) = *change else { return None };
    if from >= per_axis.len() || to >= per_axis.len() {
        return None;
    }
    let mut v = per_axis.to_vec();
    let x = v.remove(from);
    v.insert(to, x);
    Some(v)
}

/// The `Op`, `EvalOp` and `TypedOp` of a newtype around one of tract's ops that computes as that op
/// (`.0`), moves its axes by its inherent `change_axes`, and at codegen gives the graph that op back.
macro_rules! movable_newtype {
    ($wrapper:ident, $name:literal) => {
        impl Op for $wrapper {
            fn name(&self) -> StaticName {
                $name.into()
            }
            fn as_typed(&self) -> Option<&dyn TypedOp> {
                Some(self)
            }
        }

        impl EvalOp for $wrapper {
            fn eval(&self, ctx: &EvalContext, inputs: TVec<TValue>) -> TractResult<TVec<TValue>> {
                self.0.eval(ctx, inputs)
            }
            fn eval_out_of_plan(&self, inputs: TVec<TValue>) -> TractResult<Option<TVec<TValue>>> {
                self.0.eval_out_of_plan(inputs)
            }
        }

        impl TypedOp for $wrapper {
            fn as_op(&self) -> &dyn Op {
                self
            }
            fn as_op_mut(&mut self) -> &mut dyn Op {
                self
            }
            fn output_facts(&self, inputs: &[&TypedFact]) -> TractResult<TVec<TypedFact>> {
                self.0.output_facts(inputs)
            }
            fn change_axes(&self, model: &TypedModel, node: &TypedNode, io: InOut, change: &AxisOp) -> TractResult<Option<AxisChangeConsequence>> {
                $wrapper::change_axes(self, model, node, io, change)
            }
            fn codegen(&self, model: &TypedModel, node: &TypedNode) -> TractResult<Option<TypedModelPatch>> {
                Ok(Some(TypedModelPatch::replace_single_op(model, node, &node.inputs, self.0.clone())?))
            }
        }
    };
}

/// tract's `MaxPool`, whose channel axis may move to the other end (its data format swapped).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MovableMaxPool(pub MaxPool);

impl MovableMaxPool {
    fn change_axes(&self, model: &TypedModel, node: &TypedNode, _io: InOut, change: &AxisOp) -> TractResult<Option<AxisChangeConsequence>> {
        let rank = model.outlet_fact(node.inputs[0])?.rank();
        let (format, mv) = swapped(self.0.pool_spec.data_format, rank);
        if *change != mv {
            return Ok(None);
        }
        let mut op = self.0.clone();
        op.pool_spec.data_format = format;
        Ok(Some(AxisChangeConsequence::new(model, node, Some(Box::new(MovableMaxPool(op))), change)))
    }
}

movable_newtype!(MovableMaxPool, "MovableMaxPool");

/// tract's `Pad`, whose axes may move (its pads moved with them); other changes as `Pad`'s own.
#[derive(Debug, Clone, PartialEq)]
pub struct MovablePad(pub Pad);

impl Eq for MovablePad {}

impl MovablePad {
    fn change_axes(&self, model: &TypedModel, node: &TypedNode, io: InOut, change: &AxisOp) -> TractResult<Option<AxisChangeConsequence>> {
        if let Some(pads) = moved(&self.0.pads, change) {
            let op = MovablePad(Pad { pads, ..self.0.clone() });
            return Ok(Some(AxisChangeConsequence::new(model, node, Some(Box::new(op)), change)));
        }
        let Some(mut more) = TypedOp::change_axes(&self.0, model, node, io, change)? else { return Ok(None) };
        more.substitute_op = more.substitute_op.map(|op| match op.downcast_ref::<Pad>() {
            Some(pad) => Box::new(MovablePad(pad.clone())) as Box<dyn TypedOp>,
            None => op,
        });
        Ok(Some(more))
    }
}

movable_newtype!(MovablePad, "MovablePad");

/// tract's core `Resize` with constant per-axis scales held in the op (not an input), so that its
/// axes may move (the scales moved with them).
#[derive(Debug, Clone, PartialEq)]
pub struct MovableResize {
    /// The op, reading its scales from input 1.
    pub resize: Resize,
    /// One scale per input axis.
    pub scales: Arc<Tensor>,
}

impl Eq for MovableResize {}

impl MovableResize {
    /// The patch wrapping `node` (a `Resize` of constant, full-rank scales and no sizes), or none.
    fn patch(model: &TypedModel, node: &TypedNode, op: &Resize) -> TractResult<Option<TypedModelPatch>> {
        let (Some(ix), None) = (op.optional_scales_input, op.optional_sizes_input) else { return Ok(None) };
        let Some(scales) = node.inputs.get(ix).map(|&o| model.outlet_fact(o)).transpose()?.and_then(|f| f.konst.clone()) else { return Ok(None) };
        if scales.len() != model.outlet_fact(node.inputs[0])?.rank() || scales.datum_type() != f32::datum_type() {
            return Ok(None);
        }
        let wrapper = MovableResize { resize: Resize { optional_scales_input: Some(1), ..op.clone() }, scales };
        let mut patch = TypedModelPatch::default();
        let x = patch.tap_model(model, node.inputs[0])?;
        let y = patch.wire_node(&node.name, wrapper, &[x])?[0];
        patch.shunt_outside(model, node.id.into(), y)?;
        Ok(Some(patch))
    }
}

impl Op for MovableResize {
    fn name(&self) -> StaticName {
        "MovableResize".into()
    }
    fn as_typed(&self) -> Option<&dyn TypedOp> {
        Some(self)
    }
}

impl EvalOp for MovableResize {
    fn eval(&self, ctx: &EvalContext, mut inputs: TVec<TValue>) -> TractResult<TVec<TValue>> {
        inputs.truncate(1);
        inputs.push(self.scales.clone().into_tvalue());
        self.resize.eval(ctx, inputs)
    }
    fn eval_out_of_plan(&self, inputs: TVec<TValue>) -> TractResult<Option<TVec<TValue>>> {
        Ok(Some(self.eval(&EvalContext::out_of_plan(), inputs)?))
    }
}

impl TypedOp for MovableResize {
    fn as_op(&self) -> &dyn Op {
        self
    }
    fn as_op_mut(&mut self) -> &mut dyn Op {
        self
    }
    fn output_facts(&self, inputs: &[&TypedFact]) -> TractResult<TVec<TypedFact>> {
        let scales = TypedFact::try_from(self.scales.clone())?;
        self.resize.output_facts(&[inputs[0], &scales])
    }
    fn change_axes(&self, model: &TypedModel, node: &TypedNode, _io: InOut, change: &AxisOp) -> TractResult<Option<AxisChangeConsequence>> {
        let Some(scales) = moved(self.scales.try_as_plain_ram()?.as_slice::<f32>()?, change) else { return Ok(None) };
        let op = MovableResize { scales: tensor1(&scales).into_arc_tensor(), ..self.clone() };
        Ok(Some(AxisChangeConsequence::new(model, node, Some(Box::new(op)), change)))
    }
    fn codegen(&self, model: &TypedModel, node: &TypedNode) -> TractResult<Option<TypedModelPatch>> {
        let mut patch = TypedModelPatch::default();
        let x = patch.tap_model(model, node.inputs[0])?;
        let scales = patch.add_const(format!("{}.scales", node.name), self.scales.clone())?;
        let y = patch.wire_node(&node.name, self.resize.clone(), &[x, scales])?[0];
        patch.shunt_outside(model, node.id.into(), y)?;
        Ok(Some(patch))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tract_onnx::tract_core::ops::change_axes::AxisChange;
    use tract_onnx::tract_core::ops::cnn::Conv;
    use tract_onnx::tract_core::optim::change_axes::change_axes;

    /// The palm model decluttered and made movable, its first depthwise convolution's input moved
    /// channels-last by tract's own propagation (what tract-wasm's optimiser asks for; x86 never
    /// does), then optimised: the plan that runs in the browser, here natively.
    fn moved_palm(bytes: &[u8]) -> (crate::psi::models::Plan, usize, usize) {
        let typed = tract_onnx::onnx().model_for_read(&mut std::io::Cursor::new(bytes)).unwrap();
        let mut typed = typed.with_input_fact(0, f32::fact([1, 192, 192, 3]).into()).unwrap().into_typed().unwrap().into_decluttered().unwrap();
        assert!(make_movable(&mut typed).unwrap() >= 8, "4 MaxPool, 3 Pad, 2 Resize");
        let first = typed.nodes.iter().find(|n| n.op_as::<Conv>().is_some_and(|c| c.group > 1)).unwrap();
        let mut locked = typed.output_outlets().unwrap().to_vec();
        locked.extend(typed.input_outlets().unwrap());
        let change = AxisChange { outlet: first.inputs[0], op: AxisOp::Move(1, 3) };
        let (patch, _) = change_axes(&typed, &change, &locked, &[], &mut Default::default()).unwrap().expect("the move passes every node");
        patch.apply(&mut typed).unwrap();
        let live = typed.eval_order().unwrap();
        let count = |last: bool| {
            live.iter().filter_map(|&i| typed.node(i).op_as::<Conv>()).filter(|c| c.group > 1 && c.pool_spec.data_format.c_is_last() == last).count()
        };
        let (last, first) = (count(true), count(false));
        (typed.into_optimized().unwrap().into_runnable().unwrap(), last, first)
    }

    #[test]
    fn the_palm_models_run_channels_last_with_the_same_outputs() {
        for name in ["palm_detection_lite", "palm_detection_full"] {
            let bytes = std::fs::read(format!("{}/../models/psi/{name}.onnx", env!("CARGO_MANIFEST_DIR"))).unwrap();
            let (plan, last, first) = moved_palm(&bytes);
            assert!(last >= 20 && first == 0, "{name}: {last} depthwise convolutions channels-last, {first} not");
            let shipped = crate::psi::models::OnnxModel::from_bytes("palm", &bytes, 192, 2).unwrap();
            let input: Vec<f32> = (0..192 * 192 * 3).map(|i| ((i * 7919) % 255) as f32 / 255.0).collect();
            let want = shipped.run(input.clone()).unwrap();
            let got = plan.run(tvec!(Tensor::from_shape(&[1, 192, 192, 3], &input).unwrap().into_tvalue())).unwrap();
            for (w, g) in want.iter().zip(&got) {
                let g: Vec<f32> = g.to_plain_array_view::<f32>().unwrap().iter().copied().collect();
                let range = w.iter().fold(0f32, |m, x| m.max(x.abs()));
                let worst = w.iter().zip(&g).fold(0f32, |m, (a, b)| m.max((a - b).abs()));
                assert!(worst <= 1e-5 * range.max(1.0), "{name}: off by {worst} of {range}");
            }
        }
    }
}
