#!/usr/bin/env bash
# Makes the Debian package (cpack -G DEB), unpacks it into a clean root (dpkg -x) and runs the
# demo's job from it: gravifix --version, gravifix sample, gravifix run; and imports the Python
# module from it when the package has one.
# usage: deb_package.sh BUILD_DIR
set -euo pipefail
build=$(realpath "$1")
work=$(mktemp -d "${TMPDIR:-/tmp}/gravifix-deb.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "deb_package: $*" >&2; exit 1; }
(cd "$build" && cpack -G DEB -B "$work/pkg" >/dev/null)
deb=$(ls "$work"/pkg/*.deb) || fail "cpack made no .deb"
echo "deb_package: $(basename "$deb"), $(stat -c %s "$deb") bytes"
depends=$(dpkg-deb -f "$deb" Depends)
echo "deb_package: Depends: $depends"
for lib in libtbb libembree; do
  echo "$depends" | grep -q "$lib" || fail "Depends lacks $lib (dpkg-shlibdeps)"
done
root=$work/root
dpkg -x "$deb" "$root"
gfx=$root/usr/bin/gravifix
[ -x "$gfx" ] || fail "no usr/bin/gravifix in the package"
[ -e "$root/usr/share/man/man1/gravifix.1.gz" ] || [ -e "$root/usr/share/man/man1/gravifix.1" ] || fail "no man page"
"$gfx" --version
"$gfx" sample "$work/sherd.ply" --faces 60000 >/dev/null
"$gfx" run "$work/sherd.ply" --out "$work/out" --targets 20000,5000 --min-vertices 1000 --quiet
for f in sherd_clean.ply sherd_20K.ply sherd_5K.ply sherd.status; do [ -s "$work/out/$f" ] || fail "run wrote no $f"; done
pydir=$root/usr/lib/python3/dist-packages
if [ -d "$pydir/gravifix" ]; then
  PYTHONPATH=$pydir ${PYTHON:-/usr/bin/python3} -c "
import gravifix, sys
d = gravifix.diagnose(sys.argv[1]); assert d['faces'] > 0, d
print('deb_package: python module', gravifix.__version__, 'from', gravifix.__file__)" "$work/out/sherd_clean.ply"
  case $(PYTHONPATH=$pydir ${PYTHON:-/usr/bin/python3} -c "import gravifix; print(gravifix.__file__)") in
    "$pydir"/*) ;; *) fail "the Python module was not imported from the package";;
  esac
fi
echo "deb_package: ok"
