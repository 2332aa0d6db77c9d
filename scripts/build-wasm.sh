#!/usr/bin/env bash
# Builds the demo's copy of the npm package into www/pkg/: the package's modules (package/*.js,
# index.d.ts) around the SIMD build of the wasm core (wasm/simd/, wasm-bindgen --target web), the
# ONNX models of the hand estimator Ψ (models/psi/*.onnx) and of the joint and shape flow networks
# (models/), and wasm-feature-detect (vendor/, with its licence: the page's import map points the
# package's one bare import there). The same layout as pkg/ (scripts/build-package.sh) less the
# non-SIMD core build, which cannot run Ψ and so cannot run the demo: the demo imports the package
# (www/index.html's import map) and nothing else of the wasm.
#   WASM_PROFILE=<cargo profile>  overrides the profile (default: wasm-dev if Cargo.toml has it,
#                                 else release)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

profile="${WASM_PROFILE:-}"
if [ -z "$profile" ]; then
  if grep -q '^\[profile\.wasm-dev\]' Cargo.toml; then profile=wasm-dev; else profile=release; fi
fi
# shellcheck source=scripts/wasm-profile.sh
source scripts/wasm-profile.sh
target_dir="${CARGO_TARGET_DIR:-target}"
wasm="$target_dir/wasm32-unknown-unknown/$profile_dir/fourier_hand_flow.wasm"

echo "[build-wasm] cargo build --lib --target wasm32-unknown-unknown --profile $profile (simd128)"
RUSTFLAGS="-C target-feature=+simd128" flock /tmp/cargo.lock \
  cargo build --lib --target wasm32-unknown-unknown --profile "$profile" -p fourier-hand-flow

echo "[build-wasm] wasm-bindgen --target web ${WASM_PROFILE:+(profile $profile) }--out-dir www/pkg/wasm/simd $wasm"
tmp="$(mktemp -d www/.pkg.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
wasm-bindgen --target web "${strip[@]}" --out-dir "$tmp/wasm/simd" "$wasm"
mkdir -p "$tmp/models"
for m in palm_detection_full palm_detection_lite hand_landmark_full hand_landmark_lite; do
  if [ ! -f "models/psi/$m.onnx" ]; then
    echo "[build-wasm] models/psi/$m.onnx is missing (models/psi/convert.sh makes it)" >&2
    exit 1
  fi
  cp "models/psi/$m.onnx" "$tmp/models/"
done
cp models/psi/LICENSE-mediapipe-Apache-2.0.txt "$tmp/models/"
# the learned joint and shape flow networks (ours, trained by models/*/train.py)
for m in joint_flow shape_flow; do
  if [ ! -f "models/$m/$m.onnx" ]; then
    echo "[build-wasm] models/$m/$m.onnx is missing (models/$m/README.md says how to train it)" >&2
    exit 1
  fi
  cp "models/$m/$m.onnx" "$tmp/models/"
done
# the package's modules: one source (package/), the same files as pkg/
cp package/*.js package/index.d.ts package/three.d.ts "$tmp/"
# the package's one dependency, for the page's import map (npm ci installed it)
wfd=node_modules/wasm-feature-detect
if [ ! -f "$wfd/dist/esm/index.js" ]; then
  echo "[build-wasm] $wfd is missing: run npm ci first" >&2
  exit 1
fi
mkdir -p "$tmp/vendor/wasm-feature-detect"
cp "$wfd/dist/esm/index.js" "$wfd/LICENSE" "$wfd/package.json" "$tmp/vendor/wasm-feature-detect/"
chmod -R a+rX "$tmp"
rm -rf www/pkg
mv "$tmp" www/pkg
trap - EXIT
echo "[build-wasm] wrote www/pkg ($(du -h www/pkg/wasm/simd/fourier_hand_flow_bg.wasm | cut -f1) wasm, $(du -sh www/pkg/models | cut -f1) models)"
