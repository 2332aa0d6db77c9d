"""Issue #14: which exact rewrites let tract run the palm models channels-last (a probe, not shipped).

tract moves a model's depthwise convolutions channels-last where it has a SIMD depthwise routine (wasm,
aarch64), but only if the axis change can pass every node between the model's input and outputs; in the
palm models three operators have no rule for it: `Pad` (tract's has rules for adding and removing axes,
not moving them), `MaxPool` and `Resize` (none). This writes the palm models with those three replaced by
operators that have rules, each exact or within float rounding, and checks the outputs in onnxruntime:
  pad:    the channel Pad (zeros at the end of C)    -> Concat with a zero constant (bit for bit)
  resize: bilinear half_pixel 2x Resize              -> two constant MatMuls (H and W interpolation matrices)
  pool:   MaxPool 2x2 stride 2                       -> Reshape to (N, C, H/2, 2, W/2, 2) and two ReduceMax
Then `node bench/profile_psi.mjs 10 shipped=models/psi probe=OUT` profiles both in tract-wasm node by node,
and `cargo run --example axis_blockers -- OUT/palm_detection_lite.onnx` names what still blocks (natively).

Usage: models/.venv-train/bin/python bench/palm_layout.py OUT [pad,resize,pool]
"""
import os
import sys

import numpy as np
import onnx
import onnxruntime as ort
from onnx import helper, numpy_helper, shape_inference


def bilinear_matrix(n):
    """(2n, n): ONNX Resize linear, half_pixel, scale 2, edges clamped."""
    b = np.zeros((2 * n, n), np.float32)
    for o in range(2 * n):
        src = max((o + 0.5) / 2 - 0.5, 0.0)
        lo = int(np.floor(src))
        f = src - lo
        b[o, min(lo, n - 1)] += 1 - f
        b[o, min(lo + 1, n - 1)] += f
    return b


def rewrite(model, parts):
    inferred = shape_inference.infer_shapes(model)
    values = list(inferred.graph.value_info) + list(inferred.graph.input) + list(inferred.graph.output)
    shapes = {v.name: [d.dim_value for d in v.type.tensor_type.shape.dim] for v in values}
    g = model.graph
    init = {i.name: i for i in g.initializer}
    nodes, inits = [], []

    def const(name, value):
        inits.append(numpy_helper.from_array(value, name))
        return name

    for n in g.node:
        x, y = (n.input[0], n.output[0]) if n.input else (None, None)
        if n.op_type == "Pad" and "pad" in parts:
            pads = numpy_helper.to_array(init[n.input[1]])
            N, C, H, W = shapes[x]
            if list(pads[:5]) != [0] * 5 or list(pads[6:]) != [0, 0]:
                nodes.append(n)
                continue
            nodes.append(helper.make_node("Concat", [x, const(f"{y}.zeros", np.zeros((N, int(pads[5]), H, W), np.float32))], [y], axis=1))
        elif n.op_type == "Resize" and "resize" in parts:
            N, C, H, W = shapes[x]
            nodes.append(helper.make_node("MatMul", [x, const(f"{y}.w", bilinear_matrix(W).T.copy())], [f"{y}.t"]))
            nodes.append(helper.make_node("MatMul", [const(f"{y}.h", bilinear_matrix(H)), f"{y}.t"], [y]))
        elif n.op_type == "MaxPool" and "pool" in parts:
            N, C, H, W = shapes[x]
            nodes.append(helper.make_node("Reshape", [x, const(f"{y}.6d", np.array([N, C, H // 2, 2, W // 2, 2], np.int64))], [f"{y}.6"]))
            nodes.append(helper.make_node("ReduceMax", [f"{y}.6"], [f"{y}.5"], axes=[5], keepdims=0))
            nodes.append(helper.make_node("ReduceMax", [f"{y}.5"], [y], axes=[3], keepdims=0))
        else:
            nodes.append(n)
    del g.node[:]
    g.node.extend(nodes)
    g.initializer.extend(inits)
    onnx.checker.check_model(model)


def main():
    out = sys.argv[1]
    parts = set((sys.argv[2] if len(sys.argv) > 2 else "pad,resize,pool").split(","))
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "models", "psi")
    os.makedirs(out, exist_ok=True)
    for name in ["palm_detection_full", "palm_detection_lite"]:
        src = os.path.join(here, f"{name}.onnx")
        model = onnx.load(src)
        rewrite(model, parts)
        dst = os.path.join(out, f"{name}.onnx")
        onnx.save(model, dst)
        x = np.random.default_rng(0).random((1, 192, 192, 3), np.float32)
        a = ort.InferenceSession(src).run(None, {"input_1": x})
        b = ort.InferenceSession(dst).run(None, {"input_1": x})
        diff = max(float(np.abs(p - q).max() / max(np.abs(p).max(), 1e-9)) for p, q in zip(a, b))
        print(f"{name}: {sorted(parts)} rewritten, largest output difference {diff:.1e} of the output's range")
        assert diff < 1e-5, diff
    for name in ["hand_landmark_full", "hand_landmark_lite"]:  # unchanged, so profile_psi.mjs finds all four
        link = os.path.join(out, f"{name}.onnx")
        if not os.path.exists(link):
            os.symlink(os.path.abspath(os.path.join(here, f"{name}.onnx")), link)


if __name__ == "__main__":
    main()
