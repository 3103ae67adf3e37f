#!/usr/bin/env bash
# Installs every Debian 12 package guidepath needs to build, test and
# benchmark. Non-interactive and idempotent: packages already present are
# left alone and nothing is downloaded from anywhere but Debian's archive.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config
  libcgal-dev libeigen3-dev libgmp-dev libmpfr-dev
  libopencv-dev libopencv-contrib-dev
  libcli11-dev nlohmann-json3-dev libcairo2-dev
  libgtest-dev libbenchmark-dev
  libapriltag-dev
  poppler-utils python3 chromium
  clang libclang-rt-14-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
