#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine, for the campaign's Slurm executor and its tests:
#   deploy/slurm-single-node.sh up     write slurm.conf for this host, start munged, slurmctld, slurmd
#                                      (as root), wait until the node is idle
#   deploy/slurm-single-node.sh down   stop them (by the pids they wrote) and remove the state
#   deploy/slurm-single-node.sh env    print the environment a client needs (SLURM_CONF=...)
# Everything lives under $SCV_SLURM_DIR (default /tmp/scv-slurm): its own munge key and socket, its
# own ports (SCV_SLURM_PORT, default 6917, and the next one), so it does not touch a system Slurm
# or munge. Clients (sbatch, squeue, scvbench campaign --executor slurm) need SLURM_CONF set to
# $SCV_SLURM_DIR/slurm.conf. No cgroups: proctrack/linuxproc, task/none.
# Needs: slurm-wlm and munge (deploy/install-deps.sh), root. A missing piece fails loudly (exit 1).
set -euo pipefail

DIR=${SCV_SLURM_DIR:-/tmp/scv-slurm}
PORT=${SCV_SLURM_PORT:-6917}
CONF=$DIR/slurm.conf

die() {
  echo "slurm-single-node: $*" >&2
  exit 1
}

need() {
  for b in "$@"; do
    command -v "$b" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin:/sbin command -v "$b" >/dev/null 2>&1 ||
      die "'$b' not found: install slurm-wlm and munge (deploy/install-deps.sh)"
  done
}

stop_pidfile() {
  local f=$1
  [ -f "$f" ] || return 0
  local pid
  pid=$(cat "$f" 2>/dev/null || true)
  if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -9 "$pid" 2>/dev/null || true
  fi
  rm -f "$f"
}

down() {
  stop_pidfile "$DIR/slurmd.pid"
  stop_pidfile "$DIR/slurmctld.pid"
  stop_pidfile "$DIR/munged.pid"
  rm -rf "$DIR"
  echo "slurm-single-node: down"
}

up() {
  export PATH=$PATH:/usr/sbin:/sbin
  need munged mungekey slurmctld slurmd sinfo sbatch squeue scontrol
  [ "$(id -u)" -eq 0 ] || die "must run as root (slurmd runs the jobs as their users)"
  [ -f "$DIR/slurmctld.pid" ] && down >/dev/null
  mkdir -p "$DIR"/{state,spool,munge}
  chmod 700 "$DIR/munge"
  local host cpus mem
  host=$(hostname -s)
  cpus=$(nproc --all)
  mem=$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
  [ -n "$mem" ] || die "slurmd -C did not report RealMemory"
  cat >"$CONF" <<EOF
# written by deploy/slurm-single-node.sh: a single-node cluster on $host
ClusterName=scvbench
SlurmctldHost=$host
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
AuthInfo=socket=$DIR/munge/munge.socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerParameters=sched_interval=1
MessageTimeout=30
MinJobAge=2
KillWait=5
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=scv Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
  # munge: a private key and socket
  mungekey --create --keyfile="$DIR/munge/munge.key" --force >/dev/null 2>&1 ||
    dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1024 count=1 status=none
  chmod 600 "$DIR/munge/munge.key"
  munged --key-file="$DIR/munge/munge.key" --socket="$DIR/munge/munge.socket" \
    --pid-file="$DIR/munged.pid" --log-file="$DIR/munged.log" --seed-file="$DIR/munge/munged.seed" \
    --force ||
    die "munged did not start (see $DIR/munged.log)"
  slurmctld -f "$CONF" -i || die "slurmctld did not start (see $DIR/slurmctld.log)"
  slurmd -f "$CONF" || die "slurmd did not start (see $DIR/slurmd.log)"
  export SLURM_CONF=$CONF
  local state=""
  for _ in $(seq 120); do
    state=$(sinfo -h -N -n "$host" -o %T 2>/dev/null || true)
    [ "$state" = "idle" ] && break
    sleep 0.5
  done
  if [ "$state" != "idle" ]; then
    tail -5 "$DIR/slurmctld.log" "$DIR/slurmd.log" >&2 || true
    die "node $host is '${state:-unknown}', not idle, after 60 s"
  fi
  echo "slurm-single-node: up, node $host idle ($cpus CPUs, $mem MB); export SLURM_CONF=$CONF"
}

case "${1:-}" in
  up) up ;;
  down) down ;;
  env) echo "SLURM_CONF=$CONF" ;;
  *)
    echo "usage: $0 up|down|env" >&2
    exit 2
    ;;
esac
