#!/usr/bin/env bash
# Profiles the Ψ models in tract node by node, natively (cargo bench --bench psi with FHF_PROFILE)
# and in wasm (bench/profile_psi.mjs on the release wasm build, onnxruntime-web beside it), and
# writes bench/PROFILE.md (bench/profile_report.py): issue #14's "where the time goes".
#   bash bench/profile.sh [RUNS] [--baseline DIR] [--no-build]
#     RUNS        runs per measurement (default 20)
#     --baseline  also profile the models in DIR (e.g. the tf2onnx output before models/psi/rewrite.py),
#                 side by side in the same run
#     --no-build  keep www/pkg as it is (else the release wasm, profile `wasm`, is built first)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"
args="$*"
runs=20
baseline=""
build=1
while [ $# -gt 0 ]; do
  case "$1" in
    --baseline) baseline="$(cd "$2" && pwd)"; shift 2 ;;
    --no-build) build=0; shift ;;
    *) runs="$1"; shift ;;
  esac
done
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
[ -d node_modules/onnxruntime-web ] || npm install --no-audit --no-fund
if [ "$build" = 1 ]; then
  echo "[profile] building the release wasm (profile wasm)"
  WASM_PROFILE=wasm bash scripts/build-wasm.sh
fi
flock /tmp/cargo.lock cargo bench --quiet --no-run --bench psi
dirs=("shipped=$PWD/models/psi")
[ -n "$baseline" ] && dirs+=("baseline=$baseline")
echo "[profile] tract native (${dirs[*]})"
FHF_PROFILE="$(IFS=,; echo "${dirs[*]}")" FHF_BENCH_RUNS="$runs" flock /tmp/cargo.lock cargo bench --quiet --bench psi > "$out/native.json"
echo "[profile] tract wasm + onnxruntime-web (Node)"
node bench/profile_psi.mjs "$runs" "${dirs[@]}" > "$out/wasm.json"
python3 bench/profile_report.py "$out" "bash bench/profile.sh${args:+ $args}" > bench/PROFILE.md
echo "[profile] wrote bench/PROFILE.md"
