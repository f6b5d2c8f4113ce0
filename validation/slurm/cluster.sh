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
# Pitfalls (Debian 12, slurm-wlm 22.05.8, munge 0.5.15, a gVisor VM; "seen" = reproduced here,
# "guarded" = handled for other machines, not reproduced here):
#  - seen: munged refuses a key readable by group/other ("Keyfile is insecure: ... should not be
#    readable or writable by group (perms=0644)"): the key is made with `mungekey` (dd from
#    /dev/urandom where it is absent) and chmod 0400.
#  - seen: munged warns "Socket is inaccessible: execute permissions for all required" when the
#    socket's directory is 0700; it is 0755 so that non-root job users could reach it too.
#    guarded: munged checks the ownership/permissions of its directories' parents; the sticky
#    /tmp passes here, --force turns a failure there into a warning elsewhere.
#  - seen: the clients (sbatch, squeue, sinfo) and the daemons must agree on the socket:
#    slurm.conf's AuthInfo=socket=... (else they look for /run/munge/munge.socket.2 and fail
#    with "Munge encode failed ... Did you start munged?"), and every command needs
#    SLURM_CONF=$VI_SLURM_DIR/slurm.conf (the env file), else it reads /etc/slurm/slurm.conf.
#  - seen: RealMemory above what slurmd measures puts the node in state INVAL ("Low RealMemory
#    (reported:24105 < 100.00% of configured:999999)"); it is taken from `slurmd -C`.
#  - guarded: the node name is `hostname -s` (here "vm", 127.0.0.1 in /etc/hosts); NodeAddr and
#    the controller address are set to 127.0.0.1 so that a name resolving to an unreachable
#    address (or not at all) does not matter.
#  - guarded: proctrack/linuxproc, task/none, jobacct_gather/none need no cgroup; here cgroup v1
#    is mounted and proctrack/cgroup + task/cgroup also ran a job, but containers without a
#    writable /sys/fs/cgroup (unprivileged Docker CI) do not allow them. A cgroup.conf is
#    written next to slurm.conf so that the system's /etc/slurm is never read.
#  - seen, harmless: "mpi/pmix_v4: can not load PMIx library" in both logs (Debian builds the
#    plugin, MpiDefault=none does not stop slurmd from probing it); "Configured MailProg is
#    invalid" unless MailProg is set (it is /bin/true).
#  - seen: SLURM_ARRAY_TASK_COUNT is 1 in a resubmission of one index (`--array=2`), so the
#    shard count N travels in VI_SHARDS (sweep.sbatch), not in the array size.
#  - the node is "unknown" for a moment after slurmd registers; `start` waits (bounded,
#    $VI_SLURM_WAIT = 60 s) until sinfo shows it idle (1 s here) and prints the logs otherwise.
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
  # Reverse order: slurmd, slurmctld, munged. Only a pid still running the recorded program
  # is signalled (a pids file left by a crash or a reboot must not kill a reused pid).
  local pids="" name pid
  while read -r name pid; do
    if alive "$pid" && [ "$(ps -p "$pid" -o comm= 2>/dev/null)" = "$name" ]; then
      pids="$pid $pids"
    elif alive "$pid"; then
      echo "cluster.sh: pid $pid is not $name any more; left alone" >&2
    fi
  done <"$DIR/pids"
  for pid in $pids; do kill "$pid" 2>/dev/null || true; done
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
