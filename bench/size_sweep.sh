#!/usr/bin/env bash
# Cost per particle-step against the grain count, as the markdown table of docs/engine.md 17 ("Size sweep"):
# `runout_bench --grains N` for spheres (N = 1e3 .. 1e6) and Voronoi grains (N = 1e3 .. 1e5), the example
# column (alpha = 2) scaled to each N and released from rest, each size in its own process (so that the
# memory of one size is not the heap another freed).
#
# What is timed: every size runs the same steps from the release, so every row measures the same state of
# the column (the same simulated time after the release; dt differs by < 2 % between sizes):
#   1. the build of the column (not timed here; CGAL for Voronoi grains);
#   2. the first force evaluation with the first full list build, timed on its own: the "first list build"
#      column (SolverStats::rebuild_s of it, wall; then the whole first force evaluation's CPU time, in s and
#      in us a grain);
#   3. W warm-up steps (--warmup-sphere / --warmup-voronoi, default 10), not timed: the first steps after
#      the build run on a cold cache, and feature_sum's clear bounds restart at the build;
#   4. the timed window of S steps (--steps-sphere, default 200; --steps-voronoi, default 100): the
#      particle-steps/s and ns per particle-step columns (grains x S / wall), the ratio to the smallest
#      size (target: within 1.5x), the same from the process's CPU time (on a loaded machine the wall
#      time also counts the time other processes held the core), the second half of the window against its first (about 1: steady), and
#      the list rebuilds inside the window (their share of the window's wall).
# Small sizes are repeated (the median is shown) so that each row has about the same particle-steps:
# repeats = clamp(budget / (N S), 1, 9), budget 6e7 sphere / 5e5 Voronoi particle-steps. A fixed
# particle-step budget per size (the sweep of 2026-12-17) was rejected: it timed 2,000 steps at 1e3 and 20
# at 1e5, different states of the collapse (the first steps after the release carry twice the contacts a
# step of the later 2,000 does), so the rows did not compare one cost. Spheres: their lattice is 2 % apart,
# so the default window is the free fall before the first touch at every size; --warmup-sphere 8000 times
# them landed and touching (docs/engine.md 17, "Size sweep 2").
# Memory per grain: VmRSS increase over build and run (first repeat, the solver's lists alive), and the
# engine's containers (Solver::memoryUse); targets <= 1 KiB per sphere, <= 4 KiB per polyhedron.
# The default run takes about 4 minutes of one quiet core (most of it the 1e5 Voronoi row under feature_sum:
# the CGAL build, a first list build of 65 M feature pairs and 110 steps).
#
# Usage: bench/size_sweep.sh [BUILD_DIR] [--threads T] [--out FILE] [--sizes-sphere LIST] [--sizes-voronoi LIST]
#                            [--contact-model feature_sum|patch] [--steps-sphere S] [--steps-voronoi S]
#                            [--warmup-sphere W] [--warmup-voronoi W] [--json-dir DIR] [--quiet CMD]
#   --out FILE   also write the table to FILE (default: stdout only)
#   LIST         comma-separated grain counts (defaults 1000,10000,100000,1000000 and 1000,10000,100000);
#                an empty LIST skips that model
#   --contact-model  the law of the Voronoi rows (default feature_sum; docs/patch-contacts.md)
#   --json-dir DIR   keep each size's runout_bench JSON in DIR
#   --quiet CMD      run only each timed window under CMD (e.g. bench/quiet_run.sh, which pauses other work
#                    while it runs its arguments): the bench stops itself before each window
#                    (runout_bench --pause-before-window) and `CMD bash -c '...'` sends it SIGCONT and waits
#                    for the window's end; the build, first list build and warm-up run outside CMD
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build=""
threads=1
out=""
sizes_sphere="1000,10000,100000,1000000"
sizes_voronoi="1000,10000,100000"
contact_model="feature_sum"
steps_sphere=200
steps_voronoi=100
warmup_sphere=10
warmup_voronoi=10
json_dir=""
quiet=""
while (($#)); do
  case "$1" in
    --threads) threads="${2:?}"; shift 2 ;;
    --out) out="${2:?}"; shift 2 ;;
    --sizes-sphere) sizes_sphere="${2?}"; shift 2 ;;
    --sizes-voronoi) sizes_voronoi="${2?}"; shift 2 ;;
    --contact-model) contact_model="${2:?}"; shift 2 ;;
    --steps-sphere) steps_sphere="${2:?}"; shift 2 ;;
    --steps-voronoi) steps_voronoi="${2:?}"; shift 2 ;;
    --warmup-sphere) warmup_sphere="${2:?}"; shift 2 ;;
    --warmup-voronoi) warmup_voronoi="${2:?}"; shift 2 ;;
    --json-dir) json_dir="${2:?}"; shift 2 ;;
    --quiet) quiet="${2:?}"; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/{/^set -euo/d;p}' "${BASH_SOURCE[0]}"; exit 0 ;;
    -*) echo "size_sweep.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
    *) build="$1"; shift ;;
  esac
done
build="${build:-${root}/build/release}"
bench="${build}/bench/runout_bench"
[[ -x "${bench}" ]] || { echo "size_sweep.sh: ${bench} not found; build first" >&2; exit 1; }
py=/usr/bin/python3
[[ -x "${py}" ]] || py=python3
work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT

# run MODEL N STEPS WARMUP BUDGET [extra args]: one size in its own process, its JSON in work/MODEL_N.json
run() {
  local model="$1" n="$2" steps="$3" warmup="$4" budget="$5"
  shift 5
  local repeat
  repeat="$("${py}" -c "import sys; print(max(1, min(9, int(float(sys.argv[1]) / (float(sys.argv[2]) * int(sys.argv[3]))))))" \
    "${budget}" "${n}" "${steps}")"
  local args=(--model "${model}" --grains "${n}" --steps "${steps}" --warmup "${warmup}" --repeat "${repeat}"
    --threads "${threads}" --json "$@")
  if [[ -z "${quiet}" ]]; then
    "${bench}" "${args[@]}" >"${work}/${model}_${n}.json"
  else
    "${bench}" "${args[@]}" --pause-before-window >"${work}/${model}_${n}.json" &
    local pid=$!
    # /proc/PID/stat field 3: T = stopped (before a window); gone = finished
    stopped() { [[ "$(cut -d' ' -f3 "/proc/$1/stat" 2>/dev/null)" == T ]]; }
    while kill -0 "${pid}" 2>/dev/null; do
      if stopped "${pid}"; then
        ${quiet} bash -c 'kill -CONT "$1"; sleep 0.05
          while kill -0 "$1" 2>/dev/null && [[ "$(cut -d" " -f3 "/proc/$1/stat" 2>/dev/null)" != T ]]; do sleep 0.05; done' \
          _ "${pid}" ||
          echo "size_sweep.sh: ${model} ${n}: the quiet command ended before the window did (status $?); the window goes on outside it" >&2
      fi
      sleep 0.2
    done
    wait "${pid}"
  fi
  echo "size_sweep.sh: ${model} ${n} done at $(date -u +%H:%M:%S)" >&2
  if [[ -n "${json_dir}" ]]; then mkdir -p "${json_dir}" && cp "${work}/${model}_${n}.json" "${json_dir}/"; fi
}
files=()
IFS=',' read -r -a ns <<<"${sizes_sphere}"
for n in "${ns[@]}"; do
  [[ -n "${n}" ]] || continue
  run sphere "${n}" "${steps_sphere}" "${warmup_sphere}" 6e7
  files+=("${work}/sphere_${n}.json")
done
IFS=',' read -r -a ns <<<"${sizes_voronoi}"
for n in "${ns[@]}"; do
  [[ -n "${n}" ]] || continue
  run voronoi "${n}" "${steps_voronoi}" "${warmup_voronoi}" 5e5 --contact-model "${contact_model}"
  files+=("${work}/voronoi_${n}.json")
done
table="$("${py}" - "${threads}" "${contact_model}" "${files[@]}" <<'PY'
import datetime, json, statistics, sys
threads, law, files = sys.argv[1], sys.argv[2], sys.argv[3:]
cpu = open('/proc/cpuinfo').read().split('model name')[1].split(':')[1].splitlines()[0].strip()
load = open('/proc/loadavg').read().split()[:3]
print(f"Measured {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC on {cpu}, {threads} thread(s), "
      f"load average at the end {' '.join(load)}, `bench/size_sweep.sh`.\n")
print("| model | grains | window steps (warm-up) | repeats | particle-steps/s | ns / particle-step | vs smallest "
      "| CPU ns / particle-step (vs smallest) | 2nd half / 1st | rebuilds in window (share) | first list build | memory / grain | engine containers / grain |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
base, base_cpu = {}, {}
for f in files:
    o = json.load(open(f))
    (m,) = o["models"].values()
    reps = m["repeats"]
    model = f.rsplit("/", 1)[1].split("_")[0]
    pss = m["median_particle_steps_per_s"]
    ns = 1e9 / pss if pss > 0 else float("nan")
    base.setdefault(model, ns)
    cpu = statistics.median(1e9 * r["cpu_s"] / (r["n_grains"] * r["steps"]) for r in reps if r["steps"] > 0)
    base_cpu.setdefault(model, cpu)
    halves = statistics.median(r["window_halves_s"][1] / r["window_halves_s"][0] for r in reps
                               if r["window_halves_s"][0] > 0)
    r0 = reps[0]
    rebuilds = statistics.median(r["rebuilds"] for r in reps)
    share = statistics.median(r["rebuild_s"] / r["wall_s"] for r in reps if r["wall_s"] > 0)
    fb = statistics.median(r["first_build_s"] for r in reps)
    pc = statistics.median(r.get("prime_cpu_s", float("nan")) for r in reps)
    mem = m["memory"]["rss_after_run_bytes_per_grain"]
    eng = m["memory"].get("engine_bytes_per_grain", float("nan"))
    name = model if model == "sphere" else f"{model} ({law})"
    print(f"| {name} | {m['n_grains']} | {m['steps']} ({m['warmup_steps']}) | {len(reps)} | {pss:.4g} | {ns:.0f} "
          f"| {ns / base[model]:.2f}x | {cpu:.0f} ({cpu / base_cpu[model]:.2f}x) | {halves:.2f} | {rebuilds:g} ({100 * share:.0f} %) "
          f"| {fb:.3g} s; {pc:.3g} s ({1e6 * pc / m['n_grains']:.1f} us) | {mem / 1024:.2f} KiB | {eng / 1024:.2f} KiB |")
PY
)"
echo "${table}"
if [[ -n "${out}" ]]; then echo "${table}" >"${out}"; fi
