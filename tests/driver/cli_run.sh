#!/usr/bin/env bash
# gdem-run end to end on a tiny system: outputs exist, thermo.csv has the documented columns,
# run.json and summary.json parse, a re-run into the same folder is refused, periodic checkpoints
# are written, and a restart from the final state continues its step count with its springs.
source "$(dirname "$0")/common.sh"
"$run" --system.particles=120 --run.steps=600 --run.sample_every=50 --run.preparation_max_steps=3000 \
  --run.checkpoint_every=500 --run.output="$tmp/a" --run.progress=plain 2>"$tmp/err.txt" >/dev/null
check "exit 0" "[ $? -eq 0 ]"
for f in thermo.csv run.json summary.json state_final.txt state_checkpoint.txt; do check "$f written" "[ -s $tmp/a/$f ]"; done
hdr=$(head -1 "$tmp/a/thermo.csv")
for col in step time phi p sigma_xx sigma_yy sigma_zz sigma_xy sigma_xz sigma_yz L_xx L_xy gamma_dot I mu1 F_xy contacts; do
  check "column $col" "tr ',' '\n' <<<'$hdr' | grep -qx '$col'"
done
check "progress on stderr" "grep -q 'steps/s' $tmp/err.txt"
check "json parses" "python3 -c 'import json,sys; r=json.load(open(\"$tmp/a/run.json\")); s=json.load(open(\"$tmp/a/summary.json\")); assert r[\"status\"]==\"completed\"; assert \"tc\" in r[\"derived\"] and \"cell_mass_W_g\" in r[\"derived\"]; assert \"mean\" in s[\"steady\"][\"phi\"]'"
"$run" --system.particles=120 --run.steps=10 --run.output="$tmp/a" --run.progress=none >/dev/null 2>&1
check "re-run refused" "[ $? -eq 1 ]"
# run.summarise_only rewrites summary.json from thermo.csv: the same bytes with the same build,
# and nothing else touched; a folder without a completed run is refused naming the key.
cp "$tmp/a/summary.json" "$tmp/summary_first.json"
echo '{}' > "$tmp/a/summary.json"
before=$(ls -l --time-style=+%s.%N "$tmp/a" | grep -v summary.json)
"$run" --system.particles=120 --run.steps=600 --run.sample_every=50 --run.preparation_max_steps=3000 \
  --run.checkpoint_every=500 --run.output="$tmp/a" --run.summarise_only=true >/dev/null 2>&1
check "summarise_only exit 0" "[ $? -eq 0 ]"
check "summarise_only: the same summary.json" "cmp -s $tmp/a/summary.json $tmp/summary_first.json"
check "summarise_only: nothing else written" "[ \"\$(ls -l --time-style=+%s.%N $tmp/a | grep -v summary.json)\" = \"\$before\" ]"
msg=$("$run" --run.output="$tmp/none" --run.summarise_only=true 2>&1 >/dev/null)
check "summarise_only without a run: exit 1 naming the key" "[ $? -eq 1 ] && grep -q run.summarise_only <<<\"\$msg\""
check "checkpoints keep springs and P_g" "head -1 $tmp/a/state_final.txt | grep -qx 'gdem_checkpoint 4' && grep -q '^cell_momentum ' $tmp/a/state_final.txt && grep -q '^contacts [1-9]' $tmp/a/state_final.txt"
last=$(sed -n 's/^time .* step \([0-9]*\)$/\1/p' "$tmp/a/state_final.txt")
"$run" --run.restart="$tmp/a/state_final.txt" --run.steps=800 --run.sample_every=50 \
  --run.output="$tmp/b" --run.progress=none >/dev/null 2>"$tmp/err_b.txt"
check "restart exit 0" "[ $? -eq 0 ]"
check "restart continues the step count" "[ \"\$(sed -n 2p $tmp/b/thermo.csv | cut -d, -f1)\" = '$last' ] && [ \"\$(tail -1 $tmp/b/thermo.csv | cut -d, -f1)\" = \"\$(($last + 200))\" ]"
check "restart restores springs and cell momentum" "python3 -c 'import json; r=json.load(open(\"$tmp/b/run.json\"))[\"restart_result\"]; assert r[\"step\"]==$last and r[\"springs_restored\"]==r[\"contacts_in_file\"]>0 and r[\"cell_momentum_restored\"], r'"
# From the periodic checkpoint, another ensemble and law: constant_volume, frictionless.
ck=$(sed -n 's/^time .* step \([0-9]*\)$/\1/p' "$tmp/a/state_checkpoint.txt")
kp=$(sed -n 's/^phase production \([0-9]*\) .*/\1/p' "$tmp/a/state_checkpoint.txt")
"$run" --run.restart="$tmp/a/state_checkpoint.txt" --ensemble.type=constant_volume \
  --contact.law=frictionless --run.steps=$((kp + 100)) --run.sample_every=50 --run.output="$tmp/c" \
  --run.progress=none >/dev/null 2>"$tmp/err_c.txt"
check "restart from state_checkpoint.txt exit 0" "[ $? -eq 0 ]"
check "periodic checkpoint from production" "grep -q '^phase production ' $tmp/a/state_checkpoint.txt && [ \"\$(sed -n 2p $tmp/c/thermo.csv | cut -d, -f1)\" = '$ck' ]"
check "frictionless restart has no springs" "python3 -c 'import json; r=json.load(open(\"$tmp/c/run.json\"))[\"restart_result\"]; assert r[\"springs_restored\"]==0 and not r[\"cell_momentum_restored\"] and r[\"cell_momentum_in_file\"] and not r[\"exact\"] and \"not_exact_because\" in r, r'"
# The seed is recorded with all its digits; fixed_cell runs from a fresh start.
"$run" --system.particles=120 --system.seed=9223372036854775808 --ensemble.type=fixed_cell \
  --run.steps=100 --run.sample_every=50 --run.output="$tmp/d" --run.progress=none >/dev/null 2>"$tmp/err_d.txt"
check "fixed_cell from a fresh start exit 0 ($(tail -1 $tmp/err_d.txt))" "[ $? -eq 0 ]"
check "seed 2^63 recorded exactly" "grep -q '\"system.seed\": 9223372036854775808,' $tmp/d/run.json"
check "fixed_cell completed" "grep -q '\"status\": \"completed\"' $tmp/d/run.json"
# run.overwrite removes every file the earlier run wrote (state_checkpoint.txt of run a).
"$run" --system.particles=120 --ensemble.type=fixed_cell --run.steps=50 --run.sample_every=50 \
  --run.output="$tmp/a" --run.overwrite=true --run.progress=none >/dev/null 2>&1
check "overwrite exit 0" "[ $? -eq 0 ]"
check "overwrite removed the earlier checkpoint" "[ ! -e $tmp/a/state_checkpoint.txt ] && [ \"\$(wc -l < $tmp/a/thermo.csv)\" -eq 3 ]"
# constant_volume at phi = 0.69: the overlap bound refuses the production (exit 3), or warns.
"$run" --system.particles=120 --ensemble.type=constant_volume --ensemble.volume_fraction=0.69 \
  --run.compression_rate=0.01 --run.steps=50 --run.sample_every=50 --run.output="$tmp/e" \
  --run.progress=none >/dev/null 2>"$tmp/err_e.txt"
check "dense constant_volume refused (exit 3)" "[ $? -eq 3 ] && grep -q 'run.allow_overlap' $tmp/err_e.txt && grep -q '\"status\": \"failed\"' $tmp/e/run.json"
"$run" --system.particles=120 --ensemble.type=constant_volume --ensemble.volume_fraction=0.69 \
  --run.compression_rate=0.01 --run.steps=50 --run.sample_every=50 --run.output="$tmp/f" \
  --run.allow_overlap=true --run.progress=none >/dev/null 2>"$tmp/err_f.txt"
check "allow_overlap runs with a warning" "[ $? -eq 0 ] && python3 -c 'import json; r=json.load(open(\"$tmp/f/run.json\")); assert r[\"warnings\"] and r[\"preparation_result\"][\"springs_kept\"] > 0 and r[\"production_start\"][\"max_overlap_over_diameter\"] > 0.05, r'"
# run.preparation = dilute: the gas flows at I ~ 1-10 at phi < 0.4, so the runaway checks wait
# until phi reaches 0.4; before that, a gas expanding to half its start is stopped.
dil=(--system.particles=200 --run.preparation=dilute --contact.friction=0 --run.progress=none)
"$run" "${dil[@]}" --ensemble.shear_stress_ratio=0.3 --run.steps=3000 --run.output="$tmp/g" >/dev/null 2>&1
check "dilute start runs through its gas with the default runaway checks" "[ $? -eq 0 ]"
"$run" "${dil[@]}" --ensemble.shear_stress_ratio=0.3 --run.steps=60000 --run.max_inertial_number=0.05 \
  --run.output="$tmp/h" >/dev/null 2>"$tmp/err_h.txt"
check "dilute start: I checked once dense (exit 3)" "[ $? -eq 3 ] && grep -q 'runaway flow' $tmp/err_h.txt && python3 -c 'import csv; r=list(csv.DictReader(open(\"$tmp/h/thermo.csv\"))); assert float(r[-2][\"phi\"]) >= 0.4 > float(r[-3][\"phi\"]), [x[\"phi\"] for x in r[-3:]]'"
"$run" "${dil[@]}" --ensemble.shear_stress_ratio=0.6 --run.steps=20000 --run.output="$tmp/i" >/dev/null 2>"$tmp/err_i.txt"
check "dilute start: an expanding gas stopped (exit 3)" "[ $? -eq 3 ] && grep -q 'fell below half its dilute start (0.05) before reaching 0.4' $tmp/err_i.txt && grep -q '\"status\": \"failed\"' $tmp/i/run.json"
finish
