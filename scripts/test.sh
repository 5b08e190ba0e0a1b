#!/usr/bin/env bash
# Runs every test: the Rust suite (unit, integration, doc tests) and the Python suite,
# including the cross-checks against Pinocchio and the Robotics Toolbox for Python.
# Sets up everything it needs in .venv on first use.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install -q --disable-pip-version-check \
  "maturin>=1.9.4,<2" numpy pytest mypy pin example-robot-data "roboticstoolbox-python==1.5.0"
# A stale extension module in the source tree would shadow the fresh build.
rm -f python/robodyn/_robodyn*.so
.venv/bin/maturin develop --release --quiet
cargo test --quiet
cargo build --quiet --benches
.venv/bin/python -m pytest tests/python -q
