"""Exports a trained shape_flow.onnx again in the channels-last form (issue #14), the same weights and function.

    models/.venv-train/bin/python models/shape_flow/relayout.py --val data/shape_val      # the shipped file, in place
    models/.venv-train/bin/python models/shape_flow/relayout.py --onnx IN --out OUT --val data/shape_val

As models/joint_flow/relayout.py does for the joint flow: the weights are read back from the file (every
initializer named for a parameter by its name; in a file exported constant-folded, before 2026-12-25, a
Linear's weight is an anonymous transposed MatMul initializer, found by the MatMul node that uses it,
whose last scope is the Linear's name), checked against onnxruntime on the file itself, and exported by
train.py's export_onnx, which now writes every network channels-last (ShapeFlowNet.forward_channels_last) and
checks the new file against the frame-major forward with onnxruntime and tract. --val: windows of a dataset
written by `fhf shape-dataset`. The metrics.json beside --out (when there is one) gets the new file's export
checks under "onnx" and the conversion under "relayout".
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.dirname(HERE))
from relayout_record import finish, sha256  # noqa: E402  (models/relayout_record.py)
from model import ShapeFlowNet  # noqa: E402
from train import INPUTS, export_onnx, load_dataset, subset  # noqa: E402


def load_onnx(path: str, pose_flow: bool = True) -> ShapeFlowNet:
    """ShapeFlowNet with the weights of an exported shape_flow.onnx (its width from enc_query's bias)."""
    import onnx
    from onnx import numpy_helper

    graph = onnx.load(path).graph
    init = {i.name: numpy_helper.to_array(i) for i in graph.initializer}
    model = ShapeFlowNet(hidden=int(init["enc_query.bias"].shape[0]), pose_code=int(init["pose.2.bias"].shape[0]), pose_flow=pose_flow)
    state = model.state_dict()
    new = {k: init[k] for k in state if k in init}
    for node in graph.node:  # a constant-folded file: W^T in an anonymous initializer of the Linear's MatMul
        if node.op_type == "MatMul" and node.input[1] in init and node.input[1] not in state:
            key = node.name.split("/")[-2] + ".weight"
            if key in state and key not in new:
                new[key] = init[node.input[1]].T
    missing = [k for k in state if k not in new]
    wrong = [k for k in new if tuple(state[k].shape) != new[k].shape]
    if missing or wrong:
        raise SystemExit(f"{path}: no weights for {missing}; of another shape: {wrong}")
    model.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in new.items()})  # a copy: writable, contiguous
    return model.eval()


def check_against_onnx(model: ShapeFlowNet, path: str, d: dict) -> float:
    import onnxruntime as ort

    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    worst = 0.0
    for i in range(min(3, d["side"].shape[0])):
        feed = {"query": d["query"][i].numpy(), **{k: d[k][i:i + 1].numpy() for k in INPUTS[1:]}}
        with torch.no_grad():
            got = model(*(torch.from_numpy(feed[k]) for k in INPUTS)).numpy()
        worst = max(worst, float(np.abs(sess.run(None, feed)[0] - got).max()))
    return worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--onnx", default=os.path.join(HERE, "shape_flow.onnx"), help="the exported network read")
    ap.add_argument("--out", help="the channels-last file written (default: --onnx, replaced)")
    ap.add_argument("--val", required=True, help="a dataset directory (fhf shape-dataset) whose windows the checks run on")
    a = ap.parse_args(argv)
    out = a.out or a.onnx
    val = subset(load_dataset(a.val), slice(0, 8))
    model = load_onnx(a.onnx)
    readback = check_against_onnx(model, a.onnx, val)
    if readback > 1e-5:
        raise SystemExit(f"the weights read back from {a.onnx} differ from onnxruntime on it by {readback:g}")
    before = sha256(a.onnx)
    info = export_onnx(model, out, val)
    return finish(before, out, info, readback, model.config, "channels-last", "models/shape_flow/relayout.py")


if __name__ == "__main__":
    raise SystemExit(main())
