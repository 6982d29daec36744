#!/usr/bin/env bash
# The main job, end to end on a fresh Debian 12 machine: install, build, fetch the CGAL meshes,
# sample a dense cloud from the Stanford bunny, reconstruct it as clipped quadrics and render
# out/bunny.png. Usage: scenes/demo.sh [POINTS] (default 1000000).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
points=${1:-1000000}
cd "$top"
scripts/install-deps.sh
scenes/fetch-data.sh
scripts/build.sh
q=build/bin/quadrics
mkdir -p out
data=scenes/data
"$q" sample "$data/meshes/bunny00.off" -n "$points" --seed 1 -o "$data/bunny.ply"
"$q" reconstruct "$data/bunny.ply" -o "$data/bunny.qsm" --error 0.001 --stats
"$q" info "$data/bunny.qsm"
"$q" render "$data/bunny.qsm" -o out/bunny.png --width 1024 --height 1024 --spp 4 --ground --stats
echo "demo: wrote out/bunny.png"
