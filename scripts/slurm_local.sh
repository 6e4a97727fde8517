#!/usr/bin/env bash
# A one-node Slurm on this machine, for testing `swarmcap batch --engine slurm`:
#
#   bash scripts/slurm_local.sh start   # munged, slurmctld, slurmd; prints SLURM_CONF=...
#   bash scripts/slurm_local.sh status  # exit 0 when the node takes jobs
#   bash scripts/slurm_local.sh stop
#
# Needs Debian's slurm-wlm and munge (SWARMCAP_WITH_BATCH=1 bash
# scripts/setup.sh). Everything lives in $SWARMCAP_SLURM_DIR (default
# /tmp/swarmcap_slurm): its own munge key and socket, slurm.conf, spool,
# logs and pid files; no systemd, nothing under /etc is changed. Clients
# (sbatch, squeue) find it through SLURM_CONF=$SWARMCAP_SLURM_DIR/slurm.conf.
# The daemons run as the calling user (root in a container); the ports are
# $SWARMCAP_SLURM_PORT and the one after it (default 16817, 16818).
# Exit codes: 0 ok, 1 it could not start (the reason on stderr), 2 usage,
# 3 Slurm or munge not installed.
set -u

dir=${SWARMCAP_SLURM_DIR:-/tmp/swarmcap_slurm}
port=${SWARMCAP_SLURM_PORT:-16817}
conf="$dir/slurm.conf"
socket="$dir/munge/munge.socket"

die() { echo "slurm_local: $*" >&2; exit 1; }

need_programs() {
  local missing=()
  for p in munged slurmctld slurmd sbatch squeue sinfo scontrol; do
    command -v "$p" >/dev/null 2>&1 || [ -x "/usr/sbin/$p" ] || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "slurm_local: not installed: ${missing[*]} (Debian slurm-wlm and munge; SWARMCAP_WITH_BATCH=1 bash scripts/setup.sh)" >&2
    exit 3
  fi
}

pid_alive() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

node_ready() {
  SLURM_CONF="$conf" sinfo --noheader --format=%t 2>/dev/null | grep -qE '^(idle|mix|alloc)'
}

start() {
  need_programs
  PATH="$PATH:/usr/sbin"
  if pid_alive "$dir/slurmctld.pid" && pid_alive "$dir/slurmd.pid" && node_ready; then
    echo "SLURM_CONF=$conf"
    return 0
  fi
  stop >/dev/null 2>&1
  mkdir -p "$dir/munge" "$dir/spool/ctld" "$dir/spool/d" "$dir/log" || die "cannot create $dir"
  chmod 700 "$dir/munge"
  if [ ! -s "$dir/munge/munge.key" ]; then
    head -c 1024 /dev/urandom > "$dir/munge/munge.key" || die "cannot write the munge key"
  fi
  chmod 600 "$dir/munge/munge.key"
  # --force: munged refuses a key or socket folder it does not like (root,
  # /tmp) without it; this daemon is for local tests only.
  munged --force --key-file="$dir/munge/munge.key" --socket="$socket" \
         --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" \
         --seed-file="$dir/munge/munged.seed" >/dev/null 2>&1 ||
    die "munged did not start ($dir/log/munged.log)"
  local host cpus user
  host=$(hostname -s 2>/dev/null || hostname)
  cpus=$(nproc)
  user=$(id -un)
  cat > "$conf" <<EOF
# A one-node Slurm for swarmcap's tests (scripts/slurm_local.sh).
ClusterName=swarmcap
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$dir/spool/ctld
SlurmdSpoolDir=$dir/spool/d
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SlurmdTimeout=60
MinJobAge=60
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF="$conf"
  slurmctld -f "$conf" >"$dir/log/slurmctld.stdout" 2>&1 || die "slurmctld did not start ($dir/log/slurmctld.log)"
  slurmd -f "$conf" >"$dir/log/slurmd.stdout" 2>&1 || die "slurmd did not start ($dir/log/slurmd.log)"
  for _ in $(seq 1 60); do
    if node_ready; then
      echo "SLURM_CONF=$conf"
      return 0
    fi
    sleep 0.5
  done
  scontrol update nodename="$host" state=resume >/dev/null 2>&1
  sleep 1
  node_ready && { echo "SLURM_CONF=$conf"; return 0; }
  die "the node never became idle: $(sinfo --noheader 2>&1 | head -n 3) (logs in $dir/log)"
}

stop() {
  local f
  for f in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munge/munged.pid"; do
    if pid_alive "$f"; then
      kill "$(cat "$f")" 2>/dev/null
      for _ in $(seq 1 20); do pid_alive "$f" || break; sleep 0.25; done
    fi
    rm -f "$f"
  done
  echo "slurm_local: stopped"
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) node_ready && echo "SLURM_CONF=$conf" ;;
  *) echo "usage: $0 start|stop|status" >&2; exit 2 ;;
esac
