#!/usr/bin/env bash
# The benchmark suite behind the README's table. Builds Release, then runs every Google
# Benchmark (3 repetitions, medians reported) and the command-level figures: reconstruction at
# 1 and 2 threads, mesh accuracy against the ground truth, and the 5M-point cloud.
# Everything lands in out/bench/ (raw logs); run on an otherwise idle machine.
# Usage: tests/bench/run.sh [--quick]   (--quick skips the 5M-point cloud)
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
quick=${1:-}
scenes/fetch-data.sh >/dev/null
scripts/build.sh >/dev/null
q=build/bin/quadrics
out=out/bench
mkdir -p "$out"
{ echo "commit $(git rev-parse --short HEAD)"; nproc; grep -m1 'model name' /proc/cpuinfo; uptime; } > "$out/machine.txt"

for b in bench_io bench_reconstruct bench_normals bench_render; do
  echo "bench: $b"
  QUADRICS_BENCH_MODEL="${QUADRICS_BENCH_MODEL:-}" build/bin/$b --benchmark_repetitions=3 \
    --benchmark_report_aggregates_only=true > "$out/$b.txt" 2>&1 || echo "bench: $b failed (see $out/$b.txt)"
done

data=scenes/data
median_wall() {  # median wall seconds of 3 runs of a command
  for _ in 1 2 3; do /usr/bin/time -f %e "$@" 2>&1 >/dev/null | tail -n 1; done | sort -n | sed -n 2p
}
for n in 100000 1000000; do
  "$q" sample "$data/meshes/bunny00.off" -n $n --seed 1 -o "$out/bunny$n.ply" >/dev/null
  for t in 1 2; do
    echo "reconstruct $n points, $t threads: $(median_wall "$q" reconstruct "$out/bunny$n.ply" -o "$out/bunny$n.qsm" --error 0.001 --threads $t --no-progress) s" | tee -a "$out/reconstruct.txt"
  done
  "$q" reconstruct "$out/bunny$n.ply" -o "$out/bunny$n.qsm" --error 0.001 --stats --no-progress >> "$out/reconstruct.txt"
  "$q" mesh "$out/bunny$n.qsm" -o "$out/bunny$n-mesh.ply" --stats > "$out/mesh$n.txt" 2>&1
  "$q" distance "$out/bunny$n-mesh.ply" "$data/meshes/bunny00.off" > "$out/accuracy$n.txt"
done
if [ "$quick" != "--quick" ]; then
  scenes/statue.sh > "$out/statue.txt" 2>&1
fi
echo "bench: results in $out/"
