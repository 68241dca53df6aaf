#!/usr/bin/env bash
# gdem-study's expansion of a study file into points: [study KEY=VALUE] sections give the points
# with that value their own lists (two frictions with different tau/p lists expand to exactly
# the intended points, with the right configs) and their own target_strain and max_steps; bad
# sections are refused with their name; examples/studies/paper.ini expands to its 48 points and
# every study file under examples/studies and docs/validation expands. Needs no gdem-run (emit
# only writes files).
#   study_sweep.sh GDEM_STUDY SOURCE_DIR
source "$(dirname "$0")/common.sh"
export GDEM_RUN=/nonexistent GDEM_CALIBRATE=/nonexistent

cat >"$work/two.ini" <<'INI'
[study]
name = two
mu_s = 0.1, 0.3
tau_over_p = 0.4, 0.5, 0.6
seeds = 1, 2
N = 200
steps = 1000

[study mu_s = 0.1]
tau_over_p = range(0.2, 0.3, 0.1)
N = 300
INI
"$study" emit parallel "$work/two.ini" --out "$work/two" >/dev/null || fail "emit exit $?"
sed 's/.* run-point [^ ]* //' "$work/two/parallel/jobs.txt" >"$work/got.txt"
cat >"$work/want.txt" <<'TXT'
mus0.1_tau0.2_seed1_N300
mus0.1_tau0.2_seed2_N300
mus0.1_tau0.3_seed1_N300
mus0.1_tau0.3_seed2_N300
mus0.3_tau0.4_seed1_N200
mus0.3_tau0.4_seed2_N200
mus0.3_tau0.5_seed1_N200
mus0.3_tau0.5_seed2_N200
mus0.3_tau0.6_seed1_N200
mus0.3_tau0.6_seed2_N200
TXT
diff "$work/want.txt" "$work/got.txt" || fail "the points are not the intended ones"
cmp "$work/got.txt" "$work/two/points.txt" || fail "points.txt differs from jobs.txt"
for n in $(cat "$work/want.txt"); do
  ini=$work/two/points/$n/point.ini
  mu=${n#mus}; mu=${mu%%_*}
  tau=${n#*_tau}; tau=${tau%%_*}
  seed=${n#*_seed}; seed=${seed%%_*}
  np=${n##*_N}
  grep -qx "friction = $mu" "$ini" && grep -qx "shear_stress_ratio = $tau" "$ini" &&
    grep -qx "seed = $seed" "$ini" && grep -qx "particles = $np" "$ini" ||
    { cat "$ini"; fail "$n: point.ini does not hold its values"; }
done

# Bad sections name themselves.
refuse() {  # refuse WHAT PATTERN: the study file $work/bad.ini exits 1 with PATTERN on stderr
  local rc=0
  "$study" emit parallel "$work/bad.ini" --out "$work/bad" >/dev/null 2>"$work/bad.err" || rc=$?
  [ $rc = 1 ] && grep -q -- "$2" "$work/bad.err" || { cat "$work/bad.err"; fail "$1: exit $rc"; }
}
printf '[study]\nmu_s = 0.1, 0.3\ntau_over_p = 0.5\n[study mu_s=0.2]\ntau_over_p = 0.4\n' >"$work/bad.ini"
refuse "a value the study does not sweep" "\[study mu_s=0.2\]: 0.2 is not one of the study's values of mu_s"
printf '[study]\nmu_s = 0.1, 0.3\ntau_over_p = 0.5\n[study mu_s=0.1]\np = 1e-3\n' >"$work/bad.ini"
refuse "a key without a value for the other points" "\[study mu_s=0.1\] p: give p a value"
printf '[study]\nmu_s = 0.1, 0.3\ntau_over_p = 0.5\n[study mu_s=0.1]\nmu_s = 0.2\n' >"$work/bad.ini"
refuse "the selecting key overridden" "a key that selects points cannot be overridden"
printf '[study]\nmu_s = 0.1, 0.3\np = 1, 2\ntau_over_p = 0.5\n[study mu_s=0.1]\ntau_over_p = 0.4\n[study p=1]\ntau_over_p = 0.3\n' >"$work/bad.ini"
refuse "two sections for one point" "both set ensemble.shear_stress_ratio for one point"
printf '[study]\nmu_s = 0.1, 0.3\ntau_over_p = 0.5\n[study mu_s=0.1]\nmax_steps = ten\n' >"$work/bad.ini"
refuse "a bad study setting" "\[study mu_s=0.1\] max_steps: 'ten' is not a number"
printf '[study]\nmu_s = 0.1, 0.3\ntau_over_p = 0.5\nsteps = 100\n[study mu_s=0.1]\ntarget_strain = 2\n' >"$work/bad.ini"
refuse "target_strain for some points only" "\[study mu_s=0.1\] target_strain: give target_strain in \[study\] too"
printf '[study]\nmu_s = 0.1, 0.3\np = 1, 2\ntau_over_p = 0.5\n[study mu_s=0.1]\nmax_steps = 10\n[study p=1]\nmax_steps = 20\n' >"$work/bad.ini"
refuse "two sections' max_steps for one point" "both set max_steps for one point"
printf '[study]\nmu_s = 0.1\n[study mu_s=0.1]\nname = x\n' >"$work/bad.ini"
refuse "a study setting that is not per point" "'name' is neither a \[study\] shorthand"
printf '[study]\nmu_s = 0.1\n[sweep]\nmu_s = 0.2\n' >"$work/bad.ini"
refuse "an unknown section" "\[sweep\]: unknown section"

# A section of study settings alone changes no point: the points, their order and their configs
# stay; it may select by a key that another section sets (tau/p of mu_s = 0.1 here).
printf '\n[study tau_over_p=0.3]\nmax_steps = 5000\n' | cat "$work/two.ini" - | sed 's/^steps = 1000$/&\nuntil_steady = true/' >"$work/two_cap.ini"
"$study" emit parallel "$work/two_cap.ini" --out "$work/two_cap" >/dev/null || fail "emit exit $?"
cmp "$work/two/points.txt" "$work/two_cap/points.txt" || fail "a settings section reordered the points"
for n in $(cat "$work/want.txt"); do
  diff <(grep -v '^#' "$work/two/points/$n/point.ini") <(grep -v '^#' "$work/two_cap/points/$n/point.ini") ||
    fail "$n: a settings section changed point.ini"
done
printf '[study]\nmu_s = 0.1, 0.3\ntau_over_p = 0.5\n[study mu_s=0.1]\ntau_over_p = 0.3\n[study tau_over_p=0.4]\nmax_steps = 10\n' >"$work/bad.ini"
refuse "a value no point has" "\[study tau_over_p=0.4\]: 0.4 is not one of the study's values of tau_over_p (0.5, 0.3)"
printf '[study]\nmu_s = 0.1, 0.3\ntau_over_p = 0.5\ntarget_strain = 5\n[study mu_s=0.1]\nmin_steps = 50000\nmax_steps = 20000\n' >"$work/bad.ini"
refuse "min_steps above max_steps" "point mus0.1: min_steps = 50000 is above max_steps = 20000"
printf '[study]\nmu_s = 0.1, 0.3\ntau_over_p = 0.5\nuntil_steady = true\n[study mu_s=0.1]\nmax_steps = 1.5e4\n' >"$work/bad.ini"
emit_ok() { "$study" emit parallel "$work/bad.ini" --out "$work/bad" >/dev/null 2>"$work/bad.err" ||
  { cat "$work/bad.err"; fail "$1"; }; }
emit_ok "max_steps = 1.5e4 (a whole number) refused"
printf '[study]\nmu_s = 0.1, 0.3\ntau_over_p = 0.5\n[study mu_s=0.1]\nmax_steps = 1500.5\n' >"$work/bad.ini"
refuse "a fraction of a step" "\[study mu_s=0.1\] max_steps: '1500.5' is not a whole number of steps"
printf '[study]\nmu_s = 0.1, 0.3\ntau_over_p = 0.5\nsteps = 100\n[study mu_s=0.1]\nmax_steps = 1000\n' >"$work/bad.ini"
refuse "max_steps that nothing uses" "\[study mu_s=0.1\] max_steps: used only with target_strain or until_steady = true"
printf '[study]\nmu_s = 0.1\ntau_over_p = 0.5\nsteps = 100\nmax_steps = 1000\n' >"$work/bad.ini"
refuse "the study's max_steps that nothing uses" "study.max_steps: used only with target_strain or until_steady = true"

# A section's target_strain and max_steps apply to its points only: seed 2 asks for twice the
# strain of seed 1; tau/p = 0.1 (expected to arrest) runs the max_steps of its friction.
cat >"$work/own.ini" <<'INI'
[study]
mu_s = 0.1, 0.3
tau_over_p = 0.1, 0.5
seeds = 1, 2
N = 200
target_strain = 5
max_steps = 2000000

[study mu_s=0.1]
max_steps = 3000000

[study seeds=2]
target_strain = 10
INI
"$study" emit parallel "$work/own.ini" --out "$work/own" >/dev/null || fail "emit exit $?"
steps() { sed -n 's/^steps = //p' "$work/own/points/$1/point.ini"; }
[ "$(steps mus0.1_tau0.1_seed1)" = 3000000 ] && [ "$(steps mus0.3_tau0.1_seed2)" = 2000000 ] ||
  fail "arresting points: steps $(steps mus0.1_tau0.1_seed1), $(steps mus0.3_tau0.1_seed2)"
for mu in 0.1 0.3; do
  s1=$(steps mus${mu}_tau0.5_seed1) s2=$(steps mus${mu}_tau0.5_seed2)
  [ "$s1" -lt 2000000 ] && [ $((s2 - 2 * s1)) -ge -200 ] && [ $((s2 - 2 * s1)) -le 200 ] ||
    fail "mu_s $mu: seed 2 runs $s2 steps, not twice seed 1's $s1"
done

# The paper's study: 8 tau/p of its own per friction, 2 seeds each.
"$study" emit parallel "$src/examples/studies/paper.ini" --out "$work/paper" >/dev/null
[ "$(wc -l <"$work/paper/points.txt")" = 48 ] || fail "paper.ini does not expand to 48 points"
for mu in 0.1 0.18 0.3; do
  [ "$(grep -c "^mus${mu}_.*_seed1$" "$work/paper/points.txt")" = 8 ] || fail "mu_s $mu: not 8 tau/p"
done
grep -qx "mus0.1_tau0.22_seed1" "$work/paper/points.txt" && grep -qx "mus0.1_tau0.5_seed2" "$work/paper/points.txt" &&
  grep -qx "mus0.18_tau0.58_seed1" "$work/paper/points.txt" && grep -qx "mus0.3_tau0.65_seed2" "$work/paper/points.txt" ||
  fail "paper.ini: the per-friction ranges are not the documented ones"
! grep -q "^mus0.1_tau0.6" "$work/paper/points.txt" || fail "paper.ini: mu_s 0.1 still runs tau/p 0.6"
# Every study file the project ships expands to its points.
while IFS= read -r f; do
  rm -rf "$work/shipped"
  "$study" emit parallel "$f" --out "$work/shipped" >/dev/null 2>"$work/shipped.err" ||
    { cat "$work/shipped.err"; fail "${f#"$src"/} does not expand"; }
  [ -s "$work/shipped/points.txt" ] || fail "${f#"$src"/} has no points"
done < <(find "$src/examples/studies" "$src/docs/validation" -name '*.ini' | sort)
echo "study_sweep: all checks passed"
