#!/usr/bin/env bash
# README command 1: installs the dependencies, builds, and runs the main job (`bisector demo`).
# Extra arguments go to `bisector demo` (e.g. --fast).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/build.sh" "$root/build"
cd "$root"
exec "$root/build/apps/bisector" demo --dir "$root/out/demo" "$@"
