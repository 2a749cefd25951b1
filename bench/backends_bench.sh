#!/bin/bash
# The backends' measurement (issue 14): a sweep of N (default 100) small jobs through runoutd with the
# local backend (--jobs = cores) and with the Slurm backend on the one-node test cluster (tests/slurm/
# cluster.sh; Slurm gets the same cores), submit-to-first-progress latency and end-to-end time, one JSON
# line each. Not a test: the numbers depend on the machine and on Slurm's scheduler settings (the Slurm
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
cleanup() {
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

start local --jobs "$cores"
/usr/bin/python3 "$here/backends_bench.py" "$endpoint" "local --jobs $cores" "$n"
stop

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
