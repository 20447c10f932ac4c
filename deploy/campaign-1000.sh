#!/usr/bin/env bash
# The 1,000-run campaign check (docs/performance.md, "Campaigns"): the 1 s depth step with
# lmi-fcv, 1,000 runs (a random initial depth each), --jobs 2:
#   1. started, and killed with kill -9 (the campaign process only) after KILL_AFTER runs are done
#   2. every run finished before the kill is kept: its summary.json unchanged after the resume
#   3. re-invoked: only the missing runs are run ("S already done" >= the runs done at the kill)
#   4. the resumed results.csv has 1,000 completed rows, byte-identical to an uninterrupted
#      campaign's (run here too), and the output directory's size is printed
# usage: deploy/campaign-1000.sh [KILL_AFTER]   (default 300; build/bin/scvbench; ~2 minutes)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN=${SCVBENCH:-$ROOT/build/bin/scvbench}
KILL_AFTER=${1:-300}
T=$(mktemp -d /tmp/camp-1000.XXXXXX)
trap 'rm -rf "$T"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
cat >"$T/c.yaml" <<YAML
base: $ROOT/config/scenarios/step.yaml
seed: 1000
samples: 1000
keep: summary
grid:
  mpc.controller: [lmi-fcv]
random:
  initial_state.z: {uniform: [-0.02, 0.02]}
pass:
  settling_time_s: {max: 0.8}
YAML
done_runs() { find "$T/$1/runs" -maxdepth 2 -name summary.json 2>/dev/null | wc -l; }

t0=$(date +%s.%N)
"$BIN" campaign "$T/c.yaml" --out "$T/k" --jobs 2 >/dev/null 2>&1 &
pid=$!
while [ "$(done_runs k)" -lt "$KILL_AFTER" ]; do
  kill -0 $pid 2>/dev/null || fail "the campaign ended before $KILL_AFTER runs"
  sleep 0.05
done
kill -9 $pid
wait $pid 2>/dev/null || true
sleep 0.5 # the workers of the killed campaign finish their runs (they are not killed)
at_kill=$(done_runs k)
find "$T/k/runs" -maxdepth 2 -name summary.json -exec md5sum {} + >"$T/before.md5"
echo "killed (kill -9) with $at_kill of 1000 runs done ($(ls -d "$T"/k/runs/*.tmp 2>/dev/null | wc -l) .tmp left)"
"$BIN" campaign "$T/c.yaml" --out "$T/k" --jobs 2 >"$T/resume.out" 2>&1 || fail "resume: $(cat "$T/resume.out")"
t1=$(date +%s.%N)
cat "$T/resume.out"
already=$(sed -n 's/.* 1000 runs, \([0-9]*\) already done.*/\1/p' "$T/resume.out")
[ -n "$already" ] && [ "$already" -ge "$at_kill" ] || fail "resume redid finished runs ($already < $at_kill)"
md5sum --quiet -c "$T/before.md5" || fail "a run finished before the kill changed or is gone"
[ "$(grep -c ',completed,' "$T/k/results.csv")" -eq 1000 ] || fail "results.csv has not 1000 completed rows"
"$BIN" campaign "$T/c.yaml" --out "$T/u" --jobs 2 >/dev/null 2>&1 || fail "uninterrupted campaign"
cmp "$T/k/results.csv" "$T/u/results.csv" || fail "the killed-and-resumed results.csv differs from an uninterrupted one"
echo "ok: 1000 runs, $at_kill kept across kill -9, resumed; results.csv = uninterrupted campaign's;" \
  "killed+resumed wall $(python3 -c "print(f'{$t1 - $t0:.1f}')") s; DIR $(du -sh "$T/k" | cut -f1)," \
  "results.csv $(du -h "$T/k/results.csv" | cut -f1), report/ $(du -sh "$T/k/report" | cut -f1)"
