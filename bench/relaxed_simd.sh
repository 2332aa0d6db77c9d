#!/usr/bin/env bash
# Builds the wasm core twice, +simd128 (www/pkg's build) and +simd128,+relaxed-simd (its own target
# dir, target/relaxed), and times each Ψ model in both, interleaved (bench/relaxed_simd.mjs).
#   bash bench/relaxed_simd.sh [RUNS]   (WASM_PROFILE: default wasm-dev; a cold relaxed build is ~12 min here)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"
profile="${WASM_PROFILE:-wasm-dev}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
build=(cargo build --lib --target wasm32-unknown-unknown --profile "$profile" -p fourier-hand-flow)
RUSTFLAGS="-C target-feature=+simd128" flock /tmp/cargo.lock "${build[@]}"
RUSTFLAGS="-C target-feature=+simd128,+relaxed-simd" CARGO_TARGET_DIR=target/relaxed flock /tmp/cargo.lock "${build[@]}"
wasm-bindgen --target web --out-dir "$out/simd" "target/wasm32-unknown-unknown/$profile/fourier_hand_flow.wasm"
wasm-bindgen --target web --out-dir "$out/relaxed" "target/relaxed/wasm32-unknown-unknown/$profile/fourier_hand_flow.wasm"
node --experimental-wasm-relaxed-simd bench/relaxed_simd.mjs "$out/simd" "$out/relaxed" "${1:-20}"
