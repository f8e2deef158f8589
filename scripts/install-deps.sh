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
  nlohmann-json3-dev chromium
)
# nlohmann-json3-dev: the monitor's JSON messages; chromium: the monitor page's browser test
# (tests/web/, driven by puppeteer-core from web/node_modules, which never downloads a browser).
# Node.js and npm bundle the page (web/): the machine's own if it has them, else Debian's.
command -v npm >/dev/null || PKGS+=(nodejs npm)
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
# The monitor page's build and test tools (esbuild, three, puppeteer-core), exactly as
# web/package-lock.json pins them.
root=$(cd "$(dirname "$0")/.." && pwd)
if [ ! -d "$root/web/node_modules" ] || [ "$root/web/package-lock.json" -nt "$root/web/node_modules/.package-lock.json" ]; then
  (cd "$root/web" && npm ci --no-audit --no-fund)
fi
