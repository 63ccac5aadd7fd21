#!/usr/bin/env bash
# Builds the Debian package in a release build, installs it with apt-get (as a user would:
# `apt install ./needlesteer_*.deb`), and checks the installed programs and files:
# --version, --help, the shipped configuration, the desktop entry and metainfo, and a session
# recorded, summarised and reported by the installed /usr/bin/needlesteer.
# Usage: scripts/package-test.sh [--keep]   (--keep leaves the package installed)
# NEEDLESTEER_PACKAGE_PRESET=ci packages an existing build of that preset instead (CI: the
# build the tests just ran on) rather than configuring a release build.
# Prints the time of each phase. Needs root or sudo for apt-get.
set -euo pipefail
cd "$(dirname "$0")/.."

keep=0
[[ "${1:-}" == "--keep" ]] && keep=1
SUDO=""
[[ $(id -u) -ne 0 ]] && SUDO="sudo"

t0=$(date +%s.%N)
phase() { awk -v a="$2" -v b="$(date +%s.%N)" -v n="$1" 'BEGIN { printf "package-test: %-28s %6.1f s\n", n, b - a }'; }

preset="${NEEDLESTEER_PACKAGE_PRESET:-release}"
bdir="build/$preset"
t=$(date +%s.%N)
if [[ "$preset" == "release" ]]; then
  # Only the installed programs are built: cpack must not wait for every test and benchmark.
  cmake --preset release -DCMAKE_SKIP_INSTALL_ALL_DEPENDENCY=ON -DNEEDLESTEER_BUILD_BENCH=OFF >/dev/null
fi
cmake --build --preset "$preset" -j2 --target needlesteer needlesteer-console
phase "$preset build" "$t"

t=$(date +%s.%N)
rm -f "$bdir"/needlesteer_*.deb
(cd "$bdir" && cpack -G DEB >/dev/null)
deb=$(ls "$bdir"/needlesteer_*.deb)
phase "cpack -G DEB" "$t"
echo "package-test: built $deb ($(du -h "$deb" | cut -f1))"
dpkg-deb --field "$deb" Package Version Architecture Depends

t=$(date +%s.%N)
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get install -y -qq "./$deb" >/dev/null
phase "apt-get install ./deb" "$t"

t=$(date +%s.%N)
fail() { echo "package-test: FAILED: $*" >&2; exit 1; }
[[ -x /usr/bin/needlesteer ]] || fail "/usr/bin/needlesteer missing"
[[ -x /usr/bin/needlesteer-console ]] || fail "/usr/bin/needlesteer-console missing"
version=$(/usr/bin/needlesteer --version)
echo "package-test: $version"
[[ "$version" == "needlesteer $(dpkg-deb --field "$deb" Version)" ]] || fail "version '$version' does not match the package"
/usr/bin/needlesteer --help | grep -q "^  session " || fail "--help does not list the session command"
[[ -f /usr/share/needlesteer/config/default-rig.json ]] || fail "shipped configuration missing"
[[ -f /usr/share/applications/org.needlesteer.NeedleSteer.desktop ]] || fail "desktop entry missing"
[[ -f /usr/share/icons/hicolor/256x256/apps/needlesteer.png ]] || fail "PNG icon missing"
[[ -f /usr/share/icons/hicolor/scalable/apps/needlesteer.svg ]] || fail "SVG icon missing"
[[ -f /usr/share/metainfo/org.needlesteer.NeedleSteer.metainfo.xml ]] || fail "metainfo missing"
if command -v appstreamcli >/dev/null; then
  appstreamcli validate --no-net /usr/share/metainfo/org.needlesteer.NeedleSteer.metainfo.xml >/dev/null \
    || fail "metainfo does not validate"
fi
if command -v desktop-file-validate >/dev/null; then
  desktop-file-validate /usr/share/applications/org.needlesteer.NeedleSteer.desktop || fail "desktop entry does not validate"
fi
# The installed tool finds its shipped configuration, records, summarises and reports a session.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$work" && env -u NEEDLESTEER_CONFIG /usr/bin/needlesteer session synth s.nss --seconds 5 >/dev/null) || fail "session synth"
/usr/bin/needlesteer session info "$work/s.nss" | grep -q '"rig_name":"NeedleSteer bench rig' || fail "session info"
/usr/bin/needlesteer report "$work/s.nss" --pdf "$work/s.pdf" >/dev/null 2>&1 || fail "report"
head -c 5 "$work/s.pdf" | grep -q '%PDF-' || fail "report is not a PDF"
phase "installed checks" "$t"

if [[ $keep -eq 0 ]]; then
  t=$(date +%s.%N)
  $SUDO apt-get remove -y -qq needlesteer >/dev/null
  phase "apt-get remove" "$t"
fi
phase "total" "$t0"
echo "package-test: OK"
