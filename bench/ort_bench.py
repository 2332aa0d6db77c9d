"""onnxruntime (PyPI, CPU, 1 intra-op thread) on the same ONNX files: median ms per model.
Prints one JSON object. Run by bench/run.sh."""
import json
import pathlib
import sys
import time

import numpy as np
import onnxruntime as ort

ROOT = pathlib.Path(__file__).resolve().parents[1]
RUNS = int(sys.argv[1]) if len(sys.argv) > 1 else 30
out = {"version": ort.__version__}
opts = ort.SessionOptions()
opts.intra_op_num_threads = 1
opts.inter_op_num_threads = 1


def median_run(path, feed):
    s = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
    s.run(None, feed)
    t = []
    for _ in range(RUNS):
        t0 = time.perf_counter()
        s.run(None, feed)
        t.append((time.perf_counter() - t0) * 1e3)
    return float(np.median(t))


for name, side in [("palm_detection_full", 192), ("palm_detection_lite", 192), ("hand_landmark_full", 224), ("hand_landmark_lite", 224)]:
    path = ROOT / "models" / "psi" / f"{name}.onnx"
    input_name = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"]).get_inputs()[0].name
    out[f"model/{name}"] = median_run(path, {input_name: np.full((1, side, side, 3), 0.5, np.float32)})


# the learned networks, one window (T = 17) each; the shape flow over all 1360 template vertices
V = 1360
rng = np.random.default_rng(0)
joints = (rng.standard_normal((1, 17, 21, 3)) * 0.05 + [0, 0, 0.5]).astype(np.float32)
out["model/joint_flow"] = median_run(ROOT / "models/joint_flow/joint_flow.onnx", {
    "joints": joints, "weights": np.ones((1, 17), np.float32), "init": np.zeros((1, 21, 39), np.float32)})
out["model/shape_flow"] = median_run(ROOT / "models/shape_flow/shape_flow.onnx", {
    "query": rng.random((V, 23), dtype=np.float32), "posed": (rng.standard_normal((1, 17, V, 3)) * 0.05 + [0, 0, 0.5]).astype(np.float32),
    "normals": rng.standard_normal((1, 17, V, 3)).astype(np.float32), "joints": joints, "side": np.zeros((1,), np.float32)})
print(json.dumps(out))
