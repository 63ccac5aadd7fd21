#!/usr/bin/env bash
# Installs the Debian 12 packages NeedleSteer needs to build, run and test.
# Idempotent: does nothing (and needs no network) when everything is present.
set -euo pipefail

BUILD_PKGS=(cmake g++ ninja-build pkg-config
  qt6-base-dev libqt6opengl6-dev qt6-charts-dev libqt6sql6-sqlite qt6-base-dev-tools
  libvtk9-dev libeigen3-dev libsqlite3-dev zlib1g-dev nlohmann-json3-dev
  libbenchmark-dev
  libgdcm-dev
  libopenigtlink-dev
  xvfb xauth libgl1-mesa-dri)
# can-utils: log2long/log2asc read our traces in the tests. qemu-system-x86, busybox-static,
# cpio (+ binutils' readelf/strip): the SocketCAN VM test (tests/vm/), which also downloads the
# kernel package linux-image-amd64 points at with `apt-get download` (needs the package lists).
# libgdcm-tools: tests/tst_imaging_volume makes its DICOM series with GDCM's own tools (gdcmimg, gdcmanon).
# at-spi2-core, python3-pyatspi, xdotool, dbus, dbus-x11, python3: the person-driven suite
# (tests/person/): the console's accessibility tree over AT-SPI, driven with X input events.
# universal-ctags: scripts/function-length.sh (CTest function_length: no function over 80 lines).
TEST_PKGS=(imagemagick poppler-utils can-utils dpkg-dev appstream desktop-file-utils librsvg2-bin
  qemu-system-x86 busybox-static cpio binutils locales stress-ng
  at-spi2-core python3 python3-pyatspi gir1.2-atspi-2.0 xdotool dbus dbus-x11
  universal-ctags libgdcm-tools)

# clang-14 and its runtime libraries (libFuzzer, ASan, UBSan): the fuzz targets (scripts/fuzz.sh).
FUZZ_PKGS=(clang-14 libclang-rt-14-dev)

want=("${BUILD_PKGS[@]}")
if [[ "${1:-}" == "--test" ]]; then want+=("${TEST_PKGS[@]}" "${FUZZ_PKGS[@]}"); fi
if [[ "${1:-}" == "--fuzz" ]]; then want+=("${FUZZ_PKGS[@]}"); fi

missing=()
for p in "${want[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
# The VM test fetches the kernel with apt-get download: make sure the lists know it.
kernel_deps=$(apt-cache depends linux-image-amd64 2>/dev/null || true)
if [[ "${1:-}" == "--test" && "$kernel_deps" != *"Depends: linux-image-"* ]]; then
  echo "install-deps: updating the package lists (the SocketCAN VM test downloads linux-image-amd64's kernel)" >&2
  $SUDO apt-get update -qq
fi
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "install-deps: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
# tests/tst_session_hostile reads session files under a decimal-comma locale (de_DE.UTF-8).
if [[ "${1:-}" == "--test" ]] && ! locale -a 2>/dev/null | grep -qix 'de_DE.utf8'; then
  echo "install-deps: generating the de_DE.UTF-8 locale" >&2
  $SUDO localedef -i de_DE -f UTF-8 de_DE.UTF-8
fi
