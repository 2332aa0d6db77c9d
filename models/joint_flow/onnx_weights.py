"""The weights of an exported `joint_flow.onnx` read back into `model.JointFlowNet` (hint_train.py fine-tunes
the shipped network from them; relayout.py exports them again in the joint-major form)."""

from __future__ import annotations

import torch

from model import JointFlowNet


def matmul_weights(init: dict) -> list:
    """The anonymous MatMul initializers of an exported `joint_flow.onnx` (every Linear's weight,
    transposed), from its initializers by name, in the order the export wrote them."""
    return [init[n] for n in sorted((n for n in init if n.startswith("onnx::MatMul_")), key=lambda n: int(n.rsplit("_", 1)[1]))]


def onnx_initializers(path: str) -> dict:
    """The initializers of an ONNX file by name, as numpy arrays."""
    import onnx
    from onnx import numpy_helper

    return {i.name: numpy_helper.to_array(i) for i in onnx.load(path).graph.initializer}


def onnx_widths(path: str) -> dict:
    """`hidden` and `mlp` of an exported `joint_flow.onnx`, from its weights' shapes: the joint
    embedding's bias has `hidden` values and the MLP's output layer's weight is [39, mlp] by name
    ([mlp, 39], the last anonymous MatMul weight, in the files before 2026-12-25); so a base of any
    width (128 before 2026-12-24, 64 shipped since) loads."""
    init = onnx_initializers(path)
    last = init["refine.4.weight"].T if "refine.4.weight" in init else matmul_weights(init)[-1]
    return {"hidden": int(init["embed.bias"].shape[0]), "mlp": int(last.shape[0])}


def load_shipped(path: str, **config) -> JointFlowNet:
    """`JointFlowNet` with the weights of an exported `joint_flow.onnx`: every initializer named for a
    parameter by its name (all of them in the joint-major files exported since 2026-12-25); in a file
    exported constant-folded before that, every Linear's weight is an anonymous transposed MatMul
    initializer, taken in the order the export wrote them. Checked against onnxruntime by the caller."""
    init = onnx_initializers(path)
    model = JointFlowNet(**config)
    state = model.state_dict()
    new = {}
    for k in state:
        if k in init:
            if tuple(state[k].shape) != init[k].shape:
                raise SystemExit(f"{path}: {k} is {tuple(state[k].shape)}, the ONNX weight of that name {init[k].shape}")
            new[k] = torch.from_numpy(init[k].copy())
    linear = [k for k in state if k not in new and k.endswith(".weight") and not k.startswith("temporal") and not k.startswith("hint_embed")]
    mats = matmul_weights(init) if linear else []
    if len(mats) != len(linear):
        raise SystemExit(f"{path}: {len(mats)} MatMul weights, the model has {len(linear)} Linear layers without a named weight")
    for k, m in zip(linear, mats):
        if tuple(state[k].shape) != m.T.shape:
            raise SystemExit(f"{path}: {k} is {tuple(state[k].shape)}, the ONNX weight in its place {m.shape}")
        new[k] = torch.from_numpy(m.T.copy())
    missing = [k for k in state if k not in new and not k.startswith("hint_embed")]
    if missing:
        raise SystemExit(f"{path}: no weights for {missing}")
    model.load_state_dict(new, strict=False)
    return model
