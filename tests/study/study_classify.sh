#!/usr/bin/env bash
# gdem-study collect and plot on a fixed study folder (tests/study/fixture_points.py): a point
# whose phi falls by more than 1% (and I grows) beyond its drift errors is runaway, one drifting
# the other way unsteady; a point drifting less (certified or not, even beyond its errors) or
# within large errors is flowing; a summary without the drift test (older gdem-run) is judged
# from the thermo.csv means. Runaway and unsteady points are marked in study.csv, the table and
# the figures' caption and left out of the calibration, while arrested points are kept
# (gdem-calibrate lists them), marked ARR with the steps they ran; a flow that stops within its
# window is arrested too, and not calibrated.
#   study_classify.sh GDEM_STUDY SOURCE_DIR
source "$(dirname "$0")/common.sh"
d=$work/study
python3 "$src/tests/study/fixture_points.py" "$d" \
  steady:0.3:0.5:1:1000:1e-4:steady flow:0.3:0.45:1:1000:1e-4:stationary \
  flow2:0.3:0.55:1:1000:1e-4:stationary small:0.3:0.48:1:1000:1e-4:small \
  noisy:0.3:0.52:1:1000:1e-4:noisy runaway:0.3:0.65:1:1000:1e-4:runaway \
  unsteady:0.3:0.4:1:1000:1e-4:unsteady arrested:0.3:0.3:1:1000:1e-4:arrested \
  failed:0.3:0.7:1:1000:1e-4:failed oldflow:0.3:0.47:1:1000:1e-4:legacy-stationary \
  oldrun:0.3:0.62:1:1000:1e-4:legacy-runaway stops:0.3:0.33:1:1000:1e-4:stops
# A stand-in gdem-calibrate that records the summaries it is given.
printf '#!/bin/sh\necho "$@" >>%s\n' "$work/calls" >"$work/cal"
chmod +x "$work/cal"
rc=0
GDEM_CALIBRATE=$work/cal "$study" collect "$d" >"$work/out.txt" 2>"$work/err.txt" || rc=$?
[ $rc = 3 ] || { cat "$work/err.txt"; fail "collect exit $rc, expected 3 (a failed point)"; }
python3 - "$d/study.csv" <<'PY' || fail "study.csv regimes"
import csv, sys
rows = {r["point"]: r for r in csv.DictReader(open(sys.argv[1]))}
want = {"steady": "flowing", "flow": "flowing", "flow2": "flowing", "small": "flowing",
        "noisy": "flowing", "runaway": "runaway", "unsteady": "unsteady", "arrested": "arrested",
        "failed": "runaway", "oldflow": "flowing", "oldrun": "runaway", "stops": "arrested"}
got = {k: rows[k]["regime"] for k in want}
assert got == want, got
x = lambda r, k: float(r[k])
r = rows["runaway"]
assert x(r, "phi_drift") < -10 * x(r, "phi_drift_err"), (r["phi_drift"], r["phi_drift_err"])
assert x(r, "I_drift") > 10 * x(r, "I_drift_err"), (r["I_drift"], r["I_drift_err"])
# I's drift is the summary's shear-rate drift scaled to I: a relative growth of ~27%.
assert 0.2 < x(r, "I_drift") / x(r, "I") < 0.35, (r["I_drift"], r["I"])
f = rows["flow"]
assert abs(x(f, "phi_drift")) <= 2 * x(f, "phi_drift_err"), (f["phi_drift"], f["phi_drift_err"])
# Uncertified, drifting beyond its errors but by less than 1% of phi: flowing.
s = rows["small"]
assert s["steady_state_found"] == "false"
assert -0.01 * x(s, "phi") < x(s, "phi_drift") < -2 * x(s, "phi_drift_err"), s["phi_drift"]
assert x(s, "I_drift") > 2 * x(s, "I_drift_err"), (s["I_drift"], s["I_drift_err"])
# A fall beyond 1% within its drift errors is not a runaway either.
n = rows["noisy"]
assert x(n, "phi_drift") < -0.01 * x(n, "phi") and abs(x(n, "phi_drift")) < 2 * x(n, "phi_drift_err")
# Older summaries: the drift from the thermo.csv means, no error.
for k in ("oldflow", "oldrun"):
    assert rows[k]["phi_drift"] != "" and rows[k]["phi_drift_err"] == "", rows[k]
    assert rows[k]["I_drift"] != "" and rows[k]["I_drift_err"] == "", rows[k]
assert x(rows["oldrun"], "phi_drift") < -0.01 * x(rows["oldrun"], "phi")
assert rows["runaway"]["flowing"] == "true" and rows["arrested"]["flowing"] == "false"
print("regimes", got)
PY
grep -q "^runaway .* RUNAWAY " "$work/out.txt" || fail "the table does not mark the runaway point"
grep -q "^oldrun .* RUNAWAY " "$work/out.txt" || fail "the table does not mark the older runaway"
grep -q "^small .* flowing " "$work/out.txt" || fail "the table does not mark the small drift flowing"
grep -q "^unsteady .* UNSTEADY " "$work/out.txt" || fail "the table does not mark the unsteady point"
grep -q "^arrested .* ARR  *40000 " "$work/out.txt" ||
  fail "the table does not mark the arrested point with its steps"
grep -q "^stops .* ARR .* 0.3300 ± 0.0010\* " "$work/out.txt" ||
  fail "the table does not mark the point that stopped in its window arrested"
grep -q "11 completed (6 flowing, 2 runaway, 1 unsteady, 2 arrested)" "$work/out.txt" ||
  { head -1 "$work/out.txt"; fail "the counts do not give the regimes"; }
calls=$(cat "$work/calls")
for n in steady flow flow2 small noisy oldflow arrested; do
  grep -q "points/$n/run/summary.json" <<<"$calls" || fail "$n not calibrated"
done
for n in runaway oldrun unsteady failed stops; do
  ! grep -q "points/$n/run/summary.json" <<<"$calls" || fail "$n calibrated"
done
if python3 -c 'import matplotlib' 2>/dev/null || /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  "$study" plot "$d" >/dev/null || fail "plot exit $?"
  cap=$d/figures/caption.txt
  grep -q "2 runaway (crosses, not fitted: mu_s 0.3 tau/p 0.62 seed 1, mu_s 0.3 tau/p 0.65 seed 1)" "$cap" &&
    grep -q "1 unsteady (plus signs, not fitted: mu_s 0.3 tau/p 0.4 seed 1)" "$cap" &&
    grep -q "2 arrested (triangles at the left edge, each run through all its steps; mu_s 0.3: tau/p 0.3, 0.33)" "$cap" || { cat "$cap"; fail "the caption does not list the regimes"; }
  [ -s "$d/figures/friction_and_phi.png" ] || fail "no figure"
fi
echo "study_classify: all checks passed"
