#!/usr/bin/env bash
# The thesis's 5-million-point statue, end to end: sample 5,000,000 points from the densest CGAL
# mesh (refined_elephant.off) with noise 0.05% of the diagonal, reconstruct at --error 0.001 and
# render 1920x1080 with shadows. Prints each stage's wall time and peak memory.
# Usage: scenes/statue.sh [POINTS] (default 5000000). Assumes scripts/build.sh has run.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
points=${1:-5000000}
cd "$top"
scenes/fetch-data.sh >/dev/null
q=build/bin/quadrics
[ -x "$q" ] || scripts/build.sh
data=scenes/data
mkdir -p out
stage() { local name=$1; shift; /usr/bin/time -f "statue: $name: %e s wall, %M KiB peak" "$@"; }
stage sample "$q" sample "$data/meshes/refined_elephant.off" -n "$points" --noise 0.0005 --seed 5 -o "$data/statue.ply"
stage reconstruct "$q" reconstruct "$data/statue.ply" -o "$data/statue.qsm" --error 0.001 --stats
stage render "$q" render "$data/statue.qsm" -o out/statue.png --width 1920 --height 1080 --stats
ls -l "$data/statue.ply" "$data/statue.qsm" | awk '{print "statue: " $9 ": " $5 " bytes"}'
