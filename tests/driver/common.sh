# Shared by the gdem-run CLI tests (sourced): $run is the binary given as the first argument,
# $tmp a scratch folder removed on exit; `check NAME CONDITION` counts a pass or prints the failure,
# and `finish` prints the counts and fails the script if any check failed.
set -u
run=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0 fail=0
check() { if eval "$2"; then pass=$((pass+1)); else echo "FAIL: $1"; fail=$((fail+1)); fi; }
finish() {
  echo "$pass passed, $fail failed"
  [ "$fail" -eq 0 ]
}
