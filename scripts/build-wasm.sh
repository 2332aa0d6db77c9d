#!/usr/bin/env bash
# Builds the wasm core and its JS bindings into www/pkg/ (wasm-bindgen --target web), and copies
# the ONNX models of the hand estimator Ψ (models/psi/*.onnx) and the joint and shape flow networks
# into www/pkg/models/ so the page fetches them package-relatively, and the npm package's Ψ worker
# (package/worker.js, shared.js, clock.js) into www/pkg/.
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

echo "[build-wasm] wasm-bindgen --target web ${WASM_PROFILE:+(profile $profile) }--out-dir www/pkg $wasm"
tmp="$(mktemp -d www/.pkg.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
# the release profile ships without the name section (2.3 MB of function names, 0.55 MB gzipped;
# debug information only: panics keep their messages) and the producers section
strip=()
[ "$profile" = wasm ] && strip=(--remove-name-section --remove-producers-section)
wasm-bindgen --target web "${strip[@]}" --out-dir "$tmp" "$wasm"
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
# the npm package's inference worker and its helpers, so the demo runs Ψ in the same worker: one
# source (package/); only the worker's import of the SIMD bindings moves to where www/pkg has them
sed 's#\./wasm/simd/fourier_hand_flow\.js#./fourier_hand_flow.js#' package/worker.js > "$tmp/worker.js"
grep -q "from './fourier_hand_flow.js'" "$tmp/worker.js" || { echo "[build-wasm] package/worker.js no longer imports ./wasm/simd/fourier_hand_flow.js" >&2; exit 1; }
cp package/shared.js package/clock.js "$tmp/"
chmod 755 "$tmp/models"
rm -rf www/pkg
chmod 755 "$tmp"
mv "$tmp" www/pkg
trap - EXIT
echo "[build-wasm] wrote www/pkg ($(du -h www/pkg/fourier_hand_flow_bg.wasm | cut -f1) wasm, $(du -sh www/pkg/models | cut -f1) models)"
