#!/bin/sh
# Guest test: the closed lockstep loop over two real CAN controller drivers (qemu's emulated Kvaser
# PCIcanx, SJA1000, driver kvaser_pci/sja1000; run-in-guest.sh --can-controllers 2), both on one
# emulated CAN bus:
#   mpc -> gateway on can0 -> FIN_CMD -> can1 -> scv-fin-servo -> ACT_FB -> can0 -> gateway -> plant,
# against the same scenario through the gateway's own actuator model. can0 starts down and
# unconfigured (a freshly loaded driver): the gateway brings it up from the scenario's can.bitrate
# and can.restart_ms; can1 (the servo's node) is set up by hand as a rig would be.
# usage: hw_closed_loop.sh CONFIG_DIR
set -u
cfg=$1
ip=/usr/sbin/ip
fail() { echo "hw-closed-loop: FAIL: $*"; exit 1; }
field() { grep -o "\"$2\": *[^,}]*" "$1" | head -n1 | sed 's/.*: *//'; }
now() { cut -d' ' -f1 /proc/uptime; }

/usr/sbin/ip link set lo up

# can0 and can1 are SJA1000 controllers (kind can, driver kvaser_pci), down, without bit timing.
for c in can0 can1; do
  d=$($ip -details link show dev $c) || fail "no interface $c"
  echo "$d"
  echo "$d" | grep -q 'can state STOPPED' || fail "$c is not a stopped CAN controller"
  echo "$d" | grep -q 'bitrate' && fail "$c already has a bit rate"
  [ "$(basename "$(readlink /sys/class/net/$c/device/driver)")" = kvaser_pci ] || fail "$c is not driven by kvaser_pci"
done
$ip link show dev can0 | grep -q '[<,]UP[,>]' && fail "can0 is up before the run"

# A scenario naming the real controller: step.yaml plus the bit rate and automatic restart.
cp "$cfg/scenarios/step.yaml" hw.yaml
grep -q '^can:' hw.yaml && fail "step.yaml has a can: section; this test appends its own"
printf 'can:\n  iface: can0\n  bitrate: 500000\n  restart_ms: 100\n' >> hw.yaml

# Reference: the gateway's actuator model (ideal actuators in step.yaml), no CAN.
t0=$(now)
scvbench run hw.yaml --out model > model.out 2>&1 || { cat model.out; fail "model-path run failed"; }
t1=$(now)

# The servo's node: can1 at the same bit rate, up.
$ip link set dev can1 type can bitrate 500000 restart-ms 100 && $ip link set dev can1 up || fail "cannot set up can1"
scv-fin-servo --iface can1 --tau 0 --rate 0 --travel 0 --log servo.log --stats servo.json 2> servo.err &
servo=$!
sleep 1
t2=$(now)
scvbench run hw.yaml --out can --set can.enabled=true --set can.actuator_source=can > can.out 2>&1 &
run=$!
# Every ACT_FB can0 receives, with the kernel's stamps (candump -L), to compare with the stamps the
# gateway writes to its can.log. Started once the gateway has brought can0 up (a socket on a down
# controller ends with ENETDOWN when the set-up takes it down and up).
n=0
until $ip link show dev can0 | grep -q '[<,]UP[,>]'; do
  n=$((n + 1))
  [ $n -lt 1200 ] || fail "the gateway did not bring can0 up within 60 s"
  sleep 0.05
done
candump -L can0,210:7FF > candump0.log 2>candump0.err &
dump=$!
wait $run
rc=$?
t3=$(now)
sleep 0.3
kill -INT $dump; wait $dump
kill -TERM $servo; wait $servo
servo_rc=$?
tail -n 5 can.out
[ $rc -eq 0 ] || { cat can.out; fail "CAN run exit $rc"; }
[ $servo_rc -eq 0 ] || { cat servo.err; fail "fin servo exit $servo_rc"; }
cat servo.err
awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" \
  'BEGIN { printf "hw-closed-loop: guest time: model path %.1f s, over can0/can1 %.1f s\n", b - a, d - c }'

# The gateway set the controller up from the scenario: up, 500 kbit/s, restart-ms 100, error-active.
grep -rh 'actuator-gateway: can0: set up with' can/ || fail "the gateway did not report setting can0 up"
grep -rq "actuator-gateway: can0: set up with '$ip link set dev can0 up'" can/ || fail "the gateway's set-up report is not the expected one"
d=$($ip -details -statistics link show dev can0)
echo "$d"
echo "$d" | grep -q '[<,]UP[,>]' || fail "can0 is not up after the run"
echo "$d" | grep -q 'bitrate 500000 ' || fail "can0: bitrate is not 500000"
echo "$d" | grep -q 'restart-ms 100' || fail "can0: restart-ms is not 100"
echo "$d" | grep -q 'can state ERROR-ACTIVE' || fail "can0: state is not ERROR-ACTIVE"

steps=$(field can/summary.json control_steps)
settle_can=$(field can/summary.json settling_time_s)
settle_model=$(field model/summary.json settling_time_s)
echo "hw-closed-loop: control steps $steps, settling time over can0/can1 $settle_can s, model path $settle_model s"
[ "$settle_can" != "null" ] && [ -n "$settle_can" ] || fail "the loop over the controllers did not settle"
awk -v a="$settle_can" -v b="$settle_model" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 0.0081) }' ||
  fail "settling time over can0/can1 ($settle_can s) differs from the model path ($settle_model s) by more than one control period"

# Every control step crossed the bus both ways; nothing lost, rejected or timed out.
[ -s can/can.log ] || fail "no can/can.log"
n_cmd=$(grep -c ' can0 110#' can/can.log)
n_fb=$(grep -c ' can0 210#' can/can.log)
echo "hw-closed-loop: can.log has $n_cmd FIN_CMD and $n_fb ACT_FB frames"
[ "$n_cmd" -eq "$steps" ] || fail "$n_cmd FIN_CMD frames for $steps control steps"
[ "$n_fb" -eq "$steps" ] || fail "$n_fb ACT_FB frames for $steps control steps"
cat can/can_stats.json
for k in feedback_timeouts rx_counter_errors rx_rejected tx_dropped_enobufs tx_failed_down tx_failed_other \
         rx_dropped_overflow rx_error_frames bus_errors bus_off iface_down_events servo_rejected rx_hw_timestamps; do
  [ "$(field can/can_stats.json $k)" = "0" ] || fail "can_stats.json: $k is not 0"
done
[ "$(field can/can_stats.json rx_accepted)" = "$steps" ] || fail "can_stats.json: rx_accepted is not $steps"
grep -q '"bus_state": *"error-active"' can/can_stats.json || fail "can_stats.json: bus_state is not error-active"
grep -q '"can": *{' can/summary.json || fail "summary.json has no can object"
[ "$(field can/summary.json rx_dropped_overflow)" = "0" ] || fail "summary.json: can.rx_dropped_overflow is not 0"
[ "$(field can/summary.json tx_commands)" = "$steps" ] || fail "summary.json: can.tx_commands is not $steps"
grep -q '"bus_state": *"error-active"' can/summary.json || fail "summary.json: can.bus_state is not error-active"
cat servo.json
[ "$(field servo.json rejected)" = "0" ] || fail "servo.json: the servo rejected a command"
[ "$(field servo.json rx_dropped_overflow)" = "0" ] || fail "servo.json: the servo's socket dropped frames"
scvbench can decode can/can.log > decoded.txt 2>/dev/null || fail "scvbench can decode failed"
grep -c 'e2e=ok' decoded.txt | grep -qx "$((2 * steps + $(grep -c ' 710#' can/can.log)))" ||
  fail "not every frame in can.log decodes e2e=ok"

# Kernel receive stamps: the gateway's can.log records each ACT_FB with the stamp the kernel gave
# it, the same one candump reads on its own socket on can0: candump's frames (it started after the
# set-up, so it may miss the first ones: 116-125 of 125 seen; at least half asserted) are the last
# ones of the gateway's, in the same order, with stamps within 1 ms (printed: the largest difference).
cat candump0.err
grep ' can0 210#' can/can.log | sed 's/[()]//g' > fb_gw.txt
sed 's/[()]//g' candump0.log > fb_dump.txt
n_dump=$(wc -l < fb_dump.txt)
echo "hw-closed-loop: candump on can0 saw $n_dump ACT_FB frames, the gateway $n_fb"
[ $((2 * n_dump)) -ge "$n_fb" ] && [ "$n_dump" -le "$n_fb" ] || fail "candump on can0 saw $n_dump ACT_FB frames, the gateway $n_fb"
awk -v off=$((n_fb - n_dump)) 'NR == FNR { t[FNR] = $1; f[FNR] = $3; next }
     { k = FNR + off; if ($3 != f[k]) { printf "frame %d: gateway %s, candump %s\n", k, f[k], $3; bad = 1 }
       d = $1 - t[k]; if (d < 0) d = -d; if (d > m) m = d }
     END { printf "hw-closed-loop: ACT_FB receive stamps, gateway vs candump: max difference %.0f us\n", m * 1e6;
           exit !(!bad && m < 1e-3) }' fb_gw.txt fb_dump.txt || fail "the gateway's receive stamps are not the kernel's"

# Command-to-answer time per step (measured, printed): FIN_CMD send time to the kernel's receive
# stamp of the next ACT_FB in can.log (the servo's answer; bus, both drivers and the servo process).
awk '/ 110#/ { gsub(/[()]/, "", $1); t = $1; w = 1; next }
     / 210#/ && w { gsub(/[()]/, "", $1); printf "%.3f\n", ($1 - t) * 1e3; w = 0 }' can/can.log | sort -n |
  awk '{ d[++n] = $1; s += $1 }
       END { p = int(0.95 * n); if (p < 1) p = 1
             printf "hw-closed-loop: command-to-answer time over %d steps: min %.2f ms, median %.2f ms, p95 %.2f ms, max %.2f ms, mean %.2f ms\n",
                    n, d[1], d[int((n + 1) / 2)], d[p], d[n], s / n }'

# The applied deflections over the controllers follow the model path's (bus quantisation).
awk -F, 'NR == FNR { if (FNR > 1) f[FNR] = $5; next }
         FNR > 1 { d = $5 - f[FNR]; if (d < 0) d = -d; if (d > m) m = d }
         END { printf "hw-closed-loop: max |delta_f(can) - delta_f(model)| = %.2e rad\n", m; exit !(m < 2e-3) }' \
  model/actuator_state.csv can/actuator_state.csv || fail "applied deflections over the controllers differ from the model path"

# The frames really crossed the emulated bus: the controllers' own counters (driver statistics).
$ip -statistics link show dev can1
tx1=$(cat /sys/class/net/can1/statistics/tx_packets)
rx1=$(cat /sys/class/net/can1/statistics/rx_packets)
tx0=$(cat /sys/class/net/can0/statistics/tx_packets)
echo "hw-closed-loop: can0 tx $tx0, can1 rx $rx1 tx $tx1"
[ "$tx0" -eq "$rx1" ] || fail "can0 sent $tx0 frames, can1 received $rx1"
[ "$tx1" -eq "$steps" ] || fail "can1 sent $tx1 frames, expected $steps answers"
echo "hw-closed-loop: PASS"
