#!/usr/bin/env bash
# Creates .venv (if missing), builds the Rust core into it and installs the Python dependencies
# declared in pyproject.toml with the extras asked for:
#
#   bash scripts/setup.sh [EXTRAS]   # EXTRAS: pyproject extras, comma-separated; `none` for none;
#                                    # default $STEINGRASP_EXTRAS, else `test`
#
# scripts/test.sh (and so CI) asks for `test` (pytest, ruff, torch, MuJoCo, ...), scripts/demo.sh
# for `sim` (MuJoCo, CoACD, trimesh; no torch). Where constraints.txt sits at the repository
# root, every pip install here is held to it: PIP_CONSTRAINT reaches the pip that maturin runs too.
set -euo pipefail
cd "$(dirname "$0")/.."
extras="${1:-${STEINGRASP_EXTRAS:-test}}"
if [ -f constraints.txt ]; then
  export PIP_CONSTRAINT="$PWD/constraints.txt"
fi
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
. .venv/bin/activate
python -m pip install --quiet --upgrade "pip>=23" "maturin>=1.5,<2"
if [ "$extras" = none ]; then
  maturin develop --release --quiet
else
  maturin develop --release --quiet --extras "$extras"
fi
