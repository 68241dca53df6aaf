#!/usr/bin/env bash
# gdem-study's until_steady: a flowing point that is not certified steady continues in place,
# doubling its production steps up to max_steps (its section's), and ends with the thermo.csv and
# state_final.txt of a run of max_steps from the start; an arrested point does not continue; a
# second run does nothing, also when only the order of the keys in point.ini changes; a finished
# study asked for more steps continues in place (to the same bytes), one asked for fewer is
# refused; a point classed runaway while it still accelerates from rest (less than 20 units of
# strain in its window) continues, a runaway that has sheared further does not; run-point (the
# SLURM and GNU parallel path) continues the same way, and a continuation interrupted by SIGTERM
# resumes to the same bytes, under run counted as a continuation in place.
#   study_extend.sh GDEM_STUDY SOURCE_DIR GDEM_RUN GDEM_CALIBRATE
source "$(dirname "$0")/common.sh"
export GDEM_RUN=$(realpath "$3") GDEM_CALIBRATE=$4

cat >"$work/ext.ini" <<'INI'
[study]
name = ext
tau_over_p = 0.2, 0.6
mu_s = 0.3
p = 1e-4
seeds = 1
N = 200
steps = 6000
max_steps = 12000
until_steady = true

[study tau_over_p=0.6]
max_steps = 24000

[run]
sample_every = 50
checkpoint_every = 1000
preparation_max_steps = 20000
INI
nocap=(-e '/until_steady/d' -e '/^max_steps = /d' -e '/^\[study tau_over_p=0.6\]/d')  # no max_steps without it
sed -e 's/^steps = 6000/steps = 24000/' "${nocap[@]}" "$work/ext.ini" >"$work/ref.ini"
"$study" run "$work/ref.ini" --out "$work/ref" --jobs 2 >/dev/null 2>"$work/ref.err" ||
  { cat "$work/ref.err"; fail "reference run exit $?"; }

same_as_ref() {  # same_as_ref DIR: the flowing point's outputs are those of the reference run
  for f in thermo.csv state_final.txt; do
    cmp "$1/points/tau0.6/run/$f" "$work/ref/points/tau0.6/run/$f" ||
      fail "$1: tau0.6's $f differs from a run of 24000 steps"
  done
}

"$study" run "$work/ext.ini" --out "$work/a" --jobs 2 >"$work/a.out" 2>"$work/a.err" ||
  { cat "$work/a.err"; fail "run exit $?"; }
for s in 12000 24000; do
  grep -q "point tau0.6: not certified steady; continuing to $s steps" "$work/a.err" ||
    { cat "$work/a.err"; fail "tau0.6 was not continued to $s steps"; }
done
[ "$(grep -c '^\$ ' "$work/a/points/tau0.2/gdem-run.log")" = 1 ] || fail "the arrested point continued"
grep -q '^tau0.2,.*,arrested,' "$work/a/study.csv" || fail "tau0.2 is not arrested"
grep -q '^tau0.6,completed,.*,24000,' "$work/a/study.csv" || fail "study.csv's steps are not 24000"
same_as_ref "$work/a"

logs=$(cat "$work"/a/points/*/gdem-run.log | md5sum)
"$study" run "$work/ext.ini" --out "$work/a" --jobs 2 >/dev/null 2>"$work/a2.err" || fail "rerun exit $?"
grep -q "2 finished, 0 to run" "$work/a2.err" || { cat "$work/a2.err"; fail "the rerun did not skip"; }
[ "$(cat "$work"/a/points/*/gdem-run.log | md5sum)" = "$logs" ] || fail "the rerun started gdem-run"
# Another name and a section that selects by mu_s reorder the keys of each point.ini, not their
# values: the finished points stay finished.
sed -e 's/^name = ext/name = ext_renamed/' "$work/ext.ini" >"$work/same.ini"
printf '\n[study mu_s=0.3]\np = 1e-4\n' >>"$work/same.ini"
"$study" run "$work/same.ini" --out "$work/a" --jobs 2 >/dev/null 2>"$work/a3.err" ||
  { cat "$work/a3.err"; fail "the same study, reordered, exit $?"; }
grep -q "2 finished, 0 to run" "$work/a3.err" || { cat "$work/a3.err"; fail "reordered keys rerun"; }
[ "$(cat "$work"/a/points/*/gdem-run.log | md5sum)" = "$logs" ] || fail "reordered keys started gdem-run"

# A study that now asks for more steps continues its finished points in place; fewer is refused.
sed "${nocap[@]}" "$work/ext.ini" >"$work/short.ini"
"$study" run "$work/short.ini" --out "$work/m" --jobs 2 >/dev/null 2>"$work/m1.err" ||
  { cat "$work/m1.err"; fail "short run exit $?"; }
sed -e 's/^steps = 6000/steps = 24000/' "$work/short.ini" >"$work/long.ini"
"$study" run "$work/long.ini" --out "$work/m" --jobs 2 >/dev/null 2>"$work/m2.err" ||
  { cat "$work/m2.err"; fail "longer run exit $?"; }
grep -q "0 finished, 2 to run (2 to continue in place)" "$work/m2.err" ||
  { cat "$work/m2.err"; fail "the longer study did not continue both points"; }
grep -q -- "--run.restart=points/tau0.6/run/state_final.txt --run.steps=24000" \
  "$work/m/points/tau0.6/gdem-run.log" || fail "the longer study did not continue tau0.6 in place"
same_as_ref "$work/m"
sed -e 's/^steps = 6000/steps = 12000/' "$work/short.ini" >"$work/fewer.ini"
rc=0
"$study" run "$work/fewer.ini" --out "$work/m" >/dev/null 2>"$work/m3.err" || rc=$?
[ $rc = 1 ] && grep -q "finished with another config" "$work/m3.err" ||
  { cat "$work/m3.err"; fail "fewer steps than run were not refused (exit $rc)"; }

# run-point, with the last continuation stopped by SIGTERM half-way, then resumed.
cat >"$work/stop.sh" <<SH
#!/usr/bin/env bash
# gdem-run, stopped by SIGTERM once the continuation to 24000 steps has written 60 rows
rows=\$(wc -l <points/tau0.6/run/thermo.csv 2>/dev/null || echo 0)
"$GDEM_RUN" "\$@" &
pid=\$!
if [[ " \$* " == *" --run.steps=24000 "* ]]; then
  while kill -0 \$pid 2>/dev/null; do
    [ "\$(wc -l <points/tau0.6/run/thermo.csv)" -gt \$((rows + 60)) ] && { kill -TERM \$pid; break; }
    sleep 0.02
  done
fi
wait \$pid
SH
chmod +x "$work/stop.sh"
"$study" emit parallel "$work/ext.ini" --out "$work/b" >/dev/null || fail "emit exit $?"
rc=0
GDEM_RUN=$work/stop.sh "$study" run-point "$work/b" tau0.6 >"$work/b1.out" 2>&1 || rc=$?
[ $rc = 143 ] || { cat "$work/b1.out"; fail "the stopped run-point exit $rc, not 143"; }
grep -q "continuing to 24000 steps" "$work/b1.out" || { cat "$work/b1.out"; fail "no continuation"; }
cp -a "$work/b" "$work/c"
"$study" run "$work/ext.ini" --out "$work/c" >/dev/null 2>"$work/c.err" || { cat "$work/c.err"; fail "run exit $?"; }
grep -q "0 finished, 2 to run (1 to continue in place)" "$work/c.err" ||
  { cat "$work/c.err"; fail "the interrupted continuation is not counted as one"; }
same_as_ref "$work/c"
"$study" run-point "$work/b" tau0.6 >"$work/b2.out" 2>&1 || { cat "$work/b2.out"; fail "resume exit $?"; }
grep -q -- "--run.restart=points/tau0.6/run/state_checkpoint.txt --run.steps=24000" \
  "$work/b/points/tau0.6/gdem-run.log" || fail "the resume did not continue the checkpoint"
same_as_ref "$work/b"
# Runaway: mu_s = 0.3, tau/p = 0.5 is still accelerating from rest after 20000 steps (0.56 units
# of strain); mu_s = 0, tau/p = 0.42 dilates and accelerates through 29 units.
cat >"$work/acc.ini" <<'INI'
[study]
name = acc
mu_s = 0.3, 0.0
tau_over_p = 0.5
seeds = 1
N = 200
steps = 20000
max_steps = 160000
until_steady = true

[study mu_s=0.0]
tau_over_p = 0.42
steps = 100000

[run]
sample_every = 50
preparation_max_steps = 20000
INI
"$study" run "$work/acc.ini" --out "$work/acc" --jobs 2 >/dev/null 2>"$work/acc.err" ||
  { cat "$work/acc.err"; fail "runaway study exit $?"; }
slow=mus0.3_tau0.5_steps20000 fast=mus0.0_tau0.42_steps100000
grep -q "point $slow: runaway after 0.558 units of strain in its window, less than 20; continuing to 40000 steps" \
  "$work/acc.err" || { cat "$work/acc.err"; fail "the accelerating point did not continue"; }
grep -q "^$slow,completed,.*,constant_stress,160000," "$work/acc/study.csv" ||
  fail "the accelerating point did not continue to max_steps"
[ "$(grep -c '^\$ ' "$work/acc/points/$fast/gdem-run.log")" = 1 ] || fail "the runaway continued"
grep -q "^$fast,completed,.*,runaway," "$work/acc/study.csv" || fail "$fast is not runaway"
echo "study_extend: ok"
