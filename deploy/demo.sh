#!/usr/bin/env bash
# make demo: simulate a robot run, start loopmapd on a temporary database,
# stream the run into it over gRPC, print the accepted closures and write a
# picture of the map beside the ground truth.
set -euo pipefail
build=${1:-build}
bin="$(cd "$build/bin" && pwd)"
out=${LOOPMAP_DEMO_DIR:-$(mktemp -d /tmp/loopmap-demo.XXXXXX)}
mkdir -p "$out"

echo "== simulating a robot in the 'loop' world (seed 1) -> $out/log"
"$bin/loopmap" simulate --out "$out/log" --world loop --seed 1

echo "== starting loopmapd on $out/map.db"
"$bin/loopmapd" --db "$out/map.db" --listen 127.0.0.1:0 >"$out/loopmapd.log" 2>&1 &
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null || true; wait $daemon 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do
  grep -q "listening on" "$out/loopmapd.log" 2>/dev/null && break
  sleep 0.1
done
addr=$(sed -n 's/^loopmapd listening on \([^ ]*\) .*/\1/p' "$out/loopmapd.log")
[ -n "$addr" ] || { echo "loopmapd did not start:"; cat "$out/loopmapd.log"; exit 1; }
# Auth is on: the first start wrote the admin token beside the database.
lm() { "$bin/loopmap" --server "$addr" --token-file "$out/map.db.admin-token" "$@"; }

echo "== streaming keyframes to $addr"
lm map create demo
lm replay --map demo "$out/log"

echo "== accepted closures"
lm closures --map demo

echo "== map picture"
lm map render --map demo --out "$out/map.png" --gt "$out/log"
lm map list

kill -TERM $daemon
wait $daemon || true
trap - EXIT
echo "== done: $out/map.png (database $out/map.db)"
