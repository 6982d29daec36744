#!/usr/bin/env bash
# Extracts the CGAL sample meshes the project uses into scenes/data/ (ignored by git).
# Installs Debian's libcgal-demo when its data archive is missing. Idempotent.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
dest="$here/data"
archive=/usr/share/doc/libcgal-dev/data.tar.gz
meshes=(bunny00.off armadillo.off refined_elephant.off elephant.off)

have_all=1
for m in "${meshes[@]}"; do [ -s "$dest/meshes/$m" ] || have_all=0; done
if [ "$have_all" = 1 ]; then
  echo "fetch-data: meshes already in $dest/meshes"
  exit 0
fi

if [ ! -f "$archive" ]; then
  echo "fetch-data: $archive missing, installing libcgal-demo..." >&2
  as_root=()
  [ "$(id -u)" = 0 ] || as_root=(sudo)
  if ! "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q libcgal-demo >/dev/null; then
    echo "fetch-data: error: could not install Debian's libcgal-demo (needed for $archive)." >&2
    echo "fetch-data: run 'apt-get update' or check the package mirror, then retry." >&2
    exit 1
  fi
fi
[ -f "$archive" ] || { echo "fetch-data: error: libcgal-demo installed but $archive is absent" >&2; exit 1; }

mkdir -p "$dest"
tar -xzf "$archive" -C "$dest" --strip-components=1 "${meshes[@]/#/data/meshes/}"
echo "fetch-data: extracted ${meshes[*]} into $dest/meshes"
