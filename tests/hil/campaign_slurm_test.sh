#!/usr/bin/env bash
# scvbench campaign --executor slurm against the real single-node Slurm of
# deploy/slurm-single-node.sh (ctest fixture slurm_up / slurm_down, label slurm):
#   1. the same campaign through slurm and local (--jobs 1 and 2): byte-identical results.csv
#   2. resume: --limit 3 through slurm, then the whole campaign: the 3 done runs are not redone
#      (not in the second array's task list, their summary.json untouched), results equal; the
#      5 others go in automatic chunks (two tasks per CPU of the cluster)
#   3. nothing left to do: no job is submitted
#   4. tasks that cannot write the shared directory (run as nobody): exit 1, each task named
#   5. runner run (the DDS bench) in parallel array tasks on domains 151-153 = local
#   6. Ctrl-C (SIGINT) while the array runs: the job is cancelled (scancel), exit 1, the unfinished
#      task named; a re-invocation finishes the campaign
# Missing Slurm is a failure, never a skip.
# usage: campaign_slurm_test.sh BIN_DIR CONFIG_DIR
set -euo pipefail
BIN=$1/scvbench
CFG=$2
export SLURM_CONF=${SCV_SLURM_DIR:-/tmp/scv-slurm}/slurm.conf
export PATH=$PATH:/usr/sbin:/sbin
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
for b in sbatch squeue sinfo scancel; do
  command -v $b >/dev/null || fail "'$b' not found: install slurm-wlm and munge (deploy/install-deps.sh)"
done
[ -f "$SLURM_CONF" ] || fail "no $SLURM_CONF: the cluster is not up (ctest fixture slurm_up: deploy/slurm-single-node.sh up)"
sinfo -h -o %T | grep -q idle || fail "the single-node cluster has no idle node: $(sinfo 2>&1)"

T=$(mktemp -d /tmp/camp-slurm-test.XXXXXX)
trap 'rm -rf "$T"' EXIT
cat >"$T/c.yaml" <<YAML
base: $CFG/scenarios/step.yaml
seed: 11
samples: 2
keep: summary
grid:
  duration_s: [0.3, 0.4]
  reference.amplitude_m: [0.5, 1.0]
random:
  initial_state.z: {uniform: [-0.02, 0.02]}
pass:
  rms_depth_error_m: {max: 0.35}
YAML

# 1. determinism across executors
"$BIN" campaign "$T/c.yaml" --out "$T/l1" --jobs 1 >/dev/null || fail "local --jobs 1"
"$BIN" campaign "$T/c.yaml" --out "$T/l2" --jobs 2 >/dev/null || fail "local --jobs 2"
"$BIN" campaign "$T/c.yaml" --out "$T/s" --executor slurm --runs-per-task 3 >"$T/s.out" 2>&1 ||
  fail "slurm campaign: $(cat "$T/s.out")"
grep -q "slurm job [0-9]*, 3 array tasks of up to 3 runs" "$T/s.out" || fail "not one 3-task array: $(cat "$T/s.out")"
[ "$(wc -l <"$T/s/results.csv")" -eq 9 ] || fail "slurm results.csv has not 8 rows"
cmp "$T/l1/results.csv" "$T/l2/results.csv" || fail "local --jobs 1 and 2 differ"
cmp "$T/l1/results.csv" "$T/s/results.csv" || fail "slurm and local results.csv differ"
for k in 0 1 2; do
  grep -q "^exit=0" "$T/s/slurm/task-$k.status" || fail "task $k status: $(cat "$T/s/slurm/task-$k.status")"
done
echo "ok: slurm = local --jobs 1 = local --jobs 2 (results.csv byte-identical)"

# 2. resume
"$BIN" campaign "$T/c.yaml" --out "$T/r" --executor slurm --limit 3 >/dev/null 2>&1 || fail "slurm --limit 3"
[ "$(ls "$T/r/runs" | wc -l)" -eq 3 ] || fail "--limit 3 did not leave 3 runs: $(ls "$T/r/runs")"
before=$(stat -c %Y.%y "$T/r/runs/2/summary.json")
"$BIN" campaign "$T/c.yaml" --out "$T/r" --executor slurm >"$T/r.out" 2>&1 || fail "slurm resume: $(cat "$T/r.out")"
grep -q "8 runs, 3 already done, 5 run now" "$T/r.out" || fail "resume did not run exactly the 5 missing: $(cat "$T/r.out")"
# automatic chunks: two tasks per CPU of the cluster (sinfo), so 5 runs on N CPUs -> ceil(5 / 2N) a task
cpus=$(sinfo -h -o %C | cut -d/ -f4)
per=$(((5 + 2 * cpus - 1) / (2 * cpus)))
grep -q "array tasks of up to $per runs" "$T/r.out" || fail "automatic chunks: expected $per runs a task ($cpus CPUs): $(cat "$T/r.out")"
[ "$(tr ' ' '\n' <"$T/r/slurm/tasks.txt" | sort -n | tr '\n' ' ')" = "3 4 5 6 7 " ] ||
  fail "the resumed array's tasks list $(cat "$T/r/slurm/tasks.txt")"
[ "$(stat -c %Y.%y "$T/r/runs/2/summary.json")" = "$before" ] || fail "a done run was redone"
cmp "$T/r/results.csv" "$T/l1/results.csv" || fail "resumed results differ from an uninterrupted campaign's"
echo "ok: resume through slurm runs only the missing runs"

# 3. nothing to do: no submission
job=$(cat "$T/r/slurm/job_id")
"$BIN" campaign "$T/c.yaml" --out "$T/r" --executor slurm >"$T/n.out" 2>&1 || fail "no-op resume: $(cat "$T/n.out")"
grep -q "8 runs, 8 already done, 0 run now" "$T/n.out" || fail "$(cat "$T/n.out")"
grep -q "slurm job" "$T/n.out" && fail "a job was submitted with nothing to do"
[ "$(cat "$T/r/slurm/job_id")" = "$job" ] || fail "job_id changed"
echo "ok: nothing submitted when every run is done"

# 4. failed tasks are reported, the campaign exits 1
set +e
"$BIN" campaign "$T/c.yaml" --out "$T/f" --executor slurm --limit 4 --runs-per-task 2 --sbatch-arg --uid=nobody \
  >"$T/f.out" 2>&1
rc=$?
set -e
[ $rc -eq 1 ] || fail "tasks that could not write DIR: exit $rc, expected 1: $(cat "$T/f.out")"
grep -q "task 0 did not finish" "$T/f.out" && grep -q "task 1 did not finish" "$T/f.out" ||
  fail "failed tasks not named: $(cat "$T/f.out")"
grep -q "4 runs not done" "$T/f.out" || fail "$(cat "$T/f.out")"
echo "ok: failed tasks named, exit 1"

# 5. runner run through slurm: one run per task, two tasks at a time, distinct domains
cat >"$T/run.yaml" <<YAML
base: $CFG/scenarios/step.yaml
runner: run
domains: [151, 153]
seed: 3
samples: 2
keep: summary
grid:
  duration_s: [0.2]
  reference.amplitude_m: [0.5, 1.0]
YAML
"$BIN" campaign "$T/run.yaml" --out "$T/rs" --executor slurm --runs-per-task 1 >"$T/rs.out" 2>&1 ||
  fail "runner run through slurm: $(cat "$T/rs.out")"
"$BIN" campaign "$T/run.yaml" --out "$T/rl" --jobs 2 >/dev/null 2>&1 || fail "runner run, local"
cmp "$T/rs/results.csv" "$T/rl/results.csv" || fail "runner run: slurm and local results differ"
grep -h -o '"domain": [0-9]*' "$T"/rs/runs/*/summary.json | sort -u | grep -qv '"domain": 15[123]' &&
  fail "a run outside domains 151-153: $(grep -h -o '"domain": [0-9]*' "$T"/rs/runs/*/summary.json)"
echo "ok: runner run through slurm on domains 151-153 = local"

# 6. Ctrl-C while the array runs
cat >"$T/long.yaml" <<YAML
base: $CFG/scenarios/step.yaml
seed: 4
samples: 60
keep: summary
grid:
  mpc.controller: [lmi-fcv]
random:
  initial_state.z: {uniform: [-0.01, 0.01]}
YAML
"$BIN" campaign "$T/long.yaml" --out "$T/int" --executor slurm --runs-per-task 60 >"$T/int.out" 2>&1 &
pid=$!
for _ in $(seq 200); do
  [ -n "$(ls "$T/int/runs" 2>/dev/null | grep -v tmp)" ] && break
  sleep 0.05
done
[ -n "$(ls "$T/int/runs" 2>/dev/null | grep -v tmp)" ] || fail "no run finished within 10 s: $(cat "$T/int.out")"
kill -INT $pid
set +e
wait $pid
rc=$?
set -e
[ $rc -eq 1 ] || fail "Ctrl-C: exit $rc, expected 1: $(cat "$T/int.out")"
job=$(cat "$T/int/slurm/job_id")
[ -z "$(squeue -h -j "$job" -o %i 2>/dev/null)" ] || fail "job $job still queued after Ctrl-C"
grep -q "task 0 exit=1 runs=60 not_done=" "$T/int.out" || fail "the cancelled task not named: $(cat "$T/int.out")"
done_at_stop=$(ls "$T/int/runs" | grep -vc '[.]tmp$' || true)
[ "$done_at_stop" -ge 1 ] || fail "no run done at the stop"
[ "$done_at_stop" -lt 60 ] || fail "Ctrl-C came too late to test (all 60 runs done)"
"$BIN" campaign "$T/long.yaml" --out "$T/int" --executor slurm >"$T/int2.out" 2>&1 || fail "resume after Ctrl-C: $(cat "$T/int2.out")"
grep -q "60 runs, $done_at_stop already done" "$T/int2.out" || fail "$(cat "$T/int2.out")"
echo "ok: Ctrl-C cancels the array ($done_at_stop of 60 runs done), the resume finishes it"
