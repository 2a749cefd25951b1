#!/usr/bin/env bash
# Quick start (README): set up a fresh Debian 12 machine and run the main job.
#   1. deploy/setup.sh: installs the Debian packages and builds the release preset into build/release;
#   2. runs one column locally through `runout run` (default: examples/column-voronoi.json, the paper's
#      scene with R_i/d = 5, alpha = 2) into out/example-voronoi;
#   3. prints the run-out from the run's summary.json.
# A later version starts the server (runoutd) and submits the job to it instead.
#
# Usage: deploy/quickstart.sh [CONFIG]
#   CONFIG  a column config (docs/config.md); its outputs go to out/example-<name> for the examples
#           (examples/column-<name>.json) and to out/<name> otherwise
# Environment: RUNOUT_BUILD_DIR=DIR uses an existing build in DIR (setup.sh then only checks packages).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
config="${1:-examples/column-voronoi.json}"
if (($# > 1)); then
  echo "quickstart.sh: one config at most (usage: deploy/quickstart.sh [CONFIG])" >&2
  exit 2
fi
case "${config}" in
  -h|--help) sed -n '2,13p' "${BASH_SOURCE[0]}"; exit 0 ;;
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

name="$(basename "${config}" .json)"
if [[ "${config}" == "${root}/examples/"* ]]; then
  out="out/example-${name#column-}"
else
  out="out/${name}"
fi

echo "quickstart.sh: running ${config#"${root}/"} -> ${out}/ (progress on stderr)"
rc=0
"${runout}" run "${config}" -o "${out}" || rc=$?
if [[ ! -f "${out}/summary.json" ]]; then
  echo "quickstart.sh: runout exited ${rc} without writing ${out}/summary.json" >&2
  exit "$((rc == 0 ? 1 : rc))"
fi
py=/usr/bin/python3
[[ -x "${py}" ]] || py=python3
"${py}" - "${out}/summary.json" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
print("run-out: R = (R_inf - R_i)/R_i = %.4f, R_inf_m = %.4g m (R_i = %.4g m, %d %s grains, status %s, halt time %.3f s)"
      % (s["runout"], s["R_inf_m"], s["R_i_m"], s["n_grains"], s["grain_model"], s["status"], s["halt_time_s"]))
EOF
exit "${rc}"
