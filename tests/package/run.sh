#!/usr/bin/env bash
# The package test: builds the Debian packages of a build tree (cpack -G DEB), unpacks them
# into a fresh prefix, hides the source and build trees, and from an empty directory runs the
# installed `bisector --version` and `bisector demo --fast`, imports the installed Python
# module, and builds tests/package/consumer against the installed CMake package (and the
# pkg-config file) to compute one frame's feature.
#
#   tests/package/run.sh [BUILD_DIR]      (default: build/; the build must be complete)
#
# Hiding: as root with unshare(1), the rest runs in a mount namespace with empty tmpfs over the
# source and build trees (nothing outside changes). Otherwise the build tree is moved aside
# for the duration (and moved back on exit; BISECTOR_PACKAGE_HIDE=move forces this).
# BISECTOR_PACKAGE_DPKG=1 also installs the .debs
# with dpkg -i (CI machines: it checks the computed Depends against the system) and removes them.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
work=$(mktemp -d /tmp/bisector-package.XXXXXX)
trap 'rm -rf "$work"' EXIT
say() { echo "package test: $*"; }
fail() { echo "package test: FAILED: $*" >&2; exit 1; }

say "cpack -G DEB in $build"
(cd "$build" && cpack -G DEB -B "$work/debs" >"$work/cpack.log" 2>&1) || { cat "$work/cpack.log"; fail "cpack"; }
deb=$(ls "$work"/debs/bisector_*.deb)
dev=$(ls "$work"/debs/bisector-dev_*.deb)
say "built $(basename "$deb") ($(du -h "$deb" | cut -f1)), $(basename "$dev") ($(du -h "$dev" | cut -f1))"
depends=$(dpkg-deb -f "$deb" Depends)
say "bisector Depends: $depends"
# shlibdeps computed them: the binary's shared libraries must be there.
for lib in libc6 libstdc++6 libqhull-r8.0 libassimp5 libsqlite3-0 libcairo2; do
  grep -q "$lib" <<<"$depends" || fail "Depends lacks $lib (CPACK_DEBIAN_PACKAGE_SHLIBDEPS)"
done
contents=$(dpkg-deb -c "$deb")  # (not piped into grep -q: pipefail and SIGPIPE)
grep -q "./usr/share/bisector/udev/70-polhemus.rules" <<<"$contents" || fail "no udev rule in the package"
grep -q "/lib/udev/rules.d" <<<"$contents" && fail "the package must not enable the udev rule"
grep -q "./usr/bin/bisector$" <<<"$contents" || fail "no bisector binary in the package"

prefix="$work/root"
mkdir -p "$prefix"
dpkg-deb -x "$deb" "$prefix"
dpkg-deb -x "$dev" "$prefix"
cp -r "$root/tests/package/consumer" "$work/consumer"

# The checks, run with the trees hidden ($1: the install root; $2: a scratch directory).
cat >"$work/installed.sh" <<'INNER'
set -euo pipefail
R=$1; W=$2
fail() { echo "package test: FAILED: $*" >&2; exit 1; }
for d in "${HIDDEN[@]}"; do [ -n "$(ls -A "$d" 2>/dev/null)" ] && fail "$d is still visible"; done
mkdir "$W/empty" && cd "$W/empty"
export PATH="$R/usr/bin:$PATH"
unset BISECTOR_DATA_DIR BISECTOR_CONFIG_DIR
v=$(bisector --version)
echo "$v"
grep -q "^bisector [0-9]" <<<"$v" || fail "--version"
grep -qF "data $R/usr/share/bisector (installed)" <<<"$v" || fail "the installed binary does not use its own data"
t0=$(date +%s)
bisector demo --fast --dir "$W/empty/demo" >"$W/demo.log" 2>&1 || { tail -30 "$W/demo.log"; fail "demo --fast"; }
echo "package test: bisector demo --fast took $(( $(date +%s) - t0 )) s; its last lines:"
tail -4 "$W/demo.log"
grep -qi "precision" "$W/demo.log" || fail "demo printed no precision/recall"
pymod=$(find "$R/usr/lib" -path '*-packages/bisector*.so' | head -1)
if [ -n "$pymod" ]; then
  PYTHONPATH="$(dirname "$pymod")" /usr/bin/python3 -c "
import bisector, sys
path, origin = bisector.data_dir()
print('python: bisector', bisector.__version__, 'data', path, '(' + origin + ')')
assert origin == 'installed' and path == '$R/usr/share/bisector', (path, origin)
s = bisector.open_session(sys.argv[1])
f = bisector.feature(s.frames()[len(s.frames()) // 2])
assert f.valid, f
print('python: one feature of', s.path, 'valid, pfh sum', float(f.pfh.sum()))
" "$(find "$W/empty/demo" -name '*.bsn' | sort | head -1)" || fail "the installed Python module"
fi
# A C++ program against the installed CMake package...
cmake -S "$W/consumer" -B "$W/consumer-build" -DCMAKE_PREFIX_PATH="$R/usr" -DCMAKE_BUILD_TYPE=Release >"$W/consumer.log" 2>&1 \
  && cmake --build "$W/consumer-build" >>"$W/consumer.log" 2>&1 || { cat "$W/consumer.log"; fail "consumer build (find_package)"; }
grep "bisector .* from" "$W/consumer.log" || true
bisector synth --out "$W/one" --clips 1 --rate 30 >/dev/null
session=$(find "$W/one" -name '*.bsn' | sort | head -1)
[ -n "$session" ] || fail "bisector synth wrote no session"
BISECTOR_DATA_DIR="$R/usr/share/bisector" "$W/consumer-build/one_feature" "$session" || fail "one_feature (CMake)"
# ... and the same program through pkg-config.
export PKG_CONFIG_PATH="$R/usr/lib/pkgconfig"
flags=$(pkg-config --cflags --libs bisector) || fail "pkg-config bisector"
g++ -O1 "$W/consumer/one_feature.cpp" -o "$W/one_feature_pc" $flags || fail "consumer build (pkg-config)"
BISECTOR_DATA_DIR="$R/usr/share/bisector" "$W/one_feature_pc" "$session" >/dev/null || fail "one_feature (pkg-config)"
echo "package test: pkg-config build OK"
INNER

hidden=("$root")
case "$build" in "$root"/*) ;; *) hidden+=("$build") ;; esac
if [ "${BISECTOR_PACKAGE_HIDE:-}" != move ] && [ "$(id -u)" = 0 ] && command -v unshare >/dev/null && unshare -m true 2>/dev/null; then
  say "hiding ${hidden[*]} (mount namespace)"
  unshare -m bash -c '
    set -e
    for d in "${@:3}"; do mount -t tmpfs -o size=1m bisector-hidden "$d"; done
    export HIDDEN_LIST="${*:3}"
    HIDDEN=("${@:3}") bash -c "HIDDEN=(\$HIDDEN_LIST); source \"$1/installed.sh\" \"$1/root\" \"$1\"" _ "$1"
  ' _ "$work" "$work" "${hidden[@]}"
else
  say "no mount namespace: moving $build aside"
  mv "$build" "$build.hidden-$$"
  trap 'mv "$build.hidden-$$" "$build"; rm -rf "$work"' EXIT
  HIDDEN=("$build") bash -c 'HIDDEN=("$3"); source "$1/installed.sh" "$1/root" "$1"' _ "$work" x "$build"
fi

if [ "${BISECTOR_PACKAGE_DPKG:-0}" = 1 ]; then
  say "dpkg -i (BISECTOR_PACKAGE_DPKG=1)"
  dpkg -i "$deb" "$dev"
  (cd / && bisector --version | grep -q "data /usr/share/bisector (installed)") || fail "dpkg-installed --version"
  dpkg -r bisector-dev bisector
fi
say "OK"
