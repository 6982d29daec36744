#!/usr/bin/env bash
# Builds the libFuzzer targets with clang and runs each for SECONDS (default 30) on a copy of
# its corpus. Fails on any crash, leak or sanitizer report.
set -euo pipefail
seconds=${1:-30}
top=$(cd "$(dirname "$0")/../.." && pwd)
build="$top/build-fuzz"
CXX=clang++ cmake -S "$top" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUADRICS_FUZZ=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
  -DQUADRICS_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target fuzz_ply fuzz_xyz fuzz_model fuzz_off fuzz_scene
for f in fuzz_ply fuzz_xyz fuzz_model fuzz_off fuzz_scene; do
  corpus="$build/corpus-run/$f"
  rm -rf "$corpus"; mkdir -p "$corpus"
  cp "$top/tests/fuzz/corpus/${f#fuzz_}/"* "$corpus/" 2>/dev/null || true
  echo "fuzz: $f for ${seconds}s"
  "$build/bin/$f" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 \
    -artifact_prefix="$build/" "$corpus" 2>&1 | tail -n 3
done
