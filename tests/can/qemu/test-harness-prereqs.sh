#!/bin/sh
# Host test of run-in-guest.sh --can-controllers: a missing controller driver module or a qemu without
# the kvaser_pci device is exit 2 naming it, before anything boots (never a skip).
# usage: test-harness-prereqs.sh RUN_IN_GUEST WORKDIR
set -u
harness=$1; w=$2
rm -rf "$w"; mkdir -p "$w"
fail() { echo "harness-prereqs: FAIL: $*"; exit 1; }
# A kernel directory with the vcan modules only (empty files: nothing is booted).
k=$w/kernel; m=$k/lib/modules/test/kernel
mkdir -p $m/net/can $m/drivers/net/can/dev $m/net/sched $m/drivers/net/can/sja1000
echo test > $k/version; : > $k/vmlinuz
for f in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko net/sched/sch_tbf.ko; do : > $m/$f; done
echo 'x true' > $w/t.list

"$harness" --tests $w/t.list --kernel-dir $k --can-controllers 2 > $w/out1 2>&1
rc=$?; cat $w/out1
[ $rc -eq 2 ] || fail "missing sja1000.ko: exit $rc, expected 2"
grep -q 'kernel module .*drivers/net/can/sja1000/sja1000.ko missing' $w/out1 || fail "the missing module is not named"

# With the modules, a qemu that lists no kvaser_pci device.
: > $m/drivers/net/can/sja1000/sja1000.ko; : > $m/drivers/net/can/sja1000/kvaser_pci.ko
mkdir -p $w/bin
printf '#!/bin/sh\necho "QEMU emulator version 0 (fake)"\n' > $w/bin/qemu-system-x86_64; chmod +x $w/bin/qemu-system-x86_64
PATH=$w/bin:$PATH "$harness" --tests $w/t.list --kernel-dir $k --can-controllers 2 > $w/out2 2>&1
rc=$?; cat $w/out2
[ $rc -eq 2 ] || fail "qemu without kvaser_pci: exit $rc, expected 2"
grep -q 'qemu device kvaser_pci missing' $w/out2 || fail "the missing qemu device is not named"

"$harness" --tests $w/t.list --kernel-dir $k --can-controllers x > $w/out3 2>&1
rc=$?; cat $w/out3
[ $rc -eq 2 ] || fail "--can-controllers x: exit $rc, expected 2"
rm -rf "$w"
echo "harness-prereqs: PASS"
