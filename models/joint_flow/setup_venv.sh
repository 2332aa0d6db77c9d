#!/usr/bin/env bash
# Makes the training venv models/.venv-train (git-ignored) with torch, numpy, onnx, onnxruntime and
# tract's Python bindings (train.py checks that the exported ONNX loads and runs in tract, the product's
# engine; the bindings are 0.23.9, the crate uses tract-onnx 0.23.x).
# Idempotent: an existing venv whose packages import is left as it is.
# Run: bash models/joint_flow/setup_venv.sh   (needs PyPI; torch's default wheel is large, ~75 s)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${FHF_TRAIN_VENV:-$here/../.venv-train}"
if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import torch, numpy, onnx, onnxruntime, tract" 2>/dev/null; then
  echo "[joint_flow] venv $venv is ready"
  exit 0
fi
echo "[joint_flow] creating venv $venv (torch, numpy, onnx, onnxruntime, tract)"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q --upgrade pip
"$venv/bin/pip" install -q torch numpy onnx onnxruntime tract==0.23.9
"$venv/bin/python" -c "import torch, numpy, onnx, onnxruntime, tract; print('[joint_flow] torch', torch.__version__, 'onnx', onnx.__version__, 'onnxruntime', onnxruntime.__version__, 'tract', tract.version())"
