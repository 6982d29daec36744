#!/usr/bin/env bash
# Peers in the bench suite (issue 13): Open3D's screened Poisson against quadrics on the same
# clouds. For bunny00 and armadillo, clean and with 0.1% noise (of the diagonal, along the normal),
# 1M points sampled with their exact face normals (quadrics sample --seed 1):
#   Poisson  o3d.geometry.TriangleMesh.create_from_point_cloud_poisson at depths 8, 9, 10; one
#            Python process per run; "reconstruct s" times the call alone (not reading the cloud),
#            "peak MB" is the process's max RSS (Python, Open3D and the cloud included).
#            Crop: Poisson closes the surface beyond the data, so every Poisson mesh is cropped to
#            the cloud's axis-aligned bounding box grown by 1% of its diagonal on every side
#            (triangles with a vertex outside go); the accuracy and face counts are of the cropped
#            mesh (the uncropped face count is in the run's log). No density trimming.
#   quadrics reconstruct --error 0.001, 0.0003, 0.0001, and on the clean clouds the fine settings
#            --error 4e-5 and 2e-5 with --noise 0 --alpha 0.5 (README): "reconstruct s" and
#            "peak MB" are the process's wall time and max RSS (/usr/bin/time; reading the cloud
#            and writing the .qsm included); then quadrics mesh --resolution 512, timed
#            separately ("mesh s").
# Both use all cores (Open3D's n_threads -1, quadrics' --threads 0). Poisson runs with
# OMP_WAIT_POLICY=passive: with another process on the cores, OpenMP's spinning waits made it up
# to 10x slower (100k points, depth 8, 2 cores: 72 s, against 6 s single-threaded or passive).
# Accuracy of every mesh against the ground truth: Chamfer mean and Hausdorff (quadrics distance,
# fractions of the truth's bounding-box diagonal) and the mean normal error in degrees (peers.py
# normal-error: 200k area-uniform samples on the truth, the angle between the truth's face normal
# and the normal of the result's closest triangle, signed: a flipped face counts as 180).
# Writes one markdown table (stdout and out/peers/table.md) and out/peers/accuracy_vs_time.png;
# raw logs in out/peers/. The quadrics binary is copied into out/peers/ first, so a rebuild
# during the run does not mix builds. Run on an otherwise idle machine.
# Usage: tests/bench/peers.sh [--quick]   (--quick: 100k points, depths 6 7 8, errors 0.003 0.001)
# Environment: QUADRICS_BIN (default build/bin/quadrics), QUADRICS_DATA (default scenes/data).
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
quick=${1:-}
bin=${QUADRICS_BIN:-$top/build/bin/quadrics}
data=${QUADRICS_DATA:-$top/scenes/data}
py=/usr/bin/python3
helper=tests/bench/peers.py
out=out/peers
if [ "$quick" = --quick ]; then
  points=100000 depths=(6 7 8) errors=(0.003 0.001) fine=()
else
  # fine: a clean cloud refined past what the noise estimate calls noise, with smaller
  # supports (README, "Against screened Poisson").
  points=1000000 depths=(8 9 10) errors=(0.001 0.0003 0.0001)
  fine=("4e-5 --noise 0 --alpha 0.5" "2e-5 --noise 0 --alpha 0.5")
fi

install_python_packages() {  # Debian's Open3D and matplotlib for /usr/bin/python3
  local p missing=() as_root=()
  for p in python3-open3d python3-matplotlib; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return
  [ "$(id -u)" = 0 ] || as_root=(sudo)
  local apt=("${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get)
  echo "peers: installing ${missing[*]}" >&2
  "${apt[@]}" install -y -q "${missing[@]}" >/dev/null \
    || { "${apt[@]}" update -q >/dev/null && "${apt[@]}" install -y -q "${missing[@]}" >/dev/null; }
}
install_python_packages
if [ "$data" = "$top/scenes/data" ]; then scenes/fetch-data.sh >/dev/null; fi
for m in bunny00 armadillo; do
  [ -s "$data/meshes/$m.off" ] || { echo "peers: $data/meshes/$m.off missing" >&2; exit 1; }
done
[ -x "$bin" ] || { echo "peers: $bin missing (scripts/build.sh builds it)" >&2; exit 1; }

mkdir -p "$out"
q=$out/quadrics
cp "$bin" "$q"
"$q" --help >/dev/null
bin_checkout=$(git -C "$(dirname "$bin")" describe --always --dirty 2>/dev/null || echo "?")
{ echo "commit $(git rev-parse --short HEAD)"
  echo "binary $bin, sha256 $(sha256sum < "$bin" | cut -c1-16), $(date -r "$bin" '+%F %T')," \
    "its checkout $bin_checkout"
  nproc; grep -m1 'model name' /proc/cpuinfo; uptime; } > "$out/machine.txt"

rows=$out/rows.tsv
columns=(cloud method setting reconstruct_s mesh_s peak_kib chamfer hausdorff normal_deg faces
         functions qsm_bytes)
(IFS=$'\t'; echo "${columns[*]}") > "$rows"
field() {  # the word after a log line's leading words: field LOG WORD...
  local log=$1; shift
  awk -v label="$*" '{ n = split(label, w, " "); for (i = 1; i <= n && $i == w[i]; i++) {}
                       if (i > n) { print $(n + 1); exit } }' "$log"
}
# The runs below are called as `run || failed_row`, where errexit is off: every step ends in
# `|| return`, and a failed run becomes a row saying so instead of ending the suite.
accuracy() {  # mesh truth run -> "chamfer<TAB>hausdorff<TAB>normal degrees"; logs in run-*.txt
  "$q" distance "$1" "$2" > "$3-distance.txt" || return
  "$py" "$helper" normal-error "$1" "$2" > "$3-normals.txt" 2>&1 || return
  printf '%s\t%s\t%s' "$(field "$3-distance.txt" chamfer mean:)" \
    "$(field "$3-distance.txt" hausdorff:)" "$(field "$3-normals.txt" mean normal deg)"
}
run_poisson() {  # cloud-label cloud.ply truth depth run
  local acc
  OMP_WAIT_POLICY=passive /usr/bin/time -f %M -o "$5-time.txt" \
    "$py" "$helper" poisson "$2" "$4" "$5.ply" > "$5.txt" 2>&1 || return
  acc=$(accuracy "$5.ply" "$3" "$5") || return
  printf '%s\tpoisson\tdepth %s\t%s\t-\t%s\t%s\t%s\t-\t-\n' "$1" "$4" \
    "$(field "$5.txt" poisson seconds)" "$(tail -n 1 "$5-time.txt")" "$acc" \
    "$(field "$5.txt" faces)" >> "$rows"
}
run_quadrics() {  # cloud-label cloud.ply truth setting run: setting "ERROR[ OPTION VALUE ...]"
  local acc seconds peak error extra label
  read -r error extra <<< "$4"
  label="error $error${extra:+, ${extra//--/}}"
  # shellcheck disable=SC2086  # the extra options split into words on purpose
  /usr/bin/time -f '%e %M' -o "$5-time.txt" \
    "$q" reconstruct "$2" -o "$5.qsm" --error "$error" $extra --no-progress > "$5.txt" 2>&1 \
    || return
  /usr/bin/time -f %e -o "$5-mesh-time.txt" \
    "$q" mesh "$5.qsm" -o "$5.ply" --resolution 512 > "$5-mesh.txt" 2>&1 || return
  "$q" info "$5.qsm" > "$5-info.txt" || return
  acc=$(accuracy "$5.ply" "$3" "$5") || return
  read -r seconds peak < <(tail -n 1 "$5-time.txt")
  printf '%s\tquadrics\t%s\t%s\t%s\t%s\t%s\t-\t%s\t%s\n' "$1" "$label" "$seconds" \
    "$(tail -n 1 "$5-mesh-time.txt")" "$peak" "$acc" "$(field "$5-info.txt" functions)" \
    "$(stat -c %s "$5.qsm")" >> "$rows"
}
failed_row() {  # cloud-label method setting run
  echo "peers: $2 $3 on $1 failed (see $4*.txt)" >&2
  printf '%s\t%s\t%s\tfailed\t-\t-\t-\t-\t-\t-\t-\t-\n' "$1" "$2" "$3" >> "$rows"
}

for m in bunny00 armadillo; do
  truth=$data/meshes/$m.off
  for noise in 0 0.001; do
    cloud="$m clean" name=$m-clean
    [ "$noise" = 0 ] || cloud="$m noise 0.1%" name=$m-noise
    ply=$out/$name.ply
    "$q" sample "$truth" -n "$points" --seed 1 --noise "$noise" -o "$ply" > "$out/$name-sample.txt"
    for d in "${depths[@]}"; do
      echo "peers: $cloud, poisson depth $d" >&2
      run_poisson "$cloud" "$ply" "$truth" "$d" "$out/$name-poisson-d$d" \
        || failed_row "$cloud" poisson "depth $d" "$out/$name-poisson-d$d"
    done
    settings=("${errors[@]}")
    [ "$noise" != 0 ] || settings+=("${fine[@]}")
    for e in "${settings[@]}"; do
      echo "peers: $cloud, quadrics error $e" >&2
      run=$out/$name-quadrics-e${e// /}
      run_quadrics "$cloud" "$ply" "$truth" "$e" "$run" \
        || failed_row "$cloud" quadrics "error $e" "$run"
    done
  done
done
uptime >> "$out/machine.txt"
"$py" "$helper" report "$rows" "$out/table.md" "$out/accuracy_vs_time.png"
echo "peers: results in $out/" >&2
