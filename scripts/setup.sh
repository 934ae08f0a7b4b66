#!/usr/bin/env bash
# Creates .venv (if missing), builds the Rust core into it and installs the Python dependencies
# declared in pyproject.toml (with the `test` extra).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
. .venv/bin/activate
python -m pip install --quiet --upgrade "pip>=23" "maturin>=1.5,<2"
maturin develop --release --quiet --extras test
