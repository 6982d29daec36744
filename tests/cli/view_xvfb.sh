#!/usr/bin/env bash
# ctest cli_view_xvfb: `quadrics view --script --window` in a real window, under Xvfb with
# Mesa's software GL (scripts/install-deps.sh installs both). The scripted session orbits,
# changes the level and the AOV, takes a screenshot, and exits 0; the screenshot must be the
# file `quadrics render` writes with the command the viewer printed. Exits 77 (ctest: skipped)
# when xvfb-run is not installed.
# Usage: view_xvfb.sh QUADRICS WORK_DIR BUNNY_OFF
set -euo pipefail
q=$1 work=$2 bunny=$3
if ! command -v xvfb-run >/dev/null; then
  echo "cli_view_xvfb: xvfb-run is not installed (apt-get install xvfb xauth): skipped"
  exit 77
fi
[ -f "$bunny" ] || { echo "cli_view_xvfb: $bunny is missing: run scenes/fetch-data.sh" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"
cd "$work"
"$q" sample "$bunny" -n 20000 --seed 1 -o bunny.ply >/dev/null
"$q" reconstruct bunny.ply -o bunny.qsm --error 0.002 --no-progress >/dev/null
printf '%s\n' 'orbit 30 10' 'frames 3' 'key [' 'key 4' 'frames 2' 'screenshot window.png' \
  'key h' >session.txt
# Under AddressSanitizer (.ci/run's second pass) LeakSanitizer would report what Mesa and Xlib
# keep allocated at exit, not the viewer's: leaks are not checked in this run only.
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
xvfb-run -a -s "-screen 0 640x480x24" "$q" view bunny.qsm --width 128 --height 96 --spp 2 \
  --threads 2 --script session.txt --window >out.txt 2>err.txt || {
  echo "cli_view_xvfb: view failed:"; cat out.txt err.txt; exit 1; }
cat out.txt
line=$(grep '^view: wrote window.png; the same image: quadrics render ' out.txt) || {
  echo "cli_view_xvfb: no screenshot line in the output" >&2; exit 1; }
read -r -a args <<<"${line#*the same image: quadrics render }"
for i in "${!args[@]}"; do [ "${args[$i]}" = -o ] && args[$((i + 1))]=render.png; done
"$q" render "${args[@]}" -q
cmp window.png render.png
grep -q -- '--error' <<<"$line" || { echo "cli_view_xvfb: the level did not change" >&2; exit 1; }
grep -q -- '--aov kind' <<<"$line" || { echo "cli_view_xvfb: the AOV did not change" >&2; exit 1; }
grep -q 'print this list' out.txt || { echo "cli_view_xvfb: no key list" >&2; exit 1; }
echo "cli_view_xvfb: the windowed session's screenshot equals quadrics render's"
