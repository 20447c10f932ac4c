#!/usr/bin/env bash
# Campaign throughput on this machine (docs/performance.md, "Campaigns"): runs per minute of the
# 1 s depth step (config/scenarios/step.yaml) with lmi-fcv
#   single      N plain `scvbench closed-loop` runs one after the other (no executor)
#   local -j1   `scvbench campaign` of N runs, --jobs 1
#   local -j2   the same, --jobs 2; ratio = its rate / (2 x single) (target >= 0.8)
#   slurm       the same campaign on the single-node Slurm of deploy/slurm-single-node.sh
#               (started and stopped here unless SLURM_CONF is already set): 2 array tasks of N/2
#               runs, and N tasks of 1 run; per-task overhead = the extra wall time of the N-task
#               array per extra task, two tasks running at a time
# usage: deploy/campaign-throughput.sh [N] [--no-slurm]   (N default 200; build/bin/scvbench)
# Wrap it in `flock /tmp/scv-heavy.lock` on a shared machine.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN=${SCVBENCH:-$ROOT/build/bin/scvbench}
N=${1:-200}
SLURM=1
[ "${2:-}" = "--no-slurm" ] && SLURM=0
T=$(mktemp -d /tmp/camp-throughput.XXXXXX)
STARTED=0
cleanup() {
  [ $STARTED -eq 1 ] && "$ROOT/deploy/slurm-single-node.sh" down >/dev/null 2>&1
  rm -rf "$T"
}
trap cleanup EXIT

cat >"$T/c.yaml" <<EOF
base: $ROOT/config/scenarios/step.yaml
seed: 1
samples: $N
keep: summary
grid:
  mpc.controller: [lmi-fcv]
random:
  initial_state.z: {uniform: [-0.01, 0.01]}
EOF

now() { date +%s.%N; }
rate() { python3 -c "print(f'{$1 * 60 / $2:.0f}')"; }

t0=$(now)
for i in $(seq "$N"); do
  "$BIN" closed-loop "$ROOT/config/scenarios/step.yaml" --set mpc.controller=lmi-fcv --set initial_state.z=0.001 \
    --out "$T/single" >/dev/null
done
t1=$(now)
single=$(python3 -c "print($t1 - $t0)")
"$BIN" campaign "$T/c.yaml" --out "$T/j1" --jobs 1 >/dev/null
t2=$(now)
"$BIN" campaign "$T/c.yaml" --out "$T/j2" --jobs 2 >/dev/null
t3=$(now)
j1=$(python3 -c "print($t2 - $t1)")
j2=$(python3 -c "print($t3 - $t2)")
cmp -s "$T/j1/results.csv" "$T/j2/results.csv" || echo "WARNING: --jobs 1 and 2 results differ" >&2
echo "machine: $(nproc) CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg) before; $N runs each"
echo "single (closed-loop, one after the other): $(rate "$N" "$single") runs/min"
echo "local --jobs 1:                            $(rate "$N" "$j1") runs/min"
echo "local --jobs 2:                            $(rate "$N" "$j2") runs/min, ratio to 2x single $(python3 -c "print(f'{$single / $j2 / 2:.2f}')")"

[ $SLURM -eq 1 ] || exit 0
if [ -z "${SLURM_CONF:-}" ]; then
  "$ROOT/deploy/slurm-single-node.sh" up >/dev/null
  STARTED=1
  export SLURM_CONF=${SCV_SLURM_DIR:-/tmp/scv-slurm}/slurm.conf
fi
# warm-up: the first submission after the daemons start waits for a scheduling pass
sbatch --wait -Q --output=/dev/null --wrap true >/dev/null
t4=$(now)
"$BIN" campaign "$T/c.yaml" --out "$T/s2" --executor slurm --runs-per-task $(((N + 1) / 2)) >/dev/null 2>&1
t5=$(now)
"$BIN" campaign "$T/c.yaml" --out "$T/sN" --executor slurm --runs-per-task 1 >/dev/null 2>&1
t6=$(now)
s2=$(python3 -c "print($t5 - $t4)")
sN=$(python3 -c "print($t6 - $t5)")
cmp -s "$T/j1/results.csv" "$T/s2/results.csv" || echo "WARNING: slurm and local results differ" >&2
echo "slurm, 2 tasks of $(((N + 1) / 2)) runs:                $(rate "$N" "$s2") runs/min, ratio to 2x single $(python3 -c "print(f'{$single / $s2 / 2:.2f}')")"
echo "slurm, $N tasks of 1 run:                $(rate "$N" "$sN") runs/min"
echo "slurm per-task overhead:                   $(python3 -c "print(f'{($sN - $s2) * 2 / max(1, $N - 2) * 1000:.0f}')") ms"
