#!/bin/bash
# runoutd's Slurm backend end to end (docs/server.md "Backends"): starts the one-node test cluster
# (cluster.sh), a runoutd with --backend slurm on loopback, and runs backend_test.py against both (a sweep
# of 20 jobs as one array, cancel of one point and of a sweep, an outside scancel of one task and of a
# job, a killed slurmd).
#
#   tests/slurm/backend_test.sh RUNOUTD     exit 0: all held; 1: a check failed; 77: Slurm cannot start here
#
# RUNOUT_SLURM_REQUIRED=1 turns "cannot start" into a failure (CI, where deploy/setup.sh installed Slurm).
set -u
set -o pipefail
here=$(cd "$(dirname "$0")" && pwd)
runoutd=${1:?usage: backend_test.sh RUNOUTD}
dir=$(mktemp -d /tmp/runout-slurm-backend.XXXXXX)
data=$dir/data
rc=1
server_pid=

cleanup() {
  [[ -n $server_pid ]] && kill -TERM "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
  "$here/cluster.sh" stop --dir "$dir" >/dev/null 2>&1
  if [[ $rc -eq 0 ]]; then rm -rf "$dir"; else echo "backend_test: logs kept in $dir (log/, runoutd.log, data/runs)"; fi
}
trap cleanup EXIT

# Slurm's default batch_sched_delay (3 s) would make 20 one-second jobs a minute of waiting; the backend's
# latency is measured with both settings in docs/server.md.
export RUNOUT_SLURM_SCHEDULER_PARAMETERS=${RUNOUT_SLURM_SCHEDULER_PARAMETERS-batch_sched_delay=0,sched_min_interval=0}
if ! out=$("$here/cluster.sh" start --dir "$dir" 2>&1); then
  reason=$(grep -m1 'cannot start:' <<<"$out" | sed 's/.*cannot start: //')
  echo "Slurm cannot start here: ${reason:-unknown (cluster.sh start failed)}"
  printf '  | %s\n' "$out" | tail -n 20
  rc=0
  [[ ${RUNOUT_SLURM_REQUIRED:-0} == 1 ]] && { echo "backend_test: RUNOUT_SLURM_REQUIRED=1, so this is a failure"; rc=1; exit 1; }
  exit 77
fi
export SLURM_CONF=$dir/slurm.conf
partition=$(sinfo -h -o %P | head -n 1 | tr -d '*')
# runoutd's sbatch is the real one behind a shim that writes each call's arguments, one line per call,
# into sbatch.calls: the test counts submissions (a sweep must be one array, not 20 jobs).
mkdir -p "$dir/bin"
cat >"$dir/bin/sbatch" <<SH
#!/bin/sh
echo "\$*" >>"$dir/sbatch.calls"
exec $(command -v sbatch) "\$@"
SH
chmod 755 "$dir/bin/sbatch"
cat >"$dir/runoutd.json" <<JSON
{
  "backend": "slurm",
  "slurm": {"partition": "$partition", "poll_interval_s": 1, "min_time_limit_min": 5, "max_jobs": 50,
            "extra_args": ["--mem=0"], "sbatch": "$dir/bin/sbatch", "array_throttle": 8}
}
JSON
"$runoutd" --bind tcp://127.0.0.1:0 --endpoint-file "$dir/endpoint" --data-dir "$data" \
  --config "$dir/runoutd.json" --progress-interval-s 0.2 --cancel-grace-s 2 >"$dir/runoutd.out" 2>"$dir/runoutd.log" &
server_pid=$!
for _ in $(seq 1 100); do [[ -s $dir/endpoint ]] && break; sleep 0.1; done
if [[ ! -s $dir/endpoint ]]; then
  echo "backend_test: runoutd did not start"; cat "$dir/runoutd.log"; exit 1
fi
/usr/bin/python3 "$here/backend_test.py" "$(cat "$dir/endpoint")" "$data" "$dir"
rc=$?
if [[ $rc -ne 0 ]]; then echo "---- runoutd.log (tail)"; tail -n 40 "$dir/runoutd.log"; fi
exit $rc
