//! Issue #14's layout probe: which node keeps tract from moving a model's depthwise convolutions
//! channels-last. tract makes that move only where it has a SIMD depthwise routine (wasm, aarch64;
//! `Conv::suggested_axis_changes`), and only if the change passes every node up to the model's
//! inputs and outputs; on x86 it never suggests it, so this asks tract's own propagation
//! (`optim::change_axes::change_axes`) for the move at each depthwise convolution of the
//! decluttered model and prints its debug log's verdict: the node that blocked it, or that it passed.
//!
//! `cargo run --example axis_blockers -- MODEL.onnx [SIDE] [--movable]` (input `[1, SIDE, SIDE, 3]`,
//! default 192; `--movable`: after `psi::layout::make_movable`, as the crate loads Ψ's models);
//! `bench/palm_layout.py` writes the palm models with their blockers rewritten at the ONNX level.
use tract_onnx::prelude::*;
use tract_onnx::tract_core::ops::change_axes::{AxisChange, AxisOp};
use tract_onnx::tract_core::ops::cnn::Conv;
use tract_onnx::tract_core::optim::change_axes::change_axes;

/// Prints tract's change-axes verdicts (its `debug!` lines that say why a change stopped).
struct Verdicts;

impl log::Log for Verdicts {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        let line = record.args().to_string();
        if line.contains("locked") || line.contains("blocked") || line.contains("Blocked") {
            println!("  {}", line.trim());
        }
    }
    fn flush(&self) {}
}

fn main() -> TractResult<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let movable = args.iter().any(|a| a == "--movable");
    let mut args = args.iter().filter(|a| *a != "--movable");
    let Some(path) = args.next() else {
        eprintln!("usage: axis_blockers MODEL.onnx [SIDE] [--movable]");
        std::process::exit(2);
    };
    let side: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(192);
    let mut model = tract_onnx::onnx().model_for_path(path)?.with_input_fact(0, f32::fact([1, side, side, 3]).into())?.into_typed()?.into_decluttered()?;
    if movable {
        println!("{} nodes made movable", fourier_hand_flow::psi::layout::make_movable(&mut model)?);
    }
    // the verdicts of the moves asked for below only, not of declutter's own attempts
    log::set_logger(&Verdicts).map_err(|e| TractError::msg(e.to_string()))?;
    log::set_max_level(log::LevelFilter::Debug);
    let mut locked = model.output_outlets()?.to_vec();
    locked.extend(model.input_outlets()?.iter());
    let (mut first, mut last) = (0, 0);
    for node in model.eval_order()?.into_iter().map(|i| model.node(i)) {
        let Some(conv) = node.op_as::<Conv>() else { continue };
        if conv.group <= 1 {
            continue;
        }
        if conv.pool_spec.data_format.c_is_last() {
            last += 1;
            continue;
        }
        first += 1;
        if first > 1 {
            continue; // one verdict is enough: the first blocker stops every such move alike
        }
        let rank = model.outlet_fact(node.inputs[0])?.rank();
        println!("{}: moving channels last ({:?})", node.name, model.outlet_fact(node.inputs[0])?.shape);
        let change = AxisChange { outlet: node.inputs[0], op: AxisOp::Move(1, rank - 1) };
        let passed = change_axes(&model, &change, &locked, &[], &mut Default::default())?.is_some();
        println!("  {}", if passed { "passes every node" } else { "blocked (above)" });
    }
    println!("depthwise convolutions after declutter: {last} channels-last, {first} channels-first");
    Ok(())
}
