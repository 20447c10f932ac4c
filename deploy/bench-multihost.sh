#!/usr/bin/env bash
# The bench across hosts against one host, measured in the same run (docs/performance.md, "Bench
# across hosts"): K alternating pairs of lockstep runs of hil-step (baseline), one on loopback and
# one placed on the four network namespaces of deploy/netns-hosts.sh (config/placement/netns-4.yaml:
# plant and sensor emulator, mpc, gateway each on a host of its own, the supervisor on a fourth),
# then real time once each. Prints per pair the hop latencies (hop_latency.csv: sensor sample ->
# command, command -> actuator state; p50 and p99) and the lockstep speed (simulated s per wall s),
# and their medians with the placed / loopback ratio.
#   deploy/bench-multihost.sh [K] [BUILD_DIR]     (root; the namespaces are made and removed)
set -euo pipefail
K=${1:-5}
BUILD=${2:-build}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(cd "$BUILD/bin" && pwd)
OUT=$(mktemp -d /tmp/scv-bench-multihost.XXXXXX)
trap '"$ROOT/deploy/netns-hosts.sh" down >/dev/null 2>&1 || true; rm -rf "$OUT"' EXIT
"$ROOT/deploy/netns-hosts.sh" up 4 >/dev/null
SCN=$ROOT/config/scenarios/hil-step.yaml
PLACE=$OUT/placement.yaml
sed "s#^supervisor: ctl#work_dir: $OUT/remote\nsupervisor: ctl#" "$ROOT/config/placement/netns-4.yaml" >"$PLACE"

run() {  # run NAME MODE PLACED
  local dir=$OUT/$1 args=(run "$SCN" --out "$OUT/$1" --quiet --domain 149 --set mpc.controller=baseline --mode "$2")
  if [ "$3" = placed ]; then
    "$ROOT/deploy/netns-hosts.sh" exec 4 "$BIN/scvbench" "${args[@]}" --placement "$PLACE" 2>"$dir.err"
  else
    "$BIN/scvbench" "${args[@]}" 2>"$dir.err"
  fi
}
stats() {  # stats RUN_DIR -> "s2c_p50 s2c_p99 c2a_p50 c2a_p99 speed"
  /usr/bin/python3 - "$1" <<'PY'
import csv, json, sys, statistics
d = sys.argv[1]
rows = list(csv.DictReader(open(d + "/hop_latency.csv")))
def q(col, p):
    v = sorted(float(r[col]) for r in rows if r[col])
    return v[min(len(v) - 1, int(p * len(v)))]
s = json.load(open(d + "/summary.json"))
print(q("sensor_to_command_us", .5), q("sensor_to_command_us", .99), q("command_to_actuator_us", .5),
      q("command_to_actuator_us", .99), s["simulated_s_per_wall_s"])
PY
}
printf "%-4s %-9s %10s %10s %10s %10s %8s\n" pair where "s->c p50" "s->c p99" "c->a p50" "c->a p99" speed
for i in $(seq "$K"); do
  for where in loopback placed; do
    run "$where-$i" lockstep "$where"
    printf "%-4s %-9s %10.0f %10.0f %10.0f %10.0f %8.2f\n" "$i" "$where" $(stats "$OUT/$where-$i")
    stats "$OUT/$where-$i" >>"$OUT/$where.txt"
  done
done
/usr/bin/python3 - "$OUT" <<'PY'
import statistics, sys
d = sys.argv[1]
cols = ["sensor->command p50 us", "sensor->command p99 us", "command->actuator p50 us", "command->actuator p99 us",
        "lockstep speed (sim s / wall s)"]
m = {w: [statistics.median(float(l.split()[c]) for l in open(f"{d}/{w}.txt")) for c in range(5)]
     for w in ("loopback", "placed")}
print("\nmedians over the pairs          loopback     placed   placed/loopback")
for c, name in enumerate(cols):
    print(f"{name:32s} {m['loopback'][c]:9.2f} {m['placed'][c]:10.2f} {m['placed'][c] / m['loopback'][c]:9.2f}")
PY
for where in loopback placed; do
  run "rt-$where" realtime "$where"
  /usr/bin/python3 - "$OUT/rt-$where" "$where" <<'PY'
import json, sys
s = json.load(open(sys.argv[1] + "/summary.json"))
print(f"real time, {sys.argv[2]:9s}: settling {s['settling_time_s']} s, deadline misses {s['deadline_misses']}, verdict {s['verdict']}")
PY
done
grep -h "services ready in" "$OUT"/placed-*.err | awk '{print $6}' | sort -n | awk '{a[NR]=$1} END {print "placed start-up (ssh + discovery), median s:", a[int((NR+1)/2)]}'
