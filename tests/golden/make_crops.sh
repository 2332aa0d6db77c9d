#!/usr/bin/env bash
# Regenerates tests/data/crops/ (OpenCV's ROI crops of the photos, for tests/psi.rs) with PyPI's
# opencv-python-headless in a venv of its own. Run: bash tests/golden/make_crops.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${FHF_CROPS_VENV:-$here/../../models/.venv-crops}"
# shellcheck source=scripts/python-venv.sh
source "$here/../../scripts/python-venv.sh"
ensure_venv "$venv" crops "opencv-python-headless==${FHF_OPENCV_VERSION:-4.11.0.86}" numpy
"$venv/bin/python" "$here/make_crops.py"
