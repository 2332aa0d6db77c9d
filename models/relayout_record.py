"""What both networks' relayout.py scripts do once the file is exported: check it, and record the conversion in the
metrics.json beside it (models/joint_flow/relayout.py, models/shape_flow/relayout.py)."""

from __future__ import annotations

import hashlib
import json
import os


def sha256(path: str) -> str:
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def finish(src_sha256: str, out: str, info: dict, readback: float, config: dict, form: str, script: str) -> int:
    """Refuses an export (export_onnx's `info`) that onnxruntime or tract does not agree with to 1e-5; else writes
    `info` under "onnx" and the conversion under "relayout" into the metrics.json beside `out` (when there is one)
    and prints both."""
    if info["onnxruntime_vs_torch_max_abs_diff"] > 1e-5 or not info["tract"].get("ok", False):
        raise SystemExit(f"the {form} export failed its checks: {json.dumps(info)}")
    relayout = {"from_sha256": src_sha256, "to_sha256": sha256(out), "config": config,
                "readback_vs_onnxruntime_max_abs_diff": readback,
                "what": f"the same weights exported {form} ({script})"}
    metrics = os.path.join(os.path.dirname(os.path.abspath(out)), "metrics.json")
    if os.path.exists(metrics):
        with open(metrics) as f:
            m = json.load(f)
        m["onnx"], m["relayout"] = info, relayout
        with open(metrics, "w") as f:
            json.dump(m, f, indent=1)
    print(json.dumps({"onnx": info, "relayout": relayout}, indent=1))
    return 0
