#!/usr/bin/env bash
# Builds the npm package `fourier-hand-flow` into pkg/ (gitignored), ready for `cd pkg && npm publish`:
#   index.js (re-exports), core.js, template.js, frames.js, handflow.js, fit.js, mediapipe.js,
#   tracker.js, pool.js, stream.js, flow_worker.js, clock.js, shared.js, worker.js, index.d.ts   the high-level API (package/)
#   wasm/simd/fourier_hand_flow{.js,.d.ts,_bg.wasm}   everything (Ψ, learned networks, fit, sampling),
#                                                     built with -C target-feature=+simd128
#   wasm/core/fourier_hand_flow{.js,.d.ts,_bg.wasm}   without SIMD: the core (LPF fit, sampling, meshes,
#                                                     bone matrices), --no-default-features (no Ψ/tract)
#   models/       Ψ's ONNX models + licence, joint_flow.onnx, shape_flow.onnx (when
#                 models/shape_flow/shape_flow.onnx exists)
#   package.json, README.md
# init() picks a build by feature detection. The non-SIMD build cannot hold Ψ: tract enables
# rustfft's wasm SIMD kernels, zlib-rs and simd-adler32 carry simd128 functions, and LLVM's wasm
# backend gives every function of a codegen unit the unit's features, so a non-SIMD build with
# tract is full of SIMD instructions and does not validate without SIMD (wasm-validate
# --disable-simd, run below when wabt is installed, checks the core build).
# The core build has a target directory of its own (target/nosimd: other RUSTFLAGS and features),
# so neither build invalidates the other; the SIMD build is the same as scripts/build-wasm.sh's.
#   WASM_PROFILE=<cargo profile>  default wasm (fat LTO; "s" but opt-level 3 for this crate, tract-linalg, tract-core); wasm-small: all "s"; tests use wasm-dev
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

profile="${WASM_PROFILE:-wasm}"
# shellcheck source=scripts/wasm-profile.sh
source scripts/wasm-profile.sh
simd_dir="${CARGO_TARGET_DIR:-target}"
core_dir="$simd_dir/nosimd"
simd_wasm="$simd_dir/wasm32-unknown-unknown/$profile_dir/fourier_hand_flow.wasm"
core_wasm="$core_dir/wasm32-unknown-unknown/$profile_dir/fourier_hand_flow.wasm"
build=(cargo build --lib --target wasm32-unknown-unknown --profile "$profile" -p fourier-hand-flow)

echo "[build-package] SIMD build: ${build[*]} (simd128)"
RUSTFLAGS="-C target-feature=+simd128" flock /tmp/cargo.lock "${build[@]}"
echo "[build-package] core build: ${build[*]} --no-default-features (no SIMD; CARGO_TARGET_DIR=$core_dir)"
RUSTFLAGS="" CARGO_TARGET_DIR="$core_dir" flock /tmp/cargo.lock "${build[@]}" --no-default-features

tmp="$(mktemp -d pkg.tmp.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
out="$tmp/pkg"
mkdir -p "$out/wasm" "$out/models"
wasm-bindgen --target web "${strip[@]}" --out-dir "$out/wasm/simd" "$simd_wasm"
wasm-bindgen --target web "${strip[@]}" --out-dir "$out/wasm/core" "$core_wasm"
if command -v wasm-validate >/dev/null 2>&1; then
  # the core build must run where there is no SIMD at all (wabt's validator without the proposal)
  if ! wasm-validate --disable-simd "$out/wasm/core/fourier_hand_flow_bg.wasm"; then
    echo "[build-package] the core (non-SIMD) build has SIMD instructions" >&2
    exit 1
  fi
  echo "[build-package] wasm-validate --disable-simd: the core build is valid without SIMD"
fi

for m in palm_detection_full palm_detection_lite hand_landmark_full hand_landmark_lite; do
  if [ ! -f "models/psi/$m.onnx" ]; then
    echo "[build-package] models/psi/$m.onnx is missing (models/psi/convert.sh makes it)" >&2
    exit 1
  fi
  cp "models/psi/$m.onnx" "$out/models/"
done
cp models/psi/LICENSE-mediapipe-Apache-2.0.txt "$out/models/"
if [ ! -f models/joint_flow/joint_flow.onnx ]; then
  echo "[build-package] models/joint_flow/joint_flow.onnx is missing (models/joint_flow/README.md says how to train it)" >&2
  exit 1
fi
cp models/joint_flow/joint_flow.onnx "$out/models/"
if [ -f models/shape_flow/shape_flow.onnx ]; then
  cp models/shape_flow/shape_flow.onnx "$out/models/"
else
  echo "[build-package] note: models/shape_flow/shape_flow.onnx is not there yet: the package ships without it (fit method \"full\" reports that)"
fi

cp package/*.js package/index.d.ts package/three.d.ts package/README.md "$out/"
# the licence texts: the package's own (MIT OR Apache-2.0), and the WebXR generic hand's MIT notice
# (the template compiled into the wasm is made from it); MediaPipe's Apache-2.0 is beside the models
cp LICENSE-MIT LICENSE-APACHE "$out/"
cp models/template/LICENSE-webxr-input-profiles.md "$out/LICENSE-webxr-input-profiles.md"
# package.json: the template with the repository's version and wasm-feature-detect range, and the
# repository's address for repository / homepage / bugs: FHF_REPOSITORY_URL (https://host/owner/name),
# else the git remote "origin" when it is an https or git@ URL; without either they are left out
# (npm publish still works; say where the code lives before publishing)
repo_url="${FHF_REPOSITORY_URL:-$(git remote get-url origin 2>/dev/null || true)}"
node -e '
  const fs = require("fs");
  const root = JSON.parse(fs.readFileSync("package.json", "utf8"));
  const pkg = JSON.parse(fs.readFileSync("package/package.json", "utf8"));
  pkg.version = root.version;
  pkg.dependencies["wasm-feature-detect"] = root.dependencies["wasm-feature-detect"];
  let url = process.argv[2] || "";
  const ssh = url.match(/^git@([^:]+):(.+?)(\.git)?$/);
  if (ssh) url = `https://${ssh[1]}/${ssh[2]}`;
  url = url.replace(/\.git$/, "");
  if (/^https:\/\/[^/]+\/.+/.test(url)) {
    pkg.repository = { type: "git", url: `git+${url}.git` };
    pkg.homepage = `${url}#readme`;
    pkg.bugs = { url: `${url}/issues` };
  } else if (url) {
    console.error(`[build-package] note: ${url} is not an https or git@ repository URL: repository/homepage/bugs left out`);
  } else {
    console.error("[build-package] note: no FHF_REPOSITORY_URL and no git remote: repository/homepage/bugs left out");
  }
  fs.writeFileSync(process.argv[1], JSON.stringify(pkg, null, 2) + "\n");
' "$out/package.json" "$repo_url"

chmod -R a+rX "$out"
rm -rf pkg
mv "$out" pkg
rm -rf "$tmp"
trap - EXIT

size() { stat -c %s "$1"; }
gz() { gzip -9 -c "$1" | wc -c; }
for f in simd core; do
  echo "[build-package] pkg/wasm/$f/fourier_hand_flow_bg.wasm: $(size "pkg/wasm/$f/fourier_hand_flow_bg.wasm") bytes, $(gz "pkg/wasm/$f/fourier_hand_flow_bg.wasm") gzipped"
done
echo "[build-package] wrote pkg/ (profile $profile): $(du -sh pkg | cut -f1); npm pack --dry-run lists:"
(cd pkg && npm pack --dry-run --json 2>/dev/null | node -e '
  const [r] = JSON.parse(require("fs").readFileSync(0, "utf8"));
  for (const f of r.files) console.log(`  ${String(f.size).padStart(10)}  ${f.path}`);
  console.log(`  packed ${r.size} bytes, unpacked ${r.unpackedSize} bytes, ${r.entryCount} files`);
')
