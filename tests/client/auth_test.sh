#!/usr/bin/env bash
# The CLI against a runoutd with CURVE keys (ctest `cli_auth`): `runout keygen` (mode 0600, never
# overwrites), a users file with alice, runoutd --users, then:
#   - ping/submit/status with alice's key and the server's server.pub (--server-key, RUNOUT_SERVER_KEY);
#   - no client key: exit 2 naming `runout keygen`; a group-readable key file: exit 2 naming chmod;
#   - an unknown key (bob's): exit 3 (no reply: CURVE never answers it);
#   - alice's key with --user bob: exit 8 (forbidden);
#   - --server-key none against a plain loopback runoutd: exit 0 although a server.pub is configured.
# Usage: auth_test.sh RUNOUT RUNOUTD
set -euo pipefail

runout="${1:?usage: auth_test.sh RUNOUT RUNOUTD}"
runoutd="${2:?usage: auth_test.sh RUNOUT RUNOUTD}"
work="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do
    kill "${p}" 2>/dev/null || true
    wait "${p}" 2>/dev/null || true
  done
  rm -rf "${work}"
}
trap cleanup EXIT
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
expect_code() {  # expect_code WANT DESCRIPTION CMD...
  local want="$1" what="$2"
  shift 2
  local code=0
  "$@" >"${work}/out" 2>"${work}/err" || code=$?
  [[ "${code}" == "${want}" ]] || fail "${what}: exit ${code}, want ${want}; stderr: $(cat "${work}/err")"
}

export XDG_CONFIG_HOME="${work}/config"
unset RUNOUT_KEY RUNOUT_SERVER_KEY RUNOUT_SERVER

# --- keys ------------------------------------------------------------------------------------------------
alice_pub="$("${runout}" keygen -q)"
[[ "$(stat -c %a "${XDG_CONFIG_HOME}/runout/key.json")" == 600 ]] || fail "key.json is not mode 600"
[[ "$(stat -c %a "${XDG_CONFIG_HOME}/runout")" == 700 ]] || fail "the key folder is not mode 700"
expect_code 7 "keygen over an existing key" "${runout}" keygen
bob_pub="$("${runout}" keygen -q --out "${work}/bob.json")"
[[ "${#alice_pub}" == 40 && "${#bob_pub}" == 40 ]] || fail "public keys are not 40 characters"
/usr/bin/python3 - "${alice_pub}" >"${work}/users.json" <<'PY'
import json, sys
print(json.dumps({"schema": "runout.users/1", "users": [{"name": "alice", "public_key": sys.argv[1], "role": "user"}]}))
PY

start() {  # start NAME ARGS...: runoutd in the background; sets endpoint
  local name="$1"
  shift
  mkfifo "${work}/${name}.out"
  "${runoutd}" --bind tcp://127.0.0.1:0 --data-dir "${work}/${name}" --jobs 1 "$@" \
    >"${work}/${name}.out" 2>"${work}/${name}.log" &
  pids+=($!)
  exec 3<"${work}/${name}.out"
  read -r -t 60 endpoint <&3 || { echo "auth_test: runoutd did not start: $(cat "${work}/${name}.log")" >&2; exit 1; }
  exec 3<&-
}

start secure --users "${work}/users.json"
secure="${endpoint}"
grep -q "CURVE authentication on" "${work}/secure.log" || fail "runoutd did not say CURVE is on"
spub="${work}/secure/server.pub"
opts=(--server "${secure}" --timeout-ms 1500 --retries 0)

expect_code 0 "alice ping with --server-key FILE" "${runout}" ping "${opts[@]}" --server-key "${spub}" --user alice
server_z85="$(/usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["public_key"])' "${spub}")"
RUNOUT_SERVER_KEY="${server_z85}" expect_code 0 "alice ping with RUNOUT_SERVER_KEY=Z85" \
  "${runout}" ping "${opts[@]}" --user alice
job="$("${runout}" submit -q "${opts[@]}" --server-key "${spub}" --user alice - <<'JSON'
{"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2, "alpha": 1, "t_max_s": 0.02, "seed": 1}
JSON
)" || fail "alice submit"
expect_code 0 "alice status" "${runout}" status "${opts[@]}" --server-key "${spub}" --user alice "${job}"
expect_code 8 "alice's key naming bob" "${runout}" status "${opts[@]}" --server-key "${spub}" --user bob "${job}"
grep -q forbidden "${work}/err" || fail "no 'forbidden' in: $(cat "${work}/err")"
expect_code 3 "bob's unknown key" "${runout}" ping "${opts[@]}" --server-key "${spub}" --key "${work}/bob.json" --user bob
mv "${XDG_CONFIG_HOME}/runout/key.json" "${work}/alice.json"
expect_code 2 "no client key" "${runout}" ping "${opts[@]}" --server-key "${spub}"
grep -q "runout keygen" "${work}/err" || fail "no hint at runout keygen: $(cat "${work}/err")"
chmod 640 "${work}/alice.json"
expect_code 2 "a group-readable key" "${runout}" ping "${opts[@]}" --server-key "${spub}" --key "${work}/alice.json"
grep -q "chmod 600" "${work}/err" || fail "no hint at chmod: $(cat "${work}/err")"
chmod 600 "${work}/alice.json"
RUNOUT_KEY="${work}/alice.json" expect_code 0 "RUNOUT_KEY" "${runout}" ping "${opts[@]}" --server-key "${spub}" --user alice

# --- a plain loopback server while a server.pub is configured ------------------------------------------
cp "${spub}" "${XDG_CONFIG_HOME}/runout/server.pub"
start plain
expect_code 3 "default server.pub against a plain server" "${runout}" ping --server "${endpoint}" \
  --timeout-ms 1000 --retries 0 --key "${work}/alice.json"
expect_code 0 "--server-key none" "${runout}" ping --server "${endpoint}" --timeout-ms 3000 --server-key none
grep -q "no authentication" "${work}/plain.log" || fail "a plain runoutd did not say it trusts users"

if ((failures)); then
  echo "auth_test: ${failures} failure(s)" >&2
  exit 1
fi
echo "auth_test: all checks passed"
