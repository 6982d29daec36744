#!/usr/bin/env bash
# Runs one fixed set of commands with two builds of `quadrics` and checks that every file they
# write is byte-identical: clouds, normals, models (.qsm), meshes, renders (PNG and EXR, every
# tracer, AOV, packet width and shipped scene) and `info` output. Used to show that a refactor
# changes no behaviour: scripts/check-identical.sh OLD/bin/quadrics NEW/bin/quadrics [WORK_DIR]
# Needs scenes/fetch-data.sh to have run. Exits 1 listing the files that differ.
# CHECK_IDENTICAL_NEW_ARGS (e.g. --no-blend) is appended to the new build's mesh and render
# commands only: a new default compared with the old one's behaviour under a new flag.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
old=$(realpath "$1")
new=$(realpath "$2")
work=${3:-$(mktemp -d)}
meshes=$top/scenes/data/meshes
[ -f "$meshes/bunny00.off" ] || { echo "check-identical: run scenes/fetch-data.sh first" >&2; exit 2; }

# One run of every command into $1 with binary $2. Timings go to stdout/stderr, not to files.
run_all() {
  local out=$1 q=$2
  local -a x
  read -r -a x <<< "${3:-}"
  mkdir -p "$out/data"
  ln -sfn "$meshes" "$out/data/meshes"
  cd "$out"
  "$q" sample data/meshes/bunny00.off -n 100000 --seed 1 -o data/bunny.ply
  "$q" sample data/meshes/armadillo.off -n 20000 --seed 2 --noise 0.001 -o arma.xyz
  "$q" normals arma.xyz -o arma_normals.ply -k 12
  "$q" reconstruct data/bunny.ply -o data/bunny.qsm --error 0.001 --no-progress
  "$q" reconstruct data/bunny.ply -o bunny_pm.qsm --error 0.005 --split point-median \
    --kernel gaussian --no-progress
  "$q" reconstruct arma_normals.ply -o arma.qsm --error 0.002 --no-progress
  "$q" info data/bunny.qsm > info.txt
  "$q" info bunny_pm.qsm --levels 0.3,0.1,0.01 > info_pm.txt
  "$q" mesh data/bunny.qsm -o bunny_mesh.ply --resolution 128 "${x[@]}"
  "$q" mesh arma.qsm -o arma_mesh.off --resolution 96 --error 0.01 "${x[@]}"
  local r=(--width 160 --height 120 --spp 2 -q "${x[@]}")
  "$q" render data/bunny.qsm -o r_default.png "${r[@]}" --ground
  "$q" render data/bunny.qsm -o r_default.exr "${r[@]}"
  "$q" render data/bunny.qsm -o r_kdtree.exr "${r[@]}" --tracer kdtree
  "$q" render data/bunny.qsm -o r_p1.exr "${r[@]}" --packet 1
  "$q" render data/bunny.qsm -o r_p4.exr "${r[@]}" --packet 4
  "$q" render data/bunny.qsm -o r_p16.exr "${r[@]}" --packet 16
  "$q" render data/bunny.qsm -o r_level.exr "${r[@]}" --error 0.01
  "$q" render data/bunny.qsm -o r_kd_level.exr "${r[@]}" --error 0.01 --tracer kdtree
  for aov in normal depth kind cells; do
    "$q" render data/bunny.qsm -o "r_$aov.png" "${r[@]}" --aov "$aov"
  done
  "$q" render data/bunny.qsm -o r_ao.png "${r[@]}" --ao 4 --ground
  "$q" render arma.qsm -o r_arma.exr "${r[@]}" --frame data/meshes/armadillo.off
  "$q" render data/meshes/bunny00.off -o r_mesh.png "${r[@]}"
  for s in bunny bunny_armadillo bunny_field bunny_error_levels; do
    cp "$top/scenes/$s.json" "$s.json"
    "$q" render "$s.json" -o "s_$s.png" --width 200 --height 150 --spp 1 -q "${x[@]}"
  done
  "$q" distance bunny_mesh.ply data/meshes/bunny00.off --samples 20000 > distance.txt
  "$q" compare r_default.exr r_kdtree.exr > compare.txt || true
  rm -f data/meshes
}

( run_all "$work/old" "$old" ) >"$work/old.log" 2>&1 || { cat "$work/old.log"; exit 2; }
( run_all "$work/new" "$new" "${CHECK_IDENTICAL_NEW_ARGS:-}" ) >"$work/new.log" 2>&1 || { cat "$work/new.log"; exit 2; }

# Byte comparison; EXR headers carry the time they were written (capDate), which is blanked.
same() {
  python3 - "$1" "$2" <<'PY'
import sys
def body(path):
    b = open(path, 'rb').read()
    if path.endswith('.exr'):
        key = b'capDate\0string\0\x13\0\0\0'
        i = b.find(key)
        if i >= 0:
            j = i + len(key)
            b = b[:j] + b'0' * 19 + b[j + 19:]
    return b
sys.exit(0 if body(sys.argv[1]) == body(sys.argv[2]) else 1)
PY
}

status=0
count=0
while IFS= read -r -d '' f; do
  rel=${f#"$work/old/"}
  count=$((count + 1))
  if ! same "$f" "$work/new/$rel"; then
    echo "differs: $rel"
    status=1
  fi
done < <(find "$work/old" -type f -print0 | sort -z)
new_count=$(find "$work/new" -type f | wc -l)
if [ "$new_count" != "$count" ]; then
  echo "file count differs: $count old, $new_count new"
  status=1
fi
[ $status = 0 ] && echo "check-identical: $count files byte-identical ($work)"
exit $status
