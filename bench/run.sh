#!/usr/bin/env bash
# Benchmarks Ψ and the learned flow stages side by side in one run and writes BENCHMARKS.md:
#   tract native (cargo bench --bench psi / --bench flow), tract wasm+simd128 in Node, onnxruntime
#   (PyPI, 1 thread), onnxruntime-web (npm, wasm backend, 1 thread), on the same ONNX files; then the
#   demo page in headless Chromium (bench/browser_bench.mjs: load, playback, live tracking; bench/live_trace.mjs:
#   a trace of one live second; bench/live.mjs: issue #14's live benchmark lines), and the per-node
#   profile of the Ψ models (bench/profile.sh → bench/PROFILE.md).
# Run from the repository root: bash bench/run.sh [RUNS]   (default 30 runs per measurement)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"
runs="${1:-30}"
out="$(mktemp -d)"
venv="${FHF_BENCH_VENV:-models/.venv-bench}"
# shellcheck source=scripts/python-venv.sh
source scripts/python-venv.sh
ensure_venv "$venv" bench onnxruntime numpy
[ -d node_modules/onnxruntime-web ] || npm install --no-audit --no-fund
echo "[bench] building the release wasm (profile wasm)"
WASM_PROFILE=wasm bash scripts/build-wasm.sh
echo "[bench] tract native"
# one build of both benches first: separate invocations raced the lib's two panic strategies
flock /tmp/cargo.lock cargo bench --quiet --no-run --bench psi --bench flow
FHF_BENCH_RUNS="$runs" flock /tmp/cargo.lock cargo bench --quiet --bench psi > "$out/native.json"
echo "[bench] flow stages, tract native"
FHF_BENCH_RUNS="$runs" flock /tmp/cargo.lock cargo bench --quiet --bench flow > "$out/flow_native.json"
echo "[bench] onnxruntime (Python)"
"$venv/bin/python" bench/ort_bench.py "$runs" > "$out/ort.json"
echo "[bench] tract wasm + onnxruntime-web (Node)"
node bench/wasm_bench.mjs "$runs" > "$out/wasm.json"
# before the other browser runs: after them the machine is still busy for a while (its landmark
# lines came out 1.7-1.9x slower than on their own, 2026-12-18)
echo "[bench] the live benchmark (node bench/live.mjs: Ψ models side by side, then the demo live)"
node bench/live.mjs "$runs" > "$out/live.txt"
echo "[bench] the demo in headless Chromium (load, playback, live tracking)"
[ -f www/sample/joints.json ] || bash scripts/make-sample.sh
node bench/browser_bench.mjs > "$out/browser.json"
echo "[bench] where the main thread's time goes while live (a Chromium trace of one live second, lead 150 ms)"
node bench/live_trace.mjs --lead-ms 150 > "$out/live_trace.json"
echo "[bench] where Ψ's time goes, node by node (bash bench/profile.sh → bench/PROFILE.md)"
bash bench/profile.sh "$runs" --no-build
ls -l www/pkg/wasm/simd/fourier_hand_flow_bg.wasm | awk '{print $5}' > "$out/wasm_bytes"
gzip -9 -c www/pkg/wasm/simd/fourier_hand_flow_bg.wasm | wc -c > "$out/wasm_gz_bytes"
python3 bench/report.py "$out" "bash bench/run.sh $runs" > BENCHMARKS.md
echo "[bench] wrote BENCHMARKS.md"
cat BENCHMARKS.md
