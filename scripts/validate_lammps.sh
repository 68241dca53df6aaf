#!/usr/bin/env bash
# One constant-volume state point run by LAMMPS and by gdem, two seeds each, then compared
# (docs/validation.md, "gdem against LAMMPS"). Needs lmp (Debian's lammps) and a Release build.
#
#   scripts/validate_lammps.sh MU_S PHI ERATE [STRAIN] [OUT]
#   scripts/validate_lammps.sh 0.3 0.575 1.2e-3          # strain 4 of dv_x/dy, out/lammps/...
#
# ERATE is dv_x/dy in both codes (LAMMPS fix deform erate, gdem ensemble.shear_rate); the run
# length is STRAIN/ERATE. gdem uses the LAMMPS lever arm (contact.lever_arm = radius).
# Environment: GDEM_RUN (default build/release/examples/gdem-run), LMP (default lmp),
# SEEDS (default "1 2"), N (default 2000), DISCARD (strain dropped, default 1).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
mu_s=${1:?MU_S}
phi=${2:?PHI}
erate=${3:?ERATE}
strain=${4:-4}
out=${5:-out/lammps/mu${mu_s}_phi${phi}_e${erate}}
gdem_run=${GDEM_RUN:-$here/build/release/examples/gdem-run}
lmp=${LMP:-lmp}
n=${N:-2000}
discard=${DISCARD:-1}
steps=$(python3 -c "print(round($strain / ($erate * 0.02 * 2.2284640)))")
mkdir -p "$out"
args=()
for seed in ${SEEDS:-1 2}; do
  if [ ! -s "$out/lammps_s$seed.ts" ] || ! grep -q '^done:' "$out/lammps_s$seed.log" 2>/dev/null; then
    (cd "$out" && "$lmp" -in "$here/benchmarks/lammps/shear_const_volume.in" -log "lammps_s$seed.log" \
        -screen none -var N "$n" -var phi "$phi" -var erate "$erate" -var mu_s "$mu_s" \
        -var seed "$seed" -var steps "$steps" -var out "lammps_s$seed")
    grep -q '^done:' "$out/lammps_s$seed.log"
  fi
  if [ ! -s "$out/gdem_s$seed/summary.json" ]; then
    "$gdem_run" --system.particles="$n" --system.seed="$seed" --contact.friction="$mu_s" \
        --contact.lever_arm=radius --ensemble.type=constant_volume \
        --ensemble.volume_fraction="$phi" --ensemble.shear_rate="$erate" \
        --run.steps="$steps" --run.sample_every=100 --run.output="$out/gdem_s$seed" \
        --run.overwrite=true --run.progress=none > "$out/gdem_s$seed.log" 2>&1
  fi
  args+=("lammps=$out/lammps_s$seed.ts" "gdem=$out/gdem_s$seed")
done
python3 "$here/docs/validation/lammps/compare.py" --discard "$discard" --erate "$erate" --csv "$out/compare.csv" "${args[@]}"
