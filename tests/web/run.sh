#!/usr/bin/env bash
# The monitor's end-to-end test in a real headless browser (Debian's chromium driven by
# puppeteer-core from web/node_modules; no browser download). Run by ctest as web/e2e.
#   tests/web/run.sh BUILD_DIR BISECTOR_BINARY
# Exit 77 (ctest: skipped) only when chromium or web/node_modules is missing.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=${1:?usage: run.sh BUILD_DIR BISECTOR}
bin=${2:?usage: run.sh BUILD_DIR BISECTOR}
chromium=$(command -v chromium || true)
if [ -z "$chromium" ]; then echo "SKIP: no chromium (apt-get install chromium; scripts/install-deps.sh does)"; exit 77; fi
if [ ! -d "$root/web/node_modules/puppeteer-core" ]; then echo "SKIP: web/node_modules missing (npm ci in web/)"; exit 77; fi
if [ ! -f "$build/web/dist/index.html" ]; then echo "FAIL: the page was not built ($build/web/dist)"; exit 1; fi
export NODE_PATH="$root/web/node_modules"
exec node "$here/e2e.mjs" --build "$build" --bin "$bin" --chromium "$chromium" --root "$root"
