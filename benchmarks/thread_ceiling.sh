#!/bin/bash
# What two threads can gain on this machine: per round, one 1-thread run alone, two independent
# 1-thread runs at the same time (the ceiling a perfectly parallel code could reach), and one
# 2-thread run, all of shear_throughput on the same state.
#   GDEM_BIN=build/perf/benchmarks/shear_throughput STATE=<state file> N=10000 ROUNDS=8 \
#     bash benchmarks/thread_ceiling.sh
set -euo pipefail
B=${GDEM_BIN:-build/perf/benchmarks/shear_throughput}
ROUNDS=${ROUNDS:-8}
. "$(dirname "$0")/threads_common.sh"
run() { rate "$B" "$1"; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for r in $(seq "$ROUNDS"); do
  alone=$(run 1)
  run 1 >"$tmp/a" &
  run 1 >"$tmp/b"
  wait
  two=$(run 2)
  awk -v r="$r" -v x="$alone" -v a="$(cat "$tmp/a")" -v b="$(cat "$tmp/b")" -v t="$two" 'BEGIN {
    printf "round %d: alone %.3e  two processes %.3e + %.3e = %.2fx alone  2 threads %.3e = %.2fx alone (%.2f of the two processes)\n",
      r, x, a, b, (a + b) / x, t, t / x, t / (a + b) }'
done
