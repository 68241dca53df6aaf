#!/usr/bin/env bash
# The main job: the paper's study at a small default size (N = 500, mu_s = 0.3, p = 1e-4,
# tau/p = 0.2, 0.4, 0.45, 0.5, 0.55, 0.6 under constant_stress): progress on stderr, a results table on stdout,
# out/study/results.csv and out/study/results.svg. Extra arguments go to scripts/study.py
# (e.g. --particles 1000 --steps 300000 --ratios 0.4,0.5).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
b=build/release
cmake -S . -B $b -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build $b -j"$(nproc)" --target gdem-run
cmake --build $b -j"$(nproc)" --target gdem-calibrate 2>/dev/null || true
python3 scripts/study.py --gdem-run "$b/examples/gdem-run" "$@"
