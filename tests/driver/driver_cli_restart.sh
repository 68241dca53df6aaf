#!/usr/bin/env bash
# gdem-run restarts are exact: a run killed with SIGTERM (mid-production, or during the
# preparation, also while the jammed test evaluates its full window) and resumed in place writes
# the same state_final.txt and thermo.csv, byte for byte, as the uninterrupted run, for
# constant_stress and constant_volume on one and two threads.
# usage: driver_cli_restart.sh /path/to/gdem-run
source "$(dirname "$0")/common.sh"
exact() { python3 -c "import json; print(json.load(open('$1/run.json'))['restart_result']['exact'])"; }

# straight vs killed-and-resumed: name phase rows args... (kill after `rows` rows of `phase`;
# $expect: a line the interrupted run's checkpoint must hold)
expect=""
compare() {
  local name=$1 phase=$2 rows=$3; shift 3
  local s="$tmp/$name.straight" k="$tmp/$name.killed"
  "$run" --run.output="$s" --run.progress=none "$@" >/dev/null 2>"$s.err"
  check "$name: straight run exit 0 ($(tail -1 "$s.err"))" "[ $? -eq 0 ]"
  "$run" --run.output="$k" --run.progress=none "$@" >/dev/null 2>"$k.err" &
  local pid=$! t=0
  while [ $t -lt 3000 ]; do
    if [ -f "$k/thermo.csv" ] && awk -F, -v p="$phase" -v n="$rows" 'NR>1 && $3==p {f++} END {exit !(f>=n)}' "$k/thermo.csv"; then break; fi
    sleep 0.02; t=$((t+1))
  done
  kill -TERM $pid
  wait $pid
  local rc=$?
  check "$name: SIGTERM exit 143 (got $rc)" "[ $rc -eq 143 ]"
  check "$name: checkpoint in phase $phase" "grep -q '^phase $([ "$phase" = 0 ] && echo preparation || echo production) ' $k/state_checkpoint.txt"
  [ -n "$expect" ] && check "$name: checkpoint holds '$expect'" "grep -qx '$expect' $k/state_checkpoint.txt"
  "$run" --run.output="$k" --run.progress=none --run.restart="$k/state_checkpoint.txt" "$@" \
    >/dev/null 2>"$k.err2"
  rc=$?
  check "$name: resumed in place exit 0 (got $rc: $(tail -1 "$k.err2"))" "[ $rc -eq 0 ]"
  check "$name: the resume is exact" "[ \"\$(exact $k)\" = True ]"
  check "$name: state_final.txt identical" "cmp -s $s/state_final.txt $k/state_final.txt"
  check "$name: thermo.csv identical (every row once)" "cmp -s $s/thermo.csv $k/thermo.csv"
}

small="--system.particles=150 --run.sample_every=20"
# Two threads split the force pass above 4096 listed pairs: a larger system.
large="--system.particles=1500 --neighbour.strategy=verlet_list --run.sample_every=20"
for threads in 1 2; do
  sys="$small --run.steps=20000"
  [ $threads = 2 ] && sys="$large --run.steps=3000"
  compare "stress.t$threads" 1 3 $sys --run.threads=$threads
  compare "volume.t$threads" 1 3 $sys --run.threads=$threads \
    --ensemble.type=constant_volume --ensemble.volume_fraction=0.6
done
# Checkpoints written during the preparation (one thread; a system slow enough to be caught).
compare "stress.prep" 0 2 $large --run.steps=100 --run.preparation_max_steps=1000
compare "volume.prep" 0 2 $large --run.steps=100 --ensemble.type=constant_volume \
  --ensemble.volume_fraction=0.6 --run.compression_rate=3e-4
# Killed while the jammed test runs: 100-step samples make its window 40 samples (4000 steps);
# after 42 samples the window is full and evaluated at every sample, the gas not yet jammed.
expect="table driver.jammed_window real 40 3"
compare "stress.jamming" 0 42 --system.particles=1500 --neighbour.strategy=verlet_list \
  --run.sample_every=100 --run.steps=100 --run.preparation_max_steps=10000
expect=""
finish
