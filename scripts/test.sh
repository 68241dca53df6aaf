#!/usr/bin/env bash
# Build gdem from scratch and run its tests.
#   bash scripts/test.sh              Release build: all tests, then install + downstream check
#   bash scripts/test.sh --sanitize   Debug build (-O1, Clang) with AddressSanitizer + UBSan:
#                                     the doctest suites (the CLI tests run in the Release pass)
#   bash scripts/test.sh --tsan       Debug build (-O1, Clang) with ThreadSanitizer, OpenMP
#                                     through LLVM's libomp and its Archer tool: the doctest
#                                     suites but the allocation counter (tests/CMakeLists.txt)
# Installs missing Debian packages first (scripts/deps.sh). Build trees go to build/.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
if [ "${1:-}" = "--tsan" ]; then
  bash scripts/deps.sh clang libclang-rt-dev libomp-dev
  b=build/tsan
  cmake -S . -B $b -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
        -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" -DGDEM_SANITIZE_THREAD=ON \
        -DGDEM_BUILD_BENCHMARKS=OFF -DGDEM_BUILD_EXAMPLES=OFF
  cmake --build $b -j"$jobs"
  ctest --test-dir $b --output-on-failure -j"$jobs"
  exit 0
fi
bash scripts/deps.sh
if [ "${1:-}" = "--sanitize" ]; then
  # Clang builds these suites in half GCC's time (the Release pass checks GCC's warnings). Full
  # stacks at malloc, so that tests/lsan.supp matches libomp's own allocator only.
  bash scripts/deps.sh clang libclang-rt-dev libomp-dev
  b=build/asan
  cmake -S . -B $b -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
        -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" -DGDEM_SANITIZE=ON \
        -DGDEM_BUILD_BENCHMARKS=OFF -DGDEM_BUILD_EXAMPLES=OFF
  cmake --build $b -j"$jobs"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0 \
    LSAN_OPTIONS="suppressions='$PWD/tests/lsan.supp'" \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir $b --output-on-failure -j"$jobs"
  exit 0
fi
b=build/release
cmake -S . -B $b -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$PWD/build/install"
cmake --build $b -j"$jobs"
ctest --test-dir $b --output-on-failure -j"$jobs"
# The installed package works for a downstream project: find_package(gdem) + gdem::gdem.
cmake --install $b >/dev/null
d=build/downstream
rm -rf $d
cmake -S tests/downstream -B $d -DCMAKE_PREFIX_PATH="$PWD/build/install" >/dev/null
cmake --build $d -j"$jobs" >/dev/null
"$d/downstream_check"
