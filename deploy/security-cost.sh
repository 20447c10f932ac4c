#!/usr/bin/env bash
# What DDS Security costs the bench (docs/performance.md, "DDS Security"): N pairs of lockstep runs
# of SCENARIO (default config/scenarios/step.yaml, 5 s simulated), unsecured and secured in
# alternation: per run the lockstep speed (summary.json simulated_s_per_wall_s) and the hop
# latencies p50/p99 (hop_latency.csv), then the medians; then N pairs of real-time runs (2 s),
# unsecured and secured in alternation: their deadline misses (REALTIME_PRIORITY=P: at SCHED_FIFO P).
# Usage: deploy/security-cost.sh [N] [SCENARIO] [DOMAIN]   (keystore and runs in a temporary directory)
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-5}
scenario=${2:-config/scenarios/step.yaml}
domain=${3:-176}
bin=build/bin/scvbench
[ -x "$bin" ] || { echo "security-cost: $bin not built (deploy/build.sh)" >&2; exit 1; }
work=$(mktemp -d /tmp/scv-security-cost-XXXXXX)
trap 'rm -rf "$work"' EXIT
"$bin" security init "$work/keys" >/dev/null

# p-th percentile (nearest rank) of column c of a CSV, header skipped
pct() { tail -n +2 "$1" | cut -d, -f"$2" | sort -g | awk -v p="$3" '{v[NR]=$1} END {k=int((p/100)*NR+0.999999); if (k<1) k=1; print v[k]}'; }
speed() { grep -o '"simulated_s_per_wall_s": [0-9.e+-]*' "$1/summary.json" | awk '{printf "%.2f", $2}'; }
median() { sort -g | awk '{v[NR]=$1} END {print (NR%2 ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2)}'; }

echo "machine: $(nproc) CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%Y-%m-%dT%H:%MZ)"
echo "run security speed_sim_s_per_wall_s sensor_to_command_p50_us p99_us command_to_actuator_p50_us p99_us"
for i in $(seq 1 "$n"); do
  for sec in off on; do
    out="$work/$sec-$i"
    extra=()
    [ "$sec" = on ] && extra=(--set "bench.security.dir=$work/keys")
    "$bin" run "$scenario" --out "$out" --domain "$domain" --quiet --set duration_s=5 "${extra[@]}" >/dev/null 2>"$out.err" ||
      { cat "$out.err" >&2; exit 1; }
    h="$out/hop_latency.csv"
    line="$i $sec $(speed "$out") $(pct "$h" 2 50) $(pct "$h" 2 99) $(pct "$h" 3 50) $(pct "$h" 3 99)"
    echo "$line"
    echo "$line" >>"$work/rows"
  done
done
for sec in off on; do
  printf 'median security %s:' "$sec"
  for col in 3 4 5 6 7; do printf ' %s' "$(awk -v s="$sec" '$2==s' "$work/rows" | cut -d' ' -f"$col" | median)"; done
  echo
done
# real time (2 s), unsecured and secured in alternation; REALTIME_PRIORITY=P runs them at SCHED_FIFO P
rt_extra=()
[ -n "${REALTIME_PRIORITY-}" ] && rt_extra=(--set "bench.realtime_priority=$REALTIME_PRIORITY")
for i in $(seq 1 "$n"); do
  for sec in off on; do
    out="$work/rt-$sec-$i"
    extra=()
    [ "$sec" = on ] && extra=(--set "bench.security.dir=$work/keys")
    "$bin" run "$scenario" --mode realtime --out "$out" --domain "$domain" --quiet --set duration_s=2 \
      "${rt_extra[@]}" "${extra[@]}" >/dev/null 2>"$out.err" || true
    echo "realtime run $i security $sec: $(grep -o '"deadline_misses": [0-9]*' "$out/summary.json" | head -1)," \
      "$(grep -o '"verdict": "[a-z]*"' "$out/summary.json")"
  done
done
