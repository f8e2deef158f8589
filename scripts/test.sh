#!/usr/bin/env bash
# README command 2: builds and runs every test.
#  1. an AddressSanitizer + UndefinedBehaviorSanitizer build (build-asan/) runs the tests, except
#     those labelled "slow" (whole-dataset checks); this one gates (BISECTOR_ASAN_GATING=0 only
#     prints its result);
#  2. the fuzz targets, built with clang (build-fuzz/) and run 15 s each from their committed
#     seeds; this one gates (BISECTOR_CI_FUZZ=0 skips it);
#  3. the normal build (build/) runs every test (the Catch2 tests and, as the ctest
#     python/pytest, the Python module's pytest suite), then the package test
#     (tests/package/run.sh: Debian packages, installed binary, consumer program), then the
#     cluster test (tests/cluster/run.sh: a sharded index on a single-node Slurm of its own,
#     merged and compared with one machine's; skipped without Slurm or root); this one gates.
# Both ctest passes run the database tests against SQLite and against a throw-away PostgreSQL
# server this script starts (scripts/pg-test-server.sh: its own cluster in a temporary folder,
# on 127.0.0.1 and a Unix socket) and removes on exit, however the run ends.
# Usage: scripts/test.sh [--quick]   (quick: normal build only)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/install-deps.sh"
jobs=$(nproc)

pgdir=$(mktemp -d /tmp/bisector-pg.XXXXXX)
trap 'bash "$root/scripts/pg-test-server.sh" destroy "$pgdir" >/dev/null 2>&1 || true' EXIT
pgrc=0
pgenv=$(bash "$root/scripts/pg-test-server.sh" start "$pgdir") || pgrc=$?
if [ $pgrc = 0 ]; then
  eval "$pgenv"
  echo "== PostgreSQL test server: $BISECTOR_TEST_PG =="
elif [ $pgrc = 3 ]; then
  echo "!! PostgreSQL is not installed: the database tests run against SQLite only (skipped runs say so)"
else
  echo "!! the PostgreSQL test server did not start (see above)"
  exit 1
fi

if [ "${1:-}" != "--quick" ]; then
  echo "== AddressSanitizer + UndefinedBehaviorSanitizer build (build-asan/) =="
  asan_ok=1
  # -O1 with line tables: the usual sanitizer setting, and the cheapest build that still runs
  # the feature tests at a useful speed. Assertions stay on.
  bash "$root/scripts/build.sh" "$root/build-asan" -DBISECTOR_SANITIZE=ON -DBISECTOR_BENCH=OFF -DBISECTOR_WERROR=ON \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" || asan_ok=0
  if [ $asan_ok = 1 ]; then
    ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      LSAN_OPTIONS=suppressions="$root/tests/lsan.supp" \
      timeout 1200 ctest --test-dir "$root/build-asan" -j "$jobs" --output-on-failure --timeout 300 -LE slow || asan_ok=0
  fi
  if [ $asan_ok = 0 ]; then
    echo "!! the sanitizer pass FAILED (see above)"
    [ "${BISECTOR_ASAN_GATING:-1}" = 1 ] && exit 1
  fi

  if [ "${BISECTOR_CI_FUZZ:-1}" = 1 ] && command -v clang++ >/dev/null; then
    echo "== fuzz targets, a short bounded run each (build-fuzz/) =="
    targets=$(cd "$root/fuzz" && ls fuzz_*.cpp | sed 's/\.cpp$//' | tr '\n' ' ')
    BUILD_TARGETS="$targets" CC=clang CXX=clang++ bash "$root/scripts/build.sh" "$root/build-fuzz" \
      -DBISECTOR_FUZZ=ON -DBISECTOR_SANITIZE=ON -DBISECTOR_TESTS=OFF -DBISECTOR_BENCH=OFF
    bash "$root/fuzz/run-short.sh" "$root/build-fuzz" 15
  fi
fi

echo "== normal build (build/) =="
bash "$root/scripts/build.sh" "$root/build" -DBISECTOR_BENCH=OFF -DBISECTOR_WERROR=ON
ctest --test-dir "$root/build" -j "$jobs" --output-on-failure --timeout 600
echo "== package test (tests/package/run.sh) =="
bash "$root/tests/package/run.sh" "$root/build"
echo "== cluster test (tests/cluster/run.sh) =="
bash "$root/tests/cluster/run.sh" "$root/build"
