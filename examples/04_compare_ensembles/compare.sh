#!/usr/bin/env bash
# Example 04 with gdem-run — one state point under three ensembles (docs/theory.md §4).
#
#   bash examples/04_compare_ensembles/compare.sh [path/to/gdem-run] [N] [steps]
#
# 1. constant_stress (the paper): p = 1e-4, tau/p = 0.5 -> steady phi and gamma_dot = |D|.
# 2. constant_volume at that phi and at the same rate (imposed dv_x/dy = 2 gamma_dot): mu_1 and
#    p should agree with run 1 within their error bars (the rheology does not depend on the
#    ensemble in steady viscometric flow).
# 3. per_component_stress (each diagonal stress balanced separately, the paper's eq. 2.10d as
#    printed): the vorticity direction collapses (N0 < 0) and the run stops with a diagnosis.
set -euo pipefail
run=${1:-build/release/examples/gdem-run}
n=${2:-500}
steps=${3:-150000}
out=${OUT:-out/compare_ensembles}
mkdir -p "$out"
common=(--system.particles="$n" --contact.friction=0.3 --ensemble.pressure=1e-4 --run.progress=plain
        --run.overwrite=true)
get() { python3 -c "import json;print(json.load(open('$1'))['steady']['$2']['mean'])"; }

echo "== constant_stress (tau/p = 0.5)"
"$run" "${common[@]}" --ensemble.type=constant_stress --ensemble.shear_stress_ratio=0.5 \
  --run.steps="$steps" --run.output="$out/constant_stress"
phi=$(get "$out/constant_stress/summary.json" phi)
gd=$(get "$out/constant_stress/summary.json" gamma_dot)
rate=$(python3 -c "print(2*$gd)")

echo "== constant_volume (phi = $phi, dv_x/dy = $rate)"
"$run" "${common[@]}" --ensemble.type=constant_volume --ensemble.volume_fraction="$phi" \
  --ensemble.shear_rate="$rate" --run.steps="$steps" --run.output="$out/constant_volume"

echo "== per_component_stress (tau/p = 0.5): expect a vorticity-direction collapse"
set +e
"$run" "${common[@]}" --ensemble.type=per_component_stress --ensemble.shear_stress_ratio=0.5 \
  --run.steps=$((steps * 4)) --run.output="$out/per_component_stress"
rc=$?
set -e

python3 - "$out" "$rc" <<'PY'
import json, sys, csv
out, rc = sys.argv[1], int(sys.argv[2])
print()
print(f"{'ensemble':<22} {'phi':>16} {'I':>16} {'mu_1':>16} {'p/1e-4':>16}")
for e in ["constant_stress", "constant_volume"]:
    s = json.load(open(f"{out}/{e}/summary.json"))["steady"]
    f = lambda k, sc=1: f"{s[k]['mean']*sc:.4f} ± {s[k]['stderr']*sc:.4f}"
    print(f"{e:<22} {f('phi'):>16} {f('I'):>16} {f('mu1'):>16} {f('p', 1e4):>16}")
r = json.load(open(f"{out}/per_component_stress/run.json"))
rows = list(csv.DictReader(open(f"{out}/per_component_stress/thermo.csv")))
prod = [x for x in rows if x["phase"] == "1"]
if prod:
    a, b = prod[0], prod[-1]
    print(f"per_component_stress: status {r['status']} (exit {rc}); F_zz {float(a['F_zz']):.3f} -> "
          f"{float(b['F_zz']):.3f}, F_xx {float(a['F_xx']):.3f} -> {float(b['F_xx']):.3f}")
if r["status"] == "failed":
    print("  diagnosis:", r["diagnosis"])
PY
