#!/usr/bin/env bash
# Fetches the Linux kernel the CAN tests boot under qemu (the host kernel here has no CAN support at
# all: no AF_CAN, no vcan). The kernel is Debian's linux-image-amd64 (6.1), which ships can.ko,
# can-raw.ko, can-dev.ko and vcan.ko. It is NOT installed on the host: the .deb is downloaded with
# apt-get download and unpacked with dpkg-deb -x into a cache directory.
# Idempotent: does nothing when the cache already holds a kernel and the four modules.
# Cache directory: $SCV_TEST_KERNEL_DIR, default /var/cache/scvbench/test-kernel (the qemu harness,
# tests/can/qemu/run-in-guest.sh, reads the same variable and default).
set -euo pipefail

DEST=${SCV_TEST_KERNEL_DIR:-/var/cache/scvbench/test-kernel}
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"

have_kernel() {
  local d=$1
  [ -f "$d/vmlinuz" ] || return 1
  for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
    ls "$d"/lib/modules/*/kernel/$m* >/dev/null 2>&1 || return 1
  done
}

if have_kernel "$DEST"; then
  echo "fetch-test-kernel: kernel present in $DEST ($(cat "$DEST/version"))"
  exit 0
fi

# The exact package behind the linux-image-amd64 metapackage, e.g. linux-image-6.1.0-58-amd64.
resolve() { apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}'; }
pkg=$(resolve)
if [ -z "$pkg" ]; then
  # A fresh machine may have no package lists yet.
  $SUDO apt-get update -qq
  pkg=$(resolve)
fi
if [ -z "$pkg" ]; then
  echo "fetch-test-kernel: cannot resolve linux-image-amd64 (run apt-get update?)" >&2
  exit 1
fi

$SUDO mkdir -p "$DEST"
$SUDO chown "$(id -u):$(id -g)" "$DEST"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$work" && apt-get download "$pkg" >/dev/null)
deb=$(ls "$work"/*.deb)
rm -rf "$DEST/lib" "$DEST/boot"
dpkg-deb -x "$deb" "$DEST"
ver=$(ls "$DEST/lib/modules" | head -n1)
cp "$DEST/boot/vmlinuz-$ver" "$DEST/vmlinuz"
echo "$ver" > "$DEST/version"
if ! have_kernel "$DEST"; then
  echo "fetch-test-kernel: $pkg unpacked to $DEST but the kernel or a CAN module is missing" >&2
  exit 1
fi
echo "fetch-test-kernel: $pkg unpacked to $DEST"
