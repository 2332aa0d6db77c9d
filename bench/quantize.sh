#!/usr/bin/env bash
# int8 and float16 variants of the Ψ models against the shipped ones (issue #14 item 1): accuracy on
# the repository's photos, native speed in tract and onnxruntime (bench/quantize.py), then speed in
# tract-wasm and onnxruntime-web (bench/profile_psi.mjs, the variants tract loads), written to
# bench/QUANTIZE.md. ~5 min after the builds.
#   bash bench/quantize.sh [RUNS] [--no-build]
#     RUNS        timed runs per model and variant (default 20)
#     --no-build  keep www/pkg as it is (else the wasm is built first: scripts/build-wasm.sh, wasm-dev)
# The venv models/.venv-quantize: onnx, onnxruntime, onnxconverter-common, Pillow, numpy and tract
# 0.23.9 (the crate's tract, Python bindings).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"
args="$*"
runs=20
build=1
while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) build=0; shift ;;
    *) runs="$1"; shift ;;
  esac
done
venv=models/.venv-quantize
if ! [ -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import onnx, onnxruntime, onnxconverter_common, PIL, tract" 2>/dev/null; then
  echo "[quantize] creating venv $venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --upgrade pip
  "$venv/bin/pip" install -q numpy onnx onnxruntime onnxconverter-common pillow tract==0.23.9
fi
out=target/quantize
mkdir -p "$out"
"$venv/bin/python" bench/quantize.py "$out" "$runs"
[ -d node_modules/onnxruntime-web ] || npm install --no-audit --no-fund
if [ "$build" = 1 ] || [ ! -f www/pkg/wasm/simd/fourier_hand_flow_bg.wasm ]; then
  bash scripts/build-wasm.sh
fi
echo "[quantize] tract-wasm and onnxruntime-web (Node), interleaved"
node bench/profile_psi.mjs "$runs" "f32=$out/f32" "int8-static-qdq=$out/int8-static-qdq" \
  "int8-dynamic=$out/int8-dynamic" "f16-storage=$out/f16-storage" > "$out/wasm.json"
"$venv/bin/python" bench/quantize.py --report "$out" "bash bench/quantize.sh${args:+ $args}" > bench/QUANTIZE.md
echo "[quantize] wrote bench/QUANTIZE.md"
