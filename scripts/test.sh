#!/usr/bin/env bash
# Runs every test of the project: the Rust workspace, then the Python package in a local venv.
# Installs what it needs from the package registries (crates.io, PyPI) on first use.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ ! -d ../shared/meshes ]; then
  echo "SKIP: ../shared/meshes is absent: the tests that read the public test meshes skip them"
fi

echo "== Rust tests"
if cargo nextest --version >/dev/null 2>&1; then
  cargo nextest run --workspace --exclude delmesh-py --no-fail-fast
else
  echo "(cargo-nextest not found: using cargo test)"
  cargo test --workspace --exclude delmesh-py --no-fail-fast
fi

echo "== Python tests"
venv=.venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r crates/delmesh-py/requirements-test.txt
# maturin develop builds the extension and installs the package into the venv.
VIRTUAL_ENV="$PWD/$venv" "$venv/bin/maturin" develop --release --quiet -m crates/delmesh-py/Cargo.toml
"$venv/bin/python" -m pytest -q crates/delmesh-py/tests
