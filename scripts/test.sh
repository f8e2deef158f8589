#!/usr/bin/env bash
# Runs every test twice: a normal build, then one with AddressSanitizer + UndefinedBehaviorSanitizer,
# then each fuzz target for a few seconds. Tests labelled "slow" (whole-dataset checks) run in the
# normal build only. Usage: scripts/test.sh [--quick] (quick: normal build only)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/install-deps.sh"
jobs=$(nproc)

echo "== normal build (build/) =="
bash "$root/scripts/build.sh" "$root/build" -DBISECTOR_BENCH=OFF
ctest --test-dir "$root/build" -j "$jobs" --output-on-failure --timeout 600

[ "${1:-}" = "--quick" ] && exit 0

echo "== AddressSanitizer + UndefinedBehaviorSanitizer build (build-asan/) =="
bash "$root/scripts/build.sh" "$root/build-asan" -DBISECTOR_SANITIZE=ON -DBISECTOR_BENCH=OFF -DCMAKE_BUILD_TYPE=Debug
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$root/build-asan" -j "$jobs" --output-on-failure --timeout 900 -LE slow

if [ -x "$root/fuzz/run-short.sh" ] && command -v clang++ >/dev/null; then
  echo "== fuzz targets, a short bounded run each (build-fuzz/) =="
  targets=$(cd "$root/fuzz" && ls fuzz_*.cpp | sed 's/\.cpp$//' | tr '\n' ' ')
  BUILD_TARGETS="$targets" CC=clang CXX=clang++ bash "$root/scripts/build.sh" "$root/build-fuzz" -DBISECTOR_FUZZ=ON \
    -DBISECTOR_SANITIZE=ON -DBISECTOR_TESTS=OFF -DBISECTOR_BENCH=OFF
  bash "$root/fuzz/run-short.sh" "$root/build-fuzz" 20
fi
