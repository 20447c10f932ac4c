#!/usr/bin/env bash
# Several "hosts" on one machine for the bench's multi-host tests (docs/deploy.md): N network
# namespaces scvh1..scvhN, each with one veth interface eth0 at 10.77.0.<i>/24, joined by a bridge
# that lives in a namespace of its own (scvsw) so the machine's own network is left alone, and an
# sshd per namespace (root, key only) for the supervisor's ssh starter.
#
#   deploy/netns-hosts.sh up N        create hosts 1..N (existing ones are kept) and their sshd
#   deploy/netns-hosts.sh down        remove every host, the switch and their sshd
#   deploy/netns-hosts.sh cut I       host I's cable pulled (its switch port down)
#   deploy/netns-hosts.sh join I      host I's cable back
#   deploy/netns-hosts.sh restart I   host I removed (its processes killed) and created again
#   deploy/netns-hosts.sh exec I CMD  run CMD on host I
#
# State (keys, sshd configs and pids, ssh_config for the placement's ssh_options) in
# $SCV_NETNS_DIR (default /run/scvbench-netns). Needs root, iproute2 and openssh-server.
set -euo pipefail

DIR=${SCV_NETNS_DIR:-/run/scvbench-netns}
SW=scvsw
BR=scvbr0
NET=10.77.0

die() { echo "netns-hosts: $*" >&2; exit 1; }
[ "$(id -u)" -eq 0 ] || die "needs root (network namespaces)"
command -v ip >/dev/null || die "needs iproute2 (ip)"

ns() { echo "scvh$1"; }
exists() { ip netns list | awk '{print $1}' | grep -qx "$1"; }

keys() {
  mkdir -p "$DIR" /run/sshd
  chmod 700 "$DIR"
  [ -f "$DIR/id_ed25519" ] || ssh-keygen -q -t ed25519 -N '' -f "$DIR/id_ed25519"
  [ -f "$DIR/host_ed25519" ] || ssh-keygen -q -t ed25519 -N '' -f "$DIR/host_ed25519"
  cp "$DIR/id_ed25519.pub" "$DIR/authorized_keys"
  chmod 600 "$DIR/authorized_keys"
  cat >"$DIR/ssh_config" <<CFG
Host $NET.*
  User root
  IdentityFile $DIR/id_ed25519
  IdentitiesOnly yes
  UserKnownHostsFile /dev/null
  StrictHostKeyChecking no
  LogLevel ERROR
  BatchMode yes
  ServerAliveInterval 1
  ServerAliveCountMax 3
CFG
}

switch_up() {
  exists $SW || ip netns add $SW
  ip -n $SW link set lo up
  ip -n $SW link show $BR >/dev/null 2>&1 || ip -n $SW link add $BR type bridge
  ip -n $SW link set $BR up
}

sshd_start() {
  local i=$1 n
  n=$(ns "$i")
  command -v /usr/sbin/sshd >/dev/null || die "needs openssh-server (/usr/sbin/sshd)"
  cat >"$DIR/sshd-$i.conf" <<CFG
ListenAddress $NET.$i
HostKey $DIR/host_ed25519
PidFile $DIR/sshd-$i.pid
AuthorizedKeysFile $DIR/authorized_keys
PermitRootLogin prohibit-password
PasswordAuthentication no
KbdInteractiveAuthentication no
UsePAM no
StrictModes no
PrintMotd no
LogLevel ERROR
MaxStartups 100:30:200
MaxSessions 100
ClientAliveInterval 1
ClientAliveCountMax 3
CFG
  ip netns exec "$n" /usr/sbin/sshd -f "$DIR/sshd-$i.conf" -E "$DIR/sshd-$i.log"
  # wait until it accepts connections
  for _ in $(seq 50); do
    if ip netns exec "$n" bash -c "exec 3<>/dev/tcp/$NET.$i/22" 2>/dev/null; then return 0; fi
    sleep 0.1
  done
  die "sshd on host $i ($NET.$i) did not start: $(cat "$DIR/sshd-$i.log" 2>/dev/null)"
}

host_up() {
  local i=$1 n
  n=$(ns "$i")
  if ! exists "$n"; then
    ip netns add "$n"
    ip -n "$n" link set lo up
    # a fixed MAC per host, as a real machine's NIC keeps across a reboot: the other hosts' ARP
    # entries stay right when it comes back
    ip link add "scvh$i-sw" type veth peer name eth0 address "02:77:00:00:00:$(printf %02x "$i")" netns "$n"
    ip link set "scvh$i-sw" netns $SW
    ip -n $SW link set "scvh$i-sw" master $BR up
    ip -n "$n" addr add "$NET.$i/24" dev eth0
    ip -n "$n" link set eth0 up
  fi
  if ! { [ -f "$DIR/sshd-$i.pid" ] && kill -0 "$(cat "$DIR/sshd-$i.pid")" 2>/dev/null; }; then sshd_start "$i"; fi
}

host_down() {
  local i=$1 n
  n=$(ns "$i")
  if [ -f "$DIR/sshd-$i.pid" ]; then kill "$(cat "$DIR/sshd-$i.pid")" 2>/dev/null || true; rm -f "$DIR/sshd-$i.pid"; fi
  if exists "$n"; then
    # everything still running on that "host" (what a power cut would end)
    for p in $(ip netns pids "$n" 2>/dev/null); do kill -9 "$p" 2>/dev/null || true; done
    ip netns del "$n"
  fi
  ip -n $SW link del "scvh$i-sw" 2>/dev/null || true
}

case "${1:-}" in
  up)
    N=${2:-}
    [[ "$N" =~ ^[0-9]+$ ]] && [ "$N" -ge 1 ] && [ "$N" -le 200 ] || die "usage: $0 up N (1..200)"
    keys
    switch_up
    for i in $(seq "$N"); do host_up "$i"; done
    echo "netns-hosts: $N hosts up ($NET.1..$NET.$N); ssh -F $DIR/ssh_config $NET.1"
    ;;
  down)
    for n in $(ip netns list | awk '{print $1}' | grep -E '^scvh[0-9]+$' || true); do host_down "${n#scvh}"; done
    exists $SW && ip netns del $SW
    rm -f "$DIR"/sshd-*.conf "$DIR"/sshd-*.log
    echo "netns-hosts: down"
    ;;
  cut | join)
    [[ "${2:-}" =~ ^[0-9]+$ ]] || die "usage: $0 $1 I"
    ip -n $SW link set "scvh$2-sw" "$([ "$1" = cut ] && echo down || echo up)"
    ;;
  restart)
    [[ "${2:-}" =~ ^[0-9]+$ ]] || die "usage: $0 restart I"
    host_down "$2"
    keys
    switch_up
    host_up "$2"
    ;;
  exec)
    [[ "${2:-}" =~ ^[0-9]+$ ]] || die "usage: $0 exec I CMD..."
    i=$2
    shift 2
    exec ip netns exec "$(ns "$i")" "$@"
    ;;
  *)
    sed -n '2,16p' "$0" >&2
    exit 2
    ;;
esac
