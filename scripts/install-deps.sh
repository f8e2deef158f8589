#!/usr/bin/env bash
# Installs every build, test and tool dependency of bisector from Debian 12's packages.
# Called by the README's first command and by .ci/run. Safe to run again.
set -euo pipefail
PKGS=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libqhull-dev libusb-1.0-0-dev libboost-dev catch2
  libtomlplusplus-dev libcli11-dev libspdlog-dev libsqlite3-dev sqlite3
  libpq-dev postgresql
  libassimp-dev libnanoflann-dev libcairo2-dev libbenchmark-dev
  umockdev libumockdev-dev can-utils clang libclang-rt-14-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib dpkg-dev file
  slurm-wlm munge
)
# slurm-wlm and munge: the cluster test (tests/cluster/run.sh) runs its own single-node Slurm;
# their packaged services are not needed (the test starts and stops its daemons itself).
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
