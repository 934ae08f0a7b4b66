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
# The wheel on its own: built, installed into a fresh venv without torch or MuJoCo, it plans.
# It runs here, while setup.sh's release build is current: maturin build then reuses it. After
# clippy (whose build scripts run without maturin's PYO3_* variables) or cargo test (which
# writes its own build of the cdylib, without the python feature, to the same file) it would
# compile the core again.
python -m pytest -q -m slow tests/test_wheel.py
# --release: clippy then reuses the proc macros and build scripts of the release build (the dev
# profile would build them again, at opt-level 3 through its package."*").
cargo clippy --release --all-targets --features python --quiet -- -D warnings
cargo test --release --quiet
python -m pytest -q --durations=20
