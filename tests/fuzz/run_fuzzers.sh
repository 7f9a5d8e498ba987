#!/usr/bin/env bash
# Runs every libFuzzer target of a fuzz build for SECONDS each from its seed
# corpus (tests/fuzz/corpus/NAME, never written to: new inputs go to a scratch
# corpus), two at a time. A crash, leak, timeout or sanitizer report fails the
# run and leaves the reproducer in FUZZ_OUT (default build-fuzz/fuzz-out).
#   tests/fuzz/run_fuzzers.sh BUILD_DIR SECONDS
set -euo pipefail
build="${1:?build dir}"
seconds="${2:?seconds per target}"
src="$(cd "$(dirname "$0")" && pwd)"
out="${FUZZ_OUT:-$build/fuzz-out}"
mkdir -p "$out"
targets=(keyframe_request_fuzzer feature_codec_fuzzer keyframe_log_fuzzer se2_graph_fuzzer
  carmen_log_fuzzer)

run_one() {
  local name="$1" corpus_name="${1%_fuzzer}"
  local scratch="$out/$corpus_name-corpus" log="$out/$name.log"
  rm -rf "$scratch" && mkdir -p "$scratch"
  # -rss_limit_mb / -timeout: an input that needs more than 2 GiB or 10 s is a
  # finding, not a slow machine.
  if "$build/bin/$name" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$out/$name-" \
      "$scratch" "$src/corpus/$corpus_name" >"$log" 2>&1; then
    echo "fuzz $name: clean for ${seconds} s," \
      "$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') runs," \
      "$(find "$scratch" -type f | wc -l) new corpus inputs"
  else
    echo "fuzz $name: FAILED, see $log"; tail -40 "$log"; return 1
  fi
}

status=0
pids=()
for name in "${targets[@]}"; do
  [[ -x "$build/bin/$name" ]] || { echo "fuzz: $build/bin/$name not built"; exit 1; }
  run_one "$name" & pids+=($!)
  if (( ${#pids[@]} == 2 )); then
    for p in "${pids[@]}"; do wait "$p" || status=1; done
    pids=()
  fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
exit $status
