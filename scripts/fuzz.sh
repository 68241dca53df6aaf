#!/usr/bin/env bash
# Build the libFuzzer targets of fuzz/ with clang (-fsanitize=fuzzer,address) into build/fuzz and
# run each for SECONDS (default 60), starting from fuzz/corpus/<target> and fuzz/regressions/<target>.
# A crash, or an input taking over 10 s, leaves that input in build/fuzz/artifacts/<target>/ and
# makes the script exit 1; keep it under fuzz/regressions/<target>/ once fixed
# (fuzz/replay_main.cpp feeds such files to a target).
# usage: scripts/fuzz.sh [SECONDS]
set -eu
seconds=${1:-60}
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/deps.sh" clang libclang-rt-dev
out=$root/build/fuzz
mkdir -p "$out"
cxx=${CXX_FUZZ:-clang++}
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -I"$root/include" -I"$root/examples" -isystem /usr/include/eigen3 -DNDEBUG)
status=0
for t in config checkpoint lammps_data; do
  libs=()
  [ $t = config ] && libs=(-lboost_program_options)
  echo "== build fuzz_$t"
  "$cxx" "${flags[@]}" "$root/fuzz/fuzz_$t.cpp" -o "$out/fuzz_$t" "${libs[@]}"
  mkdir -p "$out/corpus/$t" "$out/artifacts/$t"
  echo "== run fuzz_$t for ${seconds}s"
  if ! "$out/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
      -artifact_prefix="$out/artifacts/$t/" "$out/corpus/$t" "$root/fuzz/corpus/$t" \
      "$root/fuzz/regressions/$t" 2>"$out/fuzz_$t.log"; then
    echo "fuzz_$t: crash or timeout, see $out/fuzz_$t.log and $out/artifacts/$t/"
    status=1
  fi
  tail -n 3 "$out/fuzz_$t.log"
done
exit $status
