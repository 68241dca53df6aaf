#!/usr/bin/env bash
# gdem-run under SIGTERM and SIGINT, in preparation and in production: exit 143 / 130, run.json
# status "interrupted", thermo.csv of whole rows, a state_checkpoint.txt of the current step that
# resumes the run in place (the earlier rows kept once, the step count continuing).
# usage: cli_signals.sh /path/to/gdem-run
source "$(dirname "$0")/common.sh"
ncol=47
# Start a run in the background, wait for $4 thermo rows of phase $2, send signal $3; returns rc.
interrupt() { # out phase signal rows args...
  local out=$1 phase=$2 sig=$3 rows=$4; shift 4
  "$run" --run.output="$out" --run.progress=none "$@" >/dev/null 2>"$out.err" &
  local pid=$! t=0
  while [ $t -lt 600 ]; do
    if [ -f "$out/thermo.csv" ] && awk -F, -v p="$phase" -v n="$rows" 'NR>1 && $3==p {f++} END {exit !(f>=n)}' "$out/thermo.csv"; then break; fi
    sleep 0.1; t=$((t+1))
  done
  kill -"$sig" $pid
  wait $pid
}
whole_rows() { awk -F, -v n=$ncol 'NF!=n {bad=1} END {exit bad}' "$1" && [ "$(tail -c1 "$1" | od -An -c | tr -d ' ')" = '\n' ]; }
status() { python3 -c "import json; print(json.load(open('$1/run.json'))['status'])"; }
# Steps increase; the one repeat allowed is the last preparation row and the first production one.
increasing() { awk -F, 'NR>2 && ($1<prev || ($1==prev && $3==ph)) {bad=1} NR>1 {prev=$1; ph=$3} END {exit bad}' "$1"; }

# 1. SIGTERM during the constant_volume preparation (a slow compression).
a="$tmp/a"
interrupt "$a" 0 TERM 1 --system.particles=120 --ensemble.type=constant_volume \
  --ensemble.volume_fraction=0.6 --run.compression_rate=3e-4 --run.steps=400 --run.sample_every=50
rc=$?
check "SIGTERM exit 143 (got $rc)" "[ $rc -eq 143 ]"
check "status interrupted" "[ \"\$(status $a)\" = interrupted ]"
check "whole rows after SIGTERM" "whole_rows $a/thermo.csv"
check "preparation checkpoint" "grep -q '^phase preparation [0-9]* [1-9]' $a/state_checkpoint.txt"
ck=$(sed -n 's/^time .* step \([0-9]*\)$/\1/p' "$a/state_checkpoint.txt")
before=$(awk -F, -v s="$ck" 'NR==1 || $1<=s' "$a/thermo.csv" | md5sum)
"$run" --run.output="$a" --run.progress=none --run.restart="$a/state_checkpoint.txt" \
  --system.particles=120 --ensemble.type=constant_volume --ensemble.volume_fraction=0.6 \
  --run.compression_rate=3e-4 --run.steps=400 --run.sample_every=50 >/dev/null 2>"$a.err2"
rc=$?
check "preparation resumed in place exit 0 (got $rc: $(tail -2 $a.err2))" "[ $rc -eq 0 ]"
check "resumed preparation completed" "[ \"\$(status $a)\" = completed ]"
check "earlier rows kept once" "[ \"\$(awk -F, -v s=$ck 'NR==1 || \$1<=s' $a/thermo.csv | md5sum)\" = \"$before\" ] && increasing $a/thermo.csv"
check "resumed preparation reaches production" "awk -F, 'NR>1 && \$3==1 {n++} END {exit !(n>=8)}' $a/thermo.csv && whole_rows $a/thermo.csv"
check "summary written" "[ -s $a/summary.json ]"

# 2. SIGINT during production (constant_stress after compress_then_shear).
b="$tmp/b"
interrupt "$b" 1 INT 4 --system.particles=120 --run.steps=100000000 \
  --run.sample_every=20 --run.dump_every=30
rc=$?
check "SIGINT exit 130 (got $rc)" "[ $rc -eq 130 ]"
check "status interrupted" "[ \"\$(status $b)\" = interrupted ]"
check "whole rows after SIGINT" "whole_rows $b/thermo.csv"
check "production checkpoint" "grep -q '^phase production [1-9]' $b/state_checkpoint.txt && grep -q '^deformation ' $b/state_checkpoint.txt"
k=$(sed -n 's/^phase production \([0-9]*\) .*/\1/p' "$b/state_checkpoint.txt")
ck=$(sed -n 's/^time .* step \([0-9]*\)$/\1/p' "$b/state_checkpoint.txt")
"$run" --run.output="$b" --run.progress=none --run.restart="$b/state_checkpoint.txt" \
  --system.particles=120 --run.steps=$((k + 100)) --run.sample_every=20 --run.dump_every=30 \
  >/dev/null 2>"$b.err2"
rc=$?
check "production resumed in place exit 0 (got $rc: $(tail -2 $b.err2))" "[ $rc -eq 0 ]"
check "production continues to run.steps in total" "[ \"\$(tail -1 $b/thermo.csv | cut -d, -f1)\" = \"\$(($ck + 100))\" ] && increasing $b/thermo.csv && whole_rows $b/thermo.csv"
check "F continues across the resume" "python3 -c '
import csv
r=[x for x in csv.DictReader(open(\"$b/thermo.csv\")) if x[\"phase\"]==\"1\"]
f=[float(x[\"F_xy\"]) for x in r]
assert abs(f[0])<1e-12 and f[-1]>max(f[:len(f)//2])>0, f'"
check "dump frames once each, whole, across the resume" "awk 'p {print} {p = (\$0 == \"ITEM: TIMESTEP\")}' $b/dump.lammpstrj | awk 'NR>1 && \$1<=prev {bad=1} {prev=\$1} END {exit bad}' && [ \"\$(grep -c '^ITEM: ATOMS' $b/dump.lammpstrj)\" -eq \"\$(( (\$(wc -l < $b/dump.lammpstrj)) / 129 ))\" ]"
# A resume that asks for no more steps than the file has is refused before anything is written.
"$run" --run.output="$b" --run.progress=none --run.restart="$b/state_checkpoint.txt" \
  --run.steps=$k >/dev/null 2>"$b.err3"
check "run.steps below the checkpoint's count refused" "[ $? -eq 1 ] && grep -q 'run.steps' $b.err3"
finish
