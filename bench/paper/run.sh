#!/usr/bin/env bash
# Reproduces the paper's section 4 (Table 1, Figures 8-11) with delmesh.
#
#   bash bench/paper/run.sh          (from anywhere; a fresh checkout is enough)
#
# Builds the `delmesh` CLI and the Python package in release, installs the bench-only Python
# dependencies from PyPI into bench/.venv, and regenerates bench/paper/results/ (see
# results/README.md for what each file is and the machine it was made on). A dependency that
# does not install is reported with a SKIP line and the parts that need it are skipped; the
# shared meshes are read from ../shared/meshes (relative to the repo root) and skipped visibly
# when absent. Environment: CARGO_TARGET_DIR (default ./target), PYTHON (default python3).
# Time on the shared 2-core machine: about 1-2 min with a warm target dir; a cold one adds the
# compilation (measured 2026-12-12 while other jobs built: 5m40s CLI, 4m00s Python package).
set -uo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
results="$root/bench/paper/results"
mkdir -p "$results"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
py="${PYTHON:-python3}"
venv="$root/bench/.venv"
log="$results/run.log"
: > "$log"
say() { echo "$*" | tee -a "$log"; }
t_start=$(date +%s)
steps=()
step_time() { steps+=("$1=$(( $(date +%s) - $2 ))"); }

t=$(date +%s)
say "== build: cargo build --release -p delmesh-cli"
cargo build --release -p delmesh-cli 2>&1 | tail -n 3 | tee -a "$log"
[ "${PIPESTATUS[0]}" -eq 0 ] || { say "FAILED: cargo build"; exit 1; }
step_time build_cli "$t"

t=$(date +%s)
say "== venv: $venv"
if [ ! -x "$venv/bin/python" ]; then
  "$py" -m venv "$venv" || { say "FAILED: python venv"; exit 1; }
fi
vpy="$venv/bin/python"
"$vpy" -m pip install -q --upgrade pip >/dev/null 2>&1 || true
"$vpy" -m pip install -q maturin numpy 2>&1 | tee -a "$log"
[ "${PIPESTATUS[0]}" -eq 0 ] || { say "FAILED: pip install maturin numpy (both required)"; exit 1; }
say "== build: maturin develop --release -m crates/delmesh-py/Cargo.toml"
( export VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH"
  maturin develop --release -m crates/delmesh-py/Cargo.toml 2>&1 | tail -n 3 ) | tee -a "$log"
"$vpy" -c "import delmesh" || { say "FAILED: the delmesh Python package did not build"; exit 1; }
step_time build_python "$t"

t=$(date +%s)
# Bench-only dependencies: each may fail alone; what needs it is then skipped, visibly.
missing=()
for pkg in scipy matplotlib pymeshlab fast-simplification libigl robust-laplacian potpourri3d; do
  if "$vpy" -m pip install -q "$pkg" >>"$log" 2>&1; then
    say "installed: $pkg"
  else
    say "SKIP: pip install $pkg failed: the parts that need it are skipped (see run.log)"
    missing+=("$pkg")
  fi
done
step_time pip "$t"

failed=()
export PYTHONPATH="$root/bench/paper${PYTHONPATH:+:$PYTHONPATH}"
for script in table1 fig8_delta heat fig10_bumpy fig11_trace; do
  t=$(date +%s)
  say "== $script"
  "$vpy" "$root/bench/paper/$script.py" 2>&1 | tee -a "$log"
  if [ "${PIPESTATUS[0]}" -ne 0 ]; then
    say "FAILED: $script.py"
    failed+=("$script")
  fi
  step_time "$script" "$t"
done

total=$(( $(date +%s) - t_start ))
say "== total ${total} s"
"$vpy" "$root/bench/paper/machine.py" "$total" "${steps[*]}" "${missing[*]:-}" "${failed[*]:-}" \
  "$CARGO_TARGET_DIR/release/delmesh" | tee -a "$log"
if [ "${#failed[@]}" -gt 0 ]; then
  say "FAILED scripts: ${failed[*]}"
  exit 1
fi
say "done: bench/paper/results/"
