#!/usr/bin/env bash
# The main job. Until the study driver lands, it builds the examples and runs the two-sphere
# collision with the paper's contact parameters (contact time and restitution vs analytic).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
b=build/release
cmake -S . -B $b -DCMAKE_BUILD_TYPE=Release -DGDEM_BUILD_TESTS=OFF -DGDEM_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build $b -j"$(nproc)" --target two_spheres
"$b/examples/two_spheres" "$@"
