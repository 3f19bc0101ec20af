#!/usr/bin/env bash
# Configures and builds nmc into ${NMC_BUILD_DIR:-build} (Release), after
# installing any missing Debian package. Extra arguments go to cmake.
# The compiler's output goes to BUILD/build.log and is shown on failure.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$root/tools/setup.sh"
build=${NMC_BUILD_DIR:-$root/build}
werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
mkdir -p "$build"
if ! { cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DNMC_WERROR=$werror "$@" &&
       cmake --build "$build" -j"$(nproc)"; } >"$build/build.log" 2>&1; then
  grep -E 'error|Error' -A3 "$build/build.log" | head -60 >&2 || tail -60 "$build/build.log" >&2
  echo "nmc: build failed; full log in $build/build.log" >&2
  exit 1
fi
