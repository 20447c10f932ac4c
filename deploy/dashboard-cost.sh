#!/usr/bin/env bash
# The dashboard's cost on a real-time bench: N alternating pairs of `scvbench up` runs of
# config/scenarios/hil-step.yaml (baseline controller), one alone and one with `scvbench dashboard`
# attached and one event-stream client (curl) reading it. Prints per run the deadline misses
# (summary.json) and the dashboard process's CPU (utime + stime from /proc over the run's wall
# time). Usage: deploy/dashboard-cost.sh [PAIRS=2] [DOMAIN=198] [SECONDS=15]
set -euo pipefail
cd "$(dirname "$0")/.."
pairs=${1:-2}
domain=${2:-198}
seconds=${3:-15}
out=build/dashboard-cost
rm -rf "$out"
mkdir -p "$out"
export SCVBENCH_UP_STATE="$PWD/$out/state.json"  # this script's benches only
tck=$(getconf CLK_TCK)
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat"; }
now() { date +%s.%N; }

echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-10s %4s %16s %14s\n' run pair deadline_misses dashboard_cpu
for i in $(seq "$pairs"); do
  for mode in alone dashboard; do
    run="$out/$mode-$i"
    build/bin/scvbench up config/scenarios/hil-step.yaml --domain "$domain" --out "$run" --max-s "$seconds" \
      --set mpc.controller=baseline 2>"$run.err" >/dev/null &
    up=$!
    cpu="-"
    if [ "$mode" = dashboard ]; then
      until [ -s "$SCVBENCH_UP_STATE" ]; do sleep 0.05; done
      build/bin/scvbench dashboard --listen 127.0.0.1:0 >"$run.url" 2>"$run.dashboard.err" &
      dash=$!
      until grep -q http "$run.url"; do sleep 0.05; done
      url=$(grep -o 'http://[^ ]*' "$run.url")
      curl -sN "${url}events" >/dev/null &
      client=$!
      t0=$(now)
      c0=$(cpu_ticks "$dash")
    fi
    wait "$up" || true
    if [ "$mode" = dashboard ]; then
      c1=$(cpu_ticks "$dash")
      t1=$(now)
      kill "$client" "$dash"
      wait "$dash" || true
      cpu=$(awk -v a="$c0" -v b="$c1" -v t0="$t0" -v t1="$t1" -v hz="$tck" \
        'BEGIN { printf "%.1f %%", 100 * (b - a) / hz / (t1 - t0) }')
    fi
    misses=$(grep -m1 '"deadline_misses":' "$run/summary.json" | tr -dc '0-9')
    printf '%-10s %4s %16s %14s\n' "$mode" "$i" "$misses" "$cpu"
  done
done
echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
