#!/bin/bash
# A one-node Slurm cluster on this machine, for the tests of runoutd's Slurm backend (issue 14).
#
#   tests/slurm/cluster.sh start  [--dir DIR] [--timeout SECONDS]
#   tests/slurm/cluster.sh status --dir DIR
#   tests/slurm/cluster.sh stop   --dir DIR
#
# Everything the cluster owns lives under DIR: slurm.conf, a munge key and munged socket of our own, state,
# spool, log and pid files. The Debian packages' system daemons (/etc/init.d/munge, slurmctld, slurmd) are
# never started and /etc/slurm, /etc/munge are never read: the client commands find the cluster through
# SLURM_CONF=DIR/slurm.conf (`start` writes DIR/env.sh to source) and slurm.conf's AuthInfo names our munged
# socket. Why not the system munged and /etc/slurm/slurm.conf: a test must not depend on, nor disturb, a
# Slurm or munge the machine may already run, and two test runs must be able to coexist.
#
# `start` installs slurmctld, slurmd, slurm-client and munge when missing (Debian 12, root), starts munged,
# slurmctld and slurmd, and waits (bounded) until sinfo shows the node idle. When Slurm cannot start it prints
# "cluster.sh: cannot start: <reason>" and the log tail, stops what it started and exits 2 (1 for usage).
# `stop` kills exactly the processes named by DIR's pid files (plus the job step daemons and job processes
# carrying this cluster's SLURM_CONF) and removes nothing outside DIR; DIR itself is left for inspection
# (`rm -rf DIR` when done). `status` prints sinfo and squeue.
#
# Environment: RUNOUT_SLURM_DIR is the default for --dir; RUNOUT_SLURM_SLURMD_TIMEOUT (default 10 s) is
# SlurmdTimeout, low so that a killed slurmd is seen DOWN within a test's patience;
# RUNOUT_SLURM_SCHEDULER_PARAMETERS, when set, becomes SchedulerParameters (e.g. batch_sched_delay=0 for
# faster turnover of short jobs; unset, Slurm's defaults hold, as on a typical production cluster).

set -u
set -o pipefail

prog=cluster.sh
cmd=${1:-}
[[ $# -gt 0 ]] && shift
dir=${RUNOUT_SLURM_DIR:-}
timeout_s=60
while [[ $# -gt 0 ]]; do
  case $1 in
    --dir) dir=${2:?--dir needs a value}; shift 2 ;;
    --dir=*) dir=${1#--dir=}; shift ;;
    --timeout) timeout_s=${2:?--timeout needs a value}; shift 2 ;;
    *) echo "$prog: unknown argument '$1'" >&2; exit 1 ;;
  esac
done

usage() { echo "usage: $prog start|stop|status [--dir DIR] [--timeout SECONDS]" >&2; exit 1; }

# Prints the reason, the tail of every log under DIR, stops what was started, exits 2.
cannot_start() {
  echo "$prog: cannot start: $1" >&2
  if [[ -n ${dir:-} && -d $dir/log ]]; then
    local f
    for f in "$dir"/log/*.log; do
      [[ -s $f ]] || continue
      echo "---- tail of $f" >&2
      tail -n 15 "$f" >&2
    done
  fi
  [[ -n ${dir:-} && -d $dir ]] && stop_cluster >/dev/null 2>&1
  exit 2
}

need_packages() {
  local missing=() p
  for p in slurmctld slurmd slurm-client munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  [[ ${#missing[@]} -eq 0 ]] && return 0
  [[ $(id -u) -eq 0 ]] || cannot_start "packages missing (${missing[*]}) and not root to install them"
  command -v apt-get >/dev/null || cannot_start "packages missing (${missing[*]}) and no apt-get"
  echo "$prog: installing ${missing[*]}" >&2
  # The packages' postinst runs `invoke-rc.d munge|slurmctld|slurmd start`. Without systemd that runs the
  # SysV script unless /usr/sbin/policy-rc.d forbids it (Docker images ship one that exits 101). Where there
  # is none we put one in place for the install only, so that no system munged is left running outside our
  # control; rejected: stopping the daemons afterwards (a window in which they run, and which pid is ours?).
  local own_policy=0
  if [[ ! -e /usr/sbin/policy-rc.d ]]; then
    printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d && chmod 755 /usr/sbin/policy-rc.d && own_policy=1
  fi
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
    -o DPkg::Lock::Timeout=300 "${missing[@]}" >"$dir/log/apt-get.log" 2>&1
  local rc=$?
  [[ $own_policy -eq 1 ]] && rm -f /usr/sbin/policy-rc.d
  [[ $rc -eq 0 ]] || cannot_start "apt-get install ${missing[*]} failed (rc $rc, see $dir/log/apt-get.log)"
}

free_port() {
  /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'
}

pid_alive() { [[ -s $1 ]] && kill -0 "$(cat "$1")" 2>/dev/null; }

# Waits up to $2 seconds for the command "$3..." to succeed; gives up early once the daemon whose pid file
# is $1 has written it and died (a fatal config error shows at once, not after the whole timeout).
wait_for() {
  local pidfile=$1 limit=$2
  shift 2
  local t0=$SECONDS
  while ((SECONDS - t0 < limit)); do
    "$@" >/dev/null 2>&1 && return 0
    if [[ -s $pidfile ]] && ! pid_alive "$pidfile"; then return 1; fi
    sleep 0.5
  done
  return 1
}

write_conf() {
  local node cpus realmem ctld_port slurmd_port slurmd_timeout
  node=$(hostname -s)
  # slurmd -C reads the machine; RealMemory must not exceed what slurmd finds or the node is set INVALID.
  local hw
  hw=$(slurmd -C 2>/dev/null | head -n 1) || cannot_start "slurmd -C failed"
  cpus=$(sed -n 's/.* CPUs=\([0-9]*\).*/\1/p' <<<"$hw")
  realmem=$(sed -n 's/.* RealMemory=\([0-9]*\).*/\1/p' <<<"$hw")
  [[ -n $cpus && -n $realmem ]] || cannot_start "cannot parse 'slurmd -C': $hw"
  # Full -C line minus NodeName and UpTime: Boards/Sockets/Cores/Threads must agree with what slurmd sees.
  local topo
  topo=${hw#NodeName=* }
  ctld_port=$(free_port)
  slurmd_port=$(free_port)
  while [[ $slurmd_port == "$ctld_port" ]]; do slurmd_port=$(free_port); done
  slurmd_timeout=${RUNOUT_SLURM_SLURMD_TIMEOUT:-10}
  cat >"$dir/slurm.conf" <<EOF
# Written by tests/slurm/cluster.sh: a one-node test cluster, everything under $dir.
ClusterName=runouttest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig=$dir/plugstack.conf
# No cgroups in a container: track job processes by parent pid, no task binding.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
# No mail on a test machine; the default /bin/mail is absent and logs an error.
MailProg=/bin/true
SwitchType=switch/none
# Accounting off: no slurmdbd, no sacct; the backend must work from squeue/scontrol alone.
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
${RUNOUT_SLURM_SCHEDULER_PARAMETERS:+SchedulerParameters=$RUNOUT_SLURM_SCHEDULER_PARAMETERS}
# Low so that a killed slurmd is noticed within seconds; ReturnToService=2 lets a restarted slurmd rejoin.
SlurmdTimeout=$slurmd_timeout
SlurmctldTimeout=30
ReturnToService=2
InactiveLimit=0
KillWait=5
MinJobAge=300
NodeName=$node NodeAddr=127.0.0.1 $topo State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
  # Our own (empty) plugstack so that no SPANK plugin from /etc/slurm/plugstack.conf.d is loaded.
  : >"$dir/plugstack.conf"
  cat >"$dir/env.sh" <<EOF
export SLURM_CONF=$dir/slurm.conf
EOF
}

start_cluster() {
  [[ -z $dir ]] && dir=$(mktemp -d /tmp/runout-slurm.XXXXXX)
  mkdir -p "$dir" || { echo "$prog: cannot create $dir" >&2; exit 2; }
  dir=$(cd "$dir" && pwd)
  if pid_alive "$dir/run/slurmctld.pid" || pid_alive "$dir/run/slurmd.pid" || pid_alive "$dir/munge/munged.pid"; then
    echo "$prog: a cluster is already running in $dir (stop it first)" >&2
    exit 1
  fi
  # Clients (the submitting user, later an unprivileged service user) must reach the munge socket.
  chmod 755 "$dir"
  mkdir -p "$dir"/{state,spool,log,run,munge}
  chmod 755 "$dir/munge"
  need_packages
  write_conf
  export SLURM_CONF=$dir/slurm.conf

  # munged: our key, socket, pid, seed and log file; it refuses a key readable by others.
  if [[ ! -s $dir/munge/munge.key ]]; then
    mungekey --create --keyfile="$dir/munge/munge.key" 2>"$dir/log/mungekey.log" \
      || cannot_start "mungekey failed"
  fi
  chmod 400 "$dir/munge/munge.key"
  munged --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" \
    --seed-file="$dir/munge/munged.seed" >>"$dir/log/munged.log" 2>&1 || cannot_start "munged failed to start"
  wait_for "$dir/munge/munged.pid" 10 bash -c "munge -n -S '$dir/munge/munge.socket' | unmunge -S '$dir/munge/munge.socket'" \
    || cannot_start "munged does not answer on $dir/munge/munge.socket"

  # -i: ignore (here: absent) saved state. Both daemonize and write their pid files.
  slurmctld -f "$SLURM_CONF" -i >>"$dir/log/slurmctld.stderr.log" 2>&1 || cannot_start "slurmctld exited at once"
  wait_for "$dir/run/slurmctld.pid" "$timeout_s" bash -c "scontrol ping | grep -q 'is UP'" \
    || cannot_start "slurmctld does not answer scontrol ping within ${timeout_s} s"
  slurmd -f "$SLURM_CONF" >>"$dir/log/slurmd.stderr.log" 2>&1 || cannot_start "slurmd exited at once"
  wait_for "$dir/run/slurmd.pid" "$timeout_s" bash -c "sinfo -h -N -o %T | grep -qx idle" \
    || cannot_start "node not idle within ${timeout_s} s (sinfo: $(sinfo -h -N -o '%T %E' 2>&1 | head -n 1))"
  echo "$prog: cluster up in $dir"
  echo "export SLURM_CONF=$dir/slurm.conf"
}

# Processes that carry this cluster's SLURM_CONF and are slurm job step daemons or job processes: slurmd
# starts slurmstepd with its own environment, and jobs inherit the submitter's (sbatch exports SLURM_CONF).
# Matching on our unique conf path means we never touch another cluster's or the system's jobs; the
# SLURM_JOB_ID condition leaves alone a shell of ours that merely exported SLURM_CONF.
our_job_pids() {
  local p env comm
  for p in /proc/[0-9]*; do
    env=$(tr "\\0" "\\n" 2>/dev/null <"$p/environ") || continue
    grep -qx "SLURM_CONF=$dir/slurm.conf" <<<"$env" || continue
    comm=$(cat "$p/comm" 2>/dev/null)
    if [[ $comm == slurmstepd ]] || grep -q '^SLURM_JOB_ID=' <<<"$env"; then
      echo "${p#/proc/}"
    fi
  done
}

kill_pidfile() {
  local f=$1 name=$2 pid
  [[ -s $f ]] || return 0
  pid=$(cat "$f")
  if kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null
    local _
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then kill -KILL "$pid" 2>/dev/null; fi
    echo "$prog: stopped $name (pid $pid)"
  fi
  rm -f "$f"
}

stop_cluster() {
  # slurmd first (it ends its step daemons), then the controller, then munged which both need until the end.
  kill_pidfile "$dir/run/slurmd.pid" slurmd
  kill_pidfile "$dir/run/slurmctld.pid" slurmctld
  local pids
  pids=$(our_job_pids)
  if [[ -n $pids ]]; then
    # shellcheck disable=SC2086
    kill -KILL $pids 2>/dev/null
    echo "$prog: killed leftover job processes: ${pids//$'\n'/ }"
  fi
  kill_pidfile "$dir/munge/munged.pid" munged
}

case $cmd in
  start) start_cluster ;;
  stop | status)
    [[ -n $dir ]] || { echo "$prog: $cmd needs --dir DIR (or RUNOUT_SLURM_DIR)" >&2; exit 1; }
    [[ -d $dir ]] || { echo "$prog: no such directory $dir" >&2; exit 1; }
    dir=$(cd "$dir" && pwd)
    if [[ $cmd == stop ]]; then
      stop_cluster
    else
      export SLURM_CONF=$dir/slurm.conf
      for d in munge/munged run/slurmctld run/slurmd; do
        if pid_alive "$dir/$d.pid"; then echo "${d#*/}: running (pid $(cat "$dir/$d.pid"))"; else echo "${d#*/}: not running"; fi
      done
      sinfo -N -o '%N %T %c %m %E' 2>&1
      squeue -o '%i %j %T %r %M' 2>&1
    fi
    ;;
  *) usage ;;
esac
