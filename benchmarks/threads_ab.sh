#!/bin/bash
# Two builds of shear_throughput compared on two threads, with the one-thread speed-up of each:
# per round, one thread (A), two threads (A), two threads (B), one thread (B), all on the same
# state. The speed-up of each build is over the mean of the round's two one-thread runs (the
# host's speed drifts between rounds); the last column is B / A on two threads. Medians at the end.
#   GDEM_BIN_A=<old shear_throughput> GDEM_BIN_B=<new shear_throughput> STATE=<state file> \
#     N=10000 ROUNDS=12 bash benchmarks/threads_ab.sh
set -euo pipefail
A=${GDEM_BIN_A:?set GDEM_BIN_A to the reference shear_throughput}
B=${GDEM_BIN_B:-build/perf/benchmarks/shear_throughput}
ROUNDS=${ROUNDS:-12}
. "$(dirname "$0")/threads_common.sh"
for r in $(seq "$ROUNDS"); do
  a1=$(rate "$A" 1)
  a2=$(rate "$A" 2)
  b2=$(rate "$B" 2)
  b1=$(rate "$B" 1)
  echo "$r $a1 $a2 $b2 $b1"
done | awk '
  function median(x, n,   i, j, t) {
    for (i = 2; i <= n; ++i) for (j = i; j > 1 && x[j - 1] > x[j]; --j) { t = x[j]; x[j] = x[j - 1]; x[j - 1] = t }
    return n % 2 ? x[(n + 1) / 2] : (x[n / 2] + x[n / 2 + 1]) / 2 }
  { m = ($2 + $5) / 2; n++; sa[n] = $3 / m; sb[n] = $4 / m; q[n] = $4 / $3
    printf "round %d: 1 thread %.3e / %.3e  2 threads A %.3e (%.3fx)  B %.3e (%.3fx)  B/A %.3f\n",
      $1, $2, $5, $3, sa[n], $4, sb[n], q[n] }
  END { printf "median speed-up A %.3f  B %.3f  B/A on two threads %.3f (%d rounds)\n",
    median(sa, n), median(sb, n), median(q, n), n }'
