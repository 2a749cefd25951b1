"""bench/campaign.py and bench/validation_report.py against a real runoutd: a tiny sphere campaign is submitted
in part, collected, topped up, collected again; a second pass and a lost point-to-job map run nothing twice;
the report is generated from the table.

Usage: test_campaign.py RUNOUTD RUNOUT_CLI_BUILD_DIR
"""

import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(REPO, "python"))
sys.path.insert(0, os.path.join(REPO, "bench"))

import campaign  # noqa: E402
import harness  # noqa: E402
import runout  # noqa: E402

failures = []


def check(cond, what):
    print("%s: %s" % ("ok" if cond else "FAIL", what))
    if not cond:
        failures.append(what)


def run(args, env=None):
    p = subprocess.run([sys.executable, os.path.join(REPO, "bench", "campaign.py")] + args,
                       capture_output=True, text=True, env=env)
    return p.returncode, p.stdout + p.stderr


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    runoutd, build = sys.argv[1], sys.argv[2]
    tmp = tempfile.mkdtemp(prefix="runout-campaign-")
    spec_path = os.path.join(tmp, "spec.json")
    table = os.path.join(tmp, "runs.csv")
    spec = {
        "schema": "runout.campaign/1", "name": "test", "table": table,
        "failures": os.path.join(tmp, "failures.csv"),
        "base": harness.sphere_config(R_i_over_d=2.5, alpha=1, preset="draft", t_max_s=1.0),
        "groups": [{"name": "a", "axes": {"alpha": [0.8, 2.0]}, "seeds": [1, 2]},
                   {"name": "b", "set": {"R_i_over_d": 3}, "axes": {"alpha": [2.0]}, "seeds": [1, 2]}],
        "studies": [{"name": "mu04", "title": "mu_p = 0.4", "where": {"mu_p": 0.4}},
                    {"name": "b-only", "title": "group b", "where": {"group": "b"}, "baseline": "mu04",
                     "change": "R_i/d 3"}],
    }
    with open(spec_path, "w") as f:
        json.dump(spec, f)
    server = harness.Runoutd(runoutd, jobs=2)
    try:
        common = [spec_path, "--server", server.endpoint, "--data-dir", os.path.join(tmp, "camp")]
        rc, out = run(["plan"] + common)
        check(rc == 0 and "6 points, 0 done" in out, "plan lists 6 points (%s)" % out.strip().splitlines()[-1])
        # Seed-major order: both groups' seed-1 points come before any seed-2 point.
        pts = campaign.points(campaign.load_spec(spec_path))
        check([p["seed"] for p in pts] == [1, 1, 1, 2, 2, 2], "points are seed-major across groups")
        check(len({p["key"] for p in pts}) == 6, "every point has its own key")

        rc, out = run(["submit"] + common + ["--limit", "2"])
        check(rc == 0 and "submitted 2 of 6" in out, "submit --limit 2 (%s)" % out.strip())
        rc, out = run(["collect"] + common + ["--wait", "--poll-s", "0.5"])
        check(rc == 0 and len(rows(table)) == 2, "collect --wait records the 2 submitted points")
        rc, out = run(["collect"] + common + ["--top-up", "--wait", "--poll-s", "0.5"])
        r = rows(table)
        check(rc == 0 and len(r) == 6 and len({x["key"] for x in r}) == 6,
              "collect --top-up --wait completes the campaign, one row per point")
        check(all(x["status"] == "at_rest" and x["runout"] != "" and float(x["R_inf_m"]) > 0 for x in r),
              "rows carry the summary")
        summary = json.loads(r[0]["extra"])
        check("timing.wall_s" in summary and "build.n_seeds" in summary, "non-column leaves are kept in extra")

        with runout.Client(server.endpoint) as c:
            n_jobs = len(c.list())
        check(n_jobs == 6, "the server ran 6 jobs (%d)" % n_jobs)
        # Nothing runs twice: a second pass, and a submit after the point-to-job map is lost.
        rc, out = run(["collect"] + common + ["--top-up"])
        check(rc == 0 and len(rows(table)) == 6, "a second collect adds no row")
        os.unlink(os.path.join(tmp, "camp", "jobs.json"))
        spec["table"] = os.path.join(tmp, "other.csv")  # a table that lost its rows: resubmits every point
        with open(spec_path, "w") as f:
            json.dump(spec, f)
        rc, out = run(["submit"] + common)
        with runout.Client(server.endpoint) as c:
            n_jobs = len(c.list())
        check(rc == 0 and n_jobs == 6, "resubmitting with the same idempotency keys makes no job (%d)" % n_jobs)
        rc, out = run(["collect"] + common)
        check(len(rows(spec["table"])) == 6, "and collects the existing jobs' results")
        spec["table"] = table
        with open(spec_path, "w") as f:
            json.dump(spec, f)

        rc, out = run(["status"] + common + ["--json"])
        st = json.loads(out)
        check(st["a"]["done"] == 4 and st["b"]["done"] == 2, "status counts per group")

        # A group that runs on another server (its data_dir) is never queued on this one: its points would
        # run twice, once per store.
        elsewhere = dict(spec, groups=spec["groups"] + [
            {"name": "c", "data_dir": os.path.join(tmp, "camp2"), "set": {"R_i_over_d": 3.5}, "seeds": [1]}])
        with open(os.path.join(tmp, "elsewhere.json"), "w") as f:
            json.dump(elsewhere, f)
        rc, out = run(["submit", os.path.join(tmp, "elsewhere.json")] + common[1:])
        check(rc == 0 and "submitted 0 of 0" in out, "another server's group is not submitted here (%s)" % out.strip())

        # A refused point names the field.
        bad = dict(spec, groups=[{"name": "bad", "axes": {"mu_p": [-1.0]}}], table=os.path.join(tmp, "bad.csv"))
        with open(os.path.join(tmp, "bad.json"), "w") as f:
            json.dump(bad, f)
        rc, out = run(["submit", os.path.join(tmp, "bad.json"), "--server", server.endpoint, "--data-dir",
                       os.path.join(tmp, "camp")])
        check(rc == 2 and "mu_p" in out, "a refused point is an error naming the field (%s)" % out.strip())

        report = os.path.join(tmp, "validation.md")
        p = subprocess.run([sys.executable, os.path.join(REPO, "bench", "validation_report.py"), spec_path,
                            "--build", build, "--out", report, "--figures", os.path.join(tmp, "fig"),
                            "--bootstrap", "50"], capture_output=True, text=True)
        check(p.returncode == 0, "validation_report runs (%s)" % (p.stderr.strip()[-300:]))
        text = open(report).read() if os.path.exists(report) else ""
        check("| total | 6 | 6 | 0 |" in text, "the report's coverage table counts the campaign")
        check("| alpha_c at R_i/d = 2.5 |" in text and "| nu |" in text, "the report has the number table")
        check("## Sensitivity of the transition" in text and "| b-only | R_i/d 3 |" in text,
              "a study with a baseline gets a row in the sensitivity table")
        check(os.path.exists(os.path.join(tmp, "fig", "mu04", "analysis.json")), "the study's analysis is saved")
    finally:
        server.stop()
        if not failures:
            shutil.rmtree(tmp, ignore_errors=True)
    if failures:
        print("%d check(s) failed" % len(failures))
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
