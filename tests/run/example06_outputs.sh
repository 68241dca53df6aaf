#!/usr/bin/env bash
# Example 06 writes gdem-run's outputs through the installed run layer: thermo.csv with gdem-run's
# header, a summary.json with steady_state_found, and a dump whose first frame has every particle.
# usage: example06_outputs.sh <custom_contact_law> <gdem-run>
set -eu
example=$1
gdem_run=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$example" 4000 "$dir/out" > "$dir/stdout"
"$gdem_run" --system.particles=50 --run.steps=100 --run.preparation_max_steps=1000 \
  --run.progress=none --run.output="$dir/ref" > /dev/null 2>&1
for f in thermo.csv summary.json dump.lammpstrj; do
  [ -s "$dir/out/$f" ] || { echo "FAIL: no $f"; exit 1; }
done
[ "$(head -n 1 "$dir/out/thermo.csv")" = "$(head -n 1 "$dir/ref/thermo.csv")" ] ||
  { echo "FAIL: thermo.csv header differs from gdem-run's"; exit 1; }
python3 - "$dir/out" <<'PY'
import csv, json, sys
d = sys.argv[1]
rows = list(csv.DictReader(open(d + "/thermo.csv")))
assert len(rows) == 201, len(rows)
assert all(len(r) == 47 and None not in r.values() for r in rows), "a cut row"
assert [int(r["step"]) for r in rows] == list(range(0, 4001, 20))
s = json.load(open(d + "/summary.json"))
assert isinstance(s["steady_state_found"], bool), s
assert s["steady_state_watched"] == ["p", "sigma_xy"], s["steady_state_watched"]
assert s["samples"] > 0 and "p" in s["steady"], s
lines = open(d + "/dump.lammpstrj").read().splitlines()
assert lines[0] == "ITEM: TIMESTEP" and lines[1] == "0", lines[:2]
assert lines[3] == "500", lines[3]
assert lines[8].startswith("ITEM: ATOMS id type radius"), lines[8]
assert sum(1 for l in lines if l == "ITEM: TIMESTEP") == 5
print("example 06 outputs: ok,", len(rows), "rows, steady_state_found =", s["steady_state_found"])
PY
