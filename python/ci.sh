#!/usr/bin/env bash
# Builds the Python package `qpdw` in a fresh virtual environment and runs its tests.
# Needs only the Rust toolchain and CPython ≥ 3.10 (python3, or $PYTHON); reaches PyPI
# for maturin, gymnasium, numpy, pytest, ray (the sweep's local-cluster test) and cma
# (the pycma test). The venv lives in $QPDW_VENV (default python/.venv) and is recreated
# on every run.
set -euo pipefail
cd "$(dirname "$0")"
PY="${PYTHON:-python3}"
VENV="${QPDW_VENV:-$PWD/.venv}"

# The PyO3 glue is behind the crate's `python` feature, which the workspace-wide
# `cargo clippy` does not enable: lint it here.
cargo clippy -p qpdw-py --features python --all-targets --quiet -- -D warnings

"$PY" -m venv --clear "$VENV"
# The maturin build backend runs the `maturin` executable from PATH.
export PATH="$VENV/bin:$PATH"
"$VENV/bin/python" -m pip install --quiet "maturin>=1.9.4,<2" "gymnasium>=1.0" numpy pytest \
  "ray>=2.9" "cma>=3"
# The build backend is already in the venv: no isolated build env to download it again.
"$VENV/bin/python" -m pip install --quiet --no-build-isolation .
# Run from tests/ so that the source tree's qpdw/ (without the compiled module) does not
# shadow the installed package.
cd tests
# Ray and pycma are installed above: their tests must run, not skip.
QPDW_TEST_RAY=1 QPDW_TEST_CMA=1 "$VENV/bin/python" -m pytest -q -p no:cacheprovider .
