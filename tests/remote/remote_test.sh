#!/bin/bash
# runoutd's remote backend end to end (docs/server.md "Remote workers"): three network namespaces, each
# joined to a bridge in this one by a veth pair (the private test network 10.77.0.0/24: runoutd's worker
# channel on 10.77.0.1, the workers on 10.77.0.11-13), a runoutd with --backend remote whose worker
# channel is CURVE with the workers' keys, and remote_test.py, which starts `runout-worker --connect` in
# the namespaces and checks the sweep, the bitwise match with a local run, kill -9 of a worker mid-job,
# a stopped worker's late messages, adding and removing workers, and a reconnect during an upload; then,
# against a second runoutd with --max-job-wall-s 3, limits_test.py (the wall-time limit of remote attempts),
# and restart_test.py (a runoutd killed with -9 and restarted under a running remote worker).
#
#   tests/remote/remote_test.sh RUNOUTD RUNOUT_WORKER RUNOUT   exit 0: all held; 1: a check failed;
#                                                              77: network namespaces cannot be made here
#
# RUNOUT_REMOTE_REQUIRED=1 turns "cannot be made" into a failure (CI runs as root).
set -u
set -o pipefail
here=$(cd "$(dirname "$0")" && pwd)
runoutd=${1:?usage: remote_test.sh RUNOUTD RUNOUT_WORKER RUNOUT}
worker=${2:?usage: remote_test.sh RUNOUTD RUNOUT_WORKER RUNOUT}
cli=${3:?usage: remote_test.sh RUNOUTD RUNOUT_WORKER RUNOUT}
dir=$(mktemp -d /tmp/runout-remote-test.XXXXXX)
tag=$(( $$ % 100000 ))
br=rtb$tag
rc=1
server_pid=
made_ns=()

cleanup() {
  [[ -n $server_pid ]] && kill -TERM "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
  for ns in "${made_ns[@]}"; do
    # Whatever still runs in a namespace (a worker the test did not stop) goes with it.
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$pid" 2>/dev/null; done
    ip netns del "$ns" 2>/dev/null
  done
  ip link del "$br" 2>/dev/null
  if [[ $rc -eq 0 ]]; then rm -rf "$dir"; else echo "remote_test: logs kept in $dir (runoutd.log, w*.log, data/runs)"; fi
}
trap cleanup EXIT

skip() {
  echo "network namespaces cannot be made here: $1"
  if [[ ${RUNOUT_REMOTE_REQUIRED:-0} == 1 ]]; then echo "remote_test: RUNOUT_REMOTE_REQUIRED=1, so this is a failure"; exit 1; fi
  rc=0
  exit 77
}
command -v ip >/dev/null || skip "no ip command (Debian package iproute2)"
if ! err=$(ip link add "$br" type bridge 2>&1); then skip "ip link add ... type bridge: $err"; fi
ip addr add 10.77.0.1/24 dev "$br" && ip link set "$br" up || skip "cannot configure the bridge $br"
for i in 1 2 3; do
  ns=rt${tag}w$i
  if ! err=$(ip netns add "$ns" 2>&1); then skip "ip netns add $ns: $err"; fi
  made_ns+=("$ns")
  ip link add "rtv${tag}a$i" type veth peer name "rtv${tag}b$i" || skip "ip link add ... type veth failed"
  ip link set "rtv${tag}b$i" netns "$ns"
  ip link set "rtv${tag}a$i" master "$br" up
  ip netns exec "$ns" ip addr add "10.77.0.1$i/24" dev "rtv${tag}b$i"
  ip netns exec "$ns" ip link set "rtv${tag}b$i" up
  ip netns exec "$ns" ip link set lo up
done
# Keys: one per worker, and one the server does not list (it must not get in).
for k in w1 w2 w3 w4 stranger; do "$cli" keygen --out "$dir/$k.key" >/dev/null || { echo "remote_test: runout keygen failed"; exit 1; }; done
pub() { /usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["public_key"])' "$1"; }
cat >"$dir/runoutd.json" <<JSON
{"backend": "remote",
 "remote": {"listen": "tcp://10.77.0.1:0", "heartbeat_timeout_s": 3, "max_chunk_bytes": 8192,
            "worker_keys": ["$(pub "$dir/w1.key")", "$(pub "$dir/w2.key")", "$(pub "$dir/w3.key")",
                            "$(pub "$dir/w4.key")"]}}
JSON
"$runoutd" --bind tcp://127.0.0.1:0 --endpoint-file "$dir/endpoint" --data-dir "$dir/data" \
  --config "$dir/runoutd.json" --progress-interval-s 0.2 --cancel-grace-s 2 >"$dir/runoutd.out" 2>"$dir/runoutd.log" &
server_pid=$!
for _ in $(seq 1 100); do [[ -s $dir/endpoint ]] && break; sleep 0.1; done
if [[ ! -s $dir/endpoint ]]; then echo "remote_test: runoutd did not start"; cat "$dir/runoutd.log"; exit 1; fi
worker_ep=$(grep -o 'workers connect to tcp://[0-9.:]*' "$dir/runoutd.log" | head -n 1 | awk '{print $4}')
/usr/bin/python3 "$here/remote_test.py" "$(cat "$dir/endpoint")" "$worker_ep" "$dir" "rt${tag}w" "$worker" "$cli"
rc=$?
if [[ $rc -ne 0 ]]; then echo "---- runoutd.log (tail)"; tail -n 40 "$dir/runoutd.log"; fi
kill -TERM "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
server_pid=

# Second phase: the wall-time limit of remote attempts (limits_test.py), against a runoutd with a tiny
# --max-job-wall-s (3 s) and a heartbeat timeout (30 s) far longer than limit + grace, so a stopped
# worker is stopped by the limit, not lost.
cat >"$dir/runoutd-limits.json" <<JSON
{"backend": "remote",
 "remote": {"listen": "tcp://10.77.0.1:0", "heartbeat_timeout_s": 30,
            "worker_keys": ["$(pub "$dir/w1.key")"]}}
JSON
"$runoutd" --bind tcp://127.0.0.1:0 --endpoint-file "$dir/endpoint-limits" --data-dir "$dir/data-limits" \
  --config "$dir/runoutd-limits.json" --progress-interval-s 0.2 --cancel-grace-s 2 --max-job-wall-s 3 \
  >"$dir/runoutd-limits.out" 2>"$dir/runoutd-limits.log" &
server_pid=$!
for _ in $(seq 1 100); do [[ -s $dir/endpoint-limits ]] && break; sleep 0.1; done
if [[ ! -s $dir/endpoint-limits ]]; then echo "remote_test: the limited runoutd did not start"; cat "$dir/runoutd-limits.log"; exit 1; fi
limits_ep=$(grep -o 'workers connect to tcp://[0-9.:]*' "$dir/runoutd-limits.log" | head -n 1 | awk '{print $4}')
/usr/bin/python3 "$here/limits_test.py" "$(cat "$dir/endpoint-limits")" "$limits_ep" "$dir" "rt${tag}w1" "$worker" \
  "$dir/w1.key" "$dir/data-limits"
limits_rc=$?
if [[ $limits_rc -ne 0 ]]; then echo "---- runoutd-limits.log (tail)"; tail -n 40 "$dir/runoutd-limits.log"; fi
[[ $rc -eq 0 ]] && rc=$limits_rc
kill -TERM "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
server_pid=

# Third phase: a runoutd killed with -9 and started again while its remote worker runs a job
# (restart_test.py starts both runoutd processes itself). The worker channel's port is fixed (7391 on the
# test bridge's own address): the worker reconnects to the endpoint it was given.
cat >"$dir/runoutd-restart.json" <<JSON
{"backend": "remote",
 "remote": {"listen": "tcp://10.77.0.1:7391", "heartbeat_timeout_s": 4,
            "worker_keys": ["$(pub "$dir/w1.key")"]}}
JSON
/usr/bin/python3 "$here/restart_test.py" "$runoutd" "$dir/runoutd-restart.json" "$dir/data-restart" "$dir" \
  "rt${tag}w1" "$worker" "$dir/w1.key"
restart_rc=$?
if [[ $restart_rc -ne 0 ]]; then
  for f in "$dir"/runoutd-restart-*.log; do echo "---- $f (tail)"; tail -n 20 "$f"; done
fi
[[ $rc -eq 0 ]] && rc=$restart_rc
exit $rc
