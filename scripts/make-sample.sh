#!/usr/bin/env bash
# Regenerates the demo's bundled clip www/sample/joints.json: 8 s of synthetic two-hand motion
# of the template at 30 fps with estimator-like noise (seed 1), and its noise-free ground truth.
set -euo pipefail
cd "$(dirname "$0")/.."
flock /tmp/cargo.lock cargo run --quiet --bin fhf -- synth --seconds 8 --fps 30 --seed 1 --two-hands \
  --out www/sample/joints.json
