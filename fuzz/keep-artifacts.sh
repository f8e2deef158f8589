# Sourced by fuzz/run-short.sh and fuzz/run-long.sh.
# keep_artifacts BUILD_DIR SCRATCH NAME: copies a failed target's crashing inputs (libFuzzer
# wrote them as SCRATCH/NAME-*; the scratch directory goes at exit) to BUILD_DIR/fuzz-artifacts/
# and shows their first bytes. Each becomes a regression seed in fuzz/corpus/NAME/ and a unit
# test once the parser is fixed.
keep_artifacts() {
  mkdir -p "$1/fuzz-artifacts"
  for a in "$2/$3"-*; do
    [ -f "$a" ] || continue
    cp "$a" "$1/fuzz-artifacts/"
    echo "   artifact: $1/fuzz-artifacts/$(basename "$a") ($(wc -c < "$a") bytes):"
    od -An -c "$a" | head -8
  done
}
