#!/usr/bin/env bash
# Runs test commands inside a real Linux kernel under qemu (TCG), where CAN exists: the host kernel
# has none (no AF_CAN, no vcan). Builds an initramfs from busybox-static, the CAN kernel modules,
# iproute2 (ip, tc), can-utils, the given binaries and every shared library they need (ldd), and
# the given files; boots it; /init runs the test list and reports each test on the serial console
# between markers; this script streams the console, then prints "N passed, M failed".
# Exit 0 only if every test ran and passed; 1 if a test failed, the guest timed out, panicked or
# never finished; 2 for bad usage or a missing prerequisite (named, never skipped).
#
# usage: run-in-guest.sh --tests LIST [--bin FILE]... [--copy SRC=GUESTPATH]... [--timeout S]
#                        [--memory MB] [--kernel-dir DIR] [--work DIR] [--only NAME]... [--keep]
#                        [--test-timeout S] [--can-controllers N]
#   LIST: one test per line, "NAME COMMAND..." (COMMAND runs under busybox sh in the guest with
#   PATH=/scv/bin:...; busybox sh prefers its own applets, so call iproute2 as /usr/sbin/ip and
#   /usr/sbin/tc; a fresh vcan0 is up before each test; "#" lines are comments). Per-test
#   wall limit inside the guest: --test-timeout (default $SCV_GUEST_TEST_TIMEOUT, else 120 s).
#   --can-controllers N (default 0): N emulated CAN controllers on one qemu CAN bus
#   (-object can-bus,id=canbus0 and N x -device kvaser_pci,canbus=canbus0: a one-channel Kvaser
#   PCIcanx, SJA1000) and their drivers (can-dev, sja1000, kvaser_pci) in the guest, so that the
#   real controller interfaces can0 .. can<N-1> exist. Before each test the driver is reloaded, so
#   every test starts with them down and unconfigured (no bit rate, restart-ms 0), as a freshly
#   plugged adapter; the guest checks that exactly N controller interfaces can0.. appeared.
set -euo pipefail

die() { echo "run-in-guest: $*" >&2; exit 2; }

tests=""; timeout_s=300; memory=768; work=""; keep=0; test_timeout=${SCV_GUEST_TEST_TIMEOUT:-120}
kernel_dir=${SCV_TEST_KERNEL_DIR:-/var/cache/scvbench/test-kernel}
can_controllers=0
bins=(); copies=(); only=()
while [ $# -gt 0 ]; do
  case "$1" in
    --tests) tests=$2; shift 2 ;;
    --bin) bins+=("$2"); shift 2 ;;
    --copy) copies+=("$2"); shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --memory) memory=$2; shift 2 ;;
    --kernel-dir) kernel_dir=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --only) only+=("$2"); shift 2 ;;
    --keep) keep=1; shift ;;
    --test-timeout) test_timeout=$2; shift 2 ;;
    --can-controllers) can_controllers=$2; shift 2 ;;
    *) die "unknown argument '$1'" ;;
  esac
done
[ -n "$tests" ] || die "missing --tests LIST"
[ -f "$tests" ] || die "test list $tests not found"
case "$can_controllers" in ''|*[!0-9]*) die "--can-controllers '$can_controllers' must be a number 0..4" ;; esac
[ "$can_controllers" -le 4 ] || die "--can-controllers '$can_controllers' must be a number 0..4"

# Prerequisites: fail loudly with the reason (a CAN test that cannot run is a failed test).
[ -f "$kernel_dir/vmlinuz" ] || die "no test kernel in $kernel_dir (run deploy/fetch-test-kernel.sh, or set SCV_TEST_KERNEL_DIR)"
kver=$(cat "$kernel_dir/version" 2>/dev/null || ls "$kernel_dir/lib/modules" | head -n1)
moddir="$kernel_dir/lib/modules/$kver/kernel"
modules=(net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko net/sched/sch_tbf.ko)
# The emulated controllers' drivers: kvaser_pci depends on sja1000, sja1000 on can-dev (modinfo -F depends).
hw_modules=()
[ "$can_controllers" -eq 0 ] || hw_modules=(drivers/net/can/sja1000/sja1000.ko drivers/net/can/sja1000/kvaser_pci.ko)
for m in "${modules[@]}" "${hw_modules[@]}"; do [ -f "$moddir/$m" ] || die "kernel module $moddir/$m missing (re-run deploy/fetch-test-kernel.sh)"; done
command -v qemu-system-x86_64 >/dev/null || die "qemu-system-x86_64 not installed (deploy/install-deps.sh: qemu-system-x86)"
qemu_can=()
if [ "$can_controllers" -gt 0 ]; then
  # (captured first: with pipefail, grep -q closing the pipe early could fail the pipeline)
  qemu_devices=$(qemu-system-x86_64 -device help 2>/dev/null || true)
  qemu_objects=$(qemu-system-x86_64 -object help 2>/dev/null || true)
  grep -q '"kvaser_pci"' <<<"$qemu_devices" ||
    die "qemu device kvaser_pci missing: this qemu-system-x86_64 ($(qemu-system-x86_64 --version | head -n1)) emulates no Kvaser PCIcanx (needed for --can-controllers)"
  grep -qx ' *can-bus' <<<"$qemu_objects" ||
    die "qemu object can-bus missing: this qemu-system-x86_64 has no CAN bus emulation (needed for --can-controllers)"
  qemu_can=(-object can-bus,id=canbus0)
  for _ in $(seq "$can_controllers"); do qemu_can+=(-device kvaser_pci,canbus=canbus0); done
fi
[ -x /bin/busybox ] || [ -x /usr/bin/busybox ] || die "busybox not installed (deploy/install-deps.sh: busybox-static)"
busybox=$(command -v busybox)
command -v cpio >/dev/null || die "cpio not installed"
host_tools=(/usr/bin/candump /usr/bin/cansend /usr/bin/canplayer /usr/bin/cangen /usr/sbin/ip /usr/sbin/tc)
for t in "${host_tools[@]}"; do [ -x "$t" ] || die "$t missing (deploy/install-deps.sh: can-utils, iproute2)"; done
for b in "${bins[@]}"; do [ -x "$b" ] || die "binary $b not built"; done

if [ -z "$work" ]; then work=$(mktemp -d /tmp/scv-guest.XXXXXX); fi
[ $keep -eq 1 ] || trap 'rm -rf "$work"' EXIT
root="$work/root"
rm -rf "$root"; mkdir -p "$root"/{bin,sbin,usr/bin,usr/sbin,proc,sys,dev,tmp,etc,scv/bin,modules}

cp "$busybox" "$root/bin/busybox"
for m in "${modules[@]}" "${hw_modules[@]}"; do cp "$moddir/$m" "$root/modules/"; done

# A binary and the shared libraries it needs, at their host paths (so the loader finds them).
add_libs() {
  ldd "$1" 2>/dev/null | awk '/=> \// {print $3} /^[ \t]*\/[^ ]+ \(/ {print $1}' | while read -r lib; do
    [ -f "$root$lib" ] && continue
    mkdir -p "$root$(dirname "$lib")"
    cp -L "$lib" "$root$lib"
  done
}
for t in "${host_tools[@]}"; do cp "$t" "$root$t"; add_libs "$t"; done
for b in "${bins[@]}"; do cp "$b" "$root/scv/bin/"; add_libs "$b"; done
for c in "${copies[@]}"; do
  src=${c%%=*}; dst=${c#*=}
  [ -e "$src" ] || die "--copy source $src missing"
  mkdir -p "$root$(dirname "$dst")"
  cp -a "$src" "$root$dst"
done

# The test list, filtered by --only.
: > "$root/scv/tests.list"
n_tests=0
while read -r name cmd; do
  case "$name" in ''|'#'*) continue ;; esac
  if [ ${#only[@]} -gt 0 ]; then
    keep_it=0; for o in "${only[@]}"; do [ "$o" = "$name" ] && keep_it=1; done
    [ $keep_it -eq 1 ] || continue
  fi
  printf '%s %s\n' "$name" "$cmd" >> "$root/scv/tests.list"
  n_tests=$((n_tests + 1))
done < "$tests"
[ $n_tests -gt 0 ] || die "no test selected from $tests"

cat > "$root/init" <<INIT
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/scv/bin:/usr/sbin:/usr/bin:/sbin:/bin HOME=/tmp
mount -t proc proc /proc; mount -t sysfs sysfs /sys; mount -t devtmpfs devtmpfs /dev 2>/dev/null
# No tmpfs over /tmp: the initramfs root is already in RAM, and files copied in under /tmp (a build
# tree cloned below /tmp, as CI may do) must stay visible.
mkdir -p /dev/shm /dev/pts /tmp; chmod 1777 /tmp; mount -t tmpfs tmpfs /dev/shm
echo "@@SCV-GUEST-BOOTED \$(uname -r)"
for m in can can-raw can-dev vcan sch_tbf; do
  insmod /modules/\$m.ko || echo "@@SCV-GUEST-SETUP-FAILED insmod \$m"
done
/usr/sbin/ip link set lo up
# The emulated controllers (--can-controllers): reloading kvaser_pci gives fresh, unconfigured
# interfaces; exactly $can_controllers of kind "can" named can0.. must appear.
hw_reset() {
  [ $can_controllers -gt 0 ] || return 0
  rmmod kvaser_pci 2>/dev/null
  insmod /modules/kvaser_pci.ko || { echo "@@SCV-GUEST-SETUP-FAILED insmod kvaser_pci"; return 1; }
  n=0; i=0
  while [ \$i -lt $can_controllers ]; do
    /usr/sbin/ip -details link show dev can\$i 2>/dev/null | grep -q 'can state' && n=\$((n + 1))
    i=\$((i + 1))
  done
  [ \$n -eq $can_controllers ] && [ ! -e /sys/class/net/can$can_controllers ] ||
    { echo "@@SCV-GUEST-SETUP-FAILED kvaser_pci: expected $can_controllers CAN controller interfaces can0.., found: \$(ls /sys/class/net | tr '\\n' ' ')"; return 1; }
}
if [ $can_controllers -gt 0 ]; then
  for m in sja1000; do insmod /modules/\$m.ko || echo "@@SCV-GUEST-SETUP-FAILED insmod \$m"; done
  hw_reset && echo "@@SCV-GUEST-CAN-CONTROLLERS \$(for d in /sys/class/net/can*; do echo \$(basename \$d)=\$(basename \$(readlink \$d/device/driver)); done)"
fi
while read -r name cmd; do
  hw_reset
  /usr/sbin/ip link del vcan0 2>/dev/null
  /usr/sbin/ip link add dev vcan0 type vcan && /usr/sbin/ip link set up vcan0 || echo "@@SCV-GUEST-SETUP-FAILED vcan0"
  mkdir -p /tmp/\$name; cd /tmp/\$name
  echo "@@SCV-GUEST-BEGIN \$name"
  timeout $test_timeout sh -c "\$cmd" </dev/null 2>&1
  rc=\$?
  echo
  echo "@@SCV-GUEST-END \$name rc=\$rc"
  cd /
done < /scv/tests.list
echo "@@SCV-GUEST-DONE"
sync
poweroff -f
INIT
chmod +x "$root/init"

(cd "$root" && find . -print0 | cpio --null -o -H newc --quiet) > "$work/initrd.cpio"

console="$work/console.log"
echo "run-in-guest: booting $kver under qemu (TCG, ${memory} MB, timeout ${timeout_s} s), $n_tests test(s)${qemu_can:+, $can_controllers kvaser_pci CAN controller(s) on canbus0}"
set +e
timeout --kill-after=5 "$timeout_s" qemu-system-x86_64 -accel tcg -m "$memory" -nographic -no-reboot \
  -kernel "$kernel_dir/vmlinuz" -initrd "$work/initrd.cpio" \
  "${qemu_can[@]}" -append "console=ttyS0 quiet panic=-1" </dev/null 2>&1 | tr -d '\r' | tee "$console" | sed -u 's/^/guest| /'
qemu_rc=${PIPESTATUS[0]}
set -e

passed=0; failed=0; failed_names=()
while read -r _ name rcfield; do
  if [ "$rcfield" = "rc=0" ]; then passed=$((passed + 1)); else failed=$((failed + 1)); failed_names+=("$name($rcfield)"); fi
done < <(grep -o '@@SCV-GUEST-END [^ ]* rc=[0-9]*' "$console" || true)
missing=$((n_tests - passed - failed))
status=0
if [ "$qemu_rc" -eq 124 ] || [ "$qemu_rc" -eq 137 ]; then
  echo "run-in-guest: FAIL: guest timed out after ${timeout_s} s"; status=1
elif ! grep -q '@@SCV-GUEST-DONE' "$console"; then
  echo "run-in-guest: FAIL: guest ended without finishing the test list (kernel panic or crash of /init; qemu rc=$qemu_rc)"; status=1
fi
if grep -q '@@SCV-GUEST-SETUP-FAILED' "$console"; then
  echo "run-in-guest: FAIL: guest setup: $(grep -o '@@SCV-GUEST-SETUP-FAILED.*' "$console" | head -n3 | tr '\n' ' ')"; status=1
fi
if grep -q 'Kernel panic' "$console"; then echo "run-in-guest: FAIL: kernel panic"; status=1; fi
[ $failed -eq 0 ] || status=1
[ $missing -eq 0 ] || status=1
echo "run-in-guest: $passed passed, $failed failed, $missing not run${failed_names:+ (failed: ${failed_names[*]})}"
exit $status
