#!/usr/bin/env bash
# Construction benchmark: every shared mesh and perturbed icospheres of ~100k, 1M and 2M faces,
# default options, release build, one core (RAYON_NUM_THREADS=1). Writes
# bench/construct/results.md.
#
#   bench/construct/run.sh                 # all sizes
#   SIZES=100000 bench/construct/run.sh    # quicker
set -euo pipefail
cd "$(dirname "$0")/../.."
out=bench/construct/results.md
sizes="${SIZES:-100000,1000000,2000000}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-target}"
# One core: the construction's only parallel part (the initial NLD scan) runs on one thread.
export RAYON_NUM_THREADS=1
cmd="cargo test --release -p delmesh --test delaunay_bench -- --ignored --nocapture --test-threads 1"
cargo test --release -p delmesh --test delaunay_bench --no-run >/dev/null 2>&1

{
  echo "# Construction benchmark (Algorithm 1)"
  echo
  echo "Produced by \`bench/construct/run.sh\` (\`SIZES=$sizes\`), i.e."
  echo "\`RAYON_NUM_THREADS=1 DELMESH_BENCH_SIZES=$sizes $cmd\`, on $(date -u +%Y-%m-%d), $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs))."
  echo "Load average when started: $(cut -d' ' -f1-3 /proc/loadavg) (the machine is shared; times are wall-clock)."
  echo "Default options: delta = 2 * mean edge * sin 15 deg, shape guard 5e-4 of the diagonal, coplanar and near-coplanar flips on, sliver pass on."
  echo "\`collapses (sliver pass)\`: all collapses, and in brackets those of the sliver pass run once the queue is empty."
  echo "\`time\` is the construction alone; faces/s = input faces / time. Hausdorff is the symmetric"
  echo "distance to the input (delmesh::metrics::compare), in % of the bounding-box diagonal."
  echo "The Liu 2015 column is the vertex count of Liu et al.'s splitting as quoted in the issue."
  echo
  echo "## Default options"
  echo
} > "$out"
tmp=$(mktemp)
DELMESH_BENCH_SIZES="$sizes" DELMESH_BENCH_OUT="$tmp" $cmd >/dev/null
cat "$tmp" >> "$out"
# n log n check of the generated rows: time / (n log2 n), n = input faces (= faces/s * time).
{
  echo
  awk -F'|' '/perturbed-icosphere/ {
      t = $13 / 1e3; n = $14 * t; gsub(/^ +| +$/, "", $2)
      printf "%s%s: %.2f ns", sep, $2, 1e9 * t / (n * log(n) / log(2)); sep = "; " }
    END { if (sep != "") print "" }' "$tmp" |
    sed 's/^/n log n check, time \/ (n log2 n) with n = input faces (flat if the cost grows like n log n): /'
} >> "$out"
rm -f "$tmp"

{
  echo
  echo "## Other generated kinds, ~5k and ~100k faces (DELMESH_BENCH_KINDS), default options"
  echo
} >> "$out"
tmp=$(mktemp)
DELMESH_BENCH_SHARED=0 DELMESH_BENCH_KINDS=uv-sphere,perturbed-uv-sphere,perturbed-torus,cad-cylinder,cad-box-with-hole \
  DELMESH_BENCH_SIZES=5000,100000 DELMESH_BENCH_OUT="$tmp" $cmd >/dev/null
cat "$tmp" >> "$out"; rm -f "$tmp"

{
  echo
  echo "## Without coplanar flips (DELMESH_BENCH_FLIP=0), shared meshes only"
  echo
} >> "$out"
tmp=$(mktemp)
DELMESH_BENCH_FLIP=0 DELMESH_BENCH_SIZES="" DELMESH_BENCH_OUT="$tmp" $cmd >/dev/null
cat "$tmp" >> "$out"; rm -f "$tmp"

{
  echo
  echo "## Exact mode: delta = 0 (no collapses; the surface does not move), shared meshes only"
  echo
} >> "$out"
tmp=$(mktemp)
DELMESH_BENCH_DELTA=0 DELMESH_BENCH_SIZES="" DELMESH_BENCH_OUT="$tmp" $cmd >/dev/null
cat "$tmp" >> "$out"; rm -f "$tmp"
echo "wrote $out"
