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

# house rules: rustfmt (rustfmt.toml), and clippy with warnings as errors (lints in Cargo.toml) natively
# and for wasm32 (the web layer compiles only there). Clippy runs inside the builds below, not as
# `cargo clippy` passes of its own: clippy-driver wraps rustc for this workspace's crate only
# (RUSTC_WORKSPACE_WRAPPER, which is how `cargo clippy` calls it; CLIPPY_ARGS carries its `-D warnings`),
# so every stable cargo build here lints the crate while it compiles it — the native test build
# (--all-targets: lib, bins, tests, benches), the wasm32 core tests, the demo's SIMD wasm build and
# the package's core build. The dependencies are not wrapped, so they are compiled once, for the
# builds; the two `cargo clippy` passes checked every dependency once more (natively and for wasm32),
# 11 of CI's minutes. A lint fails the build that found it, with clippy's message. (fuzz.sh, on
# nightly, unsets both.) FHF_TEST_NO_CLIPPY=1 builds without the wrapper.
stage "cargo fmt --check"
cargo fmt --all -- --check
if [ "${FHF_TEST_NO_CLIPPY:-0}" != 1 ]; then
  RUSTC_WORKSPACE_WRAPPER="$(rustup which clippy-driver)"
  export RUSTC_WORKSPACE_WRAPPER
  export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
fi

stage "cargo test --all-targets (native; clippy -D warnings on the crate as it builds)"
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
stage "cargo test --lib --no-default-features --target wasm32-unknown-unknown (core tests under wasm-bindgen-test-runner in Node; clippy)"
CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner \
RUSTFLAGS="-C target-feature=+simd128" \
  flock /tmp/cargo.lock cargo test --lib --no-default-features --target wasm32-unknown-unknown

stage "build wasm (www/pkg; clippy -D warnings on the wasm32 build with Ψ and the web layer)"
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
