#!/usr/bin/env bash
# Rebuilds the estimator Ψ's ONNX models from MediaPipe's Apache-2.0 hand models.
#
# Source: npm @mediapipe/hands 0.4.1675469240. hand_landmark_{full,lite}.tflite are files of the
# package; palm_detection_{full,lite}.tflite are packed in hands_solution_packed_assets.data at
# bytes [11, 2341291) and [2341291, 4326731) (handedness.txt is [0, 11)). Each tflite is converted
# with tf2onnx (opset 17, NHWC kept, fp16 weights become fp32) in a venv this script makes,
# rewritten exactly by rewrite.py (PRelu as Max/Min/Mul/Add for tract: bench/PROFILE.md; the weights,
# all float16 values, stored as float16 again with a Cast: half the bytes, the same outputs), then
# MANIFEST entries (sha256, input/output shapes) are written by manifest.py.
# Run: bash models/psi/convert.sh   (needs the npm and PyPI registries; ~5 min)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
version=0.4.1675469240
venv="${FHF_CONVERT_VENV:-$here/../.venv-convert}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# shellcheck source=scripts/python-venv.sh
source "$here/../../scripts/python-venv.sh"
ensure_venv "$venv" psi tf2onnx tensorflow-cpu onnx onnxruntime
echo "[psi] fetching @mediapipe/hands@$version from the npm registry"
(cd "$work" && npm pack --silent "@mediapipe/hands@$version" >/dev/null && tar xzf ./*.tgz)
pkg="$work/package"
cp "$pkg/hand_landmark_full.tflite" "$pkg/hand_landmark_lite.tflite" "$work/"
head -c 2341291 "$pkg/hands_solution_packed_assets.data" | tail -c +12 > "$work/palm_detection_full.tflite"
# byte ranges by dd, not `tail | head -c`: head's early exit would kill tail (SIGPIPE) under pipefail
dd if="$pkg/hands_solution_packed_assets.data" of="$work/palm_detection_lite.tflite" \
  iflag=skip_bytes,count_bytes skip=2341291 count=$((4326731 - 2341291)) bs=1M status=none
head -c 11 "$pkg/hands_solution_packed_assets.data" > "$here/handedness.txt"
for m in palm_detection_full palm_detection_lite hand_landmark_full hand_landmark_lite; do
  echo "[psi] converting $m.tflite → $m.onnx"
  "$venv/bin/python" -m tf2onnx.convert --tflite "$work/$m.tflite" --output "$here/$m.onnx" --opset 17 >"$work/$m.log" 2>&1 \
    || { cat "$work/$m.log"; exit 1; }
  # exact rewrites (PRelu as Max/Min/Mul/Add, float16 storage; checked against the original in onnxruntime)
  "$venv/bin/python" "$here/rewrite.py" "$here/$m.onnx" "$here/$m.onnx"
done
cp /usr/share/common-licenses/Apache-2.0 "$here/LICENSE-mediapipe-Apache-2.0.txt"
"$venv/bin/python" "$here/manifest.py" "$pkg" "$work" "$version"
