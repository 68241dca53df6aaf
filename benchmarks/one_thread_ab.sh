#!/bin/bash
# Two builds of shear_throughput on one thread, alternating A, B, B, A per round on the same
# state, pinned to one vCPU; prints each round's B / A (the mean of its two runs of each) and the
# median with the range at the end.
#   GDEM_BIN_A=<old shear_throughput> GDEM_BIN_B=<new shear_throughput> STATE=st2000.txt \
#     N=2000 STEPS=20000 ROUNDS=6 CPU=0 bash benchmarks/one_thread_ab.sh
set -euo pipefail
A=${GDEM_BIN_A:?set GDEM_BIN_A to the reference shear_throughput}
B=${GDEM_BIN_B:-build/perf/benchmarks/shear_throughput}
: "${STATE:?set STATE to a state file for shear_throughput --state (docs/performance.md)}"
N=${N:-2000}
STEPS=${STEPS:-20000}
ROUNDS=${ROUNDS:-6}
CPU=${CPU:-0}
rate() { taskset -c "$CPU" "$1" --particles "$N" --state "$STATE" --steps "$STEPS" --threads 1 |
  sed -n 's/^RESULT.*atom_steps_per_s=\([^ ]*\).*/\1/p'; }
for r in $(seq "$ROUNDS"); do
  a1=$(rate "$A")
  b1=$(rate "$B")
  b2=$(rate "$B")
  a2=$(rate "$A")
  echo "$r $a1 $b1 $b2 $a2"
done | awk '
  function median(x, n,   i, j, t) {
    for (i = 2; i <= n; ++i) for (j = i; j > 1 && x[j - 1] > x[j]; --j) { t = x[j]; x[j] = x[j - 1]; x[j - 1] = t }
    return n % 2 ? x[(n + 1) / 2] : (x[n / 2] + x[n / 2 + 1]) / 2 }
  { n++; q[n] = ($3 + $4) / ($2 + $5)
    printf "round %d: A %.4e %.4e  B %.4e %.4e  B/A %.3f\n", $1, $2, $5, $3, $4, q[n] }
  END { median(q, n); printf "median B/A %.3f (%.3f-%.3f, %d rounds)\n", median(q, n), q[1], q[n], n }'
