#!/usr/bin/env bash
# The main job on the bundled mesh: remesh → encode → decode several prefixes,
# printing bytes, bits per input vertex and distortion for each.
# Installs what is missing and builds first. Usage: tools/demo.sh [MESH]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$root/tools/build.sh"
build=${NMC_BUILD_DIR:-$root/build}
nmc="$build/tools/nmc"
mesh=${1:-$root/tests/data/demo.off}
out=$root/out/demo
mkdir -p "$out"

step() { echo; echo "== $*"; }
# Runs a stage; a stage whose issue is still open says "not yet built" and the demo goes on.
run() {
  if ! "$@" 2>"$out/stderr.txt"; then
    if grep -q "not yet built" "$out/stderr.txt"; then cat "$out/stderr.txt"; return 1; fi
    cat "$out/stderr.txt" >&2; exit 1
  fi
  cat "$out/stderr.txt" >&2
}

step "input"
run "$nmc" check "$mesh"

step "remesh (4 levels)"
run "$nmc" remesh "$mesh" "$out/remeshed.obj" --levels 4 --report "$out/remesh.json" &&
  python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); print("  base %d vertices, output %d vertices, %.2f%% non-normal, rel. RMS %.2e, %.2f s" % (r["base_vertices"], r["output_vertices"], r["non_normal_percent"], r["rms_rel"], r["seconds"]))' "$out/remesh.json" || true

step "encode"
if run "$nmc" encode "$mesh" "$out/demo.nmc" --levels 4 --report "$out/encode.json"; then
  "$nmc" info "$out/demo.nmc"
  step "decode prefixes (distortion against the input, from nmc metro)"
  run "$nmc" stream "$out/demo.nmc" "$out/prefixes" --steps 8 --ref "$mesh" || true
fi
echo
echo "outputs in $out"
