#!/usr/bin/env bash
# gdem-run end to end on a tiny system: outputs exist, thermo.csv has the documented columns,
# run.json and summary.json parse, a re-run into the same folder is refused.
set -u
run=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0 fail=0
check() { if eval "$2"; then pass=$((pass+1)); else echo "FAIL: $1"; fail=$((fail+1)); fi; }
"$run" --system.particles=120 --run.steps=600 --run.sample_every=50 --run.preparation_max_steps=3000 \
  --run.output="$tmp/a" --run.progress=plain 2>"$tmp/err.txt" >/dev/null
check "exit 0" "[ $? -eq 0 ]"
for f in thermo.csv run.json summary.json state_final.txt; do check "$f written" "[ -s $tmp/a/$f ]"; done
hdr=$(head -1 "$tmp/a/thermo.csv")
for col in step time phi p sigma_xx sigma_yy sigma_zz sigma_xy sigma_xz sigma_yz L_xx L_xy gamma_dot I mu1 F_xy contacts; do
  check "column $col" "tr ',' '\n' <<<'$hdr' | grep -qx '$col'"
done
check "progress on stderr" "grep -q 'steps/s' $tmp/err.txt"
check "json parses" "python3 -c 'import json,sys; r=json.load(open(\"$tmp/a/run.json\")); s=json.load(open(\"$tmp/a/summary.json\")); assert r[\"status\"]==\"completed\"; assert \"tc\" in r[\"derived\"] and \"cell_mass_W_g\" in r[\"derived\"]; assert \"mean\" in s[\"steady\"][\"phi\"]'"
"$run" --system.particles=120 --run.steps=10 --run.output="$tmp/a" --run.progress=none >/dev/null 2>&1
check "re-run refused" "[ $? -eq 1 ]"
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
