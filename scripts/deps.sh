#!/usr/bin/env bash
# Install gdem's build dependencies on Debian 12 (as root, or with sudo) if any is missing.
#   bash scripts/deps.sh [EXTRA_PACKAGE...]   (e.g. clang libomp-dev for the ThreadSanitizer build)
set -euo pipefail
pkgs=(g++ cmake make libeigen3-dev libboost-dev libboost-program-options-dev doctest-dev
      libbenchmark-dev python3 python3-matplotlib "$@")
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "deps: installing ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
