#!/usr/bin/env bash
# Cost per particle-step against the grain count, as the markdown table of docs/engine.md ("Size sweep"):
# `runout_bench --sweep` for spheres (N = 1e3 .. 1e6) and Voronoi grains (N = 1e3 .. 1e5), the example
# column (alpha = 2) scaled to each N, a fixed particle-step budget per size; per row the grains, steps,
# particle-steps/s, ns per particle-step, the ratio to the smallest size (target: within 1.5x), the list
# rebuild share, and the memory per grain (VmRSS increase over build and run, with the solver's lists;
# targets: <= 1 KiB per sphere, <= 4 KiB per polyhedron). One repeat per size (the largest sizes take
# minutes; the Voronoi build at 1e5 grains alone takes a while).
#
# Usage: bench/size_sweep.sh [BUILD_DIR] [--threads T] [--out FILE] [--sizes-sphere LIST] [--sizes-voronoi LIST]
#                            [--contact-model feature_sum|patch]
#   --out FILE   also write the table to FILE (default: stdout only)
#   LIST         comma-separated grain counts (defaults 1000,10000,100000,1000000 and 1000,10000,100000);
#                an empty LIST skips that model
#   --contact-model  the law of the Voronoi rows (default feature_sum; docs/patch-contacts.md)
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build=""
threads=1
out=""
sizes_sphere="1000,10000,100000,1000000"
sizes_voronoi="1000,10000,100000"
contact_model="feature_sum"
while (($#)); do
  case "$1" in
    --threads) threads="${2:?}"; shift 2 ;;
    --out) out="${2:?}"; shift 2 ;;
    --sizes-sphere) sizes_sphere="${2?}"; shift 2 ;;
    --sizes-voronoi) sizes_voronoi="${2?}"; shift 2 ;;
    --contact-model) contact_model="${2:?}"; shift 2 ;;
    -h|--help) sed -n '2,15p' "${BASH_SOURCE[0]}"; exit 0 ;;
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

models=()
if [[ -n "${sizes_sphere}" ]]; then
  "${bench}" --model sphere --sweep --sizes "${sizes_sphere}" --threads "${threads}" --repeat 1 --json >"${work}/sphere.json"
  models+=(sphere)
fi
if [[ -n "${sizes_voronoi}" ]]; then
  "${bench}" --model voronoi --sweep --sizes "${sizes_voronoi}" --threads "${threads}" --repeat 1 \
    --contact-model "${contact_model}" --json >"${work}/voronoi.json"
  models+=(voronoi)
fi
table="$("${py}" - "${work}" "${threads}" "${contact_model}" "${models[@]}" <<'PY'
import json, sys
work, threads, law, models = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
print(f"Measured {__import__('datetime').datetime.utcnow():%Y-%m-%d %H:%M} UTC on {open('/proc/cpuinfo').read().split('model name')[1].split(':')[1].splitlines()[0].strip()}, "
      f"{threads} thread(s), `bench/size_sweep.sh`.\n")
print("| model | grains | steps | particle-steps/s | ns / particle-step | vs smallest | rebuild share | memory / grain | engine containers / grain |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
for model in models:
    o = json.load(open(f"{work}/{model}.json"))
    rows = sorted(o["models"].values(), key=lambda m: m["n_grains"])
    base = None
    for m in rows:
        r = m["repeats"][0]
        pss = m["median_particle_steps_per_s"]
        ns = 1e9 / pss if pss > 0 else float("nan")
        base = base or ns
        wall = sum(r["stage_s"].values())
        share = r["stage_s"]["broad"] / wall if wall > 0 else 0.0
        mem = m["memory"]["rss_after_run_bytes_per_grain"]
        eng = m["memory"].get("engine_bytes_per_grain", float("nan"))
        name = model if model == "sphere" else f"{model} ({law})"
        print(f"| {name} | {m['n_grains']} | {m['steps']} | {pss:.4g} | {ns:.0f} | {ns / base:.2f}x | {100 * share:.0f} % | {mem / 1024:.2f} KiB | {eng / 1024:.2f} KiB |")
PY
)"
echo "${table}"
if [[ -n "${out}" ]]; then echo "${table}" >"${out}"; fi
