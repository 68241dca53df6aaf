#!/usr/bin/env bash
# The three-friction study at N = 2000 (docs/validation.md, "N = 2000"): the studies of
# docs/validation/paper_n2000/ one after the other, one gdem-run at a time, then collected.
# Resumable: rerun the same command after an interruption (SIGTERM to gdem-study).
#
#   scripts/validate_n2000.sh [OUT] [JOBS]          # default out/paper_n2000, 1 job
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-out/paper_n2000}
jobs=${2:-1}
study=${GDEM_STUDY:-$here/scripts/gdem-study}
for mu in 0.3 0.1 0; do
  "$study" run "$here/docs/validation/paper_n2000/mu$mu.ini" --out "$out/mu$mu" --jobs "$jobs"
done
