#!/bin/bash
# Smoke test of the one-node test cluster (tests/slurm/cluster.sh), and a record of the job states and
# reasons squeue/scontrol report, which the Slurm backend of runoutd maps to its own (docs/slurm-test-cluster.md).
#
#   tests/slurm/smoke.sh            exit 0: all checks held; 1: a check failed; 77: Slurm cannot start here
#
# RUNOUT_SLURM_REQUIRED=1 turns "cannot start" into a failure (exit 1): where Slurm is known to be
# installable (CI after deploy/setup.sh), a broken slurm.conf of ours must not pass as a skip.
#
# Checks: a 20-task `sbatch --array` sweep completes (every task COMPLETED, exit 0, its own output); a job
# exiting 3 is FAILED; `scancel` of a running job gives CANCELLED; a job over its time limit gives TIMEOUT;
# after `kill -9` of slurmd the node goes NOT_RESPONDING then DOWN within bounds and a running job is ended
# (NODE_FAIL) or requeued; a restarted slurmd brings the node back to idle. Every observed state is printed.

set -u
set -o pipefail
here=$(cd "$(dirname "$0")" && pwd)
dir=$(mktemp -d /tmp/runout-slurm-smoke.XXXXXX)
work=$dir/jobs
failures=0

cleanup() {
  "$here/cluster.sh" stop --dir "$dir" >/dev/null 2>&1
  if [[ $failures -eq 0 ]]; then rm -rf "$dir"; else echo "smoke: logs kept in $dir/log"; fi
}
trap cleanup EXIT

if ! out=$("$here/cluster.sh" start --dir "$dir" 2>&1); then
  reason=$(grep -m1 'cannot start:' <<<"$out" | sed 's/.*cannot start: //')
  echo "Slurm cannot start here: ${reason:-unknown (cluster.sh start failed)}"
  mapfile -t outl <<<"$out"
  printf "  | %s\n" "${outl[@]}"
  [[ ${RUNOUT_SLURM_REQUIRED:-0} == 1 ]] && { echo "smoke: RUNOUT_SLURM_REQUIRED=1, so this is a failure"; exit 1; }
  exit 77
fi
export SLURM_CONF=$dir/slurm.conf
mkdir -p "$work"
cd "$work" || exit 1
t_start=$SECONDS

check() { # check DESCRIPTION CONDITION-COMMAND...
  local what=$1
  shift
  if "$@"; then echo "ok   $what"; else echo "FAIL $what"; failures=$((failures + 1)); fi
}
# One field of `scontrol show job -o`, e.g. field 12 JobState.
field() { scontrol show job -o "$1" 2>/dev/null | head -n 1 | tr ' ' '\n' | sed -n "s/^$2=//p"; }
# Waits up to $2 s until job $1 has JobState $3 (a regex); prints the elapsed seconds.
wait_state() {
  local t0=$SECONDS
  while ((SECONDS - t0 < $2)); do
    [[ $(field "$1" JobState) =~ ^($3)$ ]] && { echo $((SECONDS - t0)); return 0; }
    sleep 0.5
  done
  echo $((SECONDS - t0))
  return 1
}
show() { echo "     scontrol: $(scontrol show job -o "$1" | tr ' ' '\n' | grep -E '^(JobState|Reason|ExitCode|Restarts|Requeue|RunTime|TimeLimit)=' | tr '\n' ' ')"; }
sq() { echo "     squeue:   $(squeue -h -j "$1" -o '%i %T %r' 2>&1 | tr '\n' ';')"; }

echo "== time limit job (runs alongside, Slurm's limits are in whole minutes)"
tl=$(sbatch --parsable --time=1 --wrap 'sleep 600') || exit 1

echo "== sweep: sbatch --array=0-19"
# shellcheck disable=SC2016 # expanded by the job's shell, not ours
arr=$(sbatch --parsable --array=0-19 -o "$work/arr-%a.out" --wrap 'echo task=$SLURM_ARRAY_TASK_ID; sleep 1') || exit 1
declare -A seen=()
t0=$SECONDS
while ((SECONDS - t0 < 180)); do
  lines=$(squeue -h -j "$arr" -o '%T %r' 2>/dev/null)
  [[ -z $lines ]] && break
  while read -r st rs; do seen["$st $rs"]=1; done <<<"$lines"
  sleep 0.3
done
echo "     squeue (state reason) seen while the sweep ran: ${!seen[*]}"
echo "     sweep took $((SECONDS - t0)) s"
n_ok=0
for i in $(seq 0 19); do
  st=$(field "${arr}_$i" JobState)
  ec=$(field "${arr}_$i" ExitCode)
  [[ $st == COMPLETED && $ec == 0:0 && $(cat "$work/arr-$i.out" 2>/dev/null) == "task=$i" ]] && n_ok=$((n_ok + 1))
done
check "sweep: 20 of 20 tasks COMPLETED, exit 0:0, own output (got $n_ok)" test "$n_ok" -eq 20
show "${arr}_0"

echo "== a job that exits 3"
bad=$(sbatch --parsable --wrap 'exit 3')
wait_state "$bad" 30 'FAILED|COMPLETED' >/dev/null
show "$bad"
check "exit 3: JobState=FAILED ExitCode=3:0" test "$(field "$bad" JobState) $(field "$bad" ExitCode)" = "FAILED 3:0"

echo "== scancel of a running job"
c=$(sbatch --parsable --wrap 'sleep 600')
wait_state "$c" 30 RUNNING >/dev/null
sq "$c"
scancel "$c"
dt=$(wait_state "$c" 30 CANCELLED)
show "$c"
sq "$c"
check "scancel: JobState=CANCELLED within ${dt} s" test "$(field "$c" JobState)" = CANCELLED
cp=$(sbatch --parsable --hold --wrap 'true')
scancel "$cp"
wait_state "$cp" 10 CANCELLED >/dev/null
echo "     (a held pending job, scancelled:)"
show "$cp"

echo "== time limit (submitted at the start with --time=1)"
dt=$(wait_state "$tl" 150 'TIMEOUT|FAILED|CANCELLED|COMPLETED')
show "$tl"
check "time limit: JobState=TIMEOUT (after $((SECONDS - t_start)) s from submit)" test "$(field "$tl" JobState)" = TIMEOUT

echo "== kill -9 slurmd while jobs run"
nr=$(sbatch --parsable --no-requeue --wrap 'sleep 600')
rq=$(sbatch --parsable --requeue --wrap 'sleep 600')
wait_state "$nr" 30 RUNNING >/dev/null
wait_state "$rq" 30 RUNNING >/dev/null
sq "$nr"
sq "$rq"
kill -KILL "$(cat "$dir/run/slurmd.pid")"
t0=$SECONDS
t_nr="" t_down="" last=""
while ((SECONDS - t0 < 120)); do
  ns=$(sinfo -h -N -o %T | head -n 1)
  if [[ $ns != "$last" ]]; then
    echo "     t=$((SECONDS - t0)) s node=$ns reason='$(sinfo -h -N -o %E | head -n 1)' no-requeue job: $(field "$nr" JobState)/$(field "$nr" Reason) requeue job: $(field "$rq" JobState)/$(field "$rq" Reason)"
    last=$ns
  fi
  [[ -z $t_nr && $ns == *'*' ]] && t_nr=$((SECONDS - t0))
  if [[ $ns == down* ]]; then t_down=$((SECONDS - t0)); break; fi
  sleep 0.5
done
sleep 2
show "$nr"
sq "$nr"
show "$rq"
sq "$rq"
echo "     NOT_RESPONDING (sinfo state with '*') after ${t_nr:-never} s, DOWN after ${t_down:-never} s (SlurmdTimeout=$(scontrol show config | sed -n 's/^SlurmdTimeout *= *//p'))"
check "killed slurmd: node DOWN within 120 s" test -n "$t_down"
check "killed slurmd: --no-requeue job NODE_FAIL" test "$(field "$nr" JobState)" = NODE_FAIL
check "killed slurmd: --requeue job back to PENDING with Restarts=1" \
  test "$(field "$rq" JobState) $(field "$rq" Restarts)" = "PENDING 1"

echo "== restart slurmd (ReturnToService=2)"
slurmd -f "$SLURM_CONF" >>"$dir/log/slurmd.stderr.log" 2>&1
t0=$SECONDS
while ((SECONDS - t0 < 60)); do
  ns=$(sinfo -h -N -o %T | head -n 1)
  [[ $ns == idle || $ns == mixed || $ns == allocated ]] && break
  sleep 0.5
done
echo "     node=$ns after $((SECONDS - t0)) s"
check "restarted slurmd: node usable again" test "$ns" = idle -o "$ns" = mixed -o "$ns" = allocated
# A requeued batch job is held until its EligibleTime (Slurm sets it about 2 min ahead, past the lifetime
# of the old job credential); we do not wait for it to run again.
show "$rq"
echo "     requeued job EligibleTime=$(field "$rq" EligibleTime), now $(date +%FT%T)"
scancel "$rq"
wait_state "$rq" 30 CANCELLED >/dev/null

echo "== stop"
"$here/cluster.sh" stop --dir "$dir"
left=$(pgrep -x -d ' ' slurmctld; pgrep -x -d ' ' slurmd)
for p in $left; do
  tr '\0' '\n' 2>/dev/null </proc/"$p"/environ | grep -qx "SLURM_CONF=$dir/slurm.conf" && echo "FAIL left running: $p" && failures=$((failures + 1))
done
echo "smoke: $failures failure(s), $((SECONDS - t_start)) s"
[[ $failures -eq 0 ]]
