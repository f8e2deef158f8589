#!/bin/sh
# Long fuzzing, by hand (not in CI): every built libFuzzer target, one at a time, for a number
# of executions each. Builds nothing (configure with CC=clang CXX=clang++ -DBISECTOR_FUZZ=ON
# -DBISECTOR_SANITIZE=ON and build the fuzz_* targets first, as scripts/test.sh does).
#   fuzz/run-long.sh BUILD_DIR [EXECUTIONS] [TARGET...]   (default 10000000 per target, all targets)
#   FUZZ_MAX_SECONDS=S caps each target's time as well (it then reports how many it ran).
# One process per target (-jobs is not used: the machine is shared), starting from the committed
# seeds in fuzz/corpus/<target>/ copied to a scratch corpus, so what it grows does not reach the
# repository. Prints, per target, the executions, the seconds and executions per second, and
# whether it crashed; a crashing input is kept in BUILD_DIR/fuzz-artifacts/ (add it to
# fuzz/corpus/<target>/ once the parser is fixed). Exit status is non-zero if any target failed.
set -u
build=${1:?usage: fuzz/run-long.sh BUILD_DIR [EXECUTIONS] [TARGET...]}
runs=${2:-10000000}
[ $# -ge 2 ] && shift 2 || shift $#
here=$(cd "$(dirname "$0")" && pwd)
. "$here/keep-artifacts.sh"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
if [ $# -eq 0 ]; then
  set --
  for exe in "$build"/fuzz/fuzz_*; do
    [ -x "$exe" ] && [ -f "$exe" ] && set -- "$@" "$(basename "$exe")"
  done
fi
[ $# -gt 0 ] || { echo "no fuzz targets in $build/fuzz"; exit 1; }
failed=0
printf '%-22s %12s %9s %10s %s\n' target executions seconds exec/s result
for name in "$@"; do
  exe="$build/fuzz/$name"
  [ -x "$exe" ] || { echo "$name: not built ($exe)"; failed=$((failed + 1)); continue; }
  mkdir -p "$scratch/$name"
  [ -d "$here/corpus/$name" ] && cp -r "$here/corpus/$name/." "$scratch/$name/"
  t0=$(date +%s)
  result=ok
  "$exe" -runs="$runs" ${FUZZ_MAX_SECONDS:+-max_total_time=$FUZZ_MAX_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$scratch/$name-" "$scratch/$name" > "$scratch/$name.log" 2>&1 || result=FAILED
  secs=$(( $(date +%s) - t0 ))
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$scratch/$name.log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$scratch/$name.log" | tail -1)
  printf '%-22s %12s %9s %10s %s\n' "$name" "${execs:-?}" "$secs" "${rate:-?}" "$result"
  if [ "$result" != ok ]; then
    failed=$((failed + 1))
    tail -40 "$scratch/$name.log"
    keep_artifacts "$build" "$scratch" "$name"
  fi
done
echo "$# targets, $failed failed"
[ "$failed" -eq 0 ]
