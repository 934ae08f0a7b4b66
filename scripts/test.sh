#!/usr/bin/env bash
# The test command of the README: builds everything, then runs the Rust and Python test suites.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
# Lints first: they are quick and fail fast.
ruff check python tests studies benches scripts
ruff format --check python tests studies benches scripts
cargo fmt --check
cargo clippy --all-targets --features python --quiet -- -D warnings
cargo test --release --quiet
python -m pytest -q
# The wheel on its own: built, installed into a fresh venv without torch or MuJoCo, it plans.
python -m pytest -q -m slow tests/test_wheel.py
