#!/bin/bash
# Runs examples/python_client.py (Debian's /usr/bin/python3 with python3-zmq) against a real runoutd on
# tcp://127.0.0.1 port 0: the endpoint comes from runoutd's first stdout line through a fifo (no sleep, no
# fixed port). Usage: test_python_client.sh RUNOUTD CLIENT_PY
set -euo pipefail
runoutd="$1"
client="$2"
dir="$(mktemp -d /tmp/runoutd-py-XXXXXX)"
pid=""
cleanup() {
  if [[ -n "${pid}" ]]; then kill -TERM "${pid}" 2>/dev/null || true; wait "${pid}" 2>/dev/null || true; fi
  rm -rf "${dir}"
}
trap cleanup EXIT
mkfifo "${dir}/stdout"
"${runoutd}" --bind tcp://127.0.0.1:0 --data-dir "${dir}/data" --endpoint-file "${dir}/endpoint" --jobs 1 \
  >"${dir}/stdout" 2>"${dir}/stderr" &
pid=$!
exec 3<"${dir}/stdout"
read -r -t 30 endpoint <&3
[[ "$(cat "${dir}/endpoint")" == "${endpoint}" ]] || { echo "endpoint file differs"; exit 1; }
out="$(/usr/bin/python3 "${client}" --endpoint-file "${dir}/endpoint" --user pytest --timeout-s 90)"
echo "${out}"
[[ "${out}" =~ ^job\ j-[0-9]+\ run-out\ [-0-9.e]+ ]] || { echo "unexpected output"; exit 1; }
