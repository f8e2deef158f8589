#!/bin/sh
# Runs every built libFuzzer target for a bounded time (CI): builds nothing.
#   fuzz/run-short.sh BUILD_DIR [SECONDS]   (default 30 s per target)
# Each target starts from its committed seeds in fuzz/corpus/<target>/ (copied to a scratch
# corpus so the committed one stays small). Exit status is non-zero if any target failed
# (crash, sanitizer report, timeout) or no target was found; a failing input is kept in
# BUILD_DIR/fuzz-artifacts/.
set -u
build=${1:?usage: fuzz/run-short.sh BUILD_DIR [SECONDS]}
secs=${2:-30}
here=$(cd "$(dirname "$0")" && pwd)
. "$here/keep-artifacts.sh"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
found=0
failed=0
for exe in "$build"/fuzz/fuzz_*; do
  [ -x "$exe" ] && [ -f "$exe" ] || continue
  name=$(basename "$exe")
  found=$((found + 1))
  mkdir -p "$scratch/$name"
  [ -d "$here/corpus/$name" ] && cp -r "$here/corpus/$name/." "$scratch/$name/"
  echo "== $name: $secs s"
  if "$exe" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$scratch/$name-" "$scratch/$name" > "$scratch/$name.log" 2>&1; then
    grep -E '^stat::number_of_executed_units|^#[0-9]+.*DONE' "$scratch/$name.log" | tail -2
  else
    failed=$((failed + 1))
    echo "!! $name FAILED; last lines of its log:"
    tail -40 "$scratch/$name.log"
    keep_artifacts "$build" "$scratch" "$name"
  fi
done
if [ "$found" -eq 0 ]; then
  echo "no fuzz targets in $build/fuzz (configure with CC=clang CXX=clang++ -DBISECTOR_FUZZ=ON)"
  exit 1
fi
echo "$found targets, $failed failed"
[ "$failed" -eq 0 ]
