#!/usr/bin/env bash
# tools/get-corpus.sh DIR — fetches the test-mesh corpus: Debian's
# libcgal-demo package is downloaded (not installed), the data/meshes/*.off of
# its demos are copied flat into DIR, and `nmc check` prints a table of them
# (name, V, F, genus, components, closed manifold). Idempotent: the download
# is skipped when DIR already holds the meshes. The development set used in
# issues and benchmarks is the DEV list below.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [ $# -ne 1 ] || [ "${1:0:1}" = "-" ]; then
  echo "usage: tools/get-corpus.sh DIR" >&2
  exit 2
fi
dir=$1
DEV="bunny00 armadillo fandisk knot1 camel homer femur elephant"

bash "$root/tools/setup.sh"
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
stamp="$dir/.libcgal-demo-version"

if [ ! -s "$stamp" ] || ! ls "$dir"/*.off >/dev/null 2>&1; then
  work=$(mktemp -d "${TMPDIR:-/tmp}/nmc-corpus-XXXXXX")
  trap 'rm -rf "$work"' EXIT
  # apt-get download needs no root, but a stale package list may not know the
  # package: refresh it (needs root, or sudo) and try again.
  if ! (cd "$work" && apt-get download -qq libcgal-demo >/dev/null 2>&1); then
    sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    $sudo apt-get update -qq >/dev/null
    (cd "$work" && apt-get download -qq libcgal-demo >/dev/null) || {
      echo "get-corpus: cannot download libcgal-demo with apt-get" >&2
      exit 1
    }
  fi
  deb=$(ls "$work"/libcgal-demo_*.deb)
  # The package holds the demos' data as usr/share/doc/libcgal-dev/data.tar.gz;
  # its data/meshes/*.off are the corpus.
  mkdir "$work/x"
  if command -v dpkg-deb >/dev/null; then
    dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$work/x" --wildcards '*/data.tar.gz'
  else
    (cd "$work" && ar x "$deb" && tar -x -C x -f data.tar.* --wildcards '*/data.tar.gz')
  fi
  inner=$(find "$work/x" -name data.tar.gz | head -1)
  if [ -z "$inner" ]; then
    echo "get-corpus: no data.tar.gz inside $(basename "$deb")" >&2
    exit 1
  fi
  mkdir "$work/data"
  tar -xz -C "$work/data" -f "$inner" --wildcards '*/meshes/*.off'
  count=0
  while IFS= read -r -d '' f; do
    cp "$f" "$dir/$(basename "$f")"
    count=$((count + 1))
  done < <(find "$work/data" -path '*/meshes/*' -name '*.off' -print0)
  if [ "$count" -eq 0 ]; then
    echo "get-corpus: no data/meshes/*.off in $(basename "$deb")" >&2
    exit 1
  fi
  dpkg-deb -f "$deb" Version >"$stamp" 2>/dev/null || basename "$deb" >"$stamp"
  echo "get-corpus: $count meshes from $(basename "$deb") in $dir" >&2
fi

nmc="${NMC_BUILD_DIR:-$root/build}/tools/nmc"
[ -x "$nmc" ] || bash "$root/tools/build.sh"
echo "Development set:"
dev_files=()
for n in $DEV; do
  [ -f "$dir/$n.off" ] && dev_files+=("$dir/$n.off") || echo "get-corpus: $n.off is not in the corpus" >&2
done
"$nmc" check "${dev_files[@]}" 2>/dev/null || true
echo
echo "All meshes:"
"$nmc" check "$dir"/*.off 2>/dev/null || true
