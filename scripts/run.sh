#!/usr/bin/env bash
# The main job: gdem-study on examples/studies/default.ini (mu_s = 0.3, p a/kn = 1e-4, N = 1000,
# six tau/p under constant_stress, two points at a time). Builds gdem-run and gdem-calibrate
# (output in out/build.log), shows the study's progress on stderr, prints the table with each
# point's steady-state status and the calibration, and writes out/study/ (study.csv, table.txt,
# calibration.csv/.json, figures/*.png and *.pdf). Rerunning resumes; extra arguments go to
# `gdem-study run` (e.g. --jobs 1, --rerun-failed).
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p out
log=out/build.log
b=build/release
echo "run.sh: building gdem-run and gdem-calibrate (log: $log)" >&2
if ! { bash scripts/deps.sh &&
       cmake -S . -B $b -DCMAKE_BUILD_TYPE=Release &&
       cmake --build $b -j"$(nproc)" --target gdem-run gdem-calibrate; } >"$log" 2>&1; then
  tail -20 "$log" >&2
  echo "run.sh: the build failed; see $log" >&2
  exit 1
fi
export GDEM_RUN=$PWD/$b/examples/gdem-run GDEM_CALIBRATE=$PWD/$b/examples/gdem-calibrate
exec scripts/gdem-study run examples/studies/default.ini --out out/study --jobs 2 "$@"
