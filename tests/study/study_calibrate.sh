#!/usr/bin/env bash
# gdem-study collect's calibration pools: on a fixed study folder (tests/study/fixture_points.py)
# sweeping mu_s, N, tau/p and the seed, gdem-calibrate runs once per (mu_s, N) group, each time
# on that group's flowing and arrested points only (every tau/p and seed, no runaway point), and
# calibration.csv/.json and study.csv name the groups. With GDEM_CALIBRATE given, its fits have
# one point per tau/p of the group (the seeds combined, the other N not pooled in).
#   study_calibrate.sh GDEM_STUDY SOURCE_DIR [GDEM_CALIBRATE]
set -euo pipefail
study=$1
src=$2
real=${3:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
d=$work/study
specs=()
for mu in 0.1 0.3; do
  for n in 1000 2000; do
    [ $mu = 0.1 ] && [ $n = 2000 ] && continue
    for tau in 0.45 0.5 0.55 0.6; do
      for seed in 1 2; do
        specs+=("mus${mu}_N${n}_tau${tau}_seed${seed}:$mu:$tau:$seed:$n:1e-4:stationary")
      done
    done
    specs+=("mus${mu}_N${n}_tau0.3_seed1:$mu:0.3:1:$n:1e-4:arrested")
  done
done
specs+=("mus0.3_N1000_tau0.7_seed1:0.3:0.7:1:1000:1e-4:runaway")
python3 "$src/tests/study/fixture_points.py" "$d" "${specs[@]}"

printf '#!/bin/sh\necho "$@" >>%s\n' "$work/calls" >"$work/cal"
chmod +x "$work/cal"
GDEM_CALIBRATE=$work/cal "$study" collect "$d" >"$work/out.txt" 2>"$work/err.txt" ||
  { cat "$work/err.txt"; fail "collect exit $?"; }
python3 - "$work/calls" "$d/study.csv" <<'PY' || fail "the calibration groups"
import csv, re, sys
calls = [l.split() for l in open(sys.argv[1])]
assert len(calls) == 3, f"{len(calls)} gdem-calibrate runs, expected 3"
groups = set()
for c in calls:
    names = [re.search(r"points/([^/]+)/run/summary.json", a).group(1) for a in c if "summary" in a]
    keys = {re.sub(r"_tau[^_]+_seed\d+$", "", n) for n in names}
    assert len(keys) == 1, f"one run pools {keys}"
    key = keys.pop()
    want = 9  # 4 tau/p x 2 seeds flowing, 1 arrested
    assert len(names) == want and len(set(names)) == want, (key, names)
    assert not any("tau0.7" in n for n in names), f"{key}: the runaway point is calibrated"
    groups.add(key)
assert groups == {"mus0.1_N1000", "mus0.3_N1000", "mus0.3_N2000"}, groups
rows = list(csv.DictReader(open(sys.argv[2])))
got = {r["point"]: r["group"] for r in rows}
for n, g in got.items():
    mu, num = re.match(r"mus([^_]+)_N(\d+)_", n).groups()
    assert g == f"mu_s={mu} N={num}", (n, g)
print("groups", sorted(groups))
PY

if [ -n "$real" ]; then
  GDEM_CALIBRATE=$real "$study" collect "$d" >"$work/out2.txt" 2>"$work/err2.txt" ||
    { cat "$work/err2.txt"; fail "collect with gdem-calibrate exit $?"; }
  python3 - "$d" <<'PY' || fail "the calibration files"
import csv, json, os, sys
d = sys.argv[1]
fits = json.load(open(os.path.join(d, "calibration.json")))["fits"]
assert set(fits) == {"mu_s=0.1 N=1000", "mu_s=0.3 N=1000", "mu_s=0.3 N=2000"}, sorted(fits)
for name, f in fits.items():
    assert f["_points"] == {"flowing": 4, "arrested": 1}, (name, f["_points"])
    assert f["mu1"]["points"] == 4, (name, f["mu1"])
rows = list(csv.DictReader(open(os.path.join(d, "calibration.csv"))))
assert sorted({(r["group"], r["mu_s"]) for r in rows}) == [
    ("mu_s=0.1 N=1000", "0.1"), ("mu_s=0.3 N=1000", "0.3"), ("mu_s=0.3 N=2000", "0.3")], rows
assert len(rows) == 12
print("fits", sorted(fits))
PY
  grep -q "mu_s=0.3 N=2000 mu1" "$work/out2.txt" || fail "the printed calibration does not name the groups"
  # A bad option is named at once (exit 2), even one holding a Boost placeholder.
  rc=0
  timeout -s KILL 20 "$real" '--x%canonical_option%' >/dev/null 2>"$work/err3.txt" || rc=$?
  [ $rc = 2 ] && grep -qF "'--x%canonical_option%'" "$work/err3.txt" ||
    fail "gdem-calibrate on an unknown option with '%': exit $rc"
fi
echo "study_calibrate: all checks passed"
