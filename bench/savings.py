#!/usr/bin/env python3
"""What modelling only what the scene needs saves (issue "Speed against accuracy").

Runs one column (default: Voronoi grains, R_i/d 2.5, alpha 4, seed 1, the `standard` preset) through
`runout run` in variants that add or drop one piece of work, interleaved (A B C ... A B C ...) so that a
change of machine load hits every variant alike, and reports the median CPU time (user + system of the
`runout run` process, which a busy machine disturbs far less than the wall time) and wall time of each
against the plain run:

  plain        standard preset: stop rule, series every 5 ms, results.h5 + xdmf, no diagnostics
  no_series    series_interval_s = 0 (no energy account: the contact loops skip the bookkeeping)
  no_files     results_h5 = false and no series: only summary.json and grains.csv
  diagnostics  + contact snapshot / strong force network at 0.05 s and G(z) / xi at 0.05 s
  sleep        + grain sleeping (sleep_speed_rel 1e-3)
  strict_stop  a stop rule 10^7 times stricter (stop_ke_fraction 1e-12)

and, computed from the plain run's step count and time step, how many more steps a run to a fixed
t_max = 5 s (a code without a stop rule) would take;

and the share of the step spent on the analytic floor and tube (the solver's `walls` stage) in the
plain run. Writes OUT/savings.md and OUT/savings.json.

Usage: bench/savings.py --runout build/release/client/runout [--model voronoi] [--size 2.5] [--alpha 4]
       [--repeats 2] [--out out/savings] [--skip fixed_time]
"""
import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time

VARIANTS = [
    ("plain", {}),
    ("no_series", {"series_interval_s": 0}),
    ("no_files", {"series_interval_s": 0, "results_h5": False}),
    ("diagnostics", {"contact_snapshot_s": 0.05, "correlation_t_s": 0.05}),
    ("sleep", {"sleep_speed_rel": 1e-3}),
    ("strict_stop", {"stop_ke_fraction": 1e-12}),
]


def run(runout, cfg, out_dir, reuse):
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "config.in.json")
    wall_file = os.path.join(out_dir, "process_times_s.json")
    same = False
    if reuse and os.path.exists(wall_file) and os.path.exists(path):
        with open(path) as f:
            same = json.load(f) == cfg
    if same:
        with open(wall_file) as f:
            wall, cpu = json.load(f)
    else:
        with open(path, "w") as f:
            json.dump(cfg, f)
        t0 = time.monotonic()
        ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        p = subprocess.run([runout, "run", path, "-o", out_dir, "--json", "-q"], capture_output=True, text=True)
        ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        wall = time.monotonic() - t0
        cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
        if p.returncode != 0:
            sys.exit(f"savings.py: {out_dir}: runout run exited {p.returncode}: {p.stderr.strip()[-300:]}")
        with open(wall_file, "w") as f:
            json.dump([wall, cpu], f)
    with open(os.path.join(out_dir, "summary.json")) as f:
        s = json.load(f)
    stages = s.get("timing", {}).get("stage_s", {})
    total = sum(stages.values()) or float("nan")
    return {"wall_s": wall, "cpu_s": cpu, "engine_wall_s": s.get("wall_s"), "steps": s.get("steps"), "dt_s": s.get("dt_s"),
            "status": s.get("status"), "runout": s.get("runout"), "end_time_s": s.get("end_time_s"),
            "walls_share": stages.get("walls", float("nan")) / total,
            "asleep_fraction": s.get("sleep", {}).get("asleep_fraction")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runout", required=True)
    ap.add_argument("--model", default="voronoi")
    ap.add_argument("--size", type=float, default=2.5)
    ap.add_argument("--alpha", type=float, default=4.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out", default="out/savings")
    ap.add_argument("--skip", default="", help="comma list of variants to leave out")
    ap.add_argument("--reuse", action="store_true", help="take runs (and their measured wall time) from OUT")
    a = ap.parse_args()
    skip = set(a.skip.split(",")) if a.skip else set()
    variants = [v for v in VARIANTS if v[0] not in skip]
    base = {"schema": "runout.column/1", "grain_model": a.model, "d_m": 0.002, "R_i_over_d": a.size,
            "alpha": a.alpha, "mu_p": 0.4, "mu_w": 0.4, "restitution": 0.1, "seed": a.seed, "t_max_s": 5.0}
    results = {name: [] for name, _ in variants}
    for k in range(a.repeats):
        for name, extra in variants:
            r = run(a.runout, dict(base, **extra), os.path.join(a.out, f"{name}_{k}"), a.reuse)
            results[name].append(r)
            print(f"[{k + 1}/{a.repeats}] {name}: {r['status']} R={r['runout']:.3g} cpu={r['cpu_s']:.1f}s "
                  f"wall={r['wall_s']:.1f}s "
                  f"steps={r['steps']}", file=sys.stderr)
    plain = statistics.median(r["cpu_s"] for r in results["plain"])
    plain_wall = statistics.median(r["wall_s"] for r in results["plain"])
    plain_steps = results["plain"][0]["steps"]
    lines = [f"Column: {a.model}, R_i/d {a.size:g}, alpha {a.alpha:g}, seed {a.seed}, `standard` preset; "
             f"median CPU and wall time of the `runout run` process over {a.repeats} interleaved repeats, on {platform.node()} "
             f"({os.cpu_count()} cores), {time.strftime('%Y-%m-%d', time.gmtime())}. Generated by "
             f"`bench/savings.py --model {a.model} --size {a.size:g} --alpha {a.alpha:g} --repeats {a.repeats}`.",
             "",
             "| variant | what changes | CPU [s] | against plain | wall [s] | against plain | steps | R |",
             "|---|---|---|---|---|---|---|---|"]
    what = {"plain": "stop rule, 5 ms series, results.h5 + xdmf", "no_series": "no time series / energy account",
            "no_files": "no series, no results.h5 / xdmf", "diagnostics": "+ contacts, force network, G(z) at 0.05 s",
            "sleep": "+ grain sleeping (1e-3 sqrt(g d))", "strict_stop": "stop rule at KE < 1e-12 PE (1e-5)"}
    summary = {}
    for name, _ in variants:
        rs = results[name]
        cpu = statistics.median(r["cpu_s"] for r in rs)
        wall = statistics.median(r["wall_s"] for r in rs)
        summary[name] = {"cpu_s": cpu, "ratio": cpu / plain, "wall_s": wall, "wall_ratio": wall / plain_wall,
                         "steps": rs[0]["steps"], "runout": rs[0]["runout"], "walls_share": rs[0]["walls_share"],
                         "asleep_fraction": rs[0]["asleep_fraction"], "cpus": [r["cpu_s"] for r in rs],
                         "walls": [r["wall_s"] for r in rs]}
        lines.append(f"| {name} | {what[name]} | {cpu:.1f} | {cpu / plain:.2f}x | {wall:.1f} | {wall / plain_wall:.2f}x | "
                     f"{rs[0]['steps']} | {rs[0]['runout']:.2f} |")
    p = results["plain"][0]
    lines += ["",
              f"- The analytic floor and tube (one plane and one cylinder, per core vertex) take "
              f"{100 * p['walls_share']:.1f} % of the solver's stage time in the plain run.",
              f"- The plain run stops at t = {p['end_time_s']:.3f} s after {plain_steps} steps; a run to a fixed "
              f"t_max = 5 s would take {5.0 / p['dt_s']:.0f} steps, {5.0 / p['dt_s'] / plain_steps:.1f}x as many "
              "(computed from the time step: a resting pile costs about what a moving one does per step)."]
    if "sleep" in summary and summary["sleep"]["asleep_fraction"] is not None:
        lines.append(f"- With sleeping, {100 * summary['sleep']['asleep_fraction']:.0f} % of the grain-steps were "
                     "asleep.")
    md = "\n".join(lines) + "\n"
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "savings.md"), "w") as f:
        f.write(md)
    with open(os.path.join(a.out, "savings.json"), "w") as f:
        json.dump({"plain_cpu_s": plain, "plain_wall_s": plain_wall, "variants": summary}, f, indent=1)
    print(md)


if __name__ == "__main__":
    main()
