#!/usr/bin/env bash
# Regenerates tests/data/psi_golden.json and the model-input PNGs in tests/data/model_inputs/ with
# onnxruntime (model outputs) and PyPI mediapipe==0.10.21's legacy hands solution (full image path),
# both offline. Run: bash tests/golden/make_goldens.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${FHF_GOLDEN_VENV:-$here/../../models/.venv-golden}"
# shellcheck source=scripts/python-venv.sh
source "$here/../../scripts/python-venv.sh"
ensure_venv "$venv" golden "mediapipe==0.10.21" onnxruntime numpy
# mediapipe 0.10.21 bundles other versions of the hand landmark and full palm models than npm
# @mediapipe/hands 0.4.1675469240 (whose models we ship); the goldens run mediapipe's own graph
# with our models put in place of its bundled ones, in this venv only.
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
(cd "$work" && npm pack --silent "@mediapipe/hands@0.4.1675469240" >/dev/null && tar xzf ./*.tgz)
mods="$("$venv/bin/python" -c 'import mediapipe, os; print(os.path.join(os.path.dirname(mediapipe.__file__), "modules"))')"
for f in "$mods/hand_landmark/hand_landmark_full.tflite" "$mods/hand_landmark/hand_landmark_lite.tflite" \
         "$mods/palm_detection/palm_detection_full.tflite" "$mods/palm_detection/palm_detection_lite.tflite"; do
  [ -f "$f.bundled" ] || cp "$f" "$f.bundled"
done
cp "$work/package/hand_landmark_full.tflite" "$work/package/hand_landmark_lite.tflite" "$mods/hand_landmark/"
head -c 2341291 "$work/package/hands_solution_packed_assets.data" | tail -c +12 > "$mods/palm_detection/palm_detection_full.tflite"
tail -c +2341292 "$work/package/hands_solution_packed_assets.data" > "$mods/palm_detection/palm_detection_lite.tflite"
"$venv/bin/python" "$here/make_goldens.py"
