#!/bin/sh
# Guest test: the closed lockstep loop over vcan with the fin-servo emulator,
#   mpc -> gateway -> CAN (FIN_CMD) -> scv-fin-servo -> CAN (ACT_FB) -> gateway -> actuator state -> plant,
# against the same scenario through the gateway's own actuator model.
# usage: closed_loop.sh CONFIG_DIR   (run by run-in-guest.sh in a fresh directory, vcan0 up)
set -u
cfg=$1
scenario=$cfg/scenarios/step.yaml
fail() { echo "closed-loop: FAIL: $*"; exit 1; }
field() { grep -o "\"$2\": *[^,}]*" "$1" | head -n1 | sed 's/.*: *//'; }

/usr/sbin/ip link set lo up

now() { cut -d' ' -f1 /proc/uptime; }

# Reference: the gateway's actuator model (ideal actuators in step.yaml), no CAN.
t0=$(now)
scvbench run "$scenario" --out model > model.out 2>&1 || { cat model.out; fail "model-path run failed"; }
t1=$(now)

# Over CAN, with an ideal servo (no lag, rate or travel limit: the actuator step.yaml describes), so
# the only difference to the model path is the bus: 1e-4 rad quantisation of command and feedback.
# While it runs, three ACT_FB frames that pass no end-to-end check whatever their counter are
# injected with cansend (computed independently: CRC-8 SAE J1850 over data ID 0x1120 and bytes 0..6):
# FinPositionMeas raw 0x7FFF (3.28 rad) with a valid CRC, a reserved bit (52) set with a valid CRC,
# and a frame sealed with FIN_CMD's data ID 0x1110. The gateway rejects and counts them; the run is
# the same as without them.
scv-fin-servo --iface vcan0 --tau 0 --rate 0 --travel 0 --log servo.log --stats servo.json 2> servo.err &
servo=$!
sleep 1
t2=$(now)
scvbench run "$scenario" --out can --set can.enabled=true --set can.actuator_source=can > can.out 2>&1 &
run=$!
n=0
while [ $n -lt 600 ]; do  # until the gateway has sent 20 commands (at most 60 s)
  c=$(grep -c ' 110#' can/can.log 2>/dev/null)
  [ "${c:-0}" -ge 20 ] && break
  sleep 0.1
  n=$((n + 1))
done
for f in 210#FF7F0000000005B3 210#F4010000000015A4 210#F40100000000054B; do cansend vcan0 $f; sleep 0.3; done
wait $run
rc=$?
t3=$(now)
kill -TERM $servo; wait $servo
servo_rc=$?
cat can.out | tail -n 5
[ $rc -eq 0 ] || { cat can.out; fail "CAN run exit $rc"; }
[ $servo_rc -eq 0 ] || fail "fin servo exit $servo_rc"
cat servo.err
# guest time of the two runs (compared with the same loop over real controllers in docs/can.md)
awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" \
  'BEGIN { printf "closed-loop: guest time: model path %.1f s, over vcan %.1f s\n", b - a, d - c }'

steps=$(field can/summary.json control_steps)
settle_can=$(field can/summary.json settling_time_s)
settle_model=$(field model/summary.json settling_time_s)
echo "closed-loop: control steps $steps, settling time over CAN $settle_can s, model path $settle_model s"
[ "$settle_can" != "null" ] && [ -n "$settle_can" ] || fail "the loop over CAN did not settle"
awk -v a="$settle_can" -v b="$settle_model" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 0.0081) }' ||
  fail "settling time over CAN ($settle_can s) differs from the model path ($settle_model s) by more than one control period"

# Every control step crossed the bus both ways, in the gateway's frame log.
[ -s can/can.log ] || fail "no can/can.log"
n_cmd=$(grep -c ' 110#' can/can.log)
n_fb=$(grep -c ' 210#' can/can.log)
echo "closed-loop: can.log has $n_cmd FIN_CMD and $n_fb ACT_FB frames"
[ "$n_cmd" -eq "$steps" ] || fail "$n_cmd FIN_CMD frames for $steps control steps"
[ "$n_fb" -eq $((steps + 3)) ] || fail "$n_fb ACT_FB frames for $steps control steps and 3 injected ones"
[ -s can/can_stats.json ] || fail "no can/can_stats.json"
cat can/can_stats.json
for k in feedback_timeouts rx_counter_errors tx_dropped_enobufs tx_failed_down rx_rejected_repeated rx_rejected_stale \
         rx_rejected_skipped rx_rejected_dlc rx_dropped_overflow rx_error_frames; do
  [ "$(field can/can_stats.json $k)" = "0" ] || fail "can_stats.json: $k is not 0"
done
for k in rx_rejected_range rx_rejected_reserved rx_rejected_crc; do
  [ "$(field can/can_stats.json $k)" = "1" ] || fail "can_stats.json: $k is not 1 (one injected)"
done
[ "$(field can/can_stats.json rx_rejected)" = "3" ] || fail "can_stats.json: rx_rejected is not 3"
[ "$(field can/can_stats.json rx_accepted)" = "$steps" ] || fail "can_stats.json: rx_accepted is not $steps"
# summary.json carries the same counters in its "can" object.
grep -q '"can": *{' can/summary.json || fail "summary.json has no can object"
[ "$(field can/summary.json rx_rejected)" = "3" ] || fail "summary.json: can.rx_rejected is not 3"
[ "$(field can/summary.json rx_dropped_overflow)" = "0" ] || fail "summary.json: can.rx_dropped_overflow is not 0"
[ "$(field can/summary.json tx_commands)" = "$steps" ] || fail "summary.json: can.tx_commands is not $steps"
grep -q '"bus_state": *"error-active"' can/summary.json || fail "summary.json: can.bus_state is not error-active"
grep -rq 'actuator-gateway: CAN ACT_FB rejected (range)' can/ || fail "no log line for the rejected feedback"
cat servo.json
[ "$(field servo.json rejected)" = "0" ] || fail "servo.json: the servo rejected a command"
[ "$(field can/can_stats.json servo_rejected)" = "0" ] || fail "can_stats.json: servo_rejected is not 0"
scvbench can decode can/can.log > decoded.txt 2>/dev/null || fail "scvbench can decode failed"
[ "$(grep -c 'crc=BAD' decoded.txt)" = "1" ] || fail "frames with a bad CRC other than the injected one"

# Command-to-answer time per step (measured, printed): FIN_CMD send time to the kernel's receive
# stamp of the next ACT_FB in can.log (the servo's answer; bus, both drivers and the servo process).
awk '/ 110#/ { gsub(/[()]/, "", $1); t = $1; w = 1; next }
     / 210#/ && w { gsub(/[()]/, "", $1); printf "%.3f\n", ($1 - t) * 1e3; w = 0 }' can/can.log | sort -n |
  awk '{ d[++n] = $1; s += $1 }
       END { p = int(0.95 * n); if (p < 1) p = 1
             printf "closed-loop: command-to-answer time over %d steps: min %.2f ms, median %.2f ms, p95 %.2f ms, max %.2f ms, mean %.2f ms\n",
                    n, d[1], d[int((n + 1) / 2)], d[p], d[n], s / n }'

# The applied deflections over CAN follow the model path's within the bus quantisation as it
# propagates through the loop (assert 2e-3 rad; printed).
awk -F, 'NR == FNR { if (FNR > 1) f[FNR] = $5; next }
         FNR > 1 { d = $5 - f[FNR]; if (d < 0) d = -d; if (d > m) m = d }
         END { printf "closed-loop: max |delta_f(can) - delta_f(model)| = %.2e rad\n", m; exit !(m < 2e-3) }' \
  model/actuator_state.csv can/actuator_state.csv || fail "applied deflections over CAN differ from the model path"

# actuator.can_tx_failure over CAN: for 12 control steps (0.104 .. 0.192 s) the gateway's frames are
# kept off the bus; the servo keeps its last command, so the applied deflection (the servo's answer)
# is frozen while the commands move, and the gateway neither waits for nor counts an answer to a
# frame it did not send. Detected at the fault's first tick. The gateway's counter jumped by 13, so
# the servo's counter rule rejects the next two commands (stale) and resynchronises on the third
# (0.216 s): two more steps held, two feedback timeouts (the rejected commands' answers echo the
# last applied one).
cp "$scenario" tx.yaml
printf 'faults:\n  - {id: can-tx, kind: actuator.can_tx_failure, target: can, start_s: 0.104, duration_s: 0.096}\n' >> tx.yaml
scv-fin-servo --iface vcan0 --tau 0 --rate 0 --travel 0 --log servo_tx.log --stats servo_tx.json 2> servo_tx.err &
servo=$!
sleep 1
scvbench run tx.yaml --out tx --set can.enabled=true --set can.actuator_source=can > tx.out 2>&1
rc=$?
kill -TERM $servo; wait $servo
[ $rc -eq 0 ] || { cat tx.out; fail "CAN run with can_tx_failure exit $rc"; }
cat tx/can_stats.json
steps=$(field tx/summary.json control_steps)
# kept off the bus: the 12 FIN_CMD frames and the heartbeat due at 0.1 s (sent with the 0.104 s frame)
[ "$(field tx/can_stats.json tx_commands)" = "$((steps - 12))" ] || fail "can_stats.json: tx_commands is not $((steps - 12))"
[ "$(field tx/can_stats.json tx_failed_injected)" = "13" ] || fail "can_stats.json: tx_failed_injected is not 13"
[ "$(field tx/can_stats.json feedback_timeouts)" = "2" ] || fail "can_stats.json: feedback_timeouts is not 2"
cat servo_tx.json
[ "$(field servo_tx.json rejected_stale)" = "2" ] || fail "servo_tx.json: rejected_stale is not 2"
[ "$(field servo_tx.json rejected)" = "2" ] || fail "servo_tx.json: rejected is not 2"
[ "$(field servo_tx.json resyncs)" = "1" ] || fail "servo_tx.json: resyncs is not 1"
# the gateway counts the servo's two rejections from its answers (CmdRejected, CmdRejectReason)
[ "$(field tx/can_stats.json servo_rejected_stale)" = "2" ] || fail "can_stats.json: servo_rejected_stale is not 2"
[ "$(field tx/can_stats.json servo_rejected)" = "2" ] || fail "can_stats.json: servo_rejected is not 2"
for k in rx_crc_errors rx_counter_errors rx_rejected tx_dropped_enobufs tx_failed_down; do
  [ "$(field tx/can_stats.json $k)" = "0" ] || fail "can_stats.json (can_tx_failure run): $k is not 0"
done
n_cmd=$(grep -c ' 110#' tx/can.log)
n_fb=$(grep -c ' 210#' tx/can.log)
echo "closed-loop: can_tx_failure run: $steps control steps, $n_cmd FIN_CMD and $n_fb ACT_FB frames on the bus"
[ "$n_cmd" -eq $((steps - 12)) ] || fail "$n_cmd FIN_CMD frames on the bus, expected $((steps - 12))"
[ "$n_fb" -eq $((steps - 12)) ] || fail "$n_fb ACT_FB frames on the bus, expected $((steps - 12))"
detected=$(grep -o '"detected_at_s": *[^,}]*' tx/summary.json | head -n1 | sed 's/.*: *//')
echo "closed-loop: can_tx_failure detected at $detected s"
awk -v d="$detected" 'BEGIN { x = d - 0.104; if (x < 0) x = -x; exit !(d != "null" && x < 1e-9) }' ||
  fail "can_tx_failure detected at '$detected', expected 0.104 s"
# applied deflection: frozen over the 12 failed steps and the 2 rejected ones at its value of
# t = 0.096 s, while the commands move; afterwards it follows the commands again (to the bus
# quantisation, 1e-4 rad)
awk -F, 'function col(name,   i) { for (i = 1; i <= NF; ++i) if ($i == name) return i; return 0 }
         FNR == 1 { tc = col("t_s"); fc = col("delta_f_rad"); if (NR == FNR) next; else next }
         NR == FNR { cmd[FNR] = $fc; next }
         { t = $tc + 0 }
         t > 0.095 && t < 0.097 { before = $fc }
         t > 0.1 && t < 0.216 - 1e-9 { ++n; if ($fc != before) bad = 1; if (cmd[FNR] != before) ++moved }
         t > 0.216 - 1e-9 { d = $fc - cmd[FNR]; if (d < 0) d = -d; if (d > m) m = d }
         END { printf "closed-loop: held %d steps (%d commands moved meanwhile), then max |applied - command| = %.2e rad\n", n, moved, m;
               exit !(n == 14 && !bad && moved > 10 && m <= 1e-4) }' \
  tx/control_command.csv tx/actuator_state.csv || fail "the applied deflection was not held over the failed and rejected frames, or did not follow the commands afterwards"
echo "closed-loop: PASS"
