#!/usr/bin/env bash
# npm test: native core tests, core tests as wasm in Node, the wasm build, the JS API tests
# in Node and the demo page in headless Chromium.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

stage() { echo; echo "==> [test] $*"; }

stage "ensure tools"
bash scripts/ensure-tools.sh

stage "cargo test --all-targets (native)"
flock /tmp/cargo.lock cargo test --all-targets

stage "cargo test --lib --target wasm32-unknown-unknown (core tests under wasm-bindgen-test-runner in Node)"
CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner \
RUSTFLAGS="-C target-feature=+simd128" \
  flock /tmp/cargo.lock cargo test --lib --target wasm32-unknown-unknown

stage "build wasm (www/pkg)"
bash scripts/build-wasm.sh

if [ ! -f www/sample/joints.json ]; then
  stage "synthesise www/sample/joints.json"
  mkdir -p www/sample
  flock /tmp/cargo.lock cargo run --bin fhf -- synth --seconds 8 --fps 30 --seed 1 --two-hands --out www/sample/joints.json
fi

stage "node --test tests/node/"
node --test tests/node/*.test.mjs

stage "node --test tests/browser/"
node --test tests/browser/*.test.mjs

stage "all passed"
