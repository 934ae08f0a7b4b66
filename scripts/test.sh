#!/usr/bin/env bash
# The test command of the README: builds everything (scripts/setup.sh with the `test` extra),
# then runs the Rust and Python test suites.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --check # no build needed: fail before the long setup
bash scripts/setup.sh test
. .venv/bin/activate
# The pins of scripts/setup.sh hold for the pip installs of the tests too (tests/test_wheel.py).
if [ -f constraints.txt ]; then
  export PIP_CONSTRAINT="$PWD/constraints.txt"
fi
# Lints first: they are quick and fail fast.
ruff check python tests studies benches scripts
ruff format --check python tests studies benches scripts
# --release: clippy then reuses the proc macros and build scripts that setup.sh's release build
# compiled (the dev profile would build them again, at opt-level 3 through its package."*").
cargo clippy --release --all-targets --features python --quiet -- -D warnings
cargo test --release --quiet
python -m pytest -q --durations=20
# The wheel on its own: built, installed into a fresh venv without torch or MuJoCo, it plans.
python -m pytest -q -m slow tests/test_wheel.py
