#!/usr/bin/env bash
# Builds the wasm core and its JS bindings into www/pkg/ (wasm-bindgen --target web), and copies
# the ONNX models of the hand estimator Ψ (models/psi/*.onnx) and the joint and shape flow networks
# into www/pkg/models/ so the page fetches them package-relatively.
#   WASM_PROFILE=<cargo profile>  overrides the profile (default: wasm-dev if Cargo.toml has it,
#                                 else release)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

profile="${WASM_PROFILE:-}"
if [ -z "$profile" ]; then
  if grep -q '^\[profile\.wasm-dev\]' Cargo.toml; then profile=wasm-dev; else profile=release; fi
fi
case "$profile" in
  dev) profile_dir=debug ;;
  *) profile_dir="$profile" ;;
esac
target_dir="${CARGO_TARGET_DIR:-target}"
wasm="$target_dir/wasm32-unknown-unknown/$profile_dir/fourier_hand_flow.wasm"

echo "[build-wasm] cargo build --lib --target wasm32-unknown-unknown --profile $profile (simd128)"
RUSTFLAGS="-C target-feature=+simd128" flock /tmp/cargo.lock \
  cargo build --lib --target wasm32-unknown-unknown --profile "$profile" -p fourier-hand-flow

echo "[build-wasm] wasm-bindgen --target web --out-dir www/pkg $wasm"
tmp="$(mktemp -d www/.pkg.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
wasm-bindgen --target web --out-dir "$tmp" "$wasm"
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
chmod 755 "$tmp/models"
rm -rf www/pkg
chmod 755 "$tmp"
mv "$tmp" www/pkg
trap - EXIT
echo "[build-wasm] wrote www/pkg ($(du -h www/pkg/fourier_hand_flow_bg.wasm | cut -f1) wasm, $(du -sh www/pkg/models | cut -f1) models)"
