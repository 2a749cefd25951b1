#!/usr/bin/env bash
# Thread scaling of the step, in one sitting: for spheres and Voronoi grains at about N grains (default
# 5000 and 5000: the acceptance asks N >= 5000), ROUNDS alternations of `runout_bench --threads 1` and
# `--threads T` (so a load spike hits both), then the medians, the speed-up and the parallel efficiency
# speed-up / T. Target (issue 10): speed-up >= 1.7 for T = 2 (85 %). Also checks that both runs ended in the
# same final kinetic energy (bitwise, printed with 17 digits): the thread count must not change the result.
#
# Usage: bench/threads_bench.sh [BUILD_DIR] [--threads T] [--rounds N] [--sphere-grains N] [--voronoi-grains N]
#   BUILD_DIR  CMake build folder holding bench/runout_bench (default: build/release)
#   Run it on a quiet machine: with another job on the cores the speed-up means nothing.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build=""
threads=2
rounds=3
sphere_n=5000
voronoi_n=5000
while (($#)); do
  case "$1" in
    --threads) threads="${2:?--threads needs a value}"; shift 2 ;;
    --rounds) rounds="${2:?--rounds needs a value}"; shift 2 ;;
    --sphere-grains) sphere_n="${2:?}"; shift 2 ;;
    --voronoi-grains) voronoi_n="${2:?}"; shift 2 ;;
    -h|--help) sed -n '2,11p' "${BASH_SOURCE[0]}"; exit 0 ;;
    -*) echo "threads_bench.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
    *) build="$1"; shift ;;
  esac
done
build="${build:-${root}/build/release}"
bench="${build}/bench/runout_bench"
[[ -x "${bench}" ]] || { echo "threads_bench.sh: ${bench} not found; build first" >&2; exit 1; }
py=/usr/bin/python3
[[ -x "${py}" ]] || py=python3
work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT

echo "host: $(hostname), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //' || echo unknown CPU)"
echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ); runout_bench: ${bench}; threads 1 vs ${threads}, ${rounds} rounds"
# The core-to-core round trip before and after the runs (bench/probes/pingpong.cpp): on a VM the host may
# place two vCPUs near (~110 ns) or far (~375-460 ns) apart, and the sphere step's two-thread speed-up
# follows it (docs/engine.md 17, "Sphere threads 3"), so a speed-up is only read beside this.
probe=""
if command -v g++ >/dev/null && g++ -O2 -fopenmp -pthread "${root}/bench/probes/pingpong.cpp" -o "${work}/pingpong" 2>/dev/null; then
  probe="${work}/pingpong"
  echo "core round trip before: $("${probe}" | head -1 | sed 's/round trip //')"
fi

for model in sphere voronoi; do
  n="${sphere_n}"
  [[ "${model}" == voronoi ]] && n="${voronoi_n}"
  for ((i = 1; i <= rounds; ++i)); do
    for t in 1 "${threads}"; do
      "${bench}" --model "${model}" --grains "${n}" --threads "${t}" --repeat 1 --json >"${work}/${model}-${t}-${i}.json"
    done
  done
  "${py}" - "${work}" "${model}" "${threads}" "${rounds}" <<'PY'
import json, statistics, sys
work, model, threads, rounds = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
def load(t, i):
    o = json.load(open(f"{work}/{model}-{t}-{i}.json"))
    (m,) = o["models"].values()
    return m
one = [load(1, i) for i in range(1, rounds + 1)]
many = [load(threads, i) for i in range(1, rounds + 1)]
p1 = statistics.median(m["median_particle_steps_per_s"] for m in one)
pt = statistics.median(m["median_particle_steps_per_s"] for m in many)
ke1 = {repr(m["repeats"][0]["final_kinetic_J"]) for m in one}
ket = {repr(m["repeats"][0]["final_kinetic_J"]) for m in many}
same = "same" if ke1 == ket and len(ke1) == 1 else f"DIFFERENT ({ke1} vs {ket})"
s = pt / p1
print(f"{model}: {one[0]['n_grains']} grains, {one[0]['steps']} steps: 1 thread {p1:.4g}, {threads} threads {pt:.4g} "
      f"particle-steps/s: speed-up {s:.3f}, efficiency {100 * s / threads:.0f} %; final KE {same}")
stages = one[0]["repeats"][0]["stage_s"], many[0]["repeats"][0]["stage_s"]
print("  stages [s], 1 vs %d threads: " % threads + ", ".join(f"{k} {stages[0][k]:.3f}/{stages[1][k]:.3f}" for k in stages[0]))
PY
done
[[ -n "${probe}" ]] && echo "core round trip after: $("${probe}" | head -1 | sed 's/round trip //')"
exit 0
