#!/usr/bin/env bash
# gdem-study collect and plot on a fixed study folder (tests/study/fixture_points.py): a point is
# flowing when certified steady or when phi and I do not drift over its window; one whose phi
# falls and I grows is runaway, one drifting the other way unsteady; both are marked in
# study.csv, the table and the figures' caption and left out of the calibration, while
# arrested points are kept (gdem-calibrate lists them), marked ARR with the steps they ran.
#   study_classify.sh GDEM_STUDY SOURCE_DIR
set -euo pipefail
study=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
d=$work/study
python3 "$src/tests/study/fixture_points.py" "$d" \
  steady:0.3:0.5:1:1000:1e-4:steady flow:0.3:0.45:1:1000:1e-4:stationary \
  flow2:0.3:0.55:1:1000:1e-4:stationary runaway:0.3:0.65:1:1000:1e-4:runaway \
  unsteady:0.3:0.4:1:1000:1e-4:unsteady arrested:0.3:0.3:1:1000:1e-4:arrested \
  failed:0.3:0.7:1:1000:1e-4:failed
# A stand-in gdem-calibrate that records the summaries it is given.
printf '#!/bin/sh\necho "$@" >>%s\n' "$work/calls" >"$work/cal"
chmod +x "$work/cal"
set +e
GDEM_CALIBRATE=$work/cal "$study" collect "$d" >"$work/out.txt" 2>"$work/err.txt"
rc=$?
set -e
[ $rc = 3 ] || { cat "$work/err.txt"; fail "collect exit $rc, expected 3 (a failed point)"; }
python3 - "$d/study.csv" <<'PY' || fail "study.csv regimes"
import csv, sys
rows = {r["point"]: r for r in csv.DictReader(open(sys.argv[1]))}
want = {"steady": "flowing", "flow": "flowing", "flow2": "flowing", "runaway": "runaway",
        "unsteady": "unsteady", "arrested": "arrested", "failed": "runaway"}
got = {k: rows[k]["regime"] for k in want}
assert got == want, got
r = rows["runaway"]
assert float(r["phi_drift"]) < -10 * float(r["phi_drift_err"]), (r["phi_drift"], r["phi_drift_err"])
assert float(r["I_drift"]) > 10 * float(r["I_drift_err"]), (r["I_drift"], r["I_drift_err"])
f = rows["flow"]
assert abs(float(f["phi_drift"])) <= 3 * float(f["phi_drift_err"]), (f["phi_drift"], f["phi_drift_err"])
assert rows["runaway"]["flowing"] == "true" and rows["arrested"]["flowing"] == "false"
print("regimes", got)
PY
grep -q "^runaway .* RUNAWAY " "$work/out.txt" || fail "the table does not mark the runaway point"
grep -q "^unsteady .* UNSTEADY " "$work/out.txt" || fail "the table does not mark the unsteady point"
grep -q "^arrested .* ARR  *40000 " "$work/out.txt" ||
  fail "the table does not mark the arrested point with its steps"
grep -q "6 completed (3 flowing, 1 runaway, 1 unsteady, 1 arrested)" "$work/out.txt" ||
  { head -1 "$work/out.txt"; fail "the counts do not give the regimes"; }
calls=$(cat "$work/calls")
for n in steady flow flow2 arrested; do
  grep -q "points/$n/run/summary.json" <<<"$calls" || fail "$n not calibrated"
done
for n in runaway unsteady failed; do
  ! grep -q "points/$n/run/summary.json" <<<"$calls" || fail "$n calibrated"
done
if python3 -c 'import matplotlib' 2>/dev/null || /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  "$study" plot "$d" >/dev/null || fail "plot exit $?"
  cap=$d/figures/caption.txt
  grep -q "1 runaway (crosses, not fitted: mu_s 0.3 tau/p 0.65 seed 1)" "$cap" &&
    grep -q "1 unsteady (crosses, not fitted: mu_s 0.3 tau/p 0.4 seed 1)" "$cap" &&
    grep -q "1 arrested (triangles at the left edge, each run through all its steps; mu_s 0.3: tau/p 0.3)" "$cap" || { cat "$cap"; fail "the caption does not list the regimes"; }
  [ -s "$d/figures/friction_and_phi.png" ] || fail "no figure"
fi
echo "study_classify: all checks passed"
