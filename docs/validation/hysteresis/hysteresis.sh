#!/usr/bin/env bash
# Hysteresis near yield at mu_s = 0.3, N = 2000, p a/kn = 1e-4 (docs/validation.md, "Hysteresis
# near yield"): a packing flowing at tau/p = 0.42 has its stress ratio lowered to TAU, and runs
# on for STEPS steps (default 1e6); a jammed packing started at the same TAU arrests below 0.38
# (docs/validation/arrest). Resumable: finished runs are kept, and continued in place when STEPS
# asks for more.
#
#   [STEPS=N] bash docs/validation/hysteresis/hysteresis.sh GDEM_RUN OUT [TAU ...]   # default 0.38 0.36
#   python3 docs/validation/arrest/time_to_arrest.py OUT --md F.md --csv F.csv --png F.png
set -euo pipefail
run=$1
out=$2
shift 2
taus=${*:-0.38 0.36}
flow=400000   # production steps at tau/p = 0.42 before the step down
steps=${STEPS:-1000000} # production steps after it

ini() { # ini FILE TAU SEED STEPS
  cat >"$1" <<INI
# gdem-run config written by docs/validation/hysteresis/hysteresis.sh
[system]
particles = 2000
seed = $3
[contact]
friction = 0.3
[ensemble]
type = constant_stress
pressure = 1e-4
shear_stress_ratio = $2
[run]
steps = $4
sample_every = 100
progress = plain
INI
}

for seed in 1 2; do
  src=$out/flowing/tau0.42_seed$seed
  if [ ! -f "$src/run/state_final.txt" ]; then
    mkdir -p "$src"
    ini "$src/point.ini" 0.42 "$seed" "$flow"
    "$run" --config "$src/point.ini" --run.output="$src/run" --run.overwrite=true \
      >"$src/gdem-run.log" 2>&1
  fi
  for tau in $taus; do
    p=$out/points/tau${tau}_seed$seed
    if [ -f "$p/run/summary.json" ]; then
      done=$(sed -n 's/^phase production \([0-9]*\) .*/\1/p' "$p/run/state_final.txt")
      [ "$done" -ge $((flow + steps)) ] && continue
      # a shorter finished run continues in place to the new length
      "$run" --config "$p/point.ini" --run.restart="$p/run/state_final.txt" \
        --run.output="$p/run" --run.steps=$((flow + steps)) >>"$p/gdem-run.log" 2>&1
      echo "hysteresis: $p: $(tail -1 "$p/gdem-run.log")"
      continue
    fi
    mkdir -p "$p"
    ini "$p/point.ini" "$tau" "$seed" $((flow + steps))
    "$run" --config "$p/point.ini" --run.restart="$src/run/state_final.txt" \
      --run.output="$p/run" --run.overwrite=true >"$p/gdem-run.log" 2>&1
    echo "hysteresis: $p: $(tail -1 "$p/gdem-run.log")"
  done
done
