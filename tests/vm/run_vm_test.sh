#!/usr/bin/env bash
# Runs statically linked test programs against the real Linux CAN stack: boots Debian's own
# kernel in QEMU (software emulation), loads can, can-raw, can-dev and vcan, creates
#   vcan0 (CAN FD, MTU 72, up), vcan1 (classic, MTU 16, up), vcan2 (down)
# and runs every program of the initramfs' /tests folder. Passes only when QEMU exits through
# isa-debug-exit with the guest's "pass" byte AND the console shows the PASS line.
#
# usage: run_vm_test.sh --work-dir DIR --test PROGRAM [--test PROGRAM ...] [--timeout SECONDS]
#   DIR caches the kernel package and its extracted files between runs (under the build dir).
#   NEEDLESTEER_VM_KERNEL_DEB=/path/linux-image-*.deb uses that package instead of downloading.
# Exit status: 0 pass, 1 fail (with the reason on stderr). Missing QEMU, busybox-static or
# kernel package is a failure, not a skip: scripts/install-deps.sh --test installs the tools.
set -euo pipefail

WORK=""
TESTS=()
TIMEOUT=300
while [[ $# -gt 0 ]]; do
  case "$1" in
    --work-dir) WORK="$2"; shift 2 ;;
    --test) TESTS+=("$2"); shift 2 ;;
    --timeout) TIMEOUT="$2"; shift 2 ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "run_vm_test.sh: unknown argument '$1'" >&2; exit 1 ;;
  esac
done

fail() { echo "socketcan_vm: FAIL: $*" >&2; exit 1; }
need() { command -v "$1" >/dev/null 2>&1 || fail "'$1' not found: install the package '$2' (scripts/install-deps.sh --test)"; }

[[ -n "$WORK" ]] || fail "--work-dir is required"
[[ ${#TESTS[@]} -gt 0 ]] || fail "no --test program given"
for t in "${TESTS[@]}"; do [[ -x "$t" ]] || fail "test program '$t' does not exist (build it first)"; done
need qemu-system-x86_64 qemu-system-x86
need cpio cpio
need gzip gzip
need dpkg-deb dpkg
need timeout coreutils
BUSYBOX=/bin/busybox
[[ -x "$BUSYBOX" ]] || fail "$BUSYBOX not found: install the package 'busybox-static' (scripts/install-deps.sh --test)"
if command -v readelf >/dev/null 2>&1 && readelf -l "$BUSYBOX" | grep -q "program interpreter"; then
  fail "$BUSYBOX is dynamically linked: install the package 'busybox-static' (scripts/install-deps.sh --test)"
fi
for t in "${TESTS[@]}"; do
  if command -v readelf >/dev/null 2>&1 && readelf -l "$t" | grep -q "program interpreter"; then
    fail "test program '$t' is not statically linked"
  fi
done

START=$(date +%s.%N)
mkdir -p "$WORK/cache"
CACHE=$(cd "$WORK/cache" && pwd)

# --- the kernel package: the one linux-image-amd64 points at, downloaded once ---
DEB="${NEEDLESTEER_VM_KERNEL_DEB:-}"
if [[ -z "$DEB" ]]; then
  PKG=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9].*-amd64/ {print $2; exit}' || true)
  if [[ -n "$PKG" ]]; then
    DEB=$(ls "$CACHE/${PKG}"_*_amd64.deb 2>/dev/null | head -n1 || true)
    if [[ -z "$DEB" ]]; then
      echo "socketcan_vm: downloading $PKG (once; cached in $CACHE)"
      (cd "$CACHE" && apt-get download -q "$PKG" 2>&1 | grep -v "unsandboxed" || true)
      DEB=$(ls "$CACHE/${PKG}"_*_amd64.deb 2>/dev/null | head -n1 || true)
      [[ -n "$DEB" ]] || fail "apt-get download $PKG failed (no network or stale package lists? try apt-get update)"
    fi
  else
    # No package lists: fall back to any kernel package cached by an earlier run.
    DEB=$(ls "$CACHE"/linux-image-6.*-amd64_*_amd64.deb 2>/dev/null | sort -V | tail -n1 || true)
    [[ -n "$DEB" ]] || fail "cannot resolve the kernel package (apt-cache depends linux-image-amd64 found nothing; run apt-get update) and none is cached in $CACHE"
  fi
fi
[[ -f "$DEB" ]] || fail "kernel package '$DEB' not found"

# --- vmlinuz and the four modules, extracted once per package ---
KDIR="$CACHE/$(basename "$DEB" .deb)"
if [[ ! -f "$KDIR/vmlinuz" || ! -f "$KDIR/vcan.ko" ]]; then
  rm -rf "$KDIR.tmp" && mkdir -p "$KDIR.tmp"
  dpkg-deb --fsys-tarfile "$DEB" | tar -x -C "$KDIR.tmp" --wildcards \
    './boot/vmlinuz-*' '*/kernel/net/can/can.ko*' '*/kernel/net/can/can-raw.ko*' \
    '*/kernel/drivers/net/can/dev/can-dev.ko*' '*/kernel/drivers/net/can/vcan.ko*' \
    || fail "could not extract vmlinuz and the CAN modules from $DEB"
  mkdir -p "$KDIR.tmp/flat"
  cp "$KDIR.tmp"/boot/vmlinuz-* "$KDIR.tmp/flat/vmlinuz"
  # The kernel version comes from the package (the host runs another kernel).
  basename "$(dirname "$(find "$KDIR.tmp" -path '*/lib/modules/*/kernel' -type d | head -n1)")" > "$KDIR.tmp/flat/version"
  for m in can can-raw can-dev vcan; do
    f=$(find "$KDIR.tmp" -name "$m.ko*" -type f | head -n1)
    [[ -n "$f" ]] || fail "module $m not found in $DEB"
    case "$f" in
      *.ko) cp "$f" "$KDIR.tmp/flat/$m.ko" ;;
      *.ko.xz) need xz xz-utils; xz -dc "$f" > "$KDIR.tmp/flat/$m.ko" ;;
      *.ko.zst) need zstd zstd; zstd -qdc "$f" > "$KDIR.tmp/flat/$m.ko" ;;
      *.ko.gz) gzip -dc "$f" > "$KDIR.tmp/flat/$m.ko" ;;
      *) fail "unknown module format: $f" ;;
    esac
  done
  rm -rf "$KDIR" && mv "$KDIR.tmp/flat" "$KDIR" && rm -rf "$KDIR.tmp"
fi
KVER=$(cat "$KDIR/version")

# --- the initramfs: busybox, modules, /init, the test programs ---
ROOT="$WORK/initramfs"
rm -rf "$ROOT" && mkdir -p "$ROOT"/{bin,dev,proc,sys,tmp,lib/modules,tests}
cp "$BUSYBOX" "$ROOT/bin/busybox"
cp "$KDIR"/{can,can-raw,can-dev,vcan}.ko "$ROOT/lib/modules/"
for t in "${TESTS[@]}"; do
  # Without debug information the initramfs is a fraction of the size (faster to pack and boot).
  if command -v strip >/dev/null 2>&1; then strip -o "$ROOT/tests/$(basename "$t")" "$t"; else cp "$t" "$ROOT/tests/"; fi
done
cat > "$ROOT/init" <<'INIT'
#!/bin/busybox sh
/bin/busybox mount -t devtmpfs devtmpfs /dev
exec 0</dev/console 1>/dev/console 2>&1
/bin/busybox --install -s /bin
export PATH=/bin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t tmpfs tmpfs /tmp
report() {
  echo "NEEDLESTEER-VM-RESULT: $1"
  # isa-debug-exit: QEMU exits with (byte << 1) | 1, so 0 -> 1 (pass), 1 -> 3 (fail).
  printf "$2" | dd of=/dev/port bs=1 seek=244 count=1 conv=notrunc 2>/dev/null
  poweroff -f
}
for m in can can-raw can-dev vcan; do
  insmod /lib/modules/$m.ko || { echo "insmod $m.ko failed"; report FAIL '\001'; }
done
ip link set lo up
ip link add dev vcan0 type vcan && ip link set vcan0 up || { echo "cannot create vcan0"; report FAIL '\001'; }
ip link add dev vcan1 type vcan && ip link set vcan1 mtu 16 && ip link set vcan1 up || report FAIL '\001'
ip link add dev vcan2 type vcan || report FAIL '\001'
ip link add dev vcan3 type vcan && ip link set vcan3 up || report FAIL '\001'
echo "guest kernel $(uname -r); CAN interfaces: $(ls /sys/class/net | tr '\n' ' ')"
rc=0
for t in /tests/*; do
  [ -f "$t" ] && [ -x "$t" ] || continue
  echo "=== RUN $t"
  "$t"
  r=$?
  echo "=== EXIT $t $r"
  [ "$r" -eq 0 ] || rc=1
done
if [ "$rc" -eq 0 ]; then report PASS '\000'; else report FAIL '\001'; fi
INIT
chmod +x "$ROOT/init"
(cd "$ROOT" && find . -print0 | cpio --null -o -H newc --quiet) | gzip -1 > "$WORK/initramfs.cpio.gz"

# --- boot ---
LOG="$WORK/console.log"
echo "socketcan_vm: booting $KVER in QEMU (TCG) with ${#TESTS[@]} test program(s)"
BOOT=$(date +%s.%N)
set +e
# /dev/kvm may exist, but nested KVM hangs at "Booting from ROM": always TCG.
timeout -k 5 "$TIMEOUT" qemu-system-x86_64 -machine q35,accel=tcg -cpu max -smp 1 -m 512 \
  -kernel "$KDIR/vmlinuz" -initrd "$WORK/initramfs.cpio.gz" \
  -append 'console=ttyS0 panic=-1 quiet' -nographic -no-reboot -nic none \
  -device isa-debug-exit,iobase=0xf4,iosize=0x04 </dev/null >"$LOG.raw" 2>&1
QEMU_RC=$?
set -e
END=$(date +%s.%N)
# Plain text: no carriage returns, no terminal escapes from the firmware.
tr -d '\r' <"$LOG.raw" | sed 's/\x1b\[[0-9;?]*[A-Za-z]//g; s/\x1bc//g' >"$LOG"
sed -n '/guest kernel/,$p' "$LOG" | sed 's/^.*guest kernel/guest kernel/'
awk -v s="$START" -v b="$BOOT" -v e="$END" 'BEGIN {
  printf "socketcan_vm: wall time %.1f s (QEMU boot, tests, power-off %.1f s; preparation %.1f s)\n", e - s, e - b, b - s }'

case "$QEMU_RC" in
  1) ;;
  3) fail "the guest reported a failure (see above; full console: $LOG)" ;;
  0) tail -n 30 "$LOG" >&2; fail "the guest powered off without reporting (kernel panic or init failure? full console: $LOG)" ;;
  124|137) tail -n 30 "$LOG" >&2; fail "timed out after $TIMEOUT s (full console: $LOG)" ;;
  *) tail -n 30 "$LOG" >&2; fail "qemu-system-x86_64 exited with status $QEMU_RC (full console: $LOG)" ;;
esac
grep -qx 'NEEDLESTEER-VM-RESULT: PASS' "$LOG" || fail "QEMU reported pass but the console has no PASS line (full console: $LOG)"
echo "socketcan_vm: PASS"
