#!/usr/bin/env bash
# Installs what the build and the tests need, idempotently: the wasm32 rust target,
# wasm-bindgen-cli (pinned to the crate's wasm-bindgen), Debian chromium and ffmpeg, and npm packages.
#   --wasm   only what building the wasm needs (the rust target, wasm-bindgen-cli, and the npm
#            packages: www/pkg vendors wasm-feature-detect)
set -euo pipefail
only_wasm=false
[ "${1:-}" = "--wasm" ] && only_wasm=true
cd "$(dirname "${BASH_SOURCE[0]}")/.."

WASM_BINDGEN_VERSION=0.2.130
export PATH="$HOME/.cargo/bin:$PATH"

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

if ! command -v cargo >/dev/null 2>&1; then
  echo "[setup] cargo not found: install Rust (https://rustup.rs) first" >&2
  exit 1
fi

# lists are read whole before matching: `rustup … | grep -q` under pipefail fails when grep's early
# exit kills the writer (SIGPIPE), depending on timing
installed_targets="$(rustup target list --installed 2>/dev/null || true)"
if grep -qx wasm32-unknown-unknown <<<"$installed_targets"; then
  echo "[setup] rust target wasm32-unknown-unknown: present"
else
  echo "[setup] rustup target add wasm32-unknown-unknown"
  rustup target add wasm32-unknown-unknown
fi

# the house rules' tools (npm test runs cargo fmt --check and cargo clippy -D warnings)
installed_components="$(rustup component list --installed 2>/dev/null || true)"
for c in rustfmt clippy; do
  if grep -q "^$c" <<<"$installed_components"; then
    echo "[setup] rust component $c: present"
  else
    echo "[setup] rustup component add $c"
    rustup component add "$c"
  fi
done

have_bindgen="$(wasm-bindgen --version 2>/dev/null | awk '{print $2}' || true)"
if [ "$have_bindgen" = "$WASM_BINDGEN_VERSION" ] && command -v wasm-bindgen-test-runner >/dev/null 2>&1; then
  echo "[setup] wasm-bindgen-cli $WASM_BINDGEN_VERSION: present"
else
  echo "[setup] cargo install wasm-bindgen-cli --version $WASM_BINDGEN_VERSION (found: ${have_bindgen:-none})"
  flock /tmp/cargo.lock cargo install wasm-bindgen-cli --version "$WASM_BINDGEN_VERSION" --force
fi

if [ -d node_modules/playwright-core ] && [ -d node_modules/wasm-feature-detect ]; then
  echo "[setup] node_modules (playwright-core, wasm-feature-detect): present"
elif [ -f package-lock.json ]; then
  echo "[setup] npm ci"
  npm ci --no-audit --no-fund
else
  echo "[setup] npm install"
  npm install --no-audit --no-fund
fi

if $only_wasm; then
  echo "[setup] wasm tools ready"
  exit 0
fi

if [ -x /usr/bin/chromium ]; then
  echo "[setup] chromium: present at /usr/bin/chromium"
else
  echo "[setup] apt-get install -y chromium chromium-driver"
  as_root apt-get update
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y chromium chromium-driver
fi

# ffmpeg makes the tests' media (fake-webcam clip, upload video) and decodes the photos for the
# Node tests of the hand estimator
if command -v ffmpeg >/dev/null 2>&1 && command -v ffprobe >/dev/null 2>&1; then
  echo "[setup] ffmpeg: present at $(command -v ffmpeg)"
else
  echo "[setup] apt-get install -y ffmpeg"
  as_root apt-get update
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y ffmpeg
fi

echo "[setup] tools ready"
