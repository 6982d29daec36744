#!/usr/bin/env bash
# The benchmark suite behind the README's table. Builds Release, then runs the Google Benchmarks
# (3 repetitions, medians reported) and, for bunny00 at 100k and 1M points and the 5M-point
# statue: reconstruction at 1 and 2 threads, functions and peak memory, the exported mesh's
# accuracy against the ground truth, and bench_render (primary and shadow rays, memory); and
# for the continuous surface, bunny00 and armadillo at 1M: bench_leaks (rays escaping from
# inside, blended and --no-blend) and the meshes' boundary edges.
# Everything lands in out/bench/ (raw logs); run on an otherwise idle machine.
# Usage: tests/bench/run.sh [--quick]   (--quick skips the 5M-point statue)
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

for b in bench_io bench_reconstruct bench_normals; do
  echo "bench: $b"
  build/bin/$b --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
    > "$out/$b.txt" 2>&1 || echo "bench: $b failed (see $out/$b.txt)"
done

data=scenes/data
median_wall() {  # median wall seconds of 3 runs of a command
  for _ in 1 2 3; do /usr/bin/time -f %e "$@" 2>&1 >/dev/null | tail -n 1; done | sort -n | sed -n 2p
}
# One model: reconstruction at 1 and 2 threads, its stats, the exported mesh's accuracy against
# the ground truth, and bench_render (primary and shadow rays, memory) on it.
model_figures() {  # name cloud.ply truth-mesh
  local name=$1 cloud=$2 truth=$3
  for t in 1 2; do
    echo "reconstruct $name, $t threads: $(median_wall "$q" reconstruct "$cloud" -o "$out/$name.qsm" --error 0.001 --threads $t --no-progress) s" | tee -a "$out/reconstruct.txt"
  done
  /usr/bin/time -f "reconstruct $name: peak %M KiB" "$q" reconstruct "$cloud" -o "$out/$name.qsm" \
    --error 0.001 --stats --no-progress >> "$out/reconstruct.txt" 2>&1
  "$q" mesh "$out/$name.qsm" -o "$out/$name-mesh.ply" --stats > "$out/mesh-$name.txt" 2>&1
  "$q" distance "$out/$name-mesh.ply" "$truth" > "$out/accuracy-$name.txt"
  echo "bench: bench_render on $name"
  QUADRICS_BENCH_MODEL="$out/$name.qsm" QUADRICS_BENCH_MESH="$truth" build/bin/bench_render \
    --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
    > "$out/render-$name.txt" 2>&1 || echo "bench: bench_render failed (see $out/render-$name.txt)"
}
: > "$out/reconstruct.txt"
for n in 100000 1000000; do
  "$q" sample "$data/meshes/bunny00.off" -n $n --seed 1 -o "$out/bunny$n.ply" >/dev/null
  model_figures "bunny$n" "$out/bunny$n.ply" "$data/meshes/bunny00.off"
done
# The continuous surface: leaks from inside and mesh topology, blended and clipped.
: > "$out/leaks.txt"
for m in bunny00 armadillo; do
  "$q" sample "$data/meshes/$m.off" -n 1000000 --seed 1 -o "$out/$m-1M.ply" >/dev/null
  "$q" reconstruct "$out/$m-1M.ply" -o "$out/$m-1M.qsm" --error 0.001 --no-progress >/dev/null
  for flag in "" --no-blend; do
    echo "== $m ${flag:-blended}" >> "$out/leaks.txt"
    build/bin/bench_leaks "$out/$m-1M.qsm" "$data/meshes/$m.off" $flag >> "$out/leaks.txt" 2>&1
    "$q" mesh "$out/$m-1M.qsm" -o "$out/$m-1M-mesh.ply" --stats $flag >> "$out/leaks.txt" 2>&1
  done
done
if [ "$quick" != "--quick" ]; then
  scenes/statue.sh > "$out/statue.txt" 2>&1
  model_figures statue "$data/statue.ply" "$data/meshes/refined_elephant.off"
fi
echo "bench: results in $out/"
