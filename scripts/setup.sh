#!/usr/bin/env bash
# Creates .venv (if missing), installs the Python dependencies and builds the Rust core into it.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
. .venv/bin/activate
python -m pip install --quiet --upgrade "pip>=23" "maturin>=1.5,<2"
python -m pip install --quiet "numpy>=1.26,<3" "matplotlib>=3.8,<4" "tqdm>=4.66,<5" \
  "plyfile>=1.0,<2" "trimesh>=4.4,<6" "scipy>=1.11,<2" "pytest>=8,<10" "ruff>=0.6"
maturin develop --release --quiet
