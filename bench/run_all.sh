#!/usr/bin/env bash
# make bench: runs every benchmark binary; each prints JSON (with its own
# baseline measured in the same run). Results land in $build/bench-results/.
set -euo pipefail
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
