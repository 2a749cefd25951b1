#!/usr/bin/env bash
# Quick start (README): set up a fresh Debian 12 machine and run the main job through the job service.
#   1. deploy/setup.sh: installs the Debian packages and builds the release preset into build/release;
#   2. starts runoutd (through `runout server`) on its embedded defaults, on a free port of 127.0.0.1
#      (--bind tcp://127.0.0.1:0; the bound endpoint is read from --endpoint-file), with a temporary data dir;
#   3. submits the config (default: examples/column-voronoi.json, the paper's scene with R_i/d = 5,
#      alpha = 2), watches it to the end, fetches its files into out/example-voronoi and prints its run-out;
#   4. stops the server (also on failure or Ctrl-C) and removes the temporary data dir.
#
# Usage: deploy/quickstart.sh [CONFIG]
#   CONFIG  a column config (docs/config.md); its outputs go to out/example-<name> for the examples
#           (examples/column-<name>.json) and to out/<name> otherwise
# Environment: RUNOUT_BUILD_DIR=DIR uses an existing build in DIR (setup.sh then only checks packages).
# Exit status: runout's (docs/cli.md): 0 when the job COMPLETED, 4 FAILED, 6 CANCELLED, 3 no server reply.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
config="${1:-examples/column-voronoi.json}"
if (($# > 1)); then
  echo "quickstart.sh: one config at most (usage: deploy/quickstart.sh [CONFIG])" >&2
  exit 2
fi
case "${config}" in
  -h|--help) sed -n '2,14p' "${BASH_SOURCE[0]}"; exit 0 ;;
esac
# Resolve the config before changing folder, so a path relative to the caller works.
if [[ -f "${config}" ]]; then
  config="$(cd "$(dirname "${config}")" && pwd)/$(basename "${config}")"
elif [[ -f "${root}/${config}" ]]; then
  config="${root}/${config}"
else
  echo "quickstart.sh: config '${config}' not found" >&2
  exit 2
fi

cd "${root}"
if [[ -n "${RUNOUT_BUILD_DIR:-}" ]]; then
  bash deploy/setup.sh --no-build
  build="${RUNOUT_BUILD_DIR}"
else
  bash deploy/setup.sh
  build="${root}/build/release"
fi
runout="${build}/client/runout"
[[ -x "${runout}" ]] || { echo "quickstart.sh: ${runout} was not built" >&2; exit 1; }
[[ -x "${build}/server/runoutd" ]] || { echo "quickstart.sh: ${build}/server/runoutd was not built" >&2; exit 1; }

name="$(basename "${config}" .json)"
if [[ "${config}" == "${root}/examples/"* ]]; then
  out="out/example-${name#column-}"
else
  out="out/${name}"
fi

# --- the server ---------------------------------------------------------------------------------------
data="$(mktemp -d)"
server_pid=""
stop_server() {
  if [[ -n "${server_pid}" ]] && kill -0 "${server_pid}" 2>/dev/null; then
    kill "${server_pid}" 2>/dev/null || true
    wait "${server_pid}" 2>/dev/null || true
  fi
  server_pid=""
  rm -rf "${data}"
}
trap stop_server EXIT
trap 'exit 130' INT TERM
# `runout server` execs the runoutd built beside runout, so $! is runoutd's pid.
"${runout}" server --bind tcp://127.0.0.1:0 --endpoint-file "${data}/endpoint" --data-dir "${data}/store" \
  >"${data}/server.out" 2>"${data}/server.log" &
server_pid=$!
# runoutd writes the endpoint file (atomically) once its socket is bound.
for ((i = 0; i < 300; i++)); do
  [[ -s "${data}/endpoint" ]] && break
  if ! kill -0 "${server_pid}" 2>/dev/null; then
    echo "quickstart.sh: runoutd exited at start: $(cat "${data}/server.log")" >&2
    exit 1
  fi
  sleep 0.1
done
[[ -s "${data}/endpoint" ]] || { echo "quickstart.sh: runoutd did not bind within 30 s" >&2; exit 1; }
RUNOUT_SERVER="$(cat "${data}/endpoint")"
export RUNOUT_SERVER
echo "quickstart.sh: runoutd serving on ${RUNOUT_SERVER} (data in ${data})"

# --- the job ------------------------------------------------------------------------------------------
job="$("${runout}" submit -q "${config}")"
echo "quickstart.sh: submitted ${config#"${root}/"} as ${job}; watching it (progress on stderr on a terminal)"
rc=0
"${runout}" watch "${job}" --exit-status || rc=$?
if ((rc != 0)); then
  "${runout}" status "${job}" >&2 || true
  echo "quickstart.sh: job ${job} did not complete (exit ${rc}); server log: ${data}/server.log" >&2
  exit "${rc}"
fi
"${runout}" fetch "${job}" -o "${out}" -q >/dev/null
"${runout}" result "${job}"
py=/usr/bin/python3
[[ -x "${py}" ]] || py=python3
"${py}" - "${out}/summary.json" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
print("run-out: R = (R_inf - R_i)/R_i = %.4f, R_inf_m = %.4g m (R_i = %.4g m, %d %s grains, status %s, halt time %.3f s)"
      % (s["runout"], s["R_inf_m"], s["R_i_m"], s["n_grains"], s["grain_model"], s["status"], s["halt_time_s"]))
EOF
echo "quickstart.sh: outputs in ${out}/"
