#!/usr/bin/env bash
# The three-friction study at N = 2000 (docs/validation.md, "Three frictions at N = 2000" and
# "Near yield"): the studies of docs/validation/paper_n2000/ one after the other, JOBS points at a
# time, each point continued until certified steady, the long runs of the points next to yield
# and the tangential variants at mu_s = 0.3; then the folders laid out as published
# (OUT/published/*: tables, calibration, summaries, as in docs/validation/paper_n2000), the
# near-yield runs merged into the friction folders, the times to arrest, the variants beside the
# paper's parameters, and the three frictions drawn together with Table 1 side by side.
# Resumable: rerun the same command after an interruption (SIGTERM to gdem-study).
#
#   scripts/validate_n2000.sh [OUT] [JOBS]          # default out/paper_n2000, 2 jobs
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-out/paper_n2000}
jobs=${2:-2}
study=${GDEM_STUDY:-$here/scripts/gdem-study}
val=$here/docs/validation
for s in mu0.3 mu0.1 mu0 near_yield near_yield_mu0 long_flows long_flows_mu0 tangential tangential_damping; do
  # A failed point (exit 3) leaves the others in study.csv; any other failure stops here.
  "$study" run "$val/paper_n2000/$s.ini" --out "$out/$s" --jobs "$jobs" ||
    { rc=$?; [ $rc = 3 ] || exit $rc; }
done
pub=$out/published
for s in mu0.3 mu0.1 mu0 near_yield near_yield_mu0 long_flows long_flows_mu0 tangential tangential_damping; do
  d=$pub/$s
  rm -rf "$d"
  mkdir -p "$d/summaries"
  files="study.csv table.txt"
  [[ $s == mu* ]] && files+=" calibration.csv calibration.json"  # the friction studies alone
  for f in $files; do
    [ ! -f "$out/$s/$f" ] || cp "$out/$s/$f" "$d/"
  done
  for j in "$out/$s"/points/*/run/summary.json; do
    [ ! -f "$j" ] || cp "$j" "$d/summaries/$(basename "$(dirname "$(dirname "$j")")").json"
  done
done
python3 "$val/paper_n2000/merge.py" "$out/near_yield" "$pub/mu0.3" 0.3
python3 "$val/paper_n2000/merge.py" "$out/near_yield" "$pub/mu0.1" 0.1
python3 "$val/paper_n2000/merge.py" "$out/near_yield_mu0" "$pub/mu0" 0
for s in near_yield near_yield_mu0; do
  python3 "$val/arrest/time_to_arrest.py" "$out/$s" --md "$pub/$s/arrest.md" \
    --csv "$pub/$s/arrest.csv" --png "$pub/$s/arrest.png"
done
for s in long_flows long_flows_mu0; do
  python3 "$val/arrest/time_to_arrest.py" "$out/$s" --md "$pub/$s/arrest.md" --csv "$pub/$s/arrest.csv"
done
for s in tangential tangential_damping; do
  python3 "$val/size/compare.py" "$pub/$s" "$pub" >"$pub/$s/compare.md"
done
for mu in 0.3 0.1 0; do
  "$study" plot "$pub/mu$mu"
done
"$study" plot "$pub/mu0" "$pub/mu0.1" "$pub/mu0.3" --out "$pub"
python3 "$val/table1.py" "$pub/mu0" "$pub/mu0.1" "$pub/mu0.3" >"$pub/table1.md"
echo "validate_n2000: friction folders and figures in $pub, Table 1 side by side in $pub/table1.md"
