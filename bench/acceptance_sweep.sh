#!/usr/bin/env bash
# The analysis acceptance sweep (issue "Analysis and outputs"): Voronoi columns at R_i/d in {2.5, 5},
# alpha from 0.5 to 12, mu_p in {0.2, 0.4, 0.6}, mu_w = 0.4, e = 0.1, d = 2 mm, through a local runoutd;
# then `runout analyze` (transition point per size) and `runout plot` (the figures) on the sweep.
#
# Speed settings (stated in the closing note): the paper's stiffness k_n = 4000 N/m, dt_safety = 0.15
# (3x the standard step), at rest when KE < 1e-4 of the released energy for 0.02 s. At dt_safety = 0.15
# a few Voronoi columns trip the overlap guard (a grain pair with 70-80 feature springs: the step is
# past the stability limit dt_safety sqrt(2 n) < 2 for that pair); --rerun-failed resubmits those at
# dt_safety = 0.1.
#
# Usage: bench/acceptance_sweep.sh [BUILD_DIR] [--out DIR] [--jobs N] [--alphas-2.5 LIST] [--alphas-5 LIST]
#   BUILD_DIR  build folder with client/runout and server/runoutd (default build/release)
#   --out DIR  data dir of the server, analysis and figures (default out/acceptance-sweep)
#   --jobs N   concurrent jobs (default: the core count)
# About 2.5 hours on 2 cores shared with other work (2026-12-13).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${root}/build/release"
out="${root}/out/acceptance-sweep"
jobs="$(nproc)"
alphas_small="0.5,1,2,3,4,6,8,10,12"
alphas_large="0.5,1,2,3,4,6,8,12"
while (($#)); do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --alphas-2.5) alphas_small="$2"; shift 2 ;;
    --alphas-5) alphas_large="$2"; shift 2 ;;
    -h|--help) sed -n '2,17p' "${BASH_SOURCE[0]}"; exit 0 ;;
    -*) echo "acceptance_sweep.sh: unknown option $1" >&2; exit 2 ;;
    *) build="$1"; shift ;;
  esac
done
runout="${build}/client/runout"
mkdir -p "${out}"
base="${out}/base.json"
cat > "${base}" <<'EOF'
{"schema": "runout.column/1", "grain_model": "voronoi", "d_m": 0.002, "R_i_over_d": 2.5, "alpha": 4,
 "density_kg_m3": 2650, "restitution": 0.1, "mu_p": 0.4, "mu_w": 0.4, "seed": 1,
 "dt_safety": 0.15, "stop_ke_fraction": 1e-4, "stop_hold_s": 0.02, "t_max_s": 5}
EOF
"${runout}" server --bind tcp://127.0.0.1:0 --data-dir "${out}/data" --endpoint-file "${out}/endpoint" \
  -- --jobs "${jobs}" > "${out}/runoutd.log" 2>&1 &
server_pid=$!
trap 'kill "${server_pid}" 2>/dev/null || true' EXIT
for _ in $(seq 100); do [[ -s "${out}/endpoint" ]] && break; sleep 0.1; done
export RUNOUT_SERVER="$(cat "${out}/endpoint")"

sweeps=()
for spec in "2.5:${alphas_small}" "5:${alphas_large}"; do
  size="${spec%%:*}"; alphas="${spec#*:}"
  "${runout}" sweep "${base}" --axis "R_i_over_d=${size}" --axis "alpha=${alphas}" --axis mu_p=0.2,0.4,0.6 \
    --json > "${out}/sweep-${size}.json"
  sweeps+=("$(/usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["sweep_id"])' \
              "${out}/sweep-${size}.json")")
done
echo "sweeps ${sweeps[*]} on ${RUNOUT_SERVER}" >&2
# Wait for every job to end.
while "${runout}" list --state PENDING --state RUNNING -q --limit 1000 | grep -q .; do sleep 30; done
# Resubmit failed points at dt_safety = 0.1.
failed=$("${runout}" list --state FAILED -q --limit 1000)
reruns=()
for j in ${failed}; do
  # The grid point of the failed job, from the sweep replies.
  /usr/bin/python3 - "${base}" "${j}" "${out}/rerun-${j}.json" "${out}"/sweep-*.json <<'EOF'
import json, sys
c = json.load(open(sys.argv[1]))
for f in sys.argv[4:]:
    for job in json.load(open(f))["jobs"]:
        if job["job_id"] == sys.argv[2]:
            c.update(job["point"])
c["dt_safety"] = 0.1
json.dump(c, open(sys.argv[3], "w"))
EOF
  reruns+=("$("${runout}" submit -q "${out}/rerun-${j}.json")")
done
for j in "${reruns[@]}"; do "${runout}" watch "${j}" -q > /dev/null || true; done
"${runout}" analyze "${sweeps[@]}" "${reruns[@]}" | tee "${out}/analysis.txt"
"${runout}" analyze "${sweeps[@]}" "${reruns[@]}" --json > "${out}/analysis.json"
"${runout}" plot "${sweeps[@]}" "${reruns[@]}" -o "${out}/figures"
