#!/usr/bin/env bash
# The Python package's tests (run by .ci/run after the Rust tests): a venv in
# target/python-venv with maturin, numpy and pytest, the package built and installed from
# ./python with one pip command, then pytest. Needs target/release/clfcert (cargo build
# --release) for the comparisons with the command line.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
# maturin is called by name from the build backend.
export PATH="$PWD/$venv/bin:$PATH"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check "maturin>=1.5,<2" "numpy>=1.21" "pytest>=7"
# What the README tells users to run, with the build tools already in the venv.
"$venv/bin/pip" install --quiet --disable-pip-version-check --no-build-isolation --force-reinstall --no-deps ./python
cargo build --release --quiet --bin clfcert
CLFCERT_BIN="$PWD/target/release/clfcert" "$venv/bin/python" -m pytest -q python/tests
