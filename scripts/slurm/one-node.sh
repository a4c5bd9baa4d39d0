#!/usr/bin/env bash
# A one-node Slurm on this machine, for the sweep's Slurm test (as root, no systemd):
#   scripts/slurm/one-node.sh start DIR   # munge, slurmctld, slurmd; waits until the node is idle
#   scripts/slurm/one-node.sh stop DIR
# Needs Debian's slurm-wlm and munge (`apt-get install -y slurm-wlm munge`). The recipe is
# docs/long-runs.md, "Slurm"; the state, spool and logs go to DIR.
set -euo pipefail
what=${1:?start or stop}
dir=$(mkdir -p "${2:?DIR}" && cd "$2" && pwd)
case "$what" in
start)
    mkdir -p /run/munge "$dir/state" "$dir/spool"
    chown munge:munge /run/munge 2>/dev/null || true
    pgrep -x munged >/dev/null || munged --force
    host=$(hostname)
    cpus=$(nproc)
    mkdir -p /etc/slurm
    cat > /etc/slurm/slurm.conf <<CONF
ClusterName=local
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
NodeName=$host CPUs=$cpus RealMemory=4000 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    pgrep -x slurmctld >/dev/null || slurmctld
    pgrep -x slurmd >/dev/null || slurmd
    for _ in $(seq 60); do
        if sinfo -h -o %T 2>/dev/null | grep -q idle; then
            echo "slurm: node $host idle ($cpus CPUs); logs in $dir"
            exit 0
        fi
        sleep 1
    done
    echo "error: slurm: the node did not come up within 60 s; see $dir/slurmctld.log and $dir/slurmd.log" >&2
    exit 1
    ;;
stop)
    # By their pid files, else by name (Slurm 22.05 here did not always write the pid files).
    for p in slurmd slurmctld; do
        if [ -f "$dir/$p.pid" ]; then
            kill "$(cat "$dir/$p.pid")" 2>/dev/null || true
        else
            pkill -x "$p" 2>/dev/null || true
        fi
    done
    ;;
*)
    echo "error: $what: start or stop" >&2
    exit 2
    ;;
esac
