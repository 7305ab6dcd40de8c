#!/usr/bin/env bash
# Builds delmesh, installs the benchmark's peers (trimesh, numpy) into bench/.venv, runs run.py.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p delmesh-cli
[ -x bench/.venv/bin/python ] || python3 -m venv bench/.venv
bench/.venv/bin/python -m pip install --quiet --disable-pip-version-check numpy trimesh scipy
bench/.venv/bin/python bench/core/run.py
