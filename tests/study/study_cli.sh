#!/usr/bin/env bash
# gdem-study on examples/studies/smoke.ini: a second run does nothing; --only runs one point,
# and the rest run later give the same study.csv; a run killed mid-way and rerun finishes every
# point once, the resumed one from its checkpoint, and writes the same study.csv byte for byte;
# a bad point fails alone; a changed config of a finished point is refused and leaves the
# folder's study.ini as it was; the emitted SLURM and GNU parallel files list the points; under
# `nice`, the points' sessions get gdem-study's niceness (Linux autogroup scheduling).
#   study_cli.sh GDEM_STUDY GDEM_RUN GDEM_CALIBRATE SOURCE_DIR
set -euo pipefail
study=$1
export GDEM_RUN=$2 GDEM_CALIBRATE=$3
src=$4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
smoke=$src/examples/studies/smoke.ini

# A complete run: three completed points, the table on stdout, study.csv with a row per point.
"$study" run "$smoke" --out "$work/a" --jobs 2 >"$work/a.out" 2>"$work/a.err" ||
  { cat "$work/a.err"; fail "first run exit $?"; }
[ "$(grep -c ',completed,' "$work/a/study.csv")" = 3 ] || fail "study.csv does not hold 3 completed points"
grep -q "tau0.5" "$work/a.out" || fail "the table does not list tau0.5"
grep -q "Calibration" "$work/a.out" || fail "no calibration section"
[ -s "$work/a/calibration.csv" ] && [ -s "$work/a/calibration.json" ] || fail "no calibration files"

# The second run does nothing: no gdem-run started, the same study.csv.
cp "$work/a/study.csv" "$work/ref.csv"
logs=$(cat "$work"/a/points/*/gdem-run.log | md5sum)
"$study" run "$smoke" --out "$work/a" --jobs 2 >/dev/null 2>"$work/a2.err" || fail "second run exit $?"
grep -q "3 finished, 0 to run" "$work/a2.err" || { cat "$work/a2.err"; fail "second run did not skip"; }
[ "$(cat "$work"/a/points/*/gdem-run.log | md5sum)" = "$logs" ] || fail "second run started gdem-run"
cmp "$work/ref.csv" "$work/a/study.csv" || fail "second run changed study.csv"

# --only runs the named point alone, as the whole study would; the rest run later.
"$study" run "$smoke" --out "$work/o" --only tau0.5 >/dev/null 2>"$work/o.err" ||
  { cat "$work/o.err"; fail "--only run exit $?"; }
grep -q "1 of 3 points in .*: 0 finished, 1 to run" "$work/o.err" || { cat "$work/o.err"; fail "--only did not select one point"; }
[ -s "$work/o/points/tau0.5/run/summary.json" ] || fail "--only did not run tau0.5"
[ ! -e "$work/o/points/tau0.4/run" ] && [ ! -e "$work/o/points/tau0.6/run" ] || fail "--only ran other points"
[ "$(grep -c ',pending,' "$work/o/study.csv")" = 2 ] || fail "study.csv does not hold the 2 other points as pending"
cmp <(grep '^tau0.5,' "$work/ref.csv") <(grep '^tau0.5,' "$work/o/study.csv") || fail "--only changed the point's row"
rc=0
"$study" run "$smoke" --out "$work/o" --only tau0.5,tau7 >/dev/null 2>"$work/o2.err" || rc=$?
[ $rc = 1 ] && grep -q "^gdem-study: --only: tau7 is not a point of .*smoke.ini (its points: tau0.4, tau0.5, tau0.6)" "$work/o2.err" ||
  { cat "$work/o2.err"; fail "an unknown --only name not refused (exit $rc)"; }
rc=0
"$study" run "$smoke" --out "$work/o" --only ' , ' >/dev/null 2>"$work/o4.err" || rc=$?
[ $rc = 1 ] && grep -q "^gdem-study: --only: no point named (the points of .*smoke.ini: tau0.4, tau0.5, tau0.6)" "$work/o4.err" ||
  { cat "$work/o4.err"; fail "an empty --only list not refused (exit $rc)"; }
"$study" run "$smoke" --out "$work/o" >/dev/null 2>"$work/o3.err" || fail "run after --only exit $?"
grep -q "3 points in .*: 1 finished, 2 to run" "$work/o3.err" || { cat "$work/o3.err"; fail "the run after --only did not skip tau0.5"; }
cmp "$work/ref.csv" "$work/o/study.csv" || fail "the study run in two parts differs from the whole run"

# Killed while the second point runs (one point at a time), then resumed.
"$study" run "$smoke" --out "$work/b" --jobs 1 >/dev/null 2>"$work/b.err" &
pid=$!
for _ in $(seq 600); do
  [ -s "$work/b/points/tau0.5/run/thermo.csv" ] && break
  sleep 0.1
done
[ -s "$work/b/points/tau0.5/run/thermo.csv" ] || fail "the second point never started"
child=$(pgrep -P $pid gdem-run || true)
[ -n "$child" ] || fail "no gdem-run child of gdem-study"
kill -TERM $pid
rc=0
wait $pid || rc=$?
[ $rc = 143 ] || { cat "$work/b.err"; fail "SIGTERM: exit $rc, expected 143"; }
grep -q "interrupted; rerun" "$work/b.err" || fail "no resume hint after SIGTERM"
! kill -0 $child 2>/dev/null || fail "gdem-run still running after gdem-study exited"
[ -s "$work/b/points/tau0.4/run/summary.json" ] || fail "the first point did not finish before the kill"
[ ! -e "$work/b/points/tau0.6/run/run.json" ] || fail "the third point started before the kill"
"$study" run "$smoke" --out "$work/b" --jobs 1 >/dev/null 2>"$work/b2.err" || fail "resumed run exit $?"
grep -q "1 finished, 2 to run" "$work/b2.err" || { cat "$work/b2.err"; fail "resume did not skip the first point"; }
[ "$(grep -c '^\$ ' "$work/b/points/tau0.4/gdem-run.log")" = 1 ] || fail "the finished point ran twice"
# gdem-run's restarts are exact: the whole study.csv, the resumed point included, is the same bytes.
cmp "$work/ref.csv" "$work/b/study.csv" ||
  fail "the resumed study.csv differs from the uninterrupted one"
grep -q -- '--run.restart' "$work/b/points/tau0.5/gdem-run.log" ||
  fail "the interrupted point was not resumed from its checkpoint"
awk -F, 'NR > 2 && ($1 < last || ($1 == last && $3 == phase)) { bad = 1 }
         NR > 1 { last = $1; phase = $3 } END { exit bad }' \
  "$work/b/points/tau0.5/run/thermo.csv" || fail "the resumed thermo.csv repeats or reorders steps"

# One bad point: the others finish, the error is reported, study.csv holds them all.
sed -e 's/^tau_over_p = .*/tau_over_p = 0.4, 9, 0.6/' -e 's/^name = .*/name = bad/' "$smoke" >"$work/bad.ini"
rc=0
"$study" run "$work/bad.ini" --out "$work/c" --jobs 2 >"$work/c.out" 2>"$work/c.err" || rc=$?
[ $rc = 3 ] || { cat "$work/c.err"; fail "bad point: exit $rc, expected 3"; }
grep -q "point tau9 failed: .*ensemble.shear_stress_ratio" "$work/c.err" || { cat "$work/c.err"; fail "bad point error not reported"; }
[ "$(grep -c ',completed,' "$work/c/study.csv")" = 2 ] || fail "study.csv does not hold the 2 good points"
grep -q '^tau9,failed,.*shear_stress_ratio' "$work/c/study.csv" || fail "study.csv does not record the failure"
grep -q "tau9 .*failed" "$work/c.out" || fail "the table does not list the failed point"
rc=0
"$study" run "$work/bad.ini" --out "$work/c" --jobs 2 >/dev/null 2>"$work/c2.err" || rc=$?
[ $rc = 3 ] && grep -q "2 finished, 0 to run" "$work/c2.err" || fail "a failed point was rerun without --rerun-failed"

# A changed config of a finished point is refused, then accepted with --reconfigure.
sed -e 's/^steps = .*/steps = 2000/' "$smoke" >"$work/changed.ini"
cp "$work/a/study.ini" "$work/study_before.ini"
rc=0
"$study" run "$work/changed.ini" --out "$work/a" >/dev/null 2>"$work/d.err" || rc=$?
[ $rc = 1 ] && grep -q "finished with another config.*--reconfigure" "$work/d.err" ||
  { cat "$work/d.err"; fail "changed config not refused (exit $rc)"; }
cmp "$work/ref.csv" "$work/a/study.csv" || fail "the refused run changed study.csv"
cmp "$work/study_before.ini" "$work/a/study.ini" || fail "the refused run replaced study.ini"

# Bad study files name the key.
printf '[study]\ntau_over_p = range(0.5, 0.4, 0.1)\n' >"$work/e.ini"
rc=0
"$study" run "$work/e.ini" --out "$work/e" 2>"$work/e.err" || rc=$?
[ $rc = 1 ] && grep -q "study.tau_over_p" "$work/e.err" || fail "bad range not refused with its key"
printf '[study]\ntau_over_p = range(0.4, 0.6)\n' >"$work/e2.ini"
rc=0
"$study" run "$work/e2.ini" --out "$work/e" 2>"$work/e2.err" || rc=$?
[ $rc = 1 ] && grep -q "study.tau_over_p: .*range(start, stop, step), stop included" "$work/e2.err" ||
  { cat "$work/e2.err"; fail "a two-number range not refused with the form it needs"; }
printf '[study]\nfoo = 1\n' >"$work/f.ini"
rc=0
"$study" run "$work/f.ini" --out "$work/f" 2>"$work/f.err" || rc=$?
[ $rc = 1 ] && grep -q "study.foo: unknown key" "$work/f.err" || fail "unknown key not refused"

# emit: a GNU parallel line and a SLURM array task per point, the same point configs.
"$study" emit parallel "$smoke" --out "$work/g" >/dev/null
"$study" emit slurm "$smoke" --out "$work/g" --time 01:00:00 --cpus-per-task 2 --chunk 2 >/dev/null
[ "$(wc -l <"$work/g/parallel/jobs.txt")" = 3 ] || fail "jobs.txt does not hold 3 lines"
grep -q "run-point $work/g tau0.6" "$work/g/parallel/jobs.txt" || fail "jobs.txt lacks tau0.6"
s=$work/g/slurm/study.sbatch
bash -n "$s" || fail "study.sbatch is not valid bash"
for k in "--array=0-1" "--time=01:00:00" "--cpus-per-task=2" "--requeue" "--signal=B:TERM@"; do
  grep -q -- "#SBATCH $k" "$s" || fail "study.sbatch lacks $k"
done
grep -q "scontrol requeue" "$s" || fail "study.sbatch does not requeue"
for n in tau0.4 tau0.5 tau0.6; do
  cmp "$work/a/points/$n/point.ini" "$work/g/points/$n/point.ini" || fail "$n: emitted config differs"
done
# Niceness: each point runs in its own session, which gdem-study gives its own niceness.
if [ -e /proc/self/autogroup ]; then
  want=$(nice -n 7 nice)
  cat >"$work/nice.sh" <<SH
#!/usr/bin/env bash
for i in \$(seq 50); do grep -q "nice $want\$" /proc/self/autogroup && break; sleep 0.1; done
cat /proc/self/autogroup >>"$work/nice.txt"
exec "$(realpath "$GDEM_RUN")" "\$@"
SH
  chmod +x "$work/nice.sh"
  sed 's/^tau_over_p = .*/tau_over_p = 0.5/' "$smoke" >"$work/nice.ini"
  GDEM_RUN=$work/nice.sh nice -n 7 "$study" run "$work/nice.ini" --out "$work/n" >/dev/null 2>&1 ||
    fail "the niced study exit $?"
  grep -q "nice $want\$" "$work/nice.txt" || fail "the point's session is not at nice $want: $(cat "$work/nice.txt")"
fi
echo "study_cli: all checks passed"
