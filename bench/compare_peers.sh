#!/usr/bin/env bash
# Compares runout's sphere throughput with the LIGGGHTS peer of the same scene, in one sitting on one
# machine, and reports the Voronoi throughput against the project's target.
#
#   1. ROUNDS times, alternately: `runout_bench --model sphere --json --repeat 1` and
#      bench/peers/run_liggghts.sh (so a load spike on the machine hits both, not one);
#   2. prints both medians (particle-steps/s) and the ratio ours / LIGGGHTS;
#   3. `runout_bench --model voronoi --json` and its median against the target of 5e5 particle-steps/s.
# Both codes run serially on one core; the scenes are the example column (R_i = 10 mm, H_i = 20 mm,
# d = 2 mm), 20000 steps after the release; the grain counts differ a little (runout: FCC lattice with
# 20 % deleted; the LIGGGHTS deck: simple cubic lattice) and particle-steps/s normalises for that.
#
# Usage: bench/compare_peers.sh [BUILD_DIR] [--rounds N] [--voronoi-repeat R]
#   BUILD_DIR        CMake build folder holding bench/runout_bench (default: build/release)
#   --rounds N       alternations (default 3)
#   --voronoi-repeat repeats of the Voronoi run (default 3)
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build=""
rounds=3
voronoi_repeat=3
target=5e5
while (($#)); do
  case "$1" in
    --rounds) rounds="${2:?--rounds needs a value}"; shift 2 ;;
    --voronoi-repeat) voronoi_repeat="${2:?--voronoi-repeat needs a value}"; shift 2 ;;
    -h|--help) sed -n '2,17p' "${BASH_SOURCE[0]}"; exit 0 ;;
    -*) echo "compare_peers.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
    *)
      if [[ -n "${build}" ]]; then echo "compare_peers.sh: one build folder only" >&2; exit 2; fi
      build="$1"; shift ;;
  esac
done
[[ "${rounds}" =~ ^[1-9][0-9]*$ ]] || { echo "compare_peers.sh: --rounds must be a positive integer" >&2; exit 2; }
[[ "${voronoi_repeat}" =~ ^[1-9][0-9]*$ ]] || {
  echo "compare_peers.sh: --voronoi-repeat must be a positive integer" >&2; exit 2; }
build="${build:-${root}/build/release}"
bench="${build}/bench/runout_bench"
if [[ ! -x "${bench}" ]]; then
  echo "compare_peers.sh: ${bench} not found; build first (deploy/setup.sh, or" >&2
  echo "  cmake -S ${root} -B ${build} -G Ninja -DCMAKE_BUILD_TYPE=Release && cmake --build ${build})" >&2
  exit 1
fi
peer="${root}/bench/peers/run_liggghts.sh"
py=/usr/bin/python3
[[ -x "${py}" ]] || py=python3

# json_get FILE EXPR: evaluates EXPR on the JSON object `o` read from FILE.
json_get() {
  "${py}" -c 'import json, sys; o = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"
}
# median of the numbers given as arguments
median() {
  "${py}" -c 'import statistics, sys; print("%.6g" % statistics.median(float(x) for x in sys.argv[1:]))' "$@"
}

work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT

echo "host: $(hostname), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //' || echo unknown CPU)"
echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ); runout_bench: ${bench}"

ours=()
theirs=()
ours_n=""
theirs_n=""
for ((i = 1; i <= rounds; ++i)); do
  "${bench}" --model sphere --json --repeat 1 >"${work}/ours-${i}.json"
  o="$(json_get "${work}/ours-${i}.json" 'o["models"]["sphere"]["median_particle_steps_per_s"]')"
  ours_n="$(json_get "${work}/ours-${i}.json" 'o["models"]["sphere"]["n_grains"]')"
  line="$("${peer}")"
  t="$(sed -n 's/^liggghts_particle_steps_per_s=\([^ ]*\).*/\1/p' <<<"${line}")"
  theirs_n="$(sed -n 's/.* n=\([0-9]*\).*/\1/p' <<<"${line}")"
  if [[ -z "${t}" ]]; then
    echo "compare_peers.sh: unexpected output from run_liggghts.sh: ${line}" >&2
    exit 1
  fi
  ours+=("${o}")
  theirs+=("${t}")
  printf 'round %d: runout %.4g, LIGGGHTS %.4g particle-steps/s\n' "${i}" "${o}" "${t}"
done
ours_med="$(median "${ours[@]}")"
theirs_med="$(median "${theirs[@]}")"
ratio="$("${py}" -c 'import sys; print("%.3f" % (float(sys.argv[1]) / float(sys.argv[2])))' "${ours_med}" "${theirs_med}")"
printf 'sphere:  runout median %.4g particle-steps/s (%s grains), LIGGGHTS median %.4g (%s grains), ratio runout/LIGGGHTS %s\n' \
  "${ours_med}" "${ours_n}" "${theirs_med}" "${theirs_n}" "${ratio}"

"${bench}" --model voronoi --json --repeat "${voronoi_repeat}" >"${work}/voronoi.json"
v="$(json_get "${work}/voronoi.json" 'o["models"]["voronoi"]["median_particle_steps_per_s"]')"
vn="$(json_get "${work}/voronoi.json" 'o["models"]["voronoi"]["n_grains"]')"
vsteps="$(json_get "${work}/voronoi.json" 'o["models"]["voronoi"]["steps"]')"
vratio="$("${py}" -c 'import sys; print("%.3f" % (float(sys.argv[1]) / float(sys.argv[2])))' "${v}" "${target}")"
verdict="below"
if "${py}" -c 'import sys; sys.exit(0 if float(sys.argv[1]) >= float(sys.argv[2]) else 1)' "${v}" "${target}"; then
  verdict="meets"
fi
printf 'voronoi: runout median %.4g particle-steps/s (%s grains, %s steps, %s repeats), target %s: ratio %s (%s target)\n' \
  "${v}" "${vn}" "${vsteps}" "${voronoi_repeat}" "${target}" "${vratio}" "${verdict}"
