"""Golden ROI crops from OpenCV (see make_crops.sh): what MediaPipe's CPU ImageToTensorCalculator
does to a frame before the hand models see it, cv2.warpPerspective with INTER_LINEAR on an 8-bit
image, so that `tests/psi.rs` can hold `psi::roi::crop` to OpenCV's own arithmetic.

Rects (centre, size, rotation; output pixel (u, v) of an S x S crop reads
c + R(theta) ((u/S - 1/2) w, (v/S - 1/2) h)) on two real-photo sources: a tilted ROI inside the
image, one hanging off its corner (replicated border), and one larger than the image (black border,
as the palm letterbox). The crops are stored as PNG and the rects in crops.json.
"""
import json
import math
import pathlib

import cv2
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"


def matrix(r, size):
    """The 3 x 3 map from output pixels to photo pixels."""
    c, s = math.cos(r["rotation"]), math.sin(r["rotation"])
    a, b = r["w"] / size, r["h"] / size
    return np.array([[c * a, -s * b, r["cx"] - c * r["w"] / 2 + s * r["h"] / 2],
                     [s * a, c * b, r["cy"] - s * r["w"] / 2 - c * r["h"] / 2],
                     [0.0, 0.0, 1.0]])


def main():
    (DATA / "crops").mkdir(exist_ok=True)
    cases = []
    for photo, rotation in [("halfcurl", 0.4), ("handSrc", -2.2)]:
        # a lossless 8-bit source both sides read alike (a JPEG decodes differently in OpenCV and
        # in the image crate): the photo's 224 px centre crop that the model-level goldens use
        source = f"model_inputs/hand_{photo}.png"
        bgr = cv2.imread(str(DATA / source))
        height, width = bgr.shape[:2]
        rects = [
            dict(cx=118.37, cy=101.9, w=150.2, h=150.2, rotation=rotation, size=224, border="replicate"),
            dict(cx=width - 20.6, cy=14.1, w=90.5, h=90.5, rotation=-rotation / 2, size=128, border="replicate"),
            dict(cx=width / 2 - 5.5, cy=height / 2 + 2.25, w=300.0, h=300.0, rotation=rotation / 3, size=192, border="zero"),
        ]
        for i, r in enumerate(rects):
            border = cv2.BORDER_REPLICATE if r["border"] == "replicate" else cv2.BORDER_CONSTANT
            out = cv2.warpPerspective(bgr, matrix(r, r["size"]), (r["size"], r["size"]),
                                      flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=border, borderValue=(0, 0, 0))
            png = f"crops/{photo}_{i}.png"
            cv2.imwrite(str(DATA / png), out)
            cases.append(dict(source=source, crop=png, **r))
    about = (f"cv2.warpPerspective (opencv-python-headless {cv2.__version__}, INTER_LINEAR | WARP_INVERSE_MAP) "
             "of the model-input PNGs; tests/golden/make_crops.sh")
    json.dump({"about": about, "cases": cases}, open(DATA / "crops" / "crops.json", "w"), indent=1)
    print(about, len(cases), "crops")


if __name__ == "__main__":
    main()
