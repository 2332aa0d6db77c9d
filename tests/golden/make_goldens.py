"""Golden outputs for the estimator Ψ tests (see make_goldens.sh).

* Model level: for each ONNX model, an input image made from a real photo (letterboxed for the palm
  model, a centred square crop for the landmark model) is saved as PNG; the tensor is PNG / 255, so
  Rust builds exactly the same input. onnxruntime's outputs are stored.
* Pipeline level: mediapipe 0.10.21 `mp.solutions.hands.Hands(static_image_mode=True)` on each photo,
  full and lite models: image landmarks in pixels, world landmarks, handedness label and score.
  make_goldens.sh has put the npm package's models (the ones we ship) in place of mediapipe's
  bundled ones, which are other versions; the sha256 of the models used is recorded.
"""
import json
import pathlib

import cv2
import mediapipe as mp
import numpy as np
import onnxruntime as ort

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
PHOTOS = ["nocurl", "halfcurl", "fullcurl", "handSrc"]


def letterbox(rgb, size):
    h, w = rgb.shape[:2]
    s = size / max(h, w)
    nh, nw = round(h * s), round(w * s)
    out = np.zeros((size, size, 3), np.uint8)
    y0, x0 = (size - nh) // 2, (size - nw) // 2
    out[y0:y0 + nh, x0:x0 + nw] = cv2.resize(rgb, (nw, nh), interpolation=cv2.INTER_AREA)
    return out


def centre_crop(rgb, size):
    h, w = rgb.shape[:2]
    m = min(h, w)
    y0, x0 = (h - m) // 2, (w - m) // 2
    return cv2.resize(rgb[y0:y0 + m, x0:x0 + m], (size, size), interpolation=cv2.INTER_AREA)


def main():
    (DATA / "model_inputs").mkdir(exist_ok=True)
    models = {}
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    for name in ["palm_detection_full", "palm_detection_lite", "hand_landmark_full", "hand_landmark_lite"]:
        sess = ort.InferenceSession(str(ROOT / "models" / "psi" / f"{name}.onnx"), opts, providers=["CPUExecutionProvider"])
        cases = []
        for photo in ["halfcurl", "handSrc"]:
            rgb = cv2.imread(str(DATA / "photos" / f"{photo}.jpg"))[:, :, ::-1]
            img = letterbox(rgb, 192) if name.startswith("palm") else centre_crop(rgb, 224)
            png = f"model_inputs/{name.split('_')[0]}_{photo}.png"
            cv2.imwrite(str(DATA / png), img[:, :, ::-1].copy())
            back = cv2.imread(str(DATA / png))[:, :, ::-1].astype(np.float32) / 255.0
            outs = sess.run(None, {sess.get_inputs()[0].name: back[None]})
            if name.startswith("palm"):
                boxes, scores = outs[0][0], outs[1][0, :, 0]
                top = np.argsort(-scores)[:16]
                cases.append({"input": png, "scores": scores.tolist(), "top": top.tolist(),
                              "top_boxes": boxes[top].tolist()})
            else:
                cases.append({"input": png, "landmarks": outs[0][0].tolist(), "presence": float(outs[1][0, 0]),
                              "handedness": float(outs[2][0, 0]), "world": outs[3][0].tolist()})
        models[name] = cases
    pipeline = {}
    for photo in PHOTOS:
        rgb = cv2.imread(str(DATA / "photos" / f"{photo}.jpg"))[:, :, ::-1].copy()
        h, w = rgb.shape[:2]
        for complexity, variant in [(1, "full"), (0, "lite")]:
            with mp.solutions.hands.Hands(static_image_mode=True, max_num_hands=2, model_complexity=complexity,
                                          min_detection_confidence=0.5) as hands:
                r = hands.process(rgb)
            found = []
            for lm, wl, hd in zip(r.multi_hand_landmarks or [], r.multi_hand_world_landmarks or [], r.multi_handedness or []):
                found.append({
                    "image_landmarks": [[p.x * w, p.y * h, p.z * w] for p in lm.landmark],
                    "world": [[p.x, p.y, p.z] for p in wl.landmark],
                    "label": hd.classification[0].label,
                    "label_score": hd.classification[0].score,
                })
            pipeline[f"{photo}/{variant}"] = {"width": w, "height": h, "hands": found}
    import hashlib
    import os
    mods = os.path.join(os.path.dirname(mp.__file__), "modules")
    used = {f: hashlib.sha256(open(os.path.join(mods, f), "rb").read()).hexdigest()
            for f in ["hand_landmark/hand_landmark_full.tflite", "hand_landmark/hand_landmark_lite.tflite",
                      "palm_detection/palm_detection_full.tflite", "palm_detection/palm_detection_lite.tflite"]}
    doc = {"about": "made by tests/golden/make_goldens.py (onnxruntime %s, mediapipe %s)" % (ort.__version__, mp.__version__),
           "mediapipe_models_sha256": used, "models": models, "pipeline": pipeline}
    (DATA / "psi_golden.json").write_text(json.dumps(doc))
    print("[golden] wrote", DATA / "psi_golden.json")


if __name__ == "__main__":
    main()
