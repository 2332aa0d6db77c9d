"""Exports a trained joint_flow.onnx again in the joint-major form (issue #14), the same weights and function.

    models/.venv-train/bin/python models/joint_flow/relayout.py --val data/val            # the shipped file, in place
    models/.venv-train/bin/python models/joint_flow/relayout.py --onnx IN --out OUT --val data/val

The weights are read back from the file (onnx_weights.load_shipped), checked against onnxruntime on the
file itself, and exported by train.py's export_onnx, which now writes every network joint-major
(JointFlowNet.forward_joint_major) and checks the new file against the frame-major forward with
onnxruntime and tract. Networks trained from now on are exported that way by train.py directly; this
script is for a file exported before (frame-major, constant-folded). --val: windows of a dataset written by
`fhf dataset` for the checks (the validation set the network was trained with). The metrics.json beside
--out (when there is one) gets the new file's export checks under "onnx" and the conversion under "relayout".
"""

from __future__ import annotations

import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.dirname(HERE))
from relayout_record import finish, sha256  # noqa: E402  (models/relayout_record.py)
from hint_train import check_against_onnx  # noqa: E402
from onnx_weights import load_shipped, onnx_widths  # noqa: E402
from train import export_onnx, load_dataset, subset  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--onnx", default=os.path.join(HERE, "joint_flow.onnx"), help="the exported network read")
    ap.add_argument("--out", help="the joint-major file written (default: --onnx, replaced)")
    ap.add_argument("--val", required=True, help="a dataset directory (fhf dataset) whose windows the checks run on")
    ap.add_argument("--residual-input", type=int, default=1, choices=(0, 1), help="as the network was trained (shipped: 1)")
    ap.add_argument("--convs-per-block", type=int, default=1, choices=(1, 2), help="as the network was trained (shipped: 1)")
    a = ap.parse_args(argv)
    out = a.out or a.onnx
    val = subset(load_dataset(a.val, 6), slice(0, 64))
    config = {"residual_input": bool(a.residual_input), "convs_per_block": a.convs_per_block, **onnx_widths(a.onnx)}
    model = load_shipped(a.onnx, **config).eval()
    readback = check_against_onnx(model, a.onnx, val)
    if readback > 1e-5:
        raise SystemExit(f"the weights read back from {a.onnx} differ from onnxruntime on it by {readback:g}")
    before = sha256(a.onnx)
    info = export_onnx(model, out, val)
    return finish(before, out, info, readback, config, "joint-major", "models/joint_flow/relayout.py")


if __name__ == "__main__":
    raise SystemExit(main())
