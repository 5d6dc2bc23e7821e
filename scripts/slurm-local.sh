#!/usr/bin/env bash
# A single-node SLURM cluster on this machine, from Debian's packages (munge, slurmctld, slurmd),
# for scripts/test-slurm.sh and for trying `scripts/sweep.sh ... --slurm` by hand. Needs root
# (scripts/install-deps.sh --with-slurm installs the packages; their install starts nothing).
#
#   scripts/slurm-local.sh start STATE_DIR    0: the node is idle and ran a first job
#                                             3: the cluster cannot come up here (says why);
#                                                callers skip their SLURM tests then
#   scripts/slurm-local.sh status STATE_DIR   0: the controller answers, 1: it does not
#   scripts/slurm-local.sh stop STATE_DIR     cancels the cluster's jobs and stops, by pid, only
#                                             the daemons `start` started
#
# Everything lives in STATE_DIR (slurm.conf, state, spool, logs, pid files); /etc/slurm is not
# touched, so SLURM's commands need `export SLURM_CONF=STATE_DIR/slurm.conf` (start prints it).
# `start` gives up after 30 s (SLURM_LOCAL_START_SECONDS) from its first daemon to its first job.
# The node is this machine under its own name (hostname -s), with nproc CPUs and half its memory;
# no accounting daemon (Snakemake then reads job states from scontrol, which keeps finished jobs
# for an hour, MinJobAge), and no cgroup plugins, the choice that works inside containers.
set -euo pipefail
usage() { echo "usage: scripts/slurm-local.sh start|stop|status STATE_DIR" >&2; exit 2; }
(($# == 2)) || usage
command="$1"
[[ "$command" == start || "$command" == stop || "$command" == status ]] || usage
[[ -n "$2" ]] || usage
if [[ "$command" == start ]]; then
  mkdir -p "$2" 2>/dev/null || { echo "slurm-local: cannot create $2" >&2; exit 1; }
elif [[ ! -d "$2" ]]; then
  echo "slurm-local: $2: no such state directory (nothing was started there)" >&2
  [[ "$command" == stop ]] && exit 0 || exit 1
fi
state="$(cd "$2" && pwd)"
conf="$state/slurm.conf"
export SLURM_CONF="$conf"
# The whole of `start`, daemons to first job, before it gives up with status 3.
START_SECONDS="${SLURM_LOCAL_START_SECONDS:-30}"
[[ "$START_SECONDS" =~ ^[0-9]+$ ]] || { echo "slurm-local: SLURM_LOCAL_START_SECONDS=$START_SECONDS: not a number of seconds" >&2; exit 2; }

say() { echo "slurm-local: $*" >&2; }

# The pid in FILE when that process is alive and is NAME (a stale or reused pid is not ours).
pid_of() {
  local file="$1" name="$2" pid
  [[ -r "$file" ]] || return 1
  pid="$(tr -dc 0-9 < "$file")"
  [[ -n "$pid" && -r "/proc/$pid/comm" && "$(cat "/proc/$pid/comm" 2>/dev/null)" == "$name" ]] || return 1
  echo "$pid"
}

# Waits up to SECONDS for PID to exit; 1 when it is still there.
wait_exit() {
  local pid="$1" seconds="$2" i
  for ((i = 0; i < seconds * 10; i++)); do
    [[ -e "/proc/$pid" ]] || return 0
    sleep 0.1
  done
  [[ ! -e "/proc/$pid" ]]
}

# Stops PID (which is NAME) with SIGTERM, then SIGKILL after SECONDS.
stop_pid() {
  local pid="$1" name="$2" seconds="$3"
  kill -TERM "$pid" 2>/dev/null || return 0
  wait_exit "$pid" "$seconds" && return 0
  say "$name (pid $pid) ignored SIGTERM for ${seconds}s; killing it"
  kill -KILL "$pid" 2>/dev/null || true
  wait_exit "$pid" 2 || true
}

node_state() { timeout 5 sinfo -h -o %T 2>/dev/null | head -n1 | tr -d ' *~#'; }

do_stop() {
  local ctld slurmd munged jobs i
  ctld="$(pid_of "$state/slurmctld.pid" slurmctld)" || ctld=""
  slurmd="$(pid_of "$state/slurmd.pid" slurmd)" || slurmd=""
  munged="$(pid_of "$state/munged.pid" munged)" || munged=""
  if [[ -n "$ctld" ]]; then
    # Jobs left running (a sweep that failed half-way) would outlive slurmd: cancel them first.
    jobs="$(timeout 5 squeue -h -o %i 2>/dev/null | tr '\n' ' ')" || jobs=""
    if [[ -n "${jobs// /}" ]]; then
      say "cancelling jobs $jobs"
      # shellcheck disable=SC2086
      timeout 10 scancel $jobs 2>/dev/null || true
      for ((i = 0; i < 100; i++)); do
        [[ -z "$(timeout 5 squeue -h -o %i 2>/dev/null)" ]] && break
        sleep 0.1
      done
    fi
    # Stops the controller and the node daemon together (2-3 s).
    timeout 10 scontrol shutdown >/dev/null 2>&1 || true
    wait_exit "$ctld" 10 || stop_pid "$ctld" slurmctld 5
  fi
  if [[ -n "$slurmd" ]]; then
    wait_exit "$slurmd" 5 || stop_pid "$slurmd" slurmd 5
  fi
  if [[ -n "$munged" ]]; then
    stop_pid "$munged" munged 5
  fi
  rm -f "$state/munged.pid"
  [[ -z "$ctld$slurmd$munged" ]] || say "stopped${ctld:+ slurmctld ($ctld)}${slurmd:+ slurmd ($slurmd)}${munged:+ munged ($munged)}"
}

# `start` could not bring the cluster up: what the logs say, stop what it started, status 3.
give_up() {
  say "cannot start a SLURM cluster here: $*"
  local log
  for log in "$state/munged.stderr" "$state/slurmctld.stderr" "$state/slurmctld.log" \
             "$state/slurmd.stderr" "$state/slurmd.log"; do
    if [[ -s "$log" ]]; then
      say "last lines of $log:"
      tail -n 5 "$log" | sed 's/^/    /' >&2
    fi
  done
  do_stop
  exit 3
}

left() { echo $((deadline - SECONDS)); }

do_start() {
  deadline=$((SECONDS + START_SECONDS))
  [[ "$(id -u)" -eq 0 ]] || { say "needs root (it starts munged, slurmctld and slurmd)"; exit 3; }
  local tool
  for tool in /usr/sbin/munged /usr/bin/munge /usr/sbin/slurmctld /usr/sbin/slurmd \
              /usr/bin/sinfo /usr/bin/srun /usr/bin/scontrol /usr/bin/squeue /usr/bin/scancel; do
    [[ -x "$tool" ]] || { say "$tool is missing (scripts/install-deps.sh --with-slurm installs it)"; exit 1; }
  done
  local ctld slurmd
  ctld="$(pid_of "$state/slurmctld.pid" slurmctld)" || ctld=""
  slurmd="$(pid_of "$state/slurmd.pid" slurmd)" || slurmd=""
  if [[ -n "$ctld" && -n "$slurmd" ]]; then
    # Started before from this STATE_DIR: leave it (and its jobs) alone if the node answers.
    local now
    now="$(node_state)" || now=""
    case "$now" in
      idle | mix* | alloc* | comp*)
        say "already running from $state (slurmctld $ctld, slurmd $slurmd; node $now)"
        echo "export SLURM_CONF=$conf"
        return 0 ;;
    esac
    give_up "the cluster started before from $state does not answer (node state: ${now:-none}); stopped it, run start again"
  fi
  [[ -z "$ctld$slurmd" ]] || give_up "only half of the cluster started before from $state is running; stopped it, run start again"
  # Another cluster's daemons would hold SLURM's ports (6817, 6818): do not fight them.
  local other
  for other in slurmctld slurmd; do
    if pgrep -x "$other" >/dev/null 2>&1; then
      say "cannot start a SLURM cluster here: a $other is already running (pid $(pgrep -x "$other" | tr '\n' ' '| sed 's/ $//')), not ours"
      exit 3
    fi
  done

  local host cpus mem_kb mem_mb
  host="$(hostname -s)"
  cpus="$(nproc)"
  mem_kb="$(awk '/^MemTotal:/ {print $2}' /proc/meminfo)"
  mem_mb=$((mem_kb / 1024 / 2))  # below what slurmd detects, or the node drains
  mkdir -p "$state/state" "$state/spool"
  rm -f "$state"/slurmctld.log "$state"/slurmd.log "$state"/*.stderr
  cat > "$conf" <<EOF
# Written by scripts/slurm-local.sh for a single-node cluster on $host; SLURM_CONF=$conf
ClusterName=local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MinJobAge=3600
StateSaveLocation=$state/state
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

  # munge: reuse a munged that already answers (and leave it running); else start one as the
  # munge user (as root it refuses: "Logfile is insecure") and remember its pid.
  if munge -n >/dev/null 2>&1; then
    say "using the munged already running here"
  else
    [[ -r /etc/munge/munge.key ]] || give_up "/etc/munge/munge.key is missing (the munge package creates it)"
    install -d -o munge -g munge -m 0755 /run/munge
    runuser -u munge -- /usr/sbin/munged 2> "$state/munged.stderr" || give_up "munged did not start"
    local pid="" i
    for ((i = 0; i < 50; i++)); do
      pid="$(pid_of /run/munge/munged.pid munged)" && break
      sleep 0.1
    done
    [[ -n "$pid" ]] || give_up "munged wrote no pid file"
    echo "$pid" > "$state/munged.pid"
    until munge -n >/dev/null 2>&1; do
      ((SECONDS < deadline)) || give_up "munged (pid $pid) does not answer"
      sleep 0.1
    done
  fi

  # Both daemonise; their pid files in STATE_DIR are what `stop` stops.
  /usr/sbin/slurmctld 2> "$state/slurmctld.stderr" || give_up "slurmctld exited with status $?"
  /usr/sbin/slurmd 2> "$state/slurmd.stderr" || give_up "slurmd exited with status $?"
  local node=""
  while :; do
    node="$(node_state)" || node=""
    [[ "$node" == idle ]] && break
    # A node SLURM finds invalid or drains (memory, CPUs) does not come back by itself.
    if [[ "$node" == inval || "$node" == drain* ]]; then
      give_up "the node is $node: $(timeout 5 sinfo -h -N -o %E 2>/dev/null | head -n1)"
    fi
    ((SECONDS < deadline)) || give_up "the node is not idle after ${START_SECONDS}s (state: ${node:-no answer from slurmctld})"
    pid_of "$state/slurmctld.pid" slurmctld >/dev/null || [[ ! -s "$state/slurmctld.pid" ]] ||
      give_up "slurmctld exited"
    pid_of "$state/slurmd.pid" slurmd >/dev/null || [[ ! -s "$state/slurmd.pid" ]] || give_up "slurmd exited"
    sleep 0.2
  done
  # The node is idle; one job confirms that it runs jobs (about a second).
  local budget
  budget="$(left)"
  ((budget >= 5)) || budget=5
  timeout "$budget" srun -n1 -t 1 -J slurm-local-check true > "$state/srun.stderr" 2>&1 ||
    give_up "the node is idle but a first job (srun -n1 true) did not run within ${budget}s: $(tail -n1 "$state/srun.stderr")"
  say "cluster up in ${SECONDS}s: node $host idle, $cpus CPUs, $mem_mb MB, partition debug"
  echo "export SLURM_CONF=$conf"
}

do_status() {
  local ctld slurmd munged up=1
  if ctld="$(pid_of "$state/slurmctld.pid" slurmctld)"; then echo "slurmctld: running (pid $ctld)"; else echo "slurmctld: not running"; up=0; fi
  if slurmd="$(pid_of "$state/slurmd.pid" slurmd)"; then echo "slurmd: running (pid $slurmd)"; else echo "slurmd: not running"; fi
  if munged="$(pid_of "$state/munged.pid" munged)"; then
    echo "munged: running (pid $munged, started here)"
  elif munge -n >/dev/null 2>&1; then
    echo "munged: running (not started here)"
  else
    echo "munged: not running"
  fi
  if ((up)) && timeout 5 sinfo -h -o "node %N: %T, %c CPUs, %m MB, partition %P" 2>/dev/null; then
    echo "jobs queued or running: $(timeout 5 squeue -h -o %i 2>/dev/null | wc -l)"
    echo "export SLURM_CONF=$conf"
    return 0
  fi
  return 1
}

case "$command" in
  start) do_start ;;
  stop) do_stop ;;
  status) do_status ;;
esac
