#!/usr/bin/python3
"""docs/validation.md from a campaign's committed runs table: our numbers beside the paper's, with error bars.

    bench/validation_report.py SPEC [--build DIR] [--out docs/validation.md] [--bootstrap B]

For each study of the campaign spec (`studies`: a name, a title and a filter on the table's columns, e.g. one
set of conventions at mu_p = 0.4), it
1. rebuilds each run's folder from its table row (`summary.json`: the columns and the `extra` leaves put back
   at their paths; `config.json`: the row's config), so `runout analyze --from` and `runout plot --from` read
   the campaign exactly as they read the runs of `runout run` (no second implementation of the fits here);
2. runs `runout analyze --json` (replicate bootstrap, pooled weights: docs/cli.md) and `runout plot` (the
   paper's figures with its laws dashed) into docs/validation/<study>/;
3. draws R against alpha_eff with the paper's curves beside ours (matplotlib), the one figure `runout plot`
   does not draw with the paper's numbers;
4. writes the report: coverage, figures, a table of every paper number beside ours with its error and
   whether the difference exceeds the error, and the hand-written discussion (docs/validation/discussion.md:
   the measured sensitivities and the conclusions; included verbatim so the report stays one generated file).

The paper's numbers (Man et al. 2021, restated in docs/validation/README.md): alpha_c = 0.2 + 16 (R_i/d)^-0.75,
R_c = 0.732 + 5.4 (R_i/d)^-0.3, slopes about 1 below and 0.5 above the break, nu = 1.39 +- 0.14,
beta1 = 0.28 +- 0.04, zeta = 0.89.
"""

import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import campaign  # noqa: E402

ROOT = campaign.ROOT

PAPER = {
    "alpha_c_law": (0.2, 16.0, -0.75),
    "R_c_law": (0.732, 5.4, -0.3),
    "slope_below": 1.0,
    "slope_above": 0.5,
    "nu": (1.39, 0.14),
    "beta1": (0.28, 0.04),
    "zeta": 0.89,
}


def paper_alpha_c(size):
    c, a, b = PAPER["alpha_c_law"]
    return c + a * size ** b


def paper_R_c(size):
    c, a, b = PAPER["R_c_law"]
    return c + a * size ** b


NUMERIC = {"R_i_over_d", "alpha", "mu_p", "mu_w", "restitution", "runout", "R_inf_m", "R_i_m", "H_i_m",
           "H_inf_m", "d_m", "alpha_eff", "alpha_eff_beta", "halt_time_s", "solid_fraction", "dt_s", "wall_s",
           "particle_steps_per_s", "xi_over_H_t", "xi_m", "h_s_over_H_t", "energy_closure_rel",
           "runout_bin_width_m", "runout_threshold"}
INTEGER = {"n_grains", "steps", "seed"}


def value_of(column, text):
    if text == "":
        return None
    if column in INTEGER:
        return int(text)
    if column in NUMERIC:
        return float(text)
    return text


def set_path(d, path, v):
    keys = path.split(".")
    for k in keys[:-1]:
        d = d.setdefault(k, {})
    d[keys[-1]] = v


def summary_of(row):
    """The run's summary.json rebuilt from its table row (campaign.row_of in reverse)."""
    s = {}
    for path, v in json.loads(row["extra"] or "{}").items():
        set_path(s, path, v)
    for path, column in campaign.SUMMARY_COLUMNS.items():
        v = value_of(column, row.get(column, ""))
        if v is not None:
            set_path(s, path, v)
    config = json.loads(row["config"])
    for k in campaign.CONFIG_COLUMNS + ["seed"]:
        if k in config:
            s[k] = config[k]
    return s


def matches(row, where):
    for k, want in where.items():
        have = row.get(k, "")
        if k not in row:
            have = json.loads(row["config"]).get(k, "")
        wants = want if isinstance(want, list) else [want]
        if not any(str(have) == str(w) or (have != "" and _num_eq(have, w)) for w in wants):
            return False
    return True


def _num_eq(a, b):
    try:
        return abs(float(a) - float(b)) < 1e-12
    except (TypeError, ValueError):
        return False


def materialise(rows, folder):
    for r in rows:
        d = os.path.join(folder, r["key"])
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, "summary.json"), "w") as f:
            json.dump(summary_of(r), f)
        with open(os.path.join(d, "config.json"), "w") as f:
            f.write(r["config"])


def run_cli(cli, args):
    p = subprocess.run([cli] + args, capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def fmt(x, err=None, digits=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    s = "%.*g" % (digits, x)
    err = real_error(x, err) if isinstance(err, (int, float)) else None
    if err is not None:
        s += " ± %.2g" % err
    return s


def rb_std(node, name):
    """The replicate-bootstrap error of `name` in an analyze JSON node, else the point-resampling one."""
    rb = (node or {}).get("replicate_bootstrap") or {}
    if isinstance(rb.get(name), dict) and rb[name].get("n_ok"):
        return rb[name].get("std")
    bs = (node or {}).get("bootstrap") or {}
    if isinstance(bs.get(name), dict):
        return bs[name].get("std")
    return None


def real_error(value, err):
    """err, or None when the bootstrap had no spread: a break point pinned to one grid value gives a standard
    deviation of 1e-15 over the resamples, which is no error bar (it would make every difference "1e15 σ")."""
    if err is None or value is None or not math.isfinite(err) or err <= 1e-9 * max(abs(value), 1e-300):
        return None
    return err


def verdict(ours, err, paper, paper_err=None):
    """Whether ours and the paper's differ by more than 2 combined standard errors."""
    if ours is None or paper is None:
        return "–"
    err = real_error(ours, err)
    sigma = math.hypot(err or 0.0, paper_err or 0.0)
    if sigma == 0.0:
        return "no error bar (the bootstrap did not vary it)"
    z = abs(ours - paper) / sigma
    if z <= 2.0:
        return "agrees (%.1f σ)" % z
    return "**differs (%s σ)**" % ("%.1f" % z if z < 100 else "> 100")


def paper_figure(analysis, path, title):
    """R against alpha_eff per size, ours (point means with standard errors) and the paper's two segments
    through its (alpha_c, R_c) with slopes 1 and 0.5."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    sizes = sorted({p["R_i_over_d"] for p in analysis.get("points", []) if "R_i_over_d" in p} |
                   {r["R_i_over_d"] for r in analysis.get("runs", [])})
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, size in enumerate(sizes):
        col = colours[i % len(colours)]
        pts = [p for p in analysis.get("points", []) if p.get("R_i_over_d") == size]
        if not pts:
            continue
        x = [p["alpha_eff"] for p in pts]
        y = [p["R"] for p in pts]
        e = [p.get("R_se") or 0.0 for p in pts]
        ax.errorbar(x, y, yerr=e, fmt="o", color=col, ms=4, capsize=2, label="runout R_i/d = %g" % size)
        ac, rc = paper_alpha_c(size), paper_R_c(size)
        lo, hi = min(x + [ac]) * 0.8, max(x + [ac]) * 1.25
        xs = [lo * (hi / lo) ** (k / 60.0) for k in range(61)]
        ys = [rc * (a / ac) ** (PAPER["slope_below"] if a < ac else PAPER["slope_above"]) for a in xs]
        ax.plot(xs, ys, "--", color=col, lw=1, label="paper R_i/d = %g" % size)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("alpha_eff")
    ax.set_ylabel("R = (R_inf - R_i) / R_i")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def study_section(spec, study, rows, cli, out_dir, args):
    lines = ["## %s" % study.get("title", study["name"]), ""]
    sel = [r for r in rows if matches(r, study.get("where", {}))]
    lines.append("Runs in the table for this study: %d (filter `%s`)." % (len(sel), json.dumps(study.get("where", {}))))
    lines.append("")
    if not sel:
        lines += ["No finished run yet: the campaign has not reached this study.", ""]
        return lines, None
    fig_dir = os.path.join(out_dir, study["name"])
    shutil.rmtree(fig_dir, ignore_errors=True)
    os.makedirs(fig_dir)
    with tempfile.TemporaryDirectory() as tmp:
        materialise(sel, tmp)
        rc, out, err = run_cli(cli, ["analyze", "--from", tmp, "--json", "--bootstrap", str(args.bootstrap),
                                     "--seed", "1"])
        if rc != 0:
            lines += ["`runout analyze` failed (exit %d): `%s`" % (rc, (err or out).strip()[:300]), ""]
            return lines, None
        analysis = json.loads(out)
        with open(os.path.join(fig_dir, "analysis.json"), "w") as f:
            json.dump(analysis, f, indent=1, sort_keys=True)
        rc_text, text, _ = run_cli(cli, ["analyze", "--from", tmp, "--bootstrap", str(args.bootstrap), "--seed", "1"])
        with open(os.path.join(fig_dir, "analysis.txt"), "w") as f:
            f.write(text)
        rc_plot, plot_out, plot_err = run_cli(cli, ["plot", "--from", tmp, "-o", fig_dir, "--json"])
    # The per-run P_dm figures are left out of the committed folder (one per run; `runout plot` on a job).
    for name in os.listdir(fig_dir):
        if name.startswith("pdm_"):
            os.unlink(os.path.join(fig_dir, name))
    rel = os.path.relpath(fig_dir, os.path.dirname(os.path.abspath(args.out)))
    paper_fig = os.path.join(fig_dir, "runout_vs_alpha_eff_paper.svg")
    try:
        paper_figure(analysis, paper_fig, study.get("title", study["name"]))
    except Exception as e:  # matplotlib missing: the report says so instead of failing
        lines += ["(the paper-comparison figure needs matplotlib: %s)" % e, ""]
    figures = [("runout_vs_alpha_eff_paper.svg", "R against alpha_eff, ours (points, standard errors over seeds) "
                "and the paper's two segments through its (alpha_c, R_c) with slopes 1 and 0.5 (dashed)"),
               ("runout_vs_alpha_eff.svg", "R against alpha_eff per size with our break-point fits (paper 2b/2c)"),
               ("alpha_c_vs_size.svg", "alpha_c against R_i/d: ours with bootstrap errors, our law, the paper's dashed (2d)"),
               ("R_c_vs_size.svg", "R_c against R_i/d (2e)"),
               ("scaling_collapse.svg", "the finite-size-scaling collapse with our nu and beta1 (2f)"),
               ("xi_over_H_t.svg", "xi / H_t against alpha_eff - alpha_c_inf with our zeta (3e)")]
    for name, caption in figures:
        if os.path.exists(os.path.join(fig_dir, name)):
            lines += ["![%s](%s/%s)" % (caption, rel, name), "", "*%s.*" % caption, ""]
    if rc_plot not in (0,):
        lines += ["(`runout plot` exit %d: %s)" % (rc_plot, (plot_err or "").strip()[:200]), ""]

    # The number table.
    lines += ["| quantity | paper | runout | verdict |", "|---|---|---|---|"]
    for s in analysis.get("sizes", []):
        size = s.get("R_i_over_d")
        if not s.get("ok", True):
            # analyze writes zeros for a size it could not fit: print why, not the zeros.
            why = "not fitted (%s)" % (s.get("message") or "the fit failed")
            for name, paper in (("alpha_c", paper_alpha_c(size)), ("R_c", paper_R_c(size))):
                lines.append("| %s at R_i/d = %g | %s | %s | – |" % (name, size, fmt(paper), why))
            continue
        for name, paper in (("alpha_c", paper_alpha_c(size)), ("R_c", paper_R_c(size))):
            v = s.get(name)
            e = rb_std(s, name)
            lines.append("| %s at R_i/d = %g | %s | %s | %s |" % (name, size, fmt(paper), fmt(v, e), verdict(v, e, paper)))
        for name in ("slope_below", "slope_above"):
            v = s.get(name)
            e = rb_std(s, name)
            lines.append("| %s at R_i/d = %g | about %g | %s | %s |" % (name, size, PAPER[name], fmt(v, e),
                                                                   verdict(v, e, PAPER[name])))
    laws = analysis.get("size_laws") or {}
    for law, paper in (("alpha_c", PAPER["alpha_c_law"]), ("R_c", PAPER["R_c_law"])):
        node = laws.get(law) if isinstance(laws, dict) else None
        if node and node.get("ok", True) and "c_inf" in node:
            for i, coef in enumerate(("c_inf", "a", "b")):
                e = rb_std(node, coef)
                lines.append("| %s law %s | %g | %s | %s |" % (law, coef, paper[i], fmt(node.get(coef), e),
                                                              verdict(node.get(coef), e, paper[i])))
        else:
            lines.append("| %s law | %g + %g (R_i/d)^%g | %s | – |" % (law, paper[0], paper[1], paper[2],
                         "not fitted (%s)" % ((node or {}).get("message") or "needs break points at 4 sizes")))
    col = analysis.get("collapse") or {}
    for name in ("nu", "beta1"):
        p, pe = PAPER[name]
        v = col.get(name) if col.get("ok", True) else None
        e = rb_std(col, name) or col.get(name + "_std")
        lines.append("| %s | %s | %s | %s |" % (name, fmt(p, pe), fmt(v, e), verdict(v, e, p, pe)))
    xl = analysis.get("xi_law") or {}
    v = xl.get("zeta") if xl.get("ok", True) else None
    e = rb_std(xl, "zeta") or xl.get("zeta_std")
    lines.append("| zeta | %g | %s | %s |" % (PAPER["zeta"], fmt(v, e), verdict(v, e, PAPER["zeta"])))
    lines.append("")

    # h_s against size (paper figure 3a-d, f: the fully occupied strong region grows with the size).
    hs = {}
    for r in sel:
        if r.get("h_s_over_H_t"):
            hs.setdefault(float(r["R_i_over_d"]), []).append(float(r["h_s_over_H_t"]))
    if hs:
        lines += ["| R_i/d | runs | mean h_s / H_t | sd |", "|---|---|---|---|"]
        for size in sorted(hs):
            v = hs[size]
            m = sum(v) / len(v)
            sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else float("nan")
            lines.append("| %g | %d | %s | %s |" % (size, len(v), fmt(m), fmt(sd)))
        lines.append("")
    lines += rule_sensitivity(sel, cli, args)
    lines += ["Fits and per-point means: [%s/analysis.txt](%s/analysis.txt) (`--json`: analysis.json)." % (rel, rel), ""]
    return lines, analysis


#: The run-out rules every run reports beside its configured one (summary `runout_sensitivity`,
#: docs/results-format.md): bins of d/2, d, 2d and thresholds of 1, 5, 10 % of max P_dm.
RULE_BINS = [("bin_half_d", "d/2"), ("bin_1d", "d"), ("bin_2d", "2 d")]
RULE_THRESHOLDS = [("thr_1pct", "1 %"), ("thr_5pct", "5 %"), ("thr_10pct", "10 %")]
BIN_REL = {"bin_half_d": 0.5, "bin_1d": 1.0, "bin_2d": 2.0}
THRESHOLD = {"thr_1pct": 0.01, "thr_5pct": 0.05, "thr_10pct": 0.10}


def rule_sensitivity(sel, cli, args):
    """alpha_c and R_c per size refitted under each of the nine run-out rules, from the runs of the study
    that report them (every run since 2026-12-22): what the histogram rule alone moves the transition by."""
    have = []
    for r in sel:
        extra = json.loads(r["extra"] or "{}")
        if all("runout_sensitivity.%s.%s" % (b, t) in extra for b, _ in RULE_BINS for t, _ in RULE_THRESHOLDS):
            have.append((r, extra))
    if not have:
        return []
    sizes = sorted({float(r["R_i_over_d"]) for r, _ in have})
    lines = ["**The run-out rule.** The same %d runs refitted under nine histogram rules (bin width x "
             "threshold; the runs' own rule is marked): alpha_c and R_c per size with bootstrap errors over "
             "the seeds. A rule moves the transition by more than its error bar where these differ." % len(have),
             "", "| bin | threshold | " + " | ".join("alpha_c at %g | R_c at %g" % (s, s) for s in sizes) + " |",
             "|---|---|" + "---|---|" * len(sizes)]
    for b, bname in RULE_BINS:
        for th, tname in RULE_THRESHOLDS:
            rows = []
            own = True
            for r, extra in have:
                R_inf = extra["runout_sensitivity.%s.%s" % (b, th)]
                R_i = float(r["R_i_m"])
                own = own and abs(float(r["runout_bin_width_m"]) / float(r["d_m"]) - BIN_REL[b]) < 1e-9 \
                    and abs(float(r["runout_threshold"]) - THRESHOLD[th]) < 1e-12
                q = dict(r)
                q["R_inf_m"] = repr(R_inf)
                q["runout"] = repr((R_inf - R_i) / R_i)
                rows.append(q)
            with tempfile.TemporaryDirectory() as tmp:
                materialise(rows, tmp)
                rc, out, err = run_cli(cli, ["analyze", "--from", tmp, "--json", "--bootstrap",
                                             str(min(args.bootstrap, 200)), "--seed", "1"])
            by_size = {}
            if rc == 0:
                for s in json.loads(out).get("sizes", []):
                    by_size[float(s.get("R_i_over_d"))] = s
            cells = []
            for size in sizes:
                s = by_size.get(size)
                if not s or not s.get("ok", True):
                    cells += ["–", "–"]
                else:
                    cells += [fmt(s.get("alpha_c"), rb_std(s, "alpha_c")), fmt(s.get("R_c"), rb_std(s, "R_c"))]
            lines.append("| %s | %s%s | %s |" % (bname, tname, " (runs' own)" if own else "", " | ".join(cells)))
    lines.append("")
    return lines


def sensitivity_table(spec, analyses):
    """What one changed field moves the transition by: each study with a `baseline` (another study's name)
    against that study, per size both fitted, with the two bootstrap errors added in quadrature. A difference
    larger than its error is a measured sensitivity; the campaign's sensitivity groups change one field each."""
    rows = []
    for study in spec.get("studies", []):
        base = study.get("baseline")
        a, b = analyses.get(study["name"]), analyses.get(base)
        if not base:
            continue
        pending = "| %s | %s | – | – | – | – | – | not fitted yet |" % (study["name"], study.get("change", ""))
        if not a or not b:
            rows.append(pending)
            continue
        n_rows = len(rows)
        bsizes = {s.get("R_i_over_d"): s for s in b.get("sizes", []) if s.get("ok", True)}
        for s in a.get("sizes", []):
            size = s.get("R_i_over_d")
            t = bsizes.get(size)
            if not s.get("ok", True) or t is None:
                continue
            cells, notes = [], []
            for name in ("alpha_c", "R_c"):
                v, v0 = s.get(name), t.get(name)
                e, e0 = real_error(v, rb_std(s, name)), real_error(v0, rb_std(t, name))
                cells.append(fmt(v, e))
                if v is None or v0 is None:
                    cells.append("–")
                    continue
                d = v - v0
                de = math.hypot(e, e0) if e is not None and e0 is not None else None
                cells.append(fmt(d, de))
                if de is None:
                    notes.append("%s: no error bar on one side" % name)
                elif abs(d) > 2.0 * de:
                    notes.append("**moves %s (%.1f σ)**" % (name, abs(d) / de))
            rows.append("| %s | %s | %g | %s | %s | %s | %s | %s |" % (
                study["name"], study.get("change", ""), size, cells[0], cells[1], cells[2], cells[3],
                "; ".join(notes) or "within the errors"))
        if len(rows) == n_rows:
            rows.append(pending)
    if not rows:
        return []
    return ["## Sensitivity of the transition (generated)", "",
            "Each row: a study that changes one field against its baseline study, at the sizes both fit "
            "(differences with the bootstrap errors of both added in quadrature; a difference larger than "
            "twice its error is marked).", "",
            "| study | change | R_i/d | alpha_c | alpha_c - baseline | R_c | R_c - baseline | |",
            "|---|---|---|---|---|---|---|---|"] + rows + [""]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("spec")
    ap.add_argument("--build", default=os.path.join(ROOT, "build", "release"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "validation.md"))
    ap.add_argument("--figures", help="folder of the figures (default docs/validation/figures)")
    ap.add_argument("--bootstrap", type=int, default=1000)
    args = ap.parse_args(argv)
    spec = campaign.load_spec(args.spec)
    cli = os.path.join(os.path.abspath(args.build), "client", "runout")
    rows = campaign.read_table(campaign.repo_path(spec, spec["table"]), campaign.COLUMNS)
    out_dir = args.figures or os.path.join(os.path.dirname(os.path.abspath(args.out)), "validation", "figures")
    os.makedirs(out_dir, exist_ok=True)

    # Coverage: what the campaign has, per group.
    done = {r["key"] for r in rows}
    failed = campaign.failed_keys(spec)
    lines = ["# Validation: the paper's study, reproduced", "",
             "Generated by `bench/validation_report.py %s` from the campaign table `%s` "
             "(do not edit by hand: the discussion is docs/validation/discussion.md)." % (
                 os.path.relpath(os.path.abspath(args.spec), ROOT), spec["table"]), "",
             "## Coverage", "", "| group | points | done | failed | CPU-h |", "|---|---|---|---|---|"]
    by = {}
    cpu = {r["key"]: float(r["wall_s"] or 0) * (json.loads(r["config"]).get("threads", 1) or 1) for r in rows}
    for p in campaign.points(spec):
        g = by.setdefault(p["group"], [0, 0, 0, 0.0])
        g[0] += 1
        g[1] += p["key"] in done
        g[2] += p["key"] in failed
        g[3] += cpu.get(p["key"], 0.0)
    for name, (n, d, f, c) in by.items():
        lines.append("| %s | %d | %d | %d | %.2f |" % (name, n, d, f, c / 3600))
    tot = [sum(g[i] for g in by.values()) for i in range(4)]
    lines += ["| total | %d | %d | %d | %.2f |" % (tot[0], tot[1], tot[2], tot[3] / 3600), "",
              "Continue the campaign (resumable: finished points are never rerun): "
              "`bench/campaign.py start %s && bench/campaign.py collect %s --top-up --wait`; the groups "
              "that name a `data_dir` in the spec (%s) run on servers of their own: the same two commands with "
              "`--data-dir DIR` (docs/validation/README.md, \"Which contact law\")." % (
                  os.path.relpath(os.path.abspath(args.spec), ROOT), os.path.relpath(os.path.abspath(args.spec), ROOT),
                  ", ".join(sorted({g["data_dir"] for g in spec["groups"] if g.get("data_dir")})) or "none"), ""]
    analyses = {}
    for study in spec.get("studies", [{"name": "all", "title": "All runs", "where": {}}]):
        section, analyses[study["name"]] = study_section(spec, study, rows, cli, out_dir, args)
        lines += section
    lines += sensitivity_table(spec, analyses)
    discussion = os.path.join(ROOT, "docs", "validation", "discussion.md")
    if os.path.exists(discussion):
        with open(discussion) as f:
            lines += [f.read().rstrip(), ""]
    with open(args.out, "w") as f:
        f.write("\n".join(lines).rstrip() + "\n")
    print("wrote %s (%d runs, figures in %s)" % (args.out, len(rows), out_dir))
    return 0


if __name__ == "__main__":
    sys.exit(main())
