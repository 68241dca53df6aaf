# Shared by the gdem-study tests that take GDEM_STUDY SOURCE_DIR (sourced): $study and $src, a
# scratch folder $work removed on exit, and `fail MESSAGE` to stop with it.
set -euo pipefail
study=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
