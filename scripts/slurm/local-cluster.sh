#!/bin/bash
# A single-node Slurm on this machine, for tests: Debian's slurm-wlm and munge,
# no system service, everything (key, sockets, state, logs, pid files) in DIR.
#
#   scripts/slurm/local-cluster.sh start DIR   # then: export SLURM_CONF=DIR/slurm.conf
#   scripts/slurm/local-cluster.sh stop DIR
#
# start runs munged with its own key and socket, writes DIR/slurm.conf (the
# settings: root as SlurmUser/SlurmdUser, proctrack/linuxproc,
# task/none, select/cons_tres, free ports, one node with this machine's CPUs),
# starts slurmctld and slurmd and waits until the node is idle. If a daemon
# does not come up it prints that daemon's own log and exits 1. stop ends the
# daemons by their pid files. Needs root (Slurm's daemons run as SlurmUser).
set -euo pipefail

cmd=${1:-}
dir=${2:-}
if [ -z "$cmd" ] || [ -z "$dir" ]; then
    echo "usage: $0 start|stop DIR" >&2
    exit 2
fi

stop_pid_file() {
    local f=$1
    [ -s "$f" ] || return 0
    local pid
    pid=$(cat "$f")
    if kill -0 "$pid" 2>/dev/null; then
        kill "$pid" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$f"
}

fail() {
    echo "local-cluster: $1" >&2
    if [ -n "${2:-}" ] && [ -f "$2" ]; then
        echo "---- $2 (last 40 lines) ----" >&2
        tail -n 40 "$2" >&2
    fi
    exit 1
}

if [ "$cmd" = stop ]; then
    stop_pid_file "$dir/slurmd.pid"
    stop_pid_file "$dir/slurmctld.pid"
    stop_pid_file "$dir/munged.pid"
    exit 0
fi
[ "$cmd" = start ] || { echo "usage: $0 start|stop DIR" >&2; exit 2; }

for p in munged slurmctld slurmd sbatch sinfo; do
    command -v "$p" >/dev/null || fail "$p not found: install Debian's slurm-wlm and munge (scripts/install-deps.sh)"
done
[ "$(id -u)" -eq 0 ] || fail "needs root (SlurmUser=root, SlurmdUser=root)"

mkdir -p "$dir"
chmod 700 "$dir"
mkdir -p "$dir/state" "$dir/spool"

# munge: its own key and socket.
dd if=/dev/urandom of="$dir/munge.key" bs=1024 count=1 status=none
chmod 400 "$dir/munge.key"
if ! munged --force --key-file="$dir/munge.key" --socket="$dir/munge.sock" --pid-file="$dir/munged.pid" \
        --log-file="$dir/munged.log" --seed-file="$dir/munged.seed" 2>"$dir/munged.err"; then
    cat "$dir/munged.err" >&2
    fail "munged did not start" "$dir/munged.log"
fi
for _ in $(seq 50); do [ -S "$dir/munge.sock" ] && break; sleep 0.1; done
[ -S "$dir/munge.sock" ] || fail "munged started but made no socket" "$dir/munged.log"

# Two free TCP ports.
read -r ctld_port d_port < <(python3 -c '
import socket
s1, s2 = socket.socket(), socket.socket()
s1.bind(("127.0.0.1", 0)); s2.bind(("127.0.0.1", 0))
print(s1.getsockname()[1], s2.getsockname()[1])')

host=$(hostname -s)
cat > "$dir/slurm.conf" <<CONF
ClusterName=amm-local
SlurmctldHost=$host
AuthType=auth/munge
AuthInfo=socket=$dir/munge.sock
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf

if ! slurmctld -f "$SLURM_CONF" 2>"$dir/slurmctld.err"; then
    cat "$dir/slurmctld.err" >&2
    fail "slurmctld did not start" "$dir/slurmctld.log"
fi
if ! slurmd -f "$SLURM_CONF" 2>"$dir/slurmd.err"; then
    cat "$dir/slurmd.err" >&2
    fail "slurmd did not start" "$dir/slurmd.log"
fi
for _ in $(seq 150); do
    state=$(sinfo -h -n "$host" -o %t 2>/dev/null || true)
    [ "$state" = idle ] && break
    sleep 0.2
done
if [ "${state:-}" != idle ]; then
    cat "$dir/slurmctld.err" "$dir/slurmd.err" >&2 || true
    [ -f "$dir/slurmd.log" ] && { echo "---- slurmd.log ----" >&2; tail -n 30 "$dir/slurmd.log" >&2; }
    fail "the node did not become idle (sinfo says '${state:-nothing}')" "$dir/slurmctld.log"
fi
echo "local-cluster: up, node $host idle; export SLURM_CONF=$SLURM_CONF"
