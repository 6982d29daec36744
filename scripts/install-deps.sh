#!/usr/bin/env bash
# Installs the Debian 12 packages the project builds and tests with. Idempotent.
set -euo pipefail
packages=(
  build-essential cmake clang clang-format libclang-rt-14-dev
  libembree-dev libtbb-dev libopenimageio-dev openimageio-tools libeigen3-dev
  libcli11-dev nlohmann-json3-dev libnanoflann-dev libtinyobjloader-dev
  libgtest-dev libgmock-dev libbenchmark-dev time
  libglfw3-dev libgl1-mesa-dri xvfb xauth
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all packages present"
  exit 0
fi
as_root=()
[ "$(id -u)" = 0 ] || as_root=(sudo)
echo "install-deps: installing ${missing[*]}"
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}" >/dev/null \
  || { "${as_root[@]}" apt-get update -q >/dev/null && \
       "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}" >/dev/null; }
