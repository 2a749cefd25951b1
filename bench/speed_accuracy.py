#!/usr/bin/env python3
"""The measured speed/accuracy trade of runout's fidelity knobs (issue "Speed against accuracy").

Runs an ensemble of the same columns (sizes x aspect ratios x seeds) at every preset and at single-knob
variations of the `standard` preset, through `runout run` (the pipeline runoutd's workers use), and writes
  OUT/runs.csv                 one row per run
  OUT/table.md                 the table (also embedded in the generated doc)
  OUT/speed_accuracy.svg       speed-up against run-out difference, per variant (gnuplot)
  DOC (docs/speed-accuracy.md) the generated page, when --doc is given

Differences are paired by seed: a seed fixes the initial packing, so variant and reference start from the
same grains and the difference is the knob's, not the packing's. Each quantity Q (run-out R, H_inf, halt
time, xi) is reported as the mean and the standard deviation over seeds (and columns) of
(Q_variant - Q_reference) / Q_reference, beside the seed noise: the standard deviation over seeds of
Q_reference itself, relative to its mean, averaged over the columns. A difference smaller than the seed
noise is not distinguishable from changing the packing.

Usage: bench/speed_accuracy.py --runout build/release/client/runout [--sizes 2.5,5,10] [--alphas 1,4,10]
       [--seeds 5] [--model voronoi] [--jobs 2] [--variants presets|all|NAME,...] [--baseline reference]
       [--out out/speed-accuracy] [--reuse] [--rows-from CSV] [--doc docs/speed-accuracy.md [--section NAME]]

Resuming a sitting cut short: OUT/runs.csv is rewritten after every finished run, and each run keeps its
directory under OUT. Rerunning the same command with --reuse takes every run whose OUT/<variant>/<column>
holds a summary.json written for the same config, and runs only the rest (a run killed mid-way left no
summary and runs again). Without the out dir, --rows-from CSV (a runs.csv or a committed docs/*-runs.csv
of the same binary) takes the rows it has for a (variant, R_i/d, alpha, seed) instead of running them.

--variants NAME,... runs only those variants and the --baseline they are paired against (default
`reference`; `--baseline standard --variants patch` compares the patch law with the standard preset's
feature_sum). --section NAME writes the tables into DOC between `<!-- begin NAME -->` and `<!-- end NAME -->`
(appended when the markers are missing), leaving the rest of DOC alone, and the rows to
docs/speed-accuracy-NAME-runs.csv.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time

# Single-knob variations of `standard` (the preset's other values unchanged). Each says what it buys.
KNOBS = [
    ("dt_safety=0.1", {"dt_safety": 0.1}, "time step x2"),
    ("dt_safety=0.025", {"dt_safety": 0.025}, "time step / 2"),
    ("k_n/4", {"k_n_N_m": 1000.0}, "softer contacts (k_n 4000 -> 1000 N/m): dt x2"),
    ("skin_rel=0.02", {"skin_rel": 0.02}, "thinner Verlet skin"),
    ("skin_rel=0.2", {"skin_rel": 0.2}, "thicker Verlet skin"),
    ("stop_ke=1e-4", {"stop_ke_fraction": 1e-4, "stop_hold_s": 0.02}, "earlier stop"),
    ("no_results_h5", {"results_h5": False, "series_interval_s": 0}, "no results file / series"),
    ("sleep", {"sleep_speed_rel": 1e-3}, "grain sleeping below 1e-3 sqrt(g d) for 0.02 s"),
    ("sphere", {"grain_model": "sphere"}, "spheres instead of polyhedra"),
    ("patch", {"contact_model": "patch"}, "one contact manifold per grain pair"),
    # The patch law's stiffest pair is k_n however many features touch (docs/patch-contacts.md 8), where the
    # feature sum's reaches s k_n with s up to 83: the same dt_safety is a far smaller step for it.
    ("patch_dt0.15", {"contact_model": "patch", "dt_safety": 0.15}, "patch law at 3x the time step"),
    ("patch_dt0.25", {"contact_model": "patch", "dt_safety": 0.25}, "patch law at 5x the time step"),
    ("patch_dt0.15_sleep", {"contact_model": "patch", "dt_safety": 0.15, "sleep_speed_rel": 1e-3},
     "patch law at 3x the time step, grain sleeping as `sleep`"),
]
PRESETS = ["reference", "standard", "draft"]
QUANTITIES = [("runout", "R"), ("R95", "R95"), ("H_inf_m", "H_inf"), ("halt_time_s", "halt"), ("xi_m", "xi")]
# Run-out measures of a column that barely spreads (reference R below this) have no meaningful relative
# difference (R = 0.4 against 0 is "infinitely" off): such columns enter only the absolute difference.
SPREAD = {"runout", "R95"}
MIN_SPREAD = 0.5


def run_one(runout, cfg, out_dir, reuse=False):
    os.makedirs(out_dir, exist_ok=True)
    summary = os.path.join(out_dir, "summary.json")
    if reuse and os.path.exists(summary):
        with open(os.path.join(out_dir, "config.in.json")) as f:
            if json.load(f) == cfg:
                return summary_row(summary, 0, "", None)
    path = os.path.join(out_dir, "config.in.json")
    with open(path, "w") as f:
        json.dump(cfg, f)
    t0 = time.monotonic()
    p = subprocess.run([runout, "run", path, "-o", out_dir, "--json", "-q"], capture_output=True, text=True)
    wall = time.monotonic() - t0
    return summary_row(summary, p.returncode, p.stderr, wall)


def summary_row(path, exit_code, stderr, wall):
    s = {}
    try:
        with open(path) as f:
            s = json.load(f)
    except (OSError, ValueError):
        pass
    corr = s.get("diagnostics", {}).get("correlation", {})
    r95 = mass_radius(os.path.join(os.path.dirname(path), "grains.csv"), 0.95)
    R_i = s.get("R_i_m", float("nan"))
    return {
        "R95": (r95 - R_i) / R_i if R_i == R_i and R_i > 0 else float("nan"),
        "exit": exit_code,
        "status": s.get("status", "no summary"),
        "message": s.get("message", stderr.strip()[-200:]),
        "n_grains": s.get("n_grains", 0),
        "steps": s.get("steps", 0),
        "wall_s": s.get("wall_s", wall if wall is not None else float("nan")),
        "particle_steps_per_s": s.get("particle_steps_per_s", 0.0),
        "runout": s.get("runout", float("nan")),
        "H_inf_m": s.get("H_inf_m", float("nan")),
        "halt_time_s": s.get("halt_time_s", float("nan")),
        "xi_m": corr.get("xi_m", float("nan")) if corr.get("ok", False) else float("nan"),
    }


def mass_radius(csv_path, fraction):
    """The horizontal distance from the axis within which `fraction` of the grain mass lies (grains.csv):
    a continuous run-out measure beside the paper's histogram rule, whose R moves in steps of d / R_i."""
    pts = []
    try:
        with open(csv_path) as f:
            for line in f:
                if line.startswith("#"):
                    continue
                c = line.split(",")
                pts.append((math.hypot(float(c[1]), float(c[2])), float(c[11])))
    except (OSError, ValueError, IndexError):
        return float("nan")
    if not pts:
        return float("nan")
    pts.sort()
    total = sum(m for _, m in pts)
    acc = 0.0
    for r, m in pts:
        acc += m
        if acc >= fraction * total:
            return r
    return pts[-1][0]


KEYS = ["variant", "R_i_over_d", "alpha", "seed", "exit", "status", "n_grains", "steps", "wall_s",
        "particle_steps_per_s", "runout", "R95", "H_inf_m", "halt_time_s", "xi_m", "message"]


def write_rows(path, rows):
    rows = sorted(rows, key=lambda r: (r["variant"], r["R_i_over_d"], r["alpha"], r["seed"]))
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=KEYS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def read_rows(path):
    """Rows of a runs.csv keyed by (variant, R_i/d, alpha, seed), with the numbers as numbers."""
    out = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            for k in ("R_i_over_d", "alpha", "wall_s", "particle_steps_per_s", "runout", "R95", "H_inf_m",
                      "halt_time_s", "xi_m"):
                r[k] = float(r[k]) if r[k] not in ("", None) else float("nan")
            for k in ("seed", "exit", "n_grains", "steps"):
                r[k] = int(r[k])
            out[(r["variant"], r["R_i_over_d"], r["alpha"], r["seed"])] = r
    return out


def rel(a, b):
    if not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return float("nan")
    return (a - b) / b


def mean_std(xs):
    xs = [x for x in xs if math.isfinite(x)]
    if not xs:
        return float("nan"), float("nan"), 0
    return statistics.fmean(xs), (statistics.stdev(xs) if len(xs) > 1 else 0.0), len(xs)


def pct(m, s):
    if not math.isfinite(m):
        return "-"
    return f"{100 * m:+.1f} +- {100 * s:.1f} %"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runout", required=True)
    ap.add_argument("--sizes", default="2.5,5,10")
    ap.add_argument("--alphas", default="1,4,10")
    ap.add_argument("--columns", default="",
                    help="explicit columns L:alpha,... instead of the product of --sizes and --alphas")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--model", default="voronoi")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--variants", default="all",
                    help="presets | all | a comma list of variant names (presets and knobs, e.g. "
                         "reference,standard,draft,k_n/4)")
    ap.add_argument("--out", default="out/speed-accuracy")
    ap.add_argument("--doc", default="")
    ap.add_argument("--t-max", type=float, default=5.0)
    ap.add_argument("--include", default="",
                    help="a markdown file (bench/savings.py's savings.md) for the section on what modelling only "
                         "what the scene needs saves")
    ap.add_argument("--note", default="", help="a paragraph for the doc (conditions of the sitting)")
    ap.add_argument("--reuse", action="store_true",
                    help="take a run's summary.json from an earlier run into OUT when its config is the same")
    ap.add_argument("--rows-from", default="",
                    help="a runs.csv whose rows (by variant, R_i/d, alpha, seed) are taken instead of running")
    ap.add_argument("--baseline", default="reference",
                    help="the variant every other is paired against and whose seed noise is reported")
    ap.add_argument("--accept-time-limit", action="store_true",
                    help="let runs that reached t_max before the stop rule held enter the differences (their "
                         "deposit as it stands at t_max, their halt time = t_max: a lower bound)")
    ap.add_argument("--section", default="",
                    help="write into DOC only the section between <!-- begin NAME --> and <!-- end NAME -->")
    a = ap.parse_args()
    if a.columns:
        columns = [tuple(float(v) for v in c.split(":")) for c in a.columns.split(",")]
    else:
        columns = [(float(L), float(al)) for L in a.sizes.split(",") for al in a.alphas.split(",")]
    ensemble = a.columns or f"R_i/d {a.sizes} x alpha {a.alphas}"
    seeds = list(range(1, a.seeds + 1))
    variants = [(p, {"preset": p}, "preset") for p in PRESETS]
    variants += [(name, dict({"preset": "standard"}, **knob), why) for name, knob, why in KNOBS]
    if a.variants == "presets":
        variants = [v for v in variants if v[0] in PRESETS]
    elif a.variants != "all":
        wanted = a.variants.split(",")
        unknown = [w for w in wanted if w not in [v[0] for v in variants]]
        if unknown:
            sys.exit(f"speed_accuracy.py: unknown variants {unknown}")
        if a.baseline not in wanted:
            wanted.insert(0, a.baseline)
        variants = [v for v in variants if v[0] in wanted]
    if a.baseline not in [v[0] for v in variants]:
        sys.exit(f"speed_accuracy.py: the baseline {a.baseline} is not among the variants")
    base = a.baseline

    tasks = []
    for name, extra, _ in variants:
        for L, alpha in columns:
                for seed in seeds:
                    cfg = {"schema": "runout.column/1", "grain_model": a.model, "d_m": 0.002, "R_i_over_d": L,
                           "alpha": alpha, "mu_p": 0.4, "mu_w": 0.4, "restitution": 0.1, "seed": seed,
                           "t_max_s": a.t_max, "correlation_t_s": 0.05}
                    cfg.update(extra)
                    tag = f"{name.replace('/', '_')}/L{L:g}_a{alpha:g}_s{seed}"
                    tasks.append((name, L, alpha, seed, cfg, os.path.join(a.out, tag)))
    # Seed-major order: a sitting cut short still holds complete paired sets for the first seeds.
    order = {v[0]: k for k, v in enumerate(variants)}
    tasks.sort(key=lambda t: (t[3], t[1] * t[1] * t[1] * t[2], order[t[0]]))
    rows = []
    if a.rows_from:
        have = read_rows(a.rows_from)
        keep = []
        for t in tasks:
            r = have.get((t[0], t[1], t[2], t[3]))
            if r is not None:
                rows.append(r)
            else:
                keep.append(t)
        print(f"{len(tasks) - len(keep)} runs taken from {a.rows_from}", file=sys.stderr)
        tasks = keep
    print(f"{len(tasks)} runs on {a.jobs} workers", file=sys.stderr)
    os.makedirs(a.out, exist_ok=True)
    write_rows(os.path.join(a.out, "runs.csv"), rows)
    with cf.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        futs = {ex.submit(run_one, a.runout, t[4], t[5], a.reuse): t for t in tasks}
        for i, fut in enumerate(cf.as_completed(futs)):
            name, L, alpha, seed, _, _ = futs[fut]
            r = fut.result()
            r.update({"variant": name, "R_i_over_d": L, "alpha": alpha, "seed": seed})
            rows.append(r)
            # Rewritten after every run, so a sitting cut short keeps what finished (see --rows-from).
            write_rows(os.path.join(a.out, "runs.csv"), rows)
            print(f"[{i + 1}/{len(tasks)}] {name} L={L:g} alpha={alpha:g} seed={seed}: {r['status']} "
                  f"R={r['runout']:.3g} wall={r['wall_s']:.1f}s", file=sys.stderr)
    rows.sort(key=lambda r: (r["variant"], r["R_i_over_d"], r["alpha"], r["seed"]))

    by = {(r["variant"], r["R_i_over_d"], r["alpha"], r["seed"]): r for r in rows}
    accepted = ("at_rest", "time_limit") if a.accept_time_limit else ("at_rest",)
    ok = lambda r: r is not None and r["status"] in accepted
    # Seed noise of the reference, per quantity: std over seeds / mean, averaged over columns.
    noise = {}
    ref_R = {}  # mean reference R per column
    for L, alpha in columns:
        vals = [by.get((base, L, alpha, s)) for s in seeds]
        ref_R[(L, alpha)] = mean_std([v["runout"] for v in vals if ok(v)])[0]
    spreads = lambda col: math.isfinite(ref_R[col]) and ref_R[col] >= MIN_SPREAD
    for q, _ in QUANTITIES:
        per_col = []
        for L, alpha in columns:
                if q in SPREAD and not spreads((L, alpha)):
                    continue
                vals = [by.get((base, L, alpha, s)) for s in seeds]
                vals = [v[q] for v in vals if ok(v) and math.isfinite(v[q])]
                if len(vals) > 1 and statistics.fmean(vals) != 0:
                    per_col.append(statistics.stdev(vals) / abs(statistics.fmean(vals)))
        noise[q] = statistics.fmean(per_col) if per_col else float("nan")

    table = []
    for name, _, why in variants:
        wall_v = wall_r = work_v = work_r = 0.0
        pss = []
        diffs = {q: [] for q, _ in QUANTITIES}
        abs_dR = []
        n_ok = n_all = n_tmax = 0
        failed = []
        for L, alpha in columns:
                for s in seeds:
                    v, r = by.get((name, L, alpha, s)), by.get((base, L, alpha, s))
                    n_all += 1
                    if not ok(v):
                        failed.append(f"L{L:g} a{alpha:g} s{s}: {v['status'] if v else 'missing'}")
                        continue
                    n_ok += 1
                    n_tmax += v["status"] == "time_limit"
                    pss.append(v["particle_steps_per_s"])
                    if ok(r):
                        wall_v += v["wall_s"]
                        wall_r += r["wall_s"]
                        work_v += v["steps"] * v["n_grains"]
                        work_r += r["steps"] * r["n_grains"]
                        abs_dR.append(v["runout"] - r["runout"])
                        for q, _ in QUANTITIES:
                            if q in SPREAD and not spreads((L, alpha)):
                                continue
                            diffs[q].append(rel(v[q], r[q]))
        row = {"variant": name, "what": why,
               "ok": f"{n_ok - n_tmax}/{n_all}" + (f" (+{n_tmax} at t_max)" if n_tmax else ""),
               "speedup": wall_r / wall_v if wall_v > 0 else float("nan"),
               "work": work_r / work_v if work_v > 0 else float("nan"),
               "pss": statistics.median(pss) if pss else float("nan"), "failed": failed}
        for q, _ in QUANTITIES:
            row[q] = mean_std(diffs[q])
        row["abs_dR"] = mean_std(abs_dR)
        table.append(row)

    lines = [f"| variant | what | runs at rest | speed-up vs {base} (wall) | work ratio (particle-steps) | "
             "particle-steps/s (median) | R - R_ref | " + " | ".join(f"d{lab}" for _, lab in QUANTITIES) + " |",
             "|---|---|---|---|---|---|---|" + "---|" * len(QUANTITIES)]
    for t in table:
        m, sd, _ = t["abs_dR"]
        lines.append(f"| {t['variant']} | {t['what']} | {t['ok']} | {t['speedup']:.2f} | {t['work']:.2f} | "
                     f"{t['pss']:.3g} | {m:+.2f} +- {sd:.2f} | "
                     + " | ".join(pct(t[q][0], t[q][1]) for q, _ in QUANTITIES) + " |")
    ref_sd = [mean_std([by[(base, L, al, s)]["runout"] for s in seeds
                        if ok(by.get((base, L, al, s)))])[1] for L, al in columns]
    ref_sd = [x for x in ref_sd if math.isfinite(x)]
    lines.append(f"| seed noise ({base}) | std over seeds (R - R_ref: of R itself; d*: / mean) | | | | | "
                 + (f"{statistics.fmean(ref_sd):.2f} | " if ref_sd else "- | ")
                 + " | ".join(f"{100 * noise[q]:.1f} %" if math.isfinite(noise[q]) else "-" for q, _ in QUANTITIES)
                 + " |")
    table_md = "\n".join(lines) + "\n"
    # Per column: the reference R (mean +- std over seeds) and each variant's mean paired dR, so the
    # reader sees whether a knob's error depends on the size or the aspect ratio.
    col_lines = ["| variant | " + " | ".join(f"R_i/d {L:g}, alpha {al:g}" for L, al in columns) + " |",
                 "|---|" + "---|" * len(columns)]
    ref_cells = []
    for L, al in columns:
        vals = [by.get((base, L, al, s)) for s in seeds]
        vals = [v["runout"] for v in vals if ok(v)]
        m, sd, _ = mean_std(vals)
        ref_cells.append(f"R = {m:.2f} +- {sd:.2f}" if math.isfinite(m) else "-")
    col_lines.append(f"| {base} | " + " | ".join(ref_cells) + " |")
    for name, _, _ in variants:
        if name == base:
            continue
        cells = []
        for L, al in columns:
            pairs = [(by[(name, L, al, s)]["runout"], by[(base, L, al, s)]["runout"]) for s in seeds
                     if ok(by.get((name, L, al, s))) and ok(by.get((base, L, al, s)))]
            if spreads((L, al)):
                cells.append(pct(*mean_std([rel(v, r) for v, r in pairs])[:2]))
            else:
                m, sd, _ = mean_std([v - r for v, r in pairs])
                cells.append(f"{m:+.2f} +- {sd:.2f} (abs.)" if math.isfinite(m) else "-")
        col_lines.append(f"| {name} | " + " | ".join(cells) + " |")
    column_md = "\n".join(col_lines) + "\n"
    with open(os.path.join(a.out, "table.md"), "w") as f:
        f.write(table_md)
    print(table_md)
    print(column_md)

    # Plot: one row per variant, its speed-ups in the label, the paired R95 difference (the continuous
    # run-out) as mean +- std over seeds, against the band of the reference's own seed noise. A variant
    # off the scale (spheres) is clipped to the edge and its value written in the label.
    lim = 25.0
    dat = os.path.join(a.out, "speed_accuracy.dat")
    rows_plot = [t for t in table if t["variant"] != base and math.isfinite(t["R95"][0])]
    with open(dat, "w") as f:
        f.write("# row dR95_mean_clipped dR95_std label\n")
        for k, t in enumerate(reversed(rows_plot)):
            m, sd = 100 * t["R95"][0], 100 * t["R95"][1]
            label = f"{t['variant']}: {t['speedup']:.1f}x wall, {t['work']:.1f}x work"
            if abs(m) > lim:
                label += f" (dR95 {m:+.0f} +- {sd:.0f} %, off scale)"
            f.write(f"{k} {max(-lim, min(lim, m)):.6g} {sd if abs(m) <= lim else 0:.6g} \"{label}\"\n")
    gp = os.path.join(a.out, "speed_accuracy.gp")
    noise95 = 100 * noise["R95"] if math.isfinite(noise["R95"]) else 0
    with open(gp, "w") as f:
        f.write("set terminal svg size 1200,620 noenhanced font 'Sans,12' background rgb 'white'\n"
                "set encoding utf8\nset output 'speed_accuracy.svg'\nset grid xtics\n"
                f"set xrange [{-lim}:{lim}]\nset yrange [-0.7:{len(rows_plot) + 0.7}]\n"
                "set lmargin 60\nset rmargin 6\nset key top right horizontal\n"
                f"set xlabel 'R95 - R95 of {base}, paired by seed [%]; bars: std over seeds'\n"
                f"set title 'Speed against accuracy ({a.model}, {a.seeds} seeds)'\n"
                f"set object 1 rect from {-noise95},-0.7 to {noise95},{len(rows_plot) + 0.7} fc rgb '#dddddd' "
                "fs solid 0.5 noborder behind\n"
                "plot 'speed_accuracy.dat' using 2:1:3:ytic(4) with xerrorbars pt 7 ps 1.2 lc rgb '#1f5fa8' "
                f"title 'variant', 1/0 with boxes fc rgb '#dddddd' fs solid 0.5 title 'seed noise of R95 (+- {noise95:.1f} %)'\n")
    subprocess.run(["gnuplot", "speed_accuracy.gp"], cwd=a.out, check=False)

    if a.doc and a.section:
        write_section(a, base, columns, table, table_md, column_md, rows, noise)
    elif a.doc:
        with open(a.doc, "w") as f:
            f.write(DOC_HEAD)
            f.write(sitting_line(a, rows))
            if a.note:
                f.write(a.note + "\n\n")
            f.write(table_md)
            f.write("\nRun-out difference per column (mean +- std over seeds of the paired relative difference; "
                    "the reference row gives R itself):\n\n")
            f.write(column_md)
            f.write("\n![speed against accuracy](speed-accuracy.svg)\n\nEvery run, one row each: "
                    "[speed-accuracy-runs.csv](speed-accuracy-runs.csv).\n\n")
            f.write(failed_text(table))
            f.write(choose_text(table, noise))
            if a.include:
                with open(a.include) as inc:
                    f.write("## What modelling only what the scene needs saves\n\n" + inc.read() + "\n")
        import shutil
        svg = os.path.join(a.out, "speed_accuracy.svg")
        doc_dir = os.path.dirname(a.doc) or "."
        if os.path.exists(svg):
            shutil.copy(svg, os.path.join(doc_dir, "speed-accuracy.svg"))
        shutil.copy(os.path.join(a.out, "runs.csv"), os.path.join(doc_dir, "speed-accuracy-runs.csv"))


def sitting_line(a, rows):
    cols = f"--columns {a.columns}" if a.columns else f"--sizes {a.sizes} --alphas {a.alphas}"
    extra = f" --baseline {a.baseline}" if a.baseline != "reference" else ""
    extra += f" --t-max {a.t_max:g}" if a.t_max != 5.0 else ""
    extra += " --accept-time-limit" if a.accept_time_limit else ""
    return (f"Generated by `bench/speed_accuracy.py {cols} --seeds {a.seeds} "
            f"--model {a.model} --variants {a.variants}{extra} --jobs {a.jobs}` on {platform.node()} "
            f"({os.cpu_count()} cores), {sum(r['wall_s'] for r in rows if math.isfinite(r['wall_s'])) / 60:.0f} min "
            f"of run wall time in all, {time.strftime('%Y-%m-%d', time.gmtime())}. mu_p = mu_w = 0.4, e = 0.1, "
            "d = 2 mm; every run computes xi at t = 0.05 s. R is quantised in steps of d / R_i by the histogram "
            "rule (bin = d), which is part of the seed noise at small R_i/d. Columns whose baseline R is "
            f"below {MIN_SPREAD} have no meaningful relative run-out difference and enter only R - R_ref.\n\n")


def failed_text(table):
    failed = [(t["variant"], x) for t in table for x in t["failed"]]
    if not failed:
        return ""
    return ("Runs that did not come to rest or are missing (left out of the differences):\n\n"
            + "".join(f"- {v}: {x}\n" for v, x in failed) + "\n")


def write_section(a, base, columns, table, table_md, column_md, rows, noise):
    """Replaces the part of DOC between <!-- begin NAME --> and <!-- end NAME --> (appended when missing),
    so one page holds ensembles of different sittings and baselines side by side."""
    import shutil
    doc_dir = os.path.dirname(a.doc) or "."
    csv_name = f"speed-accuracy-{a.section}-runs.csv"
    svg_name = f"speed-accuracy-{a.section}.svg"
    shutil.copy(os.path.join(a.out, "runs.csv"), os.path.join(doc_dir, csv_name))
    svg = os.path.join(a.out, "speed_accuracy.svg")
    if os.path.exists(svg):
        shutil.copy(svg, os.path.join(doc_dir, svg_name))
    body = [sitting_line(a, rows)]
    if a.note:
        body.append(a.note + "\n\n")
    body.append(table_md)
    body.append(f"\nPer column (mean +- std over seeds of the paired relative difference of R; the {base} row "
                "gives R itself):\n\n")
    body.append(column_md)
    body.append(f"\n![{a.section}]({svg_name})\n\nEvery run, one row each: [{csv_name}]({csv_name}).\n\n")
    body.append(failed_text(table))
    begin, end = f"<!-- begin {a.section} -->", f"<!-- end {a.section} -->"
    text = open(a.doc).read() if os.path.exists(a.doc) else ""
    section = begin + "\n" + "".join(body) + end
    if begin in text and end in text:
        i, j = text.index(begin), text.index(end) + len(end)
        text = text[:i] + section + text[j:]
    else:
        text = text.rstrip("\n") + "\n\n" + section + "\n"
    with open(a.doc, "w") as f:
        f.write(text)


def choose_text(table, noise):
    out = ["## Which preset for which tolerance\n",
           "A preset qualifies for a tolerance when |mean| + standard deviation of its paired run-out difference "
           "is within it (on the columns that spread), for the paper's R and for the continuous R95:\n"]
    for q, lab in (("runout", "R"), ("R95", "R95")):
        for tol in (0.02, 0.05, 0.10):
            good = [t for t in table if t["variant"] in PRESETS and t["variant"] != "reference"
                    and math.isfinite(t[q][0]) and abs(t[q][0]) + t[q][1] <= tol]
            if good:
                best = max(good, key=lambda t: t["work"])
                out.append(f"- {lab} within {int(tol * 100)} % of the reference: `{best['variant']}`, "
                           f"{best['work']:.2f}x fewer particle-steps, {best['speedup']:.2f}x the wall speed.")
            else:
                why = ""
                if math.isfinite(noise[q]) and tol < noise[q]:
                    why = (f" (the tolerance is below the reference's own seed noise, {100 * noise[q]:.1f} %: an "
                           "ensemble this size cannot resolve it)")
                out.append(f"- {lab} within {int(tol * 100)} %: only `reference` itself in this ensemble{why}.")
    out.append(f"\nSeed noise of the reference: {100 * noise['runout']:.1f} % in R, {100 * noise['R95']:.1f} % in "
               "R95 (std over seeds / mean). Differences below it cannot be told from a different packing.\n")
    return "\n".join(out) + "\n"


DOC_HEAD = """# Speed against accuracy

What each fidelity knob buys and costs, measured: every preset and every single-knob variation of
`standard` runs the same columns with the same seeds as `reference` (a seed fixes the packing, so the
pair starts from the same grains), and the table gives

- **speed-up (wall)**: the reference's summed engine wall time over the variant's, on the runs both
  finished. It is only as good as the machine was quiet: runs of different sittings and loads mix here.
- **work ratio**: the reference's particle-steps (grains x steps) over the variant's. It does not depend
  on the load, and for a knob that leaves the cost of a step alone (time step, stiffness, stop rule) it is
  the speed-up; for one that changes the step (spheres, the skin, sleeping, the results file) only the wall
  ratio and the particle-steps/s say it.
- **R - R_ref**: the paired difference of the paper's run-out `R = (R_inf - R_i) / R_i` (histogram rule,
  bin = d, so R moves in steps of d / R_i), mean +- standard deviation over seeds and columns.
- **dR, dR95, dH_inf, dhalt, dxi**: the paired relative difference of R, of `R95 = (r_95 - R_i) / R_i`
  (`r_95`: the radius holding 95 % of the grain mass, a continuous run-out without the histogram's steps),
  of the final height, the halt time and the correlation length. The run-out ones only over the columns
  that spread (reference R >= 0.5): a column that barely moves has no meaningful relative run-out.
- **seed noise**: how much the reference itself changes from one packing to another (standard deviation
  over seeds, relative to the mean for the relative columns, averaged over the columns). A difference
  smaller than it cannot be told from a different packing.

The presets are defined in `proto/src/column_config.cpp` (`applyPreset`) and documented in
docs/config.md ("Presets"); the knobs are config fields (docs/config.md).

"""

if __name__ == "__main__":
    main()
