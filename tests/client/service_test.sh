#!/usr/bin/env bash
# End-to-end test of the runout service commands against a real runoutd (ctest `cli_service`, registered by
# tests/client/tests.cmake when the runoutd target exists):
#   - runoutd on tcp://127.0.0.1:0 in a temp data dir; its endpoint is read from its stdout through a FIFO
#     (no sleep waits for the bind) and checked against --endpoint-file;
#   - ping; submit + watch --exit-status + result + fetch of a tiny sphere column, human and --json (every
#     stdout line of --json must parse, errors as {"ok": false, "error": {code, message, path}});
#   - a repeated idempotency key returns the first job (duplicate), and a submit retried while the server
#     is stopped (SIGSTOP: the first attempts time out) makes exactly one job;
#   - sweep with --axis, list --sweep, cancel --sweep; sweep --seeds N names the point each job replicates;
#   - `runout server` starts runoutd (found beside runout) and it answers a ping;
#   - exit codes: 3 with no server on the port, 5 for an invalid config, 8 for an unknown job and for
#     another user's job (status, watch, result, fetch).
# Usage: service_test.sh RUNOUT RUNOUTD SOURCE_DIR
set -euo pipefail

runout="${1:?usage: service_test.sh RUNOUT RUNOUTD SOURCE_DIR}"
runoutd="${2:?usage: service_test.sh RUNOUT RUNOUTD SOURCE_DIR}"
src="${3:?usage: service_test.sh RUNOUT RUNOUTD SOURCE_DIR}"
py=/usr/bin/python3
[[ -x "${py}" ]] || { echo "service_test: ${py} is missing (Debian package python3)" >&2; exit 1; }

work="$(mktemp -d)"
server_pid=""
cleanup() {
  if [[ -n "${server_pid}" ]]; then
    kill -CONT "${server_pid}" 2>/dev/null || true
    kill "${server_pid}" 2>/dev/null || true
    wait "${server_pid}" 2>/dev/null || true
  fi
  rm -rf "${work}"
}
trap cleanup EXIT
failures=0
checks=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# --- start runoutd ---------------------------------------------------------------------------------------
mkfifo "${work}/server.out"
"${runoutd}" --bind tcp://127.0.0.1:0 --endpoint-file "${work}/endpoint" --data-dir "${work}/data" \
  >"${work}/server.out" 2>"${work}/server.log" &
server_pid=$!
exec 3<"${work}/server.out"
if ! read -r -t 60 endpoint <&3; then
  echo "service_test: runoutd printed no endpoint; log: $(cat "${work}/server.log")" >&2
  exit 1
fi
cat <&3 >"${work}/server.rest" &
[[ "${endpoint}" == tcp://127.0.0.1:* ]] || { echo "service_test: odd endpoint '${endpoint}'" >&2; exit 1; }
checks=$((checks + 1))
[[ "$(cat "${work}/endpoint")" == "${endpoint}" ]] || fail "--endpoint-file holds '$(cat "${work}/endpoint")', stdout '${endpoint}'"
export RUNOUT_SERVER="${endpoint}"
ro() { "${runout}" "$@" --user alice --timeout-ms 5000; }

# json_lines FILE PYTHON: every line of FILE parses as a JSON object; PYTHON (with `lines`, a list of dicts)
# must not raise.
json_lines() {
  "${py}" - "$1" "$2" <<'PYEOF'
import json, sys
text = open(sys.argv[1]).read()
lines = [json.loads(l) for l in text.splitlines()]
assert lines, "no output"
assert all(isinstance(l, dict) for l in lines), "a line is not an object"
exec(sys.argv[2])
PYEOF
}

# expect_rc NAME RC CMD...: CMD exits RC.
expect_rc() {
  local name="$1" want="$2" rc=0
  shift 2
  checks=$((checks + 1))
  "$@" >"${work}/${name}.out" 2>"${work}/${name}.err" || rc=$?
  if [[ "${rc}" != "${want}" ]]; then
    fail "${name}: exit ${rc}, expected ${want}; stdout: $(cat "${work}/${name}.out"); stderr: $(cat "${work}/${name}.err")"
    return 1
  fi
}

printf '%s\n' '{"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2.5, "alpha": 1, "t_max_s": 0.02}' >"${work}/tiny.json"

# --- ping ---------------------------------------------------------------------------------------------
expect_rc ping 0 ro ping --json && { json_lines "${work}/ping.out" 'assert lines[0]["ok"] is True and lines[0]["type"] == "ping"' || fail "ping --json"; }

# --- submit, watch, result, fetch -------------------------------------------------------------------------
if expect_rc submit 0 ro submit "${work}/tiny.json" --json; then
  json_lines "${work}/submit.out" '
l = lines[0]
assert l["ok"] is True and l["duplicate"] is False, l
assert l["idempotency_key"], l
open(sys.argv[1] + ".id", "w").write(l["job"]["job_id"])' || fail "submit --json"
fi
job="$(cat "${work}/submit.out.id" 2>/dev/null || echo none)"
expect_rc watch 0 ro watch "${job}" --exit-status --json && {
  json_lines "${work}/watch.out" '
assert lines[0]["type"] == "watch", lines[0]
seqs = [l["seq"] if "seq" in l else l["job"]["seq"] for l in lines]
assert seqs == sorted(set(seqs)), "seq not increasing: %r" % seqs
last = lines[-1]
assert (last.get("state") or last["job"]["state"]) == "COMPLETED", last' || fail "watch --json"; }
expect_rc watch_human 0 ro watch "${job}" --exit-status && {
  grep -q "COMPLETED" "${work}/watch_human.out" || fail "watch: no COMPLETED line: $(cat "${work}/watch_human.out")"; }
expect_rc result_human 0 ro result "${job}" && {
  for needle in "run-out" "alpha_eff" "halt time"; do
    grep -qF "${needle}" "${work}/result_human.out" || fail "result: no '${needle}': $(cat "${work}/result_human.out")"
  done; }
expect_rc result 0 ro result "${job}" --json && {
  json_lines "${work}/result.out" '
s = lines[0]["summary"]
assert isinstance(s["runout"], (int, float)) and isinstance(s["R_inf_m"], (int, float)), s
assert "summary.json" in [f["name"] for f in lines[0]["files"]]' || fail "result --json"; }
expect_rc fetch 0 ro fetch "${job}" -o "${work}/fetched" --json --chunk-bytes 1000 && {
  json_lines "${work}/fetch.out" 'assert {l["file"] for l in lines} >= {"summary.json", "grains.csv", "config.json"}' \
    || fail "fetch --json"
  "${py}" - "${work}/result.out" "${work}/fetched" <<'PYEOF' || fail "fetched files differ from the result"
import json, os, sys
r = json.loads(open(sys.argv[1]).read())
assert json.load(open(os.path.join(sys.argv[2], "summary.json"))) == r["summary"]
for f in r["files"]:
    assert os.path.getsize(os.path.join(sys.argv[2], f["name"])) == f["size_bytes"], f
assert not [n for n in os.listdir(sys.argv[2]) if n.endswith(".part")], "temp files left"
PYEOF
}
expect_rc fetch_one 0 ro fetch "${job}" -o "${work}/one" summary.json -q && {
  [[ "$(ls "${work}/one")" == "summary.json" ]] || fail "fetch FILE wrote $(ls "${work}/one")"; }
expect_rc fetch_missing 8 ro fetch "${job}" -o "${work}/none" no-such-file.csv
expect_rc list 0 ro list --json && { json_lines "${work}/list.out" 'assert lines[0]["jobs"]' || fail "list --json"; }

# --- idempotency ------------------------------------------------------------------------------------------
count_jobs() { ro list -q --limit 1000 | wc -l; }
expect_rc key1 0 ro submit "${work}/tiny.json" --idempotency-key same-key-1 -q
expect_rc key2 0 ro submit "${work}/tiny.json" --idempotency-key same-key-1 --json && {
  json_lines "${work}/key2.out" "assert lines[0]['duplicate'] is True and lines[0]['job']['job_id'] == '$(cat "${work}/key1.out")'" \
    || fail "a repeated idempotency key did not return the first job"; }
# A retried submit: the server is stopped, so the first attempts time out and are resent on new sockets;
# when it resumes it may read every attempt, and must make one job.
before="$(count_jobs)"
kill -STOP "${server_pid}"
"${runout}" submit "${work}/tiny.json" --user alice --timeout-ms 200 --retries 40 --idempotency-key retried-1 -q \
  >"${work}/retry.out" 2>"${work}/retry.err" &
retry_pid=$!
sleep 1  # let a few attempts time out (not a bind wait)
kill -CONT "${server_pid}"
checks=$((checks + 1))
rc=0
wait "${retry_pid}" || rc=$?
[[ "${rc}" == 0 ]] || fail "retried submit: exit ${rc}: $(cat "${work}/retry.err")"
after="$(count_jobs)"
[[ "$((after - before))" == 1 ]] || fail "retried submit made $((after - before)) jobs, expected 1"

# --- sweep, list --sweep, cancel --sweep ----------------------------------------------------------------
expect_rc sweep 0 ro sweep "${work}/tiny.json" --axis mu_p=0.2,0.3 --json && {
  json_lines "${work}/sweep.out" '
assert len(lines[0]["jobs"]) == 2, lines[0]
open(sys.argv[1] + ".id", "w").write(lines[0]["sweep_id"])' || fail "sweep --json"; }
sweep_id="$(cat "${work}/sweep.out.id" 2>/dev/null || echo none)"
expect_rc list_sweep 0 ro list --sweep "${sweep_id}" -q && {
  [[ "$(wc -l <"${work}/list_sweep.out")" == 2 ]] || fail "list --sweep: $(cat "${work}/list_sweep.out")"; }
expect_rc cancel_sweep 0 ro cancel --sweep "${sweep_id}" --json
expect_rc bad_axis 5 ro sweep "${work}/tiny.json" --axis mu_p=0.2,3
expect_rc sweep_seeds 0 ro sweep "${work}/tiny.json" --axis mu_p=0.2,0.3 --seeds 2 --json && {
  json_lines "${work}/sweep_seeds.out" '
jobs = lines[0]["jobs"]
assert len(jobs) == 4, jobs
assert [j["point"]["seed"] for j in jobs] == [1, 2, 1, 2], jobs
assert [j["replicate_of"] for j in jobs] == ["{\"mu_p\":0.2}"] * 2 + ["{\"mu_p\":0.3}"] * 2, jobs
open(sys.argv[1] + ".id", "w").write(lines[0]["sweep_id"])' || fail "sweep --seeds --json"; }
expect_rc cancel_sweep_seeds 0 ro cancel --sweep "$(cat "${work}/sweep_seeds.out.id" 2>/dev/null || echo none)"
expect_rc seeds_and_axis 2 ro sweep "${work}/tiny.json" --axis seed=1,2 --seeds 2

# --- exit codes -------------------------------------------------------------------------------------------
printf '%s\n' '{"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2.5, "alpha": 1, "mu_p": 3}' >"${work}/bad.json"
expect_rc invalid 5 ro submit "${work}/bad.json" --json && {
  json_lines "${work}/invalid.out" 'e = lines[0]["error"]; assert lines[0]["ok"] is False and e["path"] == "/mu_p" and "allowed [0, 2]" in e["message"], e' \
    || fail "invalid config --json"; }
expect_rc unknown 8 ro status j-no-such-job --json && {
  json_lines "${work}/unknown.out" 'assert lines[0]["error"]["code"] == "not_found", lines' || fail "not found --json"; }
expect_rc unknown_watch 8 ro watch j-no-such-job
for cmd in status watch result; do
  expect_rc "other_${cmd}" 8 "${runout}" "${cmd}" "${job}" --user mallory
done
expect_rc other_fetch 8 "${runout}" fetch "${job}" -o "${work}/mallory" --user mallory
free_port="$("${py}" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()')"
expect_rc unreachable 3 "${runout}" ping --server "tcp://127.0.0.1:${free_port}" --timeout-ms 200 --retries 1 --json && {
  json_lines "${work}/unreachable.out" 'assert lines[0]["error"]["code"] == "unreachable", lines' || fail "unreachable --json"; }
expect_rc usage 2 "${runout}" status
expect_rc usage_state 2 ro list --state DONE

# --- runout server: execs the runoutd beside runout (the build tree's ../server/) ------------------------
mkfifo "${work}/server2.out"
"${runout}" server --bind tcp://127.0.0.1:0 --data-dir "${work}/data2" -q >"${work}/server2.out" 2>"${work}/server2.log" &
server2_pid=$!
exec 4<"${work}/server2.out"
checks=$((checks + 1))
if read -r -t 60 endpoint2 <&4; then
  cat <&4 >/dev/null &
  expect_rc server_ping 0 "${runout}" ping --server "${endpoint2}"
  [[ -d "${work}/data2" ]] || fail "runout server: --data-dir not passed on"
else
  fail "runout server printed no endpoint: $(cat "${work}/server2.log")"
fi
kill "${server2_pid}" 2>/dev/null || true
wait "${server2_pid}" 2>/dev/null || true

if ((failures)); then
  echo "service_test: ${failures} failure(s) in ${checks} checks; server log:" >&2
  cat "${work}/server.log" >&2
  exit 1
fi
echo "service_test: all ${checks} checks passed"
