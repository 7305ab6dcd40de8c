#!/usr/bin/env bash
# Benchmark of delmesh's Delaunay simplification (paper Algorithm 2) against QEM
# (pymeshlab's quadric edge collapse and fast-simplification) at the same vertex counts.
# Usage: bash bench/simplify/run.sh   (from the repository root; writes bench/simplify/results.md)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
out="$root/bench/simplify/out"
mkdir -p "$out"
# The machine may be shared: the load averages go into results.md next to the times.
echo "start: $(cat /proc/loadavg)" > "$out/load.txt"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
meshes="${DELMESH_BENCH_MESHES:-bumpy.off,elephant.obj,fertility.off,bunny.off,fandisk.off}"

# Bench-only Python deps, in their own venv.
if [ ! -x bench/.venv/bin/python ]; then
  python3 -m venv bench/.venv
fi
bench/.venv/bin/pip install -q numpy fast-simplification || echo "fast-simplification did not install"
bench/.venv/bin/pip install -q pymeshlab || echo "pymeshlab did not install: QEM from fast-simplification alone"

# Ours (release), writing the outputs for the common measurement.
DELMESH_BENCH_MESHES="$meshes" DELMESH_BENCH_OUT="$out" \
  cargo test --release -p delmesh --test simplify_bench_rows -- --ignored --nocapture \
  | grep '^ROW ' | sed 's/^ROW //' > "$out/ours.jsonl"

# QEM at the same vertex counts, then every output measured by the same metrics code.
DELMESH_BENCH_MESHES="$meshes" bench/.venv/bin/python bench/simplify/qem.py "$out"
DELMESH_BENCH_MEASURE="$out" \
  cargo test --release -p delmesh --test simplify_bench_measure -- --ignored --nocapture \
  | grep '^MEASURE ' | sed 's/^MEASURE //' > "$out/measured.jsonl"
echo "before the speed rows: $(cat /proc/loadavg)" >> "$out/load.txt"
# Speed on a generated 1M-face perturbed icosphere to 10% (both re-keying modes), and
# fast-simplification on the same mesh in the same run.
DELMESH_BENCH_OUT="$out" \
  cargo test --release -p delmesh --test simplify_bench_large bench_large -- --ignored --nocapture \
  | grep '^LARGE ' > "$out/large_ours.txt"
bench/.venv/bin/python bench/simplify/large.py "$out"
# Growth: 100k, 1M and 2M faces to 10% (DELMESH_BENCH_GROWTH to change), fast-simplification on
# the same meshes; ns per (n log2 n) in results.md.
DELMESH_BENCH_OUT="$out" \
  cargo test --release -p delmesh --test simplify_bench_large bench_growth -- --ignored --nocapture \
  | grep '^GROWTH ' > "$out/growth_ours.txt"
bench/.venv/bin/python bench/simplify/growth.py "$out"
rm -f "$out"/growth_*.off
# CAD-like generators (fans of slivers, coplanar faces) at 1M faces to 10%.
DELMESH_BENCH_OUT="$out" \
  cargo test --release -p delmesh --test simplify_bench_large bench_cad -- --ignored --nocapture \
  | grep '^CAD ' > "$out/cad_ours.txt"
bench/.venv/bin/python bench/simplify/cad.py "$out"
rm -f "$out"/cad_*.off
bench/.venv/bin/python bench/simplify/table.py "$out" > bench/simplify/results.md
cat bench/simplify/results.md
