#!/usr/bin/env bash
# npm test: native core tests, core tests as wasm in Node, the wasm build, the JS API tests
# in Node and the demo page in headless Chromium.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

# each stage line says how long the one before it took, so a CI log shows where the time goes
stage_name=""; stage_start=$SECONDS
stage() {
  [ -n "$stage_name" ] && echo "[test] $stage_name: $((SECONDS - stage_start)) s"
  stage_name="$1"; stage_start=$SECONDS
  echo; echo "==> [test] $*"
}

stage "ensure tools"
bash scripts/ensure-tools.sh

# house rules: rustfmt (rustfmt.toml) and clippy with warnings as errors (lints in Cargo.toml), natively
# and for wasm32 (the web layer compiles only there)
stage "cargo fmt --check; cargo clippy -D warnings (native and wasm32)"
cargo fmt --all -- --check
flock /tmp/cargo.lock cargo clippy --all-targets -- -D warnings
RUSTFLAGS="-C target-feature=+simd128" flock /tmp/cargo.lock cargo clippy --lib --target wasm32-unknown-unknown -- -D warnings

stage "cargo test --all-targets (native)"
flock /tmp/cargo.lock cargo test --all-targets

# fuzzing the parsers (scripts/fuzz.sh: nightly + cargo-fuzz, installed when missing): on in CI
# (.ci/run sets FHF_FUZZ=1, FHF_FUZZ_SECONDS=20), off by default locally
if [ "${FHF_FUZZ:-0}" = 1 ]; then
  stage "fuzz the parsers (${FHF_FUZZ_SECONDS:-20} s per target)"
  bash scripts/fuzz.sh "${FHF_FUZZ_SECONDS:-20}"
fi

stage "joint flow network smoke: synthetic data → PyTorch steps → ONNX → tract"
bash scripts/smoke-joint-flow.sh

# the core (math) tests under wasm; Ψ's tract path is tested in wasm through the package (tests/node)
stage "cargo test --lib --no-default-features --target wasm32-unknown-unknown (core tests under wasm-bindgen-test-runner in Node)"
CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner \
RUSTFLAGS="-C target-feature=+simd128" \
  flock /tmp/cargo.lock cargo test --lib --no-default-features --target wasm32-unknown-unknown

stage "build wasm (www/pkg)"
bash scripts/build-wasm.sh

if [ ! -f www/sample/joints.json ]; then
  stage "synthesise www/sample/joints.json"
  mkdir -p www/sample
  bash scripts/make-sample.sh
fi

# the npm package: the same SIMD build plus the non-SIMD core build (its own target dir, incremental), fast profile
stage "build the npm package (pkg/: SIMD and non-SIMD wasm, models)"
WASM_PROFILE=wasm-dev bash scripts/build-package.sh

# house rule: the package's types (pkg/index.d.ts and the wasm-bindgen declarations it imports)
# under tsc --strict, through a client that uses every part of the API (tests/types/client.ts)
stage "tsc --strict -p tests/types (the npm package's types); tsc over the examples (checkJs)"
node_modules/.bin/tsc -p tests/types
node_modules/.bin/tsc -p tests/types/tsconfig.examples.json

# both JS suites run even when the first fails, so one run shows every failure
failed=()
stage "node --test tests/node/ (wasm API and npm package in Node)"
node --test tests/node/*.test.mjs || failed+=("tests/node")

stage "node --test tests/browser/ (demo page and three.js example in headless Chromium)"
node --test tests/browser/*.test.mjs || failed+=("tests/browser")

if [ "${#failed[@]}" -gt 0 ]; then
  stage "FAILED: ${failed[*]} (total $SECONDS s)"
  exit 1
fi
stage "all passed (total $SECONDS s)"
