#!/usr/bin/env bash
# Soak benchmark (docs/performance.md, "Soak"):
#   deploy/soak.sh [MINUTES] [SCENARIO]      (default 10 minutes, config/scenarios/step.yaml)
# runs `scvbench run SCENARIO --mode realtime` with lmi-fcv for MINUTES of real time, samples the
# resident memory (VmRSS) of the supervisor and of each service every SOAK_SAMPLE_S seconds
# (default 5), and prints the run's deadline misses (summary.json), each process's RSS at start and
# end with its growth rate (KB/s, a least-squares line through the samples after the first
# SOAK_WARMUP_S seconds, default 30), and the recording's file sizes and bytes per second.
# Extra arguments after SCENARIO go to `scvbench run` (e.g. --set bench.realtime_priority=50).
# Domain: SOAK_DOMAIN (default 146). The recording (~1 KiB per tick, capped by
# bench.max_recording_mb) is deleted at the end unless SOAK_KEEP=1; its summary.json and the RSS
# samples stay in SOAK_OUT (default build/soak).
set -euo pipefail
cd "$(dirname "$0")/.."
MINUTES=${1:-10}
SCENARIO=${2:-config/scenarios/step.yaml}
shift $(($# < 2 ? $# : 2))
SAMPLE_S=${SOAK_SAMPLE_S:-5}
WARMUP_S=${SOAK_WARMUP_S:-30}
DOMAIN=${SOAK_DOMAIN:-146}
OUT=${SOAK_OUT:-build/soak}
BIN=build/bin/scvbench
if ! [[ $MINUTES =~ ^[0-9]+$ ]] || [ "$MINUTES" -lt 1 ]; then
  echo "usage: deploy/soak.sh [MINUTES >= 1] [SCENARIO] [scvbench run options...]" >&2
  exit 2
fi
[ -x "$BIN" ] || { echo "soak: $BIN not found (build first: deploy/build.sh)" >&2; exit 1; }
command -v python3 >/dev/null || { echo "soak: python3 not found" >&2; exit 1; }

duration_s=$((MINUTES * 60))
# The recording is ~1 KiB per 8 ms tick (docs/architecture.md, bench.max_recording_mb): a cap
# twice the estimate stops a runaway recording instead of filling the disk.
cap_mb=$(((duration_s * 125 / 1024) * 2 + 16))
run_dir=$OUT/run
rm -rf "$OUT"
mkdir -p "$OUT"
samples=$OUT/rss.csv
echo "t_s,pid,name,vmrss_kb" >"$samples"

echo "soak: $MINUTES min real time of $SCENARIO with lmi-fcv (domain $DOMAIN, recording cap $cap_mb MB)"
echo "soak: machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) at start, $(date -u '+%F %T UTC')"
"$BIN" run "$SCENARIO" --mode realtime --domain "$DOMAIN" --out "$run_dir" --quiet \
  --set mpc.controller=lmi-fcv --set duration_s="$duration_s" --set bench.max_recording_mb="$cap_mb" "$@" \
  >"$OUT/run.log" 2>&1 &
sup=$!
start=$(date +%s.%N)
rss_of() { sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$1/status" 2>/dev/null; }
while kill -0 "$sup" 2>/dev/null; do
  now=$(date +%s.%N)
  t=$(python3 -c "print(f'{$now - $start:.1f}')")
  for pid in "$sup" $(pgrep -P "$sup" || true); do
    rss=$(rss_of "$pid")
    [ -n "$rss" ] || continue
    # the executable's name (comm is cut at 15 characters)
    name=supervisor
    [ "$pid" = "$sup" ] || name=$(basename "$(tr '\0' '\n' <"/proc/$pid/cmdline" 2>/dev/null | head -1)" 2>/dev/null)
    [ -n "$name" ] || continue
    echo "$t,$pid,$name,$rss" >>"$samples"
  done
  sleep "$SAMPLE_S"
done
rc=0
wait "$sup" || rc=$?
echo "soak: scvbench run exited $rc; load average $(cut -d' ' -f1-3 /proc/loadavg) at the end"
tail -3 "$OUT/run.log"
[ -f "$run_dir/summary.json" ] || { echo "soak: no summary.json (see $OUT/run.log)" >&2; exit 1; }
cp "$run_dir/summary.json" "$OUT/summary.json"

python3 - "$samples" "$run_dir" "$duration_s" "$WARMUP_S" <<'EOF'
import json, os, sys
samples, run_dir, duration_s, warmup = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
s = json.load(open(os.path.join(run_dir, "summary.json")))
print(f"deadline misses: {s.get('deadline_misses')} {s.get('deadline_misses_by_service', '')}")
print(f"verdict: {s.get('verdict')}  ticks done: {s.get('ticks_done')}  "
      f"control steps: {s.get('control_steps', s.get('controller', {}).get('control_steps', '?'))}")
rows = {}
for line in open(samples).read().splitlines()[1:]:
    t, pid, name, kb = line.split(",")
    rows.setdefault((name, pid), []).append((float(t), int(kb)))
print(f"{'process':<22}{'pid':>8}{'RSS start KB':>14}{'RSS end KB':>12}{'growth KB/s':>13}  (fit after {warmup:g} s)")
for (name, pid), pts in sorted(rows.items()):
    fit = [(t, kb) for t, kb in pts if t >= warmup]
    slope = float("nan")
    if len(fit) >= 3:
        n = len(fit)
        mt = sum(t for t, _ in fit) / n
        mk = sum(k for _, k in fit) / n
        den = sum((t - mt) ** 2 for t, _ in fit)
        slope = sum((t - mt) * (k - mk) for t, k in fit) / den if den > 0 else float("nan")
    print(f"{name:<22}{pid:>8}{pts[0][1]:>14}{pts[-1][1]:>12}{slope:>13.2f}")
total = 0
print("recording:")
for root, _, files in os.walk(run_dir):
    for f in sorted(files):
        p = os.path.join(root, f)
        size = os.path.getsize(p)
        total += size
        print(f"  {os.path.relpath(p, run_dir):<32}{size:>12} B {size / duration_s:>10.0f} B/s")
print(f"  {'total':<32}{total:>12} B {total / duration_s:>10.0f} B/s")
EOF
if [ "${SOAK_KEEP:-0}" != 1 ]; then rm -rf "$run_dir"; fi
exit "$rc"
