#!/usr/bin/env bash
# Installs what wetsilo needs from Debian's packages (only what is missing).
# Used by the README's two commands and by .ci/run. Needs root (or sudo).
set -euo pipefail
PACKAGES=(
  build-essential cmake pkg-config
  libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcairo2-dev fonts-dejavu-core ffmpeg libxxhash-dev
  openmpi-bin libopenmpi-dev
  clang libclang-rt-14-dev
  python3 python3-vtk9
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all packages present"
fi
