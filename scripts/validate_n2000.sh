#!/usr/bin/env bash
# The three-friction study at N = 2000 (docs/validation.md, "Three frictions at N = 2000"): the
# studies of docs/validation/paper_n2000/ one after the other, JOBS points at a time, each point
# continued until certified steady, then the three drawn together in OUT/figures.
# Resumable: rerun the same command after an interruption (SIGTERM to gdem-study).
#
#   scripts/validate_n2000.sh [OUT] [JOBS]          # default out/paper_n2000, 2 jobs
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-out/paper_n2000}
jobs=${2:-2}
study=${GDEM_STUDY:-$here/scripts/gdem-study}
for mu in 0.3 0.1 0; do
  "$study" run "$here/docs/validation/paper_n2000/mu$mu.ini" --out "$out/mu$mu" --jobs "$jobs" ||
    [ $? = 3 ] # a failed point leaves the others in study.csv
done
"$study" plot "$out/mu0" "$out/mu0.1" "$out/mu0.3" --out "$out"
python3 "$here/docs/validation/table1.py" "$out/mu0" "$out/mu0.1" "$out/mu0.3" >"$out/table1.md"
echo "validate_n2000: figures in $out/figures, Table 1 side by side in $out/table1.md"
