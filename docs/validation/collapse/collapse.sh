#!/usr/bin/env bash
# The vorticity-direction collapse of per_component_stress (docs/ensembles.md, "Collapse";
# docs/theory.md §4) beside constant_stress at the same state point: mu_s = 0.3, tau/p = 0.5,
# p a/kn = 1e-4, N = 2000, seeds 1 and 2, compress_then_shear preparation.
#
#   bash docs/validation/collapse/collapse.sh [path/to/gdem-run] [out-dir]
#   python3 docs/validation/collapse/collapse.py [out-dir]
#
# per_component_stress runs up to MAX_STEPS production steps and is expected to stop with the
# cell collapse diagnosis (exit 3); constant_stress runs CS_STEPS steps and completes. A run
# already finished in out-dir (its run.json status completed or failed) is not run again.
set -euo pipefail
run=${1:-build/release/examples/gdem-run}
out=${2:-out/collapse}
max_steps=${MAX_STEPS:-2000000}
cs_steps=${CS_STEPS:-300000}
mkdir -p "$out"
common=(--system.particles=2000 --contact.friction=0.3 --ensemble.pressure=1e-4
        --ensemble.shear_stress_ratio=0.5 --run.sample_every=100 --run.progress=plain
        --run.overwrite=true)

finished() {
  [[ -f $1/run.json ]] && python3 -c "import json,sys;sys.exit(json.load(open('$1/run.json'))['status'] not in ('completed','failed'))"
}

for seed in 1 2; do
  for ens in per_component_stress constant_stress; do
    dir="$out/${ens}_seed$seed"
    if finished "$dir"; then echo "== $dir: done"; continue; fi
    steps=$max_steps
    [[ $ens == constant_stress ]] && steps=$cs_steps
    echo "== $ens, seed $seed, up to $steps production steps -> $dir"
    set +e
    "$run" "${common[@]}" --system.seed="$seed" --ensemble.type="$ens" --run.steps="$steps" \
      --run.output="$dir" > "$out/${ens}_seed$seed.log" 2>&1
    rc=$?
    set -e
    tail -n 2 "$out/${ens}_seed$seed.log"
    echo "   exit $rc"
  done
done
