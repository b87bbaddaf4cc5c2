#!/usr/bin/env bash
# A throwaway single-node Slurm 22.05 cluster for tests.
#
#   tests/services/slurm.sh start DIR   munged (only if none runs), slurmctld and slurmd with their
#                                       config, state, logs and pid files under DIR; waits until the
#                                       node is idle; writes DIR/env
#   tests/services/slurm.sh stop DIR    cancels the cluster's jobs, stops slurmd and slurmctld (and
#                                       munged if start started it) by their pid files; idempotent
#
# Root only (the daemons run as root, munged as munge); installs nothing (deploy/setup-debian.sh
# installs slurm-wlm and munge). DIR/env:
#   SLURM_CONF=DIR/etc/slurm.conf           every client command (sbatch, squeue, ...) needs it
#   DLCC_TEST_SLURM_PARTITION=debug
#   DLCC_TEST_SLURM_CPUS=8
# The node declares DLCC_TEST_SLURM_CPUS CPUs (default 8; SlurmdParameters=config_overrides) so
# that 8 one-CPU tasks run at once on a 2-core machine. Ports: the first free pair of
# (6817, 6818), (6827, 6828), ... for slurmctld and slurmd. Only one such cluster per machine at a
# time: slurmd takes the machine's short host name as its node name.
#
# ---------------------------------------------------------------------------------------------
# What Slurm 22.05.8 prints on this cluster (each line below copied from a real run on this
# machine kind; for the Slurm executor's parser). Job 1 is
#   sbatch --parsable --array=0-3 --wrap 'sleep 8; echo $SLURM_ARRAY_TASK_ID > DIR/out.$SLURM_ARRAY_TASK_ID'
# and sbatch prints the bare id: "1". A missing script file fails at submission instead: sbatch
# exits 1, "sbatch: error: Unable to open file DIR/nonexistent.sh", and prints no id.
#
# Array task ids. While the whole array is pending it is ONE record; each task that starts is split
# off with a new JobId of its own, and the last task to start keeps the array's id. JobIds of tasks
# interleave with other submissions (array 6 got 8..13, 15, 16, 18 while 14 and 17 were other
# jobs), so never derive them: key on ArrayJobId + ArrayTaskId (squeue %F and %K). In the batch
# job the environment has SLURM_ARRAY_JOB_ID=1 SLURM_ARRAY_TASK_ID=1 SLURM_JOB_ID=1 (task 1 of
# array 0-1, which kept the array's id) and SLURM_ARRAY_TASK_COUNT/MIN/MAX/STEP.
#
# squeue -h -o '%i %T'   (default filter: pending, running, completing, ... only; finished tasks
#                        need -t all, and stay listed until MinJobAge = 600 s here, 300 by default)
#   all pending       1_[0-3] PENDING
#   partly started    6_[6-9] PENDING      (with %r: Resources; on a fresh submission: None)
#                     6_0 RUNNING ... 6_5 RUNNING
#   running           1_0 RUNNING / 1_1 RUNNING / 1_2 RUNNING / 1_3 RUNNING   (8 CPUs: all 4 at once)
#   -r expands pending ranges, one line a task: 2_0 PENDING ... 2_9 PENDING
#   %A|%F|%K (job id | array job id | task id), with -r:  2_3|2|2|3|PENDING (not yet split: %A=2)
#                                                   split: 4|1|2|1_2|RUNNING is %A|%F|%K|%i|%T
#   squeue -h -t all -o '%i %T' after the run (lines come unsorted):
#     1_2 CANCELLED / 1_0 COMPLETED / 1_1 COMPLETED / 1_3 COMPLETED
#     5_0 COMPLETED / 5_1 FAILED               (%r: NonZeroExitCode)
#     14_0 FAILED                              (%r: JobLaunchFailure)
#     1_0 TIMEOUT                              (%r: TimeLimit)
#     24_0 NODE_FAIL                           (%r: NodeDown)
#     2_[0-8] CANCELLED                        (a whole pending array cancelled: one record)
#   squeue -j ID of a finished (not purged) job without -t all prints nothing, exit 0; of a purged or
#   unknown id: "slurm_load_jobs error: Invalid job id specified", exit 1.
#
# scontrol -o show job ID   one line per record, "Key=Value" separated by spaces; for an array id
# every task's record, the array's own record first, then the others by falling JobId; ID_N gives
# that task only. Fields of note (abridged, in their order):
#   JobId=1 ArrayJobId=1 ArrayTaskId=0-3 JobName=wrap ... JobState=PENDING Reason=None ...
#     Requeue=1 Restarts=0 BatchFlag=1 Reboot=0 ExitCode=0:0 RunTime=00:00:00 ...
#     StartTime=Unknown EndTime=Unknown ... NodeList= ... StdOut=/tmp/slt/slurm-1_4294967294.out
#     (pending; 4294967294 is NO_VAL standing for %a: the file names are only right once split)
#   JobId=1 ArrayJobId=1 ArrayTaskId=3 ... JobState=RUNNING Reason=None ... ExitCode=0:0 ...
#     StdErr=/tmp/slt/slurm-1_3.out StdIn=/dev/null StdOut=/tmp/slt/slurm-1_3.out Power=
#   JobId=4 ArrayJobId=1 ArrayTaskId=2 ... JobState=RUNNING ...  (split-off tasks 0-2: JobId 2, 3, 4)
# ExitCode=STATUS:SIGNAL. Seen:
#   COMPLETED  Reason=None              ExitCode=0:0
#   FAILED     Reason=NonZeroExitCode   ExitCode=1:0 / 2:0   (the batch script's exit status)
#   CANCELLED  Reason=None              ExitCode=0:15        (`scancel 1_2` on a running task)
#   TIMEOUT    Reason=TimeLimit         ExitCode=0:15        (--time=1, killed after about 87 s)
#   NODE_FAIL  Reason=NodeDown          ExitCode=0:15        (node set DOWN; job had --no-requeue)
#   FAILED     Reason=JobLaunchFailure  ExitCode=0:53        (stdout file could not be opened:
#              -o /nonexistent/dir/x.out, or --chdir to a missing folder, which puts slurm-%A_%a.out
#              there); the script never runs
# The jobcomp file (JobCompLoc) says ExitCode=0:0 for the cancelled task: trust scontrol.
#
# Missing spec file: a batch script `exec cat "$spec"` whose spec.1.json does not exist runs and
# fails like any other non-zero exit: 5_1 FAILED, Reason=NonZeroExitCode, ExitCode=1:0, and its
# output file has "cat: /tmp/slt/spec.1.json: No such file or directory". Nothing at submission
# time checks files the script reads.
#
# Cancel. `scancel 1_2` of a running task: exit 0, the task becomes CANCELLED (0:15) within 1 s,
# the others run on. `scancel 2_9` of a task still inside the pending array's record removes the
# index from the record (ArrayTaskId=0-8): afterwards `scontrol -o show job 2_9` says
# "Job 2_9 not found" (exit 1) and no record says it was cancelled.
#
# Requeue of one task works. `scontrol requeue 19_1` (running): exit 0, at once
#   19_1 PENDING BeginTime   and scontrol: JobState=PENDING Reason=BeginTime Restarts=1
#   EligibleTime = now + 120 s (Slurm holds a requeued job 2 minutes); `scontrol update
#   jobid=19_1 StartTime=now` makes it run at once. A finished task (COMPLETED) requeues too
#   (PENDING, Restarts=1). A pending task refuses: "19_0: Job is pending execution", exit 1;
#   `scontrol requeue 19` with a pending task among them requeues the others and exits 1.
# Node failure (`scontrol update nodename=vm state=down reason=test` while two 2-task arrays ran): with the
#   default Requeue=1 the tasks go back to PENDING Reason=BeginTime Restarts=1 (never NODE_FAIL);
#   with sbatch --no-requeue they end NODE_FAIL Reason=NodeDown ExitCode=0:15. (ReturnToService=2:
#   the node is idle again once slurmd re-registers, here within 2 s.)
# Unknown or purged id: `scontrol -o show job 99999` prints
#   "slurm_load_jobs error: Invalid job id specified", exit 1.
# sacct does not work (no slurmdbd). Scheduling latency here: about 1-2 s from sbatch to RUNNING.
# ---------------------------------------------------------------------------------------------
set -euo pipefail

usage() { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
cmd=$1
mkdir -p "$2"
dir=$(cd "$2" && pwd)
conf=$dir/etc/slurm.conf
export SLURM_CONF=$conf
cpus=${DLCC_TEST_SLURM_CPUS:-8}

port_busy() { (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }

# The PID in pid file $1 if that process runs and its command is $2.
live_pid() {
  local pid
  [ -f "$1" ] || return 1
  pid=$(head -n 1 "$1" | tr -dc 0-9)
  [ -n "$pid" ] && [ -d "/proc/$pid" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$2" ] && echo "$pid"
}

stop_pid() {  # $1 pid file, $2 command name
  local pid
  pid=$(live_pid "$1" "$2") || return 0
  kill -TERM "$pid" 2>/dev/null || true
  for _ in $(seq 100); do [ -d "/proc/$pid" ] || return 0; sleep 0.1; done
  kill -KILL "$pid" 2>/dev/null || true
}

start() {
  [ "$(id -u)" -eq 0 ] || { echo "slurm.sh: run as root" >&2; exit 1; }
  for c in slurmctld slurmd sinfo munged; do
    command -v "$c" >/dev/null 2>&1 || [ -x "/usr/sbin/$c" ] \
      || { echo "slurm.sh: $c missing; run deploy/setup-debian.sh (slurm-wlm, munge)" >&2; exit 1; }
  done
  if live_pid "$dir/run/slurmctld.pid" slurmctld >/dev/null && live_pid "$dir/run/slurmd.pid" slurmd >/dev/null; then
    echo "slurm.sh: the cluster in $dir is already running"; return 0
  fi
  stop_pid "$dir/run/slurmd.pid" slurmd
  stop_pid "$dir/run/slurmctld.pid" slurmctld
  rm -rf "${dir:?}/etc" "${dir:?}/state" "${dir:?}/log" "${dir:?}/env"
  mkdir -p "$dir/etc" "$dir/state/ctld" "$dir/state/d" "$dir/run" "$dir/log"

  # munge: the one the machine runs, or ours.
  if ! munge -n >/dev/null 2>&1; then
    mkdir -p /run/munge && chown munge:munge /run/munge && chmod 755 /run/munge
    if [ ! -s /etc/munge/munge.key ]; then
      mungekey --create --keyfile=/etc/munge/munge.key 2>/dev/null \
        || dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
      chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
    fi
    runuser -u munge -- /usr/sbin/munged
    for _ in $(seq 50); do munge -n >/dev/null 2>&1 && break; sleep 0.1; done
    munge -n >/dev/null || { echo "slurm.sh: munged did not start" >&2; exit 1; }
    cp /run/munge/munged.pid "$dir/run/munged.started"
  else
    rm -f "$dir/run/munged.started"
  fi

  local host node ctld_port d_port
  host=$(hostname -s)
  # "NodeName=vm CPUs=2 Boards=1 SocketsPerBoard=1 CoresPerSocket=2 ThreadsPerCore=1 RealMemory=24104"
  node=$(slurmd -C | head -n 1)
  node=$(echo "$node" | sed -E "s/CPUs=[0-9]+/CPUs=$cpus/; s/Boards=[0-9]+/Boards=1/; \
    s/SocketsPerBoard=[0-9]+/SocketsPerBoard=1/; s/CoresPerSocket=[0-9]+/CoresPerSocket=$cpus/; \
    s/ThreadsPerCore=[0-9]+/ThreadsPerCore=1/")
  ctld_port=6817
  while port_busy "$ctld_port" || port_busy "$((ctld_port + 1))"; do
    ctld_port=$((ctld_port + 10))
    [ "$ctld_port" -lt 7817 ] || { echo "slurm.sh: no free port pair" >&2; exit 1; }
  done
  d_port=$((ctld_port + 1))

  cat > "$conf" <<CONF
# Written by tests/services/slurm.sh: a throwaway single-node cluster.
ClusterName=dlcctest
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
SlurmdParameters=config_overrides
ReturnToService=2
MinJobAge=600
StateSaveLocation=$dir/state/ctld
SlurmdSpoolDir=$dir/state/d
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
$node State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF

  slurmctld -c -f "$conf"
  slurmd -f "$conf"
  local state=""
  for _ in $(seq 600); do
    state=$(sinfo -h -o %T 2>/dev/null | head -n 1 || true)
    [ "$state" = idle ] && break
    sleep 0.1
  done
  if [ "$state" != idle ]; then
    echo "slurm.sh: the node is '$state', not idle, after 60 s" >&2
    tail -n 20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 || true
    exit 1
  fi
  cat > "$dir/env.tmp" <<ENV
SLURM_CONF=$conf
DLCC_TEST_SLURM_PARTITION=debug
DLCC_TEST_SLURM_CPUS=$cpus
ENV
  mv "$dir/env.tmp" "$dir/env"
  echo "slurm.sh: Slurm $(sinfo -V | awk '{print $2}') node $host ($cpus CPUs) idle, ports $ctld_port/$d_port, config $conf"
}

stop() {
  rm -f "$dir/env"
  if live_pid "$dir/run/slurmctld.pid" slurmctld >/dev/null; then
    # Cancel what still runs so that no slurmstepd outlives the cluster.
    timeout 10 scancel --partition=debug >/dev/null 2>&1 || true
    for _ in $(seq 100); do
      [ -z "$(timeout 5 squeue -h -t running,completing -o %i 2>/dev/null || true)" ] && break
      sleep 0.1
    done
  fi
  stop_pid "$dir/run/slurmd.pid" slurmd
  stop_pid "$dir/run/slurmctld.pid" slurmctld
  if [ -f "$dir/run/munged.started" ]; then
    stop_pid "$dir/run/munged.started" munged
    rm -f "$dir/run/munged.started"
  fi
  echo "slurm.sh: stopped (if it was running) the cluster in $dir"
}

case $cmd in
  start) start ;;
  stop) stop ;;
  *) usage ;;
esac
