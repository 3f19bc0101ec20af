#!/usr/bin/env bash
# Runs the base-domain tests with every thread pinned to one CPU, so the two
# threads of the simplification's heap build (maps_module.hh, build_heap) are
# preempted at arbitrary points instead of running side by side. Their result
# must not depend on how they interleave; the tests compare 1 thread with 2
# and check the bases reached.
#
# Why: in session 18 a memo that was not exact (ModMapsT::star_spokes
# compared only the last neighbour of a kept ring) went stale in the helper
# module kept from one heap build to the next, and which vertex the helper
# had judged last depended on the interleaving: "one step beyond the loosest
# thresholds after a stall reaches the request" gave 9 base vertices instead
# of 8 in 12 of 50 pinned runs of the ASan build, and in none of 40 unpinned
# runs on an idle machine; CI caught it once. Pinned, such a fault shows in a
# few runs.
#
# usage: tools/stress-threads.sh BUILD_DIR [REPEATS]
#   BUILD_DIR  a build with tests/test_base_domain (CI: build-asan)
#   REPEATS    extra runs of the stall cases (default 2)
set -euo pipefail
build=${1:?usage: stress-threads.sh BUILD_DIR [REPEATS]}
repeats=${2:-2}
test_bin="$build/tests/test_base_domain"
[[ -x "$test_bin" ]] || { echo "stress-threads: $test_bin not found (build the tests first)" >&2; exit 2; }
# The first CPU this process may run on (a container may not have CPU 0).
cpu=$(taskset -pc $$ | sed 's/.*: *//; s/[-,].*//')
echo "stress-threads: test_base_domain pinned to CPU $cpu"
taskset -c "$cpu" "$test_bin"
for ((i = 1; i <= repeats; ++i)); do
  echo "stress-threads: the stall cases again, pinned ($i of $repeats)"
  taskset -c "$cpu" "$test_bin" "*after a stall*"
done
echo "stress-threads: passed"
