#!/usr/bin/env bash
# The test command: installs dependencies, fetches the sample meshes, builds (Release,
# -Werror) and runs the whole suite with ctest.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
"$top/scripts/install-deps.sh"
"$top/scenes/fetch-data.sh"
"$top/scripts/build.sh"
cd "$top/build"
ctest --output-on-failure -j"$(nproc)" --timeout 600
