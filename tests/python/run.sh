#!/usr/bin/env bash
# Runs the Python module's pytest suite against a build tree: tests/python/run.sh [BUILD_DIR].
# The module is imported from BUILD/python, the command line compared against is
# BUILD/apps/bisector. pytest's exit code 5 (no tests collected) is not a failure here.
set -uo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
py=${BISECTOR_PYTHON_EXE:-/usr/bin/python3}
if ! compgen -G "$build/python/bisector*.so" >/dev/null; then
  echo "tests/python: no Python module in $build/python (BISECTOR_PYTHON off?): skipped"
  exit 0
fi
export PYTHONPATH="$build/python${PYTHONPATH:+:$PYTHONPATH}"
export BISECTOR_BINARY="$build/apps/bisector"
export MPLBACKEND=Agg
cd "$root"
"$py" -m pytest -q -p no:cacheprovider "$root/tests/python" "${@:2}"
rc=$?
if [ $rc = 5 ]; then
  echo "tests/python: pytest collected no tests (exit 5): not a failure"
  exit 0
fi
exit $rc
