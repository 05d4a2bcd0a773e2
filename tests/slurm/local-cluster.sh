#!/usr/bin/env bash
# A single-node Slurm on this machine, for rover-opt's Slurm backend and its tests.
#
#   tests/slurm/local-cluster.sh start   # installs slurm-wlm and munge if missing, starts them
#   tests/slurm/local-cluster.sh stop    # stops what start started, removes its files
#
# Needs root (CI runs as root). No systemd: munged, slurmctld and slurmd are started directly,
# with a generated configuration (one node named after `hostname -s`, one default partition
# `rover`, proctrack/linuxproc, task/none, select/cons_tres, accounting off) and their state,
# spool, logs and munge key under $ROVER_SLURM_DIR (default /tmp/rover-opt-slurm). The
# configuration is installed as /etc/slurm/slurm.conf so that sbatch and squeue need nothing
# else; a slurm.conf that this script did not write is never replaced. Prints nothing but
# errors.
set -euo pipefail

dir=${ROVER_SLURM_DIR:-/tmp/rover-opt-slurm}
conf=/etc/slurm/slurm.conf
marker="# written by rover-opt tests/slurm/local-cluster.sh"

die() { echo "local-cluster.sh: $*" >&2; exit 1; }

stop_pid() { # pid file, name
    [ -f "$1" ] || return 0
    local pid; pid=$(cat "$1")
    if kill "$pid" 2>/dev/null; then
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$1"
}

stop() {
    stop_pid "$dir/slurmd.pid" slurmd
    stop_pid "$dir/slurmctld.pid" slurmctld
    stop_pid "$dir/munge/munged.pid" munged
    if [ -f "$conf" ] && head -1 "$conf" | grep -qF "$marker"; then rm -f "$conf"; fi
    rm -rf "$dir"
}

start() {
    [ "$(id -u)" = 0 ] || die "must run as root (it starts slurmd and installs $conf)"
    if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq >/dev/null 2>&1 || die "apt-get update failed"
        apt-get install -y -qq slurm-wlm munge >/dev/null 2>&1 \
            || die "apt-get install slurm-wlm munge failed"
    fi
    if [ -f "$conf" ] && ! head -1 "$conf" | grep -qF "$marker"; then
        die "$conf exists and was not written by this script: not replacing it"
    fi
    stop # whatever an earlier start left
    local host cpus mem
    host=$(hostname -s)
    cpus=$(nproc)
    mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 * 9 / 10 ))
    mkdir -p "$dir"/{state,spool,log,munge}
    chmod 700 "$dir/munge"
    dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
    chmod 400 "$dir/munge/munge.key"
    munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
        --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
        --seed-file="$dir/munge/munged.seed" 2>"$dir/log/munged.err" \
        || die "munged did not start: $(cat "$dir/log/munged.err")"
    mkdir -p "$(dirname "$conf")"
    cat > "$conf" <<CONF
$marker
ClusterName=roveropt
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
InactiveLimit=0
KillWait=5
MinJobAge=60
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=rover Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    slurmctld 2>"$dir/log/slurmctld.err" || die "slurmctld did not start: $(cat "$dir/log/slurmctld.err")"
    slurmd 2>"$dir/log/slurmd.err" || die "slurmd did not start: $(cat "$dir/log/slurmd.err")"
    for _ in $(seq 150); do
        state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
        case "$state" in idle*|mixed*|allocated*) return 0 ;; esac
        sleep 0.2
    done
    die "node $host is not up (state '${state:-none}'); see $dir/log"
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    *) die "usage: $0 start|stop" ;;
esac
