#!/usr/bin/env bash
# A real, single-host Slurm cluster (munged + slurmctld + slurmd on this machine) for
# trying the job scripts and for scripts/slurm/test-cluster.sh.
#
#   scripts/slurm/local-cluster.sh start    write the config, start the three daemons,
#                                           wait until the node takes jobs
#   scripts/slurm/local-cluster.sh stop     stop them (the state folder is kept)
#   scripts/slurm/local-cluster.sh status   what runs, and sinfo
#   scripts/slurm/local-cluster.sh env      print the line that points Slurm's commands here
#
# Everything lives in one folder, $MODEVO_SLURM_DIR (default /tmp/modevo-slurm): its own
# slurm.conf, munge key and socket, spool, state and logs. Nothing in /etc is touched, so
# it can't disturb a real Slurm or munge on the machine; Slurm's commands find this
# cluster through SLURM_CONF (`eval "$(scripts/slurm/local-cluster.sh env)"`).
#
# The configuration is the simplest one that works inside a container: no cgroups
# (proctrack/linuxproc follows process parentage, task/none binds nothing), no accounting
# database (so no sacct; squeue and scontrol work), one node with this machine's real CPU
# layout (from `slurmd -C`), one partition, CPUs as the consumable resource. Needs root
# (slurmd starts jobs as their user) and Debian's slurmd, slurmctld, slurm-client, munge.
set -euo pipefail

DIR=${MODEVO_SLURM_DIR:-/tmp/modevo-slurm}
CTLD_PORT=${MODEVO_SLURMCTLD_PORT:-6817}
SLURMD_PORT=${MODEVO_SLURMD_PORT:-6818}
CONF=$DIR/slurm.conf
export SLURM_CONF=$CONF

die() {
  echo "local-cluster: $*" >&2
  exit 1
}

# Pid in a pid file if that process is alive, else nothing.
live_pid() {
  local f=$1 pid
  [ -s "$f" ] || return 1
  pid=$(cat "$f")
  kill -0 "$pid" 2>/dev/null && echo "$pid"
}

write_conf() {
  local node host
  # This machine as slurmd sees it: NodeName=<host> CPUs=.. Boards=.. ... RealMemory=..
  node=$(slurmd -C | grep '^NodeName=') || die "slurmd -C could not describe this machine"
  host=${node#NodeName=}
  host=${host%% *}
  cat >"$CONF" <<EOF
# Written by scripts/slurm/local-cluster.sh: a one-node Slurm for tests, without cgroups.
ClusterName=modevo-local
SlurmctldHost=$host
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# cred_expire is also how long a requeued job waits before it may start again (default 120 s).
AuthInfo=socket=$DIR/munge/munge.socket,cred_expire=10
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
# Finished jobs stay visible to squeue/scontrol for 5 minutes; 30 s between SIGTERM and
# SIGKILL.
MinJobAge=300
KillWait=30
# The scheduler looks at pending jobs every 5 s (default 60 s).
SchedulerParameters=sched_interval=5,bf_interval=5
$node State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
}

start_munge() {
  if live_pid "$DIR/munge/munged.pid" >/dev/null; then
    return
  fi
  mkdir -p "$DIR/munge"
  chmod 700 "$DIR/munge"
  if [ ! -s "$DIR/munge/munge.key" ]; then
    dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1024 count=1 status=none
    chmod 400 "$DIR/munge/munge.key"
  fi
  # Run as root: munged refuses that unless forced; this key and socket are ours alone.
  munged --force \
    --socket="$DIR/munge/munge.socket" \
    --key-file="$DIR/munge/munge.key" \
    --pid-file="$DIR/munge/munged.pid" \
    --log-file="$DIR/log/munged.log" \
    --seed-file="$DIR/munge/munged.seed" ||
    die "munged did not start; see $DIR/log/munged.log"
}

wait_until_idle() {
  local deadline=$((SECONDS + ${1:-60})) state
  while [ $SECONDS -lt $deadline ]; do
    state=$(sinfo -h -o '%t' 2>/dev/null | head -1 || true)
    case $state in
      idle | mix | alloc) return 0 ;;
    esac
    sleep 1
  done
  die "the node did not come up (state: ${state:-none}); see $DIR/log/slurmctld.log and slurmd.log"
}

start() {
  [ "$(id -u)" -eq 0 ] || die "needs root (slurmd runs jobs as their owner)"
  local b
  for b in munged slurmctld slurmd sinfo sbatch; do
    command -v "$b" >/dev/null ||
      die "$b is missing: apt-get install slurmd slurmctld slurm-client munge"
  done
  if live_pid "$DIR/slurmctld.pid" >/dev/null || live_pid "$DIR/slurmd.pid" >/dev/null; then
    echo "local-cluster: already running (SLURM_CONF=$CONF)"
    wait_until_idle 60
    return
  fi
  mkdir -p "$DIR/state" "$DIR/spool" "$DIR/log"
  chmod 700 "$DIR"
  write_conf
  start_munge
  # -c: forget jobs of an earlier session; -i: ignore stale state files.
  slurmctld -c -i || die "slurmctld did not start; see $DIR/log/slurmctld.log"
  slurmd || die "slurmd did not start; see $DIR/log/slurmd.log"
  wait_until_idle 60
  # A node left DOWN or DRAINED by an earlier session would refuse jobs.
  scontrol update nodename="$(sinfo -h -o '%N' | head -1)" state=resume 2>/dev/null || true
  echo "local-cluster: up: $(sinfo -h -o '%N %c CPUs, partition %P, %t')"
  echo "local-cluster: export SLURM_CONF=$CONF"
}

stop_one() {
  local name=$1 pidfile=$2 pid
  pid=$(live_pid "$pidfile") || return 0
  kill -TERM "$pid" 2>/dev/null || true
  for _ in $(seq 50); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.2
  done
  echo "local-cluster: $name ($pid) ignored SIGTERM for 10 s; killing it" >&2
  kill -KILL "$pid" 2>/dev/null || true
}

# Cancels every job of this cluster and waits (KillWait + a margin) until they are gone,
# so that stopping the daemons leaves no job processes behind.
cancel_jobs() {
  live_pid "$DIR/slurmctld.pid" >/dev/null || return 0
  local jobs
  jobs=$(squeue -h -o '%A' 2>/dev/null || true)
  [ -n "$jobs" ] || return 0
  echo "local-cluster: cancelling jobs: $(tr '\n' ' ' <<<"$jobs")"
  # shellcheck disable=SC2086
  scancel $jobs 2>/dev/null || true
  for _ in $(seq 45); do
    [ -z "$(squeue -h -o '%A' 2>/dev/null)" ] && return 0
    sleep 1
  done
  echo "local-cluster: jobs still listed after 45 s: $(squeue -h 2>/dev/null | tr '\n' ';')" >&2
}

stop() {
  cancel_jobs
  stop_one slurmd "$DIR/slurmd.pid"
  stop_one slurmctld "$DIR/slurmctld.pid"
  stop_one munged "$DIR/munge/munged.pid"
  echo "local-cluster: stopped (logs in $DIR/log)"
}

status() {
  local n pidfile pid
  for n in munged:munge/munged.pid slurmctld:slurmctld.pid slurmd:slurmd.pid; do
    pidfile=$DIR/${n#*:}
    if pid=$(live_pid "$pidfile"); then
      echo "${n%%:*}: running ($pid)"
    else
      echo "${n%%:*}: stopped"
    fi
  done
  if live_pid "$DIR/slurmctld.pid" >/dev/null; then
    sinfo
  fi
}

case ${1:-} in
  start) start ;;
  stop) stop ;;
  status) status ;;
  env) echo "export SLURM_CONF=$CONF" ;;
  *)
    echo "usage: $0 start|stop|status|env   (state in \$MODEVO_SLURM_DIR, default /tmp/modevo-slurm)" >&2
    exit 1
    ;;
esac
