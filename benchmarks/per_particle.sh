#!/bin/bash
# Per-particle cost from 1e3 to 1e5 particles (docs/performance.md, "Current figures"): a steady
# N = 1000 state tiled 5 x 5 x 4 (1e5) and 5 x 5 x 5 (1.25e5), the same local structure at every
# size. Every size runs the same STEPS steps in SEGMENTS segments, so the tiles follow the same
# trajectory and every run does the same work per particle (the mean contact number over the
# timed steps, printed as Z, is the same; it changes with the step count, so sizes timed over
# different step counts are not comparable). Per round, pinned to one vCPU: N = 1000, 1e5,
# 1.25e5, N = 1000 again; each large size is divided by the faster N = 1000 run of its round.
#   GDEM_BIN=build/perf/benchmarks/shear_throughput STATE=st1000.txt ROUNDS=8 CPU=0 \
#     STEPS=600 SEGMENTS=3 bash benchmarks/per_particle.sh
# STATE is prepared (and written) by shear_throughput when the file does not exist.
set -euo pipefail
B=${GDEM_BIN:-build/perf/benchmarks/shear_throughput}
STATE=${STATE:-st1000.txt}
ROUNDS=${ROUNDS:-8}
CPU=${CPU:-0}
STEPS=${STEPS:-600}
SEGMENTS=${SEGMENTS:-3}
ns() { # "ns Z": ns per particle-step of the fastest timed segment, mean Z of the timed steps
  taskset -c "$CPU" "$B" --particles 1000 --state "$STATE" --steps "$STEPS" --segments "$SEGMENTS" \
    "$@" | sed -n 's/^RESULT.*best_segment=\([^ ]*\).*Z_mean=\([^ ]*\).*/\1 \2/p' |
    awk '{ printf "%.2f %s", 1e9 / $1, $2 }'
}
[ -f "$STATE" ] || "$B" --particles 1000 --state "$STATE" --steps 10 >/dev/null
for r in $(seq "$ROUNDS"); do
  echo "$r $(ns) $(ns --replicate 5,5,4) $(ns --replicate 5) $(ns)"
done | awk '
  function median(x, n,   i, j, t) {
    for (i = 2; i <= n; ++i) for (j = i; j > 1 && x[j - 1] > x[j]; --j) { t = x[j]; x[j] = x[j - 1]; x[j - 1] = t }
    return n % 2 ? x[(n + 1) / 2] : (x[n / 2] + x[n / 2 + 1]) / 2 }
  { m = $2 < $8 ? $2 : $8; n++; q1[n] = $4 / m; q2[n] = $6 / m
    printf "round %d: N=1000 %s %s ns  N=1e5 %s ns (x%.3f)  N=1.25e5 %s ns (x%.3f)  Z %s %s %s %s\n",
      $1, $2, $8, $4, q1[n], $6, q2[n], $3, $5, $7, $9 }
  END { printf "median ratio to N = 1000: N = 1e5 x%.3f, N = 1.25e5 x%.3f (%d rounds)\n",
    median(q1, n), median(q2, n), n }'
