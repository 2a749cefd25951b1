#!/usr/bin/python3
"""Notebook-style example: a small sweep of sphere columns on runoutd, watched, then the normalised run-out
R = (R_inf - R_i) / R_i plotted against the effective aspect ratio alpha_eff (PHYSICS.md, the paper's
collapse of run-outs onto one curve), saved as a PNG.

Each "# %%" block is one notebook cell (Jupyter, VS Code and Spyder read them as cells). As a script:

    runoutd --bind tcp://127.0.0.1:5555 --data-dir /tmp/runs &
    examples/sweep_notebook.py --endpoint tcp://127.0.0.1:5555 --out sweep.png

Needs the runout package (`pip install ./python`, or run from the repository: the script finds
python/ next to examples/) and Debian's python3-matplotlib. A grid of 3 aspect ratios x 2 friction
coefficients of a 4 d wide sphere column runs in about a minute on two cores.
"""

# %% Setup: the client, and where the server is
import argparse
import os
import sys
import time

here = os.path.dirname(os.path.abspath(__file__))
try:
    import runout
except ImportError:  # not installed: use the package of this repository
    sys.path.insert(0, os.path.join(os.path.dirname(here), "python"))
    import runout

import matplotlib

matplotlib.use("Agg")  # no display needed: the figure goes to a file
import matplotlib.pyplot as plt  # noqa: E402

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--endpoint", default=None, help="runoutd endpoint (default: RUNOUT_SERVER or tcp://127.0.0.1:5555)")
ap.add_argument("--user", default=None)
ap.add_argument("--out", default="sweep_R_vs_alpha_eff.png", help="the figure [PNG]")
ap.add_argument("--alpha", default="1,2,3", help="aspect ratios H_i / R_i, comma-separated")
ap.add_argument("--mu-p", default="0.3,0.6", help="grain-grain friction coefficients, comma-separated")
ap.add_argument("--R-i-over-d", type=float, default=4.0, help="column radius in grain diameters")
ap.add_argument("--timeout-s", type=float, default=1800.0, help="give up waiting after this long [s]")
args = ap.parse_args()

client = runout.Client(args.endpoint, user=args.user)
print("server:", client.hello()["server_version"], "at", client.endpoint)

# %% Submit the sweep: examples/column-sphere.json as the base, alpha x mu_p as the grid
base = {
    "schema": "runout.column/1", "grain_model": "sphere", "d_m": 0.002, "R_i_over_d": args.R_i_over_d,
    "density_kg_m3": 2650, "restitution": 0.1, "mu_w": 0.4, "mu_roll": 0.1, "seed": 1,
    "t_max_s": 3.0, "series_interval_s": 0.0,
}
grid = {"alpha": [float(a) for a in args.alpha.split(",")], "mu_p": [float(m) for m in args.mu_p.split(",")]}
sweep = client.sweep(base, grid)
print("sweep", sweep["sweep_id"], "with", len(sweep["jobs"]), "jobs")

# %% Watch it: one line per job and phase as they go (the callback form of watch)
t0 = time.monotonic()


def show(ev):
    if ev.kind in ("snapshot", "state") or ev.terminal:
        phase = "" if ev.phase is None else " %s %3.0f %%" % (ev.phase, 100 * (ev.phase_fraction or 0))
        print("  %6.1f s  %s %-9s%s" % (time.monotonic() - t0, ev.job_id, ev.state, phase))


for job in sweep["jobs"]:
    left = args.timeout_s - (time.monotonic() - t0)
    client.watch(job["job_id"], callback=show, timeout_s=max(1.0, left))

# %% The table: one row per job (pandas DataFrame when pandas is installed, else a list of dicts)
table = client.sweep_table(sweep)
rows = table.to_dict("records") if hasattr(table, "to_dict") else table
done = [r for r in rows if r["state"] == "COMPLETED"]
print("%-10s %6s %5s %9s %7s %9s" % ("job", "alpha", "mu_p", "alpha_eff", "R", "halt [s]"))
for r in done:
    print("%-10s %6.2f %5.2f %9.3f %7.3f %9.3f" % (r["job_id"], r["alpha"], r["mu_p"], r["alpha_eff"], r["runout"],
                                                  r["halt_time_s"]))
if not done:
    sys.exit("no job completed")

# %% Plot R against alpha_eff, one marker per friction coefficient
fig, ax = plt.subplots(figsize=(5.5, 4.0), dpi=120)
for mu in grid["mu_p"]:
    pts = sorted((r["alpha_eff"], r["runout"]) for r in done if r["mu_p"] == mu)
    if pts:
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=r"$\mu_p$ = %g" % mu)
ax.set_xlabel(r"effective aspect ratio $\alpha_{\mathrm{eff}}$")
ax.set_ylabel(r"normalised run-out $R = (R_\infty - R_i) / R_i$")
ax.set_title("sweep %s: spheres, $R_i/d$ = %g" % (sweep["sweep_id"], args.R_i_over_d))
ax.grid(True, alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig(args.out)
print("saved", args.out)
client.close()
