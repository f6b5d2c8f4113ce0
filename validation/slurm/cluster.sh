#!/usr/bin/env bash
# A throw-away single-node Slurm cluster on this machine (docs/cluster.md, "Testing on a real
# Slurm").
#
#   validation/slurm/cluster.sh start   # install (apt-get) if needed, start munged, slurmctld, slurmd
#   validation/slurm/cluster.sh stop    # kill exactly the three daemons `start` started, by pid
#   validation/slurm/cluster.sh status  # sinfo + squeue
#
# Everything lives under one state directory, $VI_SLURM_DIR (default /tmp/vi-slurm): the munge
# key, socket, pid and log files, slurm.conf, StateSaveLocation, SlurmdSpoolDir and the daemons'
# logs. `start` writes $VI_SLURM_DIR/env (source it: it exports SLURM_CONF so that sbatch,
# squeue, sinfo and scontrol talk to this cluster and not to /etc/slurm).
#
# Needs root (slurmd starts jobs as their user; munged runs as root here). If the Slurm tools are
# absent and apt-get is not usable (not root, no network), `start` prints a SKIP line and exits
# 0 with $VI_SLURM_DIR/skip written, so that callers (validation/slurm/test.sh) skip too.
#
# Pitfalls met on this machine (Debian 12, slurm-wlm 22.05.8, munge 0.5.15, gVisor container),
# each handled below:
#  - munged refuses a key that is readable by group/other, and a key shorter than 32 bytes: the
#    key is made with `mungekey` (or dd from /dev/urandom) and chmod 0400.
#  - munged checks that the directories of its socket, key, log and pid are not writable by
#    others; /tmp is world-writable (sticky), so the state directory's parents fail that check:
#    munged runs with --force (it then only warns); the socket dir is 0755 so that non-root
#    job users could reach it too (munged warns "Socket is inaccessible" when it is 0700).
#  - the clients find munged through slurm.conf's AuthInfo=socket=..., the same socket for the
#    daemons and the commands; without it they look in /run/munge and fail with "Munge encode
#    failed: Failed to access /run/munge/munge.socket.2".
#  - the node name must be what `hostname -s` says and it must resolve (it is 127.0.0.1 in
#    /etc/hosts here); NodeAddr/ControlAddr are set to 127.0.0.1 explicitly so that a host whose
#    name resolves to an unreachable address still works.
#  - no cgroup: proctrack/linuxproc, task/none, jobacct_gather/none; with the defaults slurmd
#    aborts in a container ("cgroup namespace ... not mounted" / "unable to mount cgroup").
#    A cgroup.conf with CgroupPlugin=autodetect is still read by slurmd 22.05 at startup; one is
#    written next to slurm.conf (IgnoreSystemd=yes) so the system's /etc/slurm is never used.
#  - RealMemory: slurmd reports what it measures (`slurmd -C`); a RealMemory above it puts the
#    node in state INVAL/DRAIN ("Low RealMemory"). It is set from `slurmd -C`, minus nothing.
#  - the node comes up "unknown" for a moment after slurmd registers; `start` waits (bounded,
#    60 s) until sinfo shows it idle and prints the logs otherwise.
set -euo pipefail

DIR=${VI_SLURM_DIR:-/tmp/vi-slurm}
CTLD_PORT=${VI_SLURM_CTLD_PORT:-6817}
SLURMD_PORT=${VI_SLURM_SLURMD_PORT:-6818}
WAIT=${VI_SLURM_WAIT:-60}

skip() {
  mkdir -p "$DIR"
  echo "$*" >"$DIR/skip"
  echo "SKIP: Slurm test: $*"
  exit 0
}

have_tools() {
  command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null &&
    command -v sbatch >/dev/null
}

install_tools() {
  have_tools && return 0
  if [ "$(id -u)" != 0 ]; then
    skip "slurm-wlm/munge are not installed and this is not root (cannot apt-get)"
  fi
  if ! command -v apt-get >/dev/null; then
    skip "slurm-wlm/munge are not installed and there is no apt-get"
  fi
  echo "cluster.sh: apt-get install slurm-wlm munge"
  export DEBIAN_FRONTEND=noninteractive
  if ! { apt-get update -qq && apt-get install -y -qq slurm-wlm munge; } </dev/null >"${TMPDIR:-/tmp}/vi-slurm-apt.log" 2>&1; then
    tail -5 "${TMPDIR:-/tmp}/vi-slurm-apt.log" || true
    skip "apt-get install slurm-wlm munge failed (see ${TMPDIR:-/tmp}/vi-slurm-apt.log)"
  fi
  have_tools || skip "slurm-wlm installed but slurmctld/slurmd/munged/sbatch not on PATH"
}

alive() { [ -n "${1:-}" ] && kill -0 "$1" 2>/dev/null; }

logs() {
  for f in "$DIR"/log/munged.log "$DIR"/log/slurmctld.log "$DIR"/log/slurmd.log; do
    [ -f "$f" ] && { echo "---- $f (last 30 lines)"; tail -30 "$f"; }
  done
  return 0
}

start() {
  if [ -f "$DIR/pids" ]; then
    echo "cluster.sh: $DIR/pids exists: a cluster may be running; run '$0 stop' first" >&2
    exit 1
  fi
  install_tools
  if [ "$(id -u)" != 0 ]; then
    skip "the single-node cluster needs root (slurmd runs jobs as their user)"
  fi
  rm -rf "$DIR"
  mkdir -p "$DIR"/{munge,log,state,spool,run}
  chmod 0755 "$DIR" "$DIR/munge"
  # munge key: 1024 random bytes, owner-only.
  if command -v mungekey >/dev/null; then
    mungekey --create --keyfile="$DIR/munge/munge.key" --force >/dev/null
  else
    dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1024 count=1 status=none
  fi
  chmod 0400 "$DIR/munge/munge.key"
  local sock="$DIR/munge/munge.socket"
  munged --foreground --force --key-file="$DIR/munge/munge.key" --socket="$sock" \
    --pid-file="$DIR/run/munged.pid" --log-file="$DIR/log/munged.log" \
    --seed-file="$DIR/munge/munged.seed" </dev/null >>"$DIR/log/munged.out" 2>&1 &
  local munge_pid=$!
  echo "munged $munge_pid" >"$DIR/pids"
  for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.1; done
  if ! [ -S "$sock" ] || ! alive "$munge_pid"; then
    echo "cluster.sh: munged did not start" >&2; logs; stop_daemons; exit 1
  fi
  munge -S "$sock" -n </dev/null | unmunge -S "$sock" >/dev/null ||
    { echo "cluster.sh: munge round trip failed" >&2; logs; stop_daemons; exit 1; }

  local host mem cpus
  host=$(hostname -s)
  # What slurmd measures; RealMemory must not exceed it (else the node drains: Low RealMemory).
  mem=$(slurmd -C 2>/dev/null | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
  mem=${mem:-1000}
  cpus=$(nproc)
  [ "$cpus" -ge 2 ] && cpus=2
  cat >"$DIR/slurm.conf" <<EOF
# Written by validation/slurm/cluster.sh: single node, no cgroups, everything under $DIR.
ClusterName=vibroimpact
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
MinJobAge=600
MaxArraySize=10001
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  cat >"$DIR/cgroup.conf" <<EOF
# Not used (proctrack/linuxproc, task/none); present so slurmd never reads /etc/slurm/cgroup.conf.
CgroupPlugin=autodetect
IgnoreSystemd=yes
EOF
  export SLURM_CONF="$DIR/slurm.conf"
  printf 'export SLURM_CONF=%q\n' "$DIR/slurm.conf" >"$DIR/env"

  slurmctld -D -i -f "$DIR/slurm.conf" </dev/null >>"$DIR/log/slurmctld.out" 2>&1 &
  echo "slurmctld $!" >>"$DIR/pids"
  slurmd -D -f "$DIR/slurm.conf" </dev/null >>"$DIR/log/slurmd.out" 2>&1 &
  echo "slurmd $!" >>"$DIR/pids"

  local t0=$SECONDS state=""
  while [ $((SECONDS - t0)) -lt "$WAIT" ]; do
    state=$(sinfo -h -N -n "$host" -o '%t' 2>/dev/null || true)
    [ "$state" = idle ] && break
    while read -r name pid; do
      alive "$pid" || { echo "cluster.sh: $name (pid $pid) exited" >&2; logs; stop_daemons; exit 1; }
    done <"$DIR/pids"
    sleep 0.5
  done
  if [ "$state" != idle ]; then
    echo "cluster.sh: node $host not idle after ${WAIT}s (state '${state}')" >&2
    sinfo -N -l 2>&1 || true
    logs; stop_daemons; exit 1
  fi
  echo "cluster.sh: node $host idle after $((SECONDS - t0)) s ($cpus CPUs, RealMemory=$mem MB); source $DIR/env"
}

stop_daemons() {
  [ -f "$DIR/pids" ] || return 0
  # Reverse order: slurmd, slurmctld, munged.
  local pids
  pids=$(awk '{print $2}' "$DIR/pids" | tac)
  for pid in $pids; do alive "$pid" && kill "$pid" 2>/dev/null || true; done
  for pid in $pids; do
    for _ in $(seq 50); do alive "$pid" || break; sleep 0.1; done
    alive "$pid" && kill -9 "$pid" 2>/dev/null || true
  done
  rm -f "$DIR/pids"
}

case "${1:-}" in
  start) start ;;
  stop)
    if [ -f "$DIR/skip" ] && ! [ -f "$DIR/pids" ]; then echo "cluster.sh: nothing to stop (skipped)"; exit 0; fi
    stop_daemons
    echo "cluster.sh: stopped"
    ;;
  status)
    export SLURM_CONF="$DIR/slurm.conf"
    sinfo -N -l; squeue
    ;;
  logs) logs ;;
  *) echo "usage: $0 start|stop|status|logs" >&2; exit 2 ;;
esac
