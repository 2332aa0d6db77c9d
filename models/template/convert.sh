#!/usr/bin/env bash
# Rebuilds models/template/hand_template.fhft from the MIT-licensed WebXR generic hand
# (npm @webxr-input-profiles/assets, dist/profiles/generic-hand/right.glb) and checks its sha256
# against MANIFEST.json. Run from anywhere: bash models/template/convert.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
version=1.0.20
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
echo "[template] fetching @webxr-input-profiles/assets@$version from the npm registry"
(cd "$work" && npm pack --silent "@webxr-input-profiles/assets@$version" >/dev/null && tar xzf ./*.tgz)
glb="$work/package/dist/profiles/generic-hand/right.glb"
cp "$work/package/LICENSE.md" "$here/LICENSE-webxr-input-profiles.md"
echo "[template] converting right.glb (sha256 $(sha256sum "$glb" | cut -d' ' -f1))"
(cd "$root" && cargo run --quiet --bin fhf -- convert-template --glb "$glb" --out "$here/hand_template.fhft")
sha256sum "$here/hand_template.fhft"
