"""Writes the Ψ models' entries into models/MANIFEST.json (sha256, shapes, meaning).

Usage: manifest.py PACKAGE_DIR WORK_DIR VERSION (called by convert.sh)
       manifest.py --refresh   (the files' sha256, size and shapes again, the sources kept: after
                               running rewrite.py on the committed models without reconverting)
"""
import hashlib
import json
import pathlib
import sys

import onnx

HERE = pathlib.Path(__file__).resolve().parent
MANIFEST = HERE.parent / "MANIFEST.json"

MEANING = {
    "palm_detection": {
        "input": "[1,192,192,3] float NHWC RGB in [0,1], letterboxed with zeros",
        "outputs": [
            "[1,2016,18] raw boxes: dx, dy, w, h and 7 keypoints (x, y), in 192-pixel units relative to anchors",
            "[1,2016,1] logits (sigmoid → palm score)",
        ],
    },
    "hand_landmark": {
        "input": "[1,224,224,3] float NHWC RGB in [0,1], rotated square crop around the hand, replicated border",
        "outputs": [
            "[1,63] 21 × (x, y, z) in crop pixels (z relative, same scale as x)",
            "[1,1] hand presence (already sigmoid)",
            "[1,1] handedness P(label 'Left') under MediaPipe's mirrored-input convention (already sigmoid)",
            "[1,63] 21 × (x, y, z) world landmarks in metres around the hand's centre, crop orientation",
        ],
    },
}


MADE_BY = "models/psi/convert.sh (tf2onnx --opset 17, then rewrite.py: PRelu as Max/Min/Mul/Add, the float16 weights stored as float16)"


def sha(p):
    return hashlib.sha256(pathlib.Path(p).read_bytes()).hexdigest()


def shape(vi):
    return [d.dim_value if d.HasField("dim_value") else d.dim_param for d in vi.type.tensor_type.shape.dim]


def main():
    pkg, work, version = map(str, sys.argv[1:4])
    doc = json.loads(MANIFEST.read_text()) if MANIFEST.exists() else {"assets": []}
    doc["assets"] = [a for a in doc["assets"] if not a["file"].startswith("psi/")]
    for name in ["palm_detection_full", "palm_detection_lite", "hand_landmark_full", "hand_landmark_lite"]:
        path = HERE / f"{name}.onnx"
        m = onnx.load(str(path))
        kind = "palm_detection" if name.startswith("palm") else "hand_landmark"
        source_path = f"{name}.tflite" if kind == "hand_landmark" else (
            "hands_solution_packed_assets.data bytes [11, 2341291)" if name.endswith("full") else
            "hands_solution_packed_assets.data bytes [2341291, 4326731)")
        doc["assets"].append({
            "file": f"psi/{name}.onnx",
            "what": f"MediaPipe {kind.replace('_', ' ')} model ({name.split('_')[-1]}), converted to ONNX",
            "sha256": sha(path),
            "bytes": path.stat().st_size,
            "source": {
                "package": "npm @mediapipe/hands",
                "version": version,
                "path": source_path,
                "sha256": sha(pathlib.Path(work) / f"{name}.tflite"),
                "licence": "Apache-2.0",
                "licence_file": "psi/LICENSE-mediapipe-Apache-2.0.txt",
            },
            "made_by": MADE_BY,
            "inputs": [{"name": i.name, "shape": shape(i)} for i in m.graph.input],
            "outputs": [{"name": o.name, "shape": shape(o)} for o in m.graph.output],
            "meaning": MEANING[kind],
        })
    MANIFEST.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"[psi] wrote {MANIFEST}")


def refresh():
    doc = json.loads(MANIFEST.read_text())
    for a in doc["assets"]:
        if not a["file"].startswith("psi/"):
            continue
        path = HERE.parent / a["file"]
        m = onnx.load(str(path))
        a["sha256"] = sha(path)
        a["bytes"] = path.stat().st_size
        a["made_by"] = MADE_BY
        a["inputs"] = [{"name": i.name, "shape": shape(i)} for i in m.graph.input]
        a["outputs"] = [{"name": o.name, "shape": shape(o)} for o in m.graph.output]
    MANIFEST.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"[psi] refreshed the Ψ entries of {MANIFEST}")


if __name__ == "__main__":
    if sys.argv[1:] == ["--refresh"]:
        refresh()
    else:
        main()
