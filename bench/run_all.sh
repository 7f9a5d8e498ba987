#!/usr/bin/env bash
# make bench: runs every benchmark binary; each prints JSON (with its own
# baseline measured in the same run). Results land in $build/bench-results/.
# The benchmarks on real data read LOOPMAP_DATA and fail without it; it is
# found as .ci/run finds it (deploy/loopmap_data.sh).
set -euo pipefail
# shellcheck source=SCRIPTDIR/../deploy/loopmap_data.sh
source "$(dirname "$0")/../deploy/loopmap_data.sh"
find_loopmap_data bench || exit 1
echo "bench: LOOPMAP_DATA=$LOOPMAP_DATA" >&2
build=${1:-build}
results="$build/bench-results"
mkdir -p "$results"
for bench in "$build"/bin/*_bench; do
  [ -x "$bench" ] || continue
  name=$(basename "$bench")
  echo "== $name" >&2
  "$bench" --benchmark_format=json >"$results/$name.json" 2>"$results/$name.log" ||
    "$bench" >"$results/$name.json" 2>"$results/$name.log"
  echo "   -> $results/$name.json" >&2
done
