#!/usr/bin/env bash
# Runs every test: the Rust suite (unit, integration, doc tests; with and without the
# default features), the packaging checks (rustdoc, cargo publish --dry-run, the abi3
# wheel and the sdist) and the Python suite, including the cross-checks against Pinocchio
# and the Robotics Toolbox for Python. Sets up everything it needs in .venv on first use.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never
# A fresh clone builds everything once: incremental caches would only take disk space.
if [ -n "${CI:-}" ]; then export CARGO_INCREMENTAL=0; fi
step() { printf '\n== %s\n' "$*"; }

echo "disk: $(df -h . | tail -1)"

step "Python environment (.venv)"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install -q --disable-pip-version-check \
  "maturin>=1.9.4,<2" numpy pytest pytest-timeout hypothesis mypy pin example-robot-data "roboticstoolbox-python==1.5.0" \
  "dask[array,distributed]" joblib sympy matplotlib pillow sphinx scipy viser pycollada \
  furo sphinx-gallery sphinx-mathjax-offline mujoco gymnasium dm_control
# JAX and PyTorch for robodyn.jax and robodyn.torch (PyPI's torch wheel brings the CUDA
# libraries, several GB: not cached).
.venv/bin/python -m pip install -q --disable-pip-version-check --no-cache-dir jax torch
# Headless Chromium for the browser tests of robodyn.viewer and of the documentation.
if ! command -v chromium >/dev/null; then
  apt-get update -qq && apt-get install -y -qq chromium >/dev/null
fi

step "Rust suite (default features, and the urdf-rs door swept over example-robot-data's URDFs)"
ROBODYN_URDF_DIR="$(.venv/bin/python -c 'import os, sysconfig
print(os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots"))')" \
  cargo test --quiet --features urdf-rs
# The serde representation of the model (off by default; the bindings enable it).
cargo test --quiet --features serde --test serde
cargo build --quiet --benches

step "Rust suite (default-features = false)"
cargo test --quiet --no-default-features

step "Core crate: an rlib without pyo3; without default features neither rayon nor urdf-rs"
.venv/bin/python scripts/check_crate.py

step "rustdoc (warnings denied; all features, as docs.rs builds it)"
RUSTDOCFLAGS="-D warnings" cargo doc --quiet --no-deps --all-features

step "cargo publish --dry-run (packages the core crate and builds the package)"
# CI runs on a clean clone, where the check is strict. A developer's run tests work in
# progress, not yet committed: there the package is built from the working tree.
dirty=()
if [ -z "${CI:-}" ]; then dirty=(--allow-dirty); fi
cargo publish --quiet --dry-run "${dirty[@]}"

step "abi3 wheel (built once: installed into .venv for the suite and into a clean venv)"
# A stale extension module in the source tree would shadow the installed one.
rm -f python/robodyn/_robodyn*.so
rm -rf target/wheels/ci
.venv/bin/maturin build --release --quiet --out target/wheels/ci
wheel=$(ls target/wheels/ci/robodyn-*.whl)
case "$(basename "$wheel")" in
  *-cp310-abi3-*.whl) echo "wheel: $(basename "$wheel")" ;;
  *) echo "expected a cp310-abi3 wheel, got $(basename "$wheel")" >&2; exit 1 ;;
esac
.venv/bin/python -m pip install -q --disable-pip-version-check --force-reinstall --no-deps "$wheel"
rm -rf target/clean-venv
python3 -m venv target/clean-venv
target/clean-venv/bin/python -m pip install -q --disable-pip-version-check "$wheel"
(cd target && clean-venv/bin/python ../scripts/smoke_test.py && clean-venv/bin/robodyn --version)

step "sdist (contents)"
rm -rf target/sdist
.venv/bin/maturin sdist --out target/sdist >/dev/null
.venv/bin/python scripts/check_sdist.py target/sdist/robodyn-*.tar.gz

step "Documentation (Sphinx, warnings are errors; the gallery runs examples/*.py)"
# Built before the Python suite, which runs the guide's code and opens the built site
# offline in headless Chromium (tests/python/test_docs_site.py).
rm -rf target/docs docs/gallery
.venv/bin/python -m sphinx -W --keep-going -q -b html docs target/docs

step "Python suite"
# The JAX, PyTorch, viewer and documentation-site tests fail here, rather than skip, when
# their package (or Chromium, or the built site) is missing.
ROBODYN_REQUIRE_OPTIONAL=1 .venv/bin/python -m pytest tests/python -q

step "Python suite against the oldest numpy that pyproject.toml allows (a second venv)"
# The Pinocchio and Toolbox cross-checks need a newer numpy themselves: without pin and
# roboticstoolbox installed there, they skip (as do the Dask tests).
oldest=$(python3 -c 'import re, tomllib
deps = tomllib.load(open("pyproject.toml", "rb"))["project"]["dependencies"]
print(next(re.fullmatch(r"numpy>=([0-9.]+)", d).group(1) for d in deps if d.startswith("numpy")))')
rm -rf target/oldest-numpy-venv
python3 -m venv target/oldest-numpy-venv
target/oldest-numpy-venv/bin/python -m pip install -q --disable-pip-version-check \
  "numpy==$oldest" pytest pytest-timeout "$wheel"
target/oldest-numpy-venv/bin/python -c 'import numpy; print("numpy", numpy.__version__)'
target/oldest-numpy-venv/bin/python -m pytest tests/python -q -p no:cacheprovider

step "Portability: the wheel imports and computes on older x86-64 CPUs (qemu-x86_64)"
# The wheel built here (on any CPU) runs under emulated CPUs: Haswell takes the AVX2 + FMA
# kernels, Nehalem the baseline; a batched call agrees with this machine's result.
if [ "$(uname -m)" = x86_64 ]; then
  if ! command -v qemu-x86_64 >/dev/null; then
    apt-get update -qq && apt-get install -y -qq qemu-user >/dev/null
  fi
  portable="$(mktemp -d)"
  .venv/bin/python scripts/check_portable.py save "$portable/expected.npz"
  qemu-x86_64 -cpu Haswell .venv/bin/python scripts/check_portable.py check "$portable/expected.npz" avx2+fma
  qemu-x86_64 -cpu Nehalem .venv/bin/python scripts/check_portable.py check "$portable/expected.npz" baseline
  rm -rf "$portable"
fi
