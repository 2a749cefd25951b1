#!/bin/bash
# Not a test: the wall time of one sweep through runoutd's Slurm backend as one `sbatch --array` against
# one `sbatch` per point (slurm.arrays true / false), alternated in one sitting on the one-node test
# cluster (cluster.sh, batch_sched_delay=0 as in backend_test.sh).
#
#   tests/slurm/sweep_timing.sh RUNOUTD [POINTS (20)] [ROUNDS (2)]
#
# Prints per run: mode, sbatch calls, submit -> all COMPLETED [s], submit -> first progress [s].
set -u
set -o pipefail
here=$(cd "$(dirname "$0")" && pwd)
runoutd=${1:?usage: sweep_timing.sh RUNOUTD [POINTS] [ROUNDS]}
points=${2:-20}
rounds=${3:-2}
dir=$(mktemp -d /tmp/runout-slurm-timing.XXXXXX)
server_pid=
cleanup() {
  [[ -n $server_pid ]] && kill -TERM "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
  "$here/cluster.sh" stop --dir "$dir" >/dev/null 2>&1
  rm -rf "$dir"
}
trap cleanup EXIT
export RUNOUT_SLURM_SCHEDULER_PARAMETERS=${RUNOUT_SLURM_SCHEDULER_PARAMETERS-batch_sched_delay=0,sched_min_interval=0}
"$here/cluster.sh" start --dir "$dir" >"$dir/cluster.out" 2>&1 || { cat "$dir/cluster.out"; exit 77; }
export SLURM_CONF=$dir/slurm.conf
partition=$(sinfo -h -o %P | head -n 1 | tr -d '*')
mkdir -p "$dir/bin"
printf '#!/bin/sh\necho "$*" >>"%s/sbatch.calls"\nexec %s "$@"\n' "$dir" "$(command -v sbatch)" >"$dir/bin/sbatch"
chmod 755 "$dir/bin/sbatch"
run() {  # $1: true (one array) or false (one sbatch per point); $2: run number
  local data=$dir/data-$2
  : >"$dir/sbatch.calls"
  cat >"$dir/cfg.json" <<JSON
{"backend": "slurm", "slurm": {"partition": "$partition", "poll_interval_s": 1, "min_time_limit_min": 5,
 "max_jobs": 100, "extra_args": ["--mem=0"], "sbatch": "$dir/bin/sbatch", "arrays": $1}}
JSON
  rm -f "$dir/endpoint"
  "$runoutd" --bind tcp://127.0.0.1:0 --endpoint-file "$dir/endpoint" --data-dir "$data" --config "$dir/cfg.json" \
    --progress-interval-s 0.2 >/dev/null 2>"$dir/runoutd-$2.log" &
  server_pid=$!
  for _ in $(seq 1 100); do [[ -s $dir/endpoint ]] && break; sleep 0.1; done
  /usr/bin/python3 - "$(cat "$dir/endpoint")" "$points" "$1" "$dir/sbatch.calls" <<'PY'
import os, sys, time
sys.path.insert(0, os.path.join(os.getcwd(), "python"))
import runout
endpoint, n, mode, calls = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
c = runout.Client(endpoint=endpoint, user="timing", server_key=False, timeout_s=30)
base = {"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2, "alpha": 1, "t_max_s": 0.02, "seed": 1}
t0 = time.time()
ids = [j["job_id"] for j in c.sweep(base, {"seed": list(range(1, n + 1))})["jobs"]]
first, done = None, {}
while len(done) < n and time.time() - t0 < 600:
    for i in ids:
        if i in done:
            continue
        s = c.status(i)
        if first is None and (s["progress"].get("phase") or s["state"] == "COMPLETED"):
            first = time.time() - t0
        if s["state"] in runout.TERMINAL_STATES:
            done[i] = s["state"]
    time.sleep(0.2)
ok = sum(1 for v in done.values() if v == "COMPLETED")
print("%-8s sbatch calls %3d  end to end %6.1f s  first progress %5.1f s  COMPLETED %d/%d"
      % ("array" if mode == "true" else "per-job", len(open(calls).read().splitlines()), time.time() - t0,
         first or -1, ok, n), flush=True)
PY
  kill -TERM "$server_pid"; wait "$server_pid" 2>/dev/null; server_pid=
}
echo "sweep_timing: $points points, $rounds rounds, load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%H:%M) UTC"
k=0
for _ in $(seq 1 "$rounds"); do
  run true $((k += 1))
  run false $((k += 1))
done
echo "sweep_timing: load $(cut -d' ' -f1-3 /proc/loadavg) at the end"
