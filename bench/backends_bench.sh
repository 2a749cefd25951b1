#!/bin/bash
# The backends' measurement (issue 14): a sweep of N (default 100) small jobs through runoutd with the
# local backend (--jobs = cores), with the remote backend and 3 remote workers on loopback (--cores 1
# each; then again with one of them killed by SIGKILL after N/4 jobs: every job must COMPLETE once), and
# with the Slurm backend on the one-node test cluster (tests/slurm/cluster.sh; Slurm gets the same
# cores), submit-to-first-progress latency and end-to-end time, one JSON line each, and the load average. Not a test: the numbers depend on the machine and on Slurm's scheduler settings (the Slurm
# run uses RUNOUT_SLURM_SCHEDULER_PARAMETERS, default batch_sched_delay=0,sched_min_interval=0; set it to
# "" for Slurm's defaults).
#
#   bench/backends_bench.sh BUILD_DIR [N]
set -u
build=${1:?usage: backends_bench.sh BUILD_DIR [N]}
n=${2:-100}
here=$(cd "$(dirname "$0")" && pwd)
runoutd=$build/server/runoutd
dir=$(mktemp -d /tmp/runout-backends-bench.XXXXXX)
sdir=$(mktemp -d /tmp/runout-slurm-bench.XXXXXX)  # a folder of its own: munged checks its parents' modes
pid=
wpids=()
cleanup() {
  for w in "${wpids[@]}"; do kill -TERM "$w" 2>/dev/null; done
  [[ -n $pid ]] && kill -TERM "$pid" 2>/dev/null && wait "$pid" 2>/dev/null
  "$here/../tests/slurm/cluster.sh" stop --dir "$sdir" >/dev/null 2>&1
  rm -rf "$dir" "$sdir"
}
trap cleanup EXIT
start() {  # start LABEL ARGS...: runoutd in the background, its endpoint in $endpoint
  local label=$1
  shift
  rm -f "$dir/endpoint"
  "$runoutd" --bind tcp://127.0.0.1:0 --endpoint-file "$dir/endpoint" --data-dir "$dir/data-$label" \
    --progress-interval-s 0.2 "$@" >/dev/null 2>"$dir/runoutd-$label.log" &
  pid=$!
  for _ in $(seq 1 100); do [[ -s $dir/endpoint ]] && break; sleep 0.1; done
  endpoint=$(cat "$dir/endpoint")
}
stop() { kill -TERM "$pid"; wait "$pid" 2>/dev/null; pid=; }
cores=$(nproc)

echo "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)"
start local --jobs "$cores"
/usr/bin/python3 "$here/backends_bench.py" "$endpoint" "local --jobs $cores" "$n"
stop

# Remote: 3 workers of 1 core each on loopback, joined before the sweep is submitted.
printf '{"backend": "remote", "remote": {"listen": "tcp://127.0.0.1:0", "heartbeat_timeout_s": 3}}\n' >"$dir/remote.json"
remote() {  # remote LABEL [KILL]: runoutd --backend remote, 3 workers, the sweep
  start "remote-$1" --config "$dir/remote.json"
  local wep
  wep=$(grep -o 'workers connect to tcp://[0-9.:]*' "$dir/runoutd-remote-$1.log" | head -n 1 | awk '{print $4}')
  wpids=()
  for i in 1 2 3; do
    "$build/server/runout-worker" --connect "$wep" --cores 1 --name "w$i" --work-dir "$dir/work-$1-$i" \
      2>"$dir/worker-$1-$i.log" &
    wpids+=($!)
  done
  for _ in $(seq 1 100); do [[ $(grep -c 'joined as' "$dir/runoutd-remote-$1.log") -ge 3 ]] && break; sleep 0.1; done
  if [[ ${2:-} == kill ]]; then
    /usr/bin/python3 "$here/backends_bench.py" "$endpoint" "remote, 3 workers x 1 core, kill -9 of w1 after $((n / 4)) jobs" "$n" \
      --kill-pid "${wpids[0]}" --kill-at $((n / 4)) --data-dir "$dir/data-remote-$1"
  else
    /usr/bin/python3 "$here/backends_bench.py" "$endpoint" "remote, 3 workers x 1 core (loopback)" "$n"
  fi
  for w in "${wpids[@]}"; do kill -TERM "$w" 2>/dev/null; wait "$w" 2>/dev/null; done
  wpids=()
  stop
}
remote plain
remote fault kill
echo "load average after the remote runs: $(cut -d' ' -f1-3 /proc/loadavg)"

export RUNOUT_SLURM_SCHEDULER_PARAMETERS=${RUNOUT_SLURM_SCHEDULER_PARAMETERS-batch_sched_delay=0,sched_min_interval=0}
if ! "$here/../tests/slurm/cluster.sh" start --dir "$sdir" >"$dir/cluster.log" 2>&1; then
  echo "backends_bench: Slurm cannot start here ($(grep -m1 'cannot start' "$dir/cluster.log"))"
  exit 77
fi
export SLURM_CONF=$sdir/slurm.conf
printf '{"backend": "slurm", "slurm": {"poll_interval_s": 1, "max_jobs": 200, "min_time_limit_min": 5}}\n' \
  >"$dir/slurm.json"
start slurm --config "$dir/slurm.json"
/usr/bin/python3 "$here/backends_bench.py" "$endpoint" "slurm (SchedulerParameters=${RUNOUT_SLURM_SCHEDULER_PARAMETERS:-default})" "$n"
stop
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
