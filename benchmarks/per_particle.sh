#!/bin/bash
# Per-particle cost from 1e3 to 1e5 particles (docs/performance.md, "Per-particle cost"): a steady
# N = 1000 state tiled 5 x 5 x 4 (1e5) and 5 x 5 x 5 (1.25e5), the same local structure and
# contact number at every size. Per round, pinned to one vCPU: N = 1000, 1e5, 1.25e5, N = 1000
# again; each large size is divided by the faster N = 1000 run of its round.
#   GDEM_BIN=build/perf/benchmarks/shear_throughput STATE=st1000.txt ROUNDS=8 CPU=0 \
#     bash benchmarks/per_particle.sh
# STATE is prepared (and written) by shear_throughput when the file does not exist.
set -euo pipefail
B=${GDEM_BIN:-build/perf/benchmarks/shear_throughput}
STATE=${STATE:-st1000.txt}
ROUNDS=${ROUNDS:-8}
CPU=${CPU:-0}
ns() { # ns per particle-step of the fastest timed segment
  taskset -c "$CPU" "$B" --particles 1000 --state "$STATE" "$@" |
    sed -n 's/^RESULT.*best_segment=\([^ ]*\).*/\1/p' | awk '{ printf "%.2f", 1e9 / $1 }'
}
[ -f "$STATE" ] || "$B" --particles 1000 --state "$STATE" --steps 10 >/dev/null
for r in $(seq "$ROUNDS"); do
  a=$(ns --steps 1000 --segments 4)
  b=$(ns --replicate 5,5,4 --steps 600 --segments 3)
  c=$(ns --replicate 5 --steps 600 --segments 3)
  d=$(ns --steps 1000 --segments 4)
  awk -v r="$r" -v a="$a" -v b="$b" -v c="$c" -v d="$d" 'BEGIN { m = a < d ? a : d
    printf "round %d: N=1000 %s %s ns  N=1e5 %s ns (x%.3f)  N=1.25e5 %s ns (x%.3f)\n",
      r, a, d, b, b / m, c, c / m }'
done
