#!/usr/bin/python3
"""A resumable study campaign through runoutd: the points of a campaign spec, run as jobs of one server,
collected into a compact CSV table that is committed, so the next session continues instead of repeating.

    bench/campaign.py plan    SPEC            # the points, and which are in the table already
    bench/campaign.py start   SPEC [--jobs N] # a detached runoutd on the campaign's data dir (kept running)
    bench/campaign.py submit  SPEC [--limit N] [--group NAME]...
    bench/campaign.py collect SPEC [--wait] [--top-up] [--limit N]
    bench/campaign.py status  SPEC            # done / queued / missing per group, CPU-hours spent
    bench/campaign.py stop    SPEC

SPEC is a campaign file (`runout.campaign/1`, docs/validation/README.md): a base column config, groups of
points (fixed fields `set`, a cartesian product of `axes`, `seeds`), and the table's path. A point is the
column config base + set + one combination of axes + seed; its key is the first 16 hex digits of the SHA-256
of that config as canonical JSON (sorted keys, no spaces), so the key changes exactly when the run would.

Why the work is split this way:
- runoutd holds the queue, runs the jobs and survives this script (a store on disk; `start` leaves it running
  in its own session), so a campaign of hours runs in the background and this script only submits and
  collects. Each submit carries the idempotency key `campaign-<name>-<key>`: submitting a point again (after a
  crash, in the next session, with `--top-up`) returns the job the server already has for it instead of
  running it twice (PROTOCOL.md 7). The point-to-job map in the data dir (`jobs.json`) is only a cache of
  those answers: lost, it is rebuilt by `collect --top-up`.
- The table is the campaign's memory: one row per finished point (COMPLETED jobs only), appended and flushed
  as each is collected, never rewritten, so an interrupted `collect` loses nothing. A point whose key is in
  the table is never submitted again. A FAILED job goes to the failures table with the server's error (not
  retried by itself: a failure is information, and a rerun with other numerics is a new point with another
  key).
- The order is seed-major across the whole campaign (every group's first seed before any second seed), so a
  campaign cut short by the compute budget still covers every point once.

Only the Python standard library and the repository's `python/runout` client (pyzmq) are used.
"""

import argparse
import csv
import hashlib
import itertools
import json
import os
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))

import runout  # noqa: E402  (the repository's client package)

#: Columns of the runs table, in order. Everything else the summary holds as a scalar goes to `extra` (JSON),
#: so a field added to the summary later is kept without changing the header of a committed table.
COLUMNS = [
    "key", "group", "seed", "grain_model", "R_i_over_d", "alpha", "mu_p", "mu_w", "restitution",
    "conventions", "contact_model", "sphere_build", "floor", "preset",
    "status", "runout", "R_inf_m", "R_i_m", "H_i_m", "H_inf_m", "d_m", "alpha_eff", "alpha_eff_beta",
    "halt_time_s", "n_grains", "solid_fraction", "steps", "dt_s", "wall_s", "particle_steps_per_s",
    "xi_over_H_t", "xi_m", "h_s_over_H_t", "energy_closure_rel", "runout_bin_width_m", "runout_threshold",
    "version", "job_id", "finished_at", "config", "extra",
]
FAILURE_COLUMNS = ["key", "group", "seed", "job_id", "finished_at", "error", "config"]

#: Summary leaves (dotted paths) that have a column of their own.
SUMMARY_COLUMNS = {
    "status": "status", "runout": "runout", "R_inf_m": "R_inf_m", "R_i_m": "R_i_m", "H_i_m": "H_i_m",
    "H_inf_m": "H_inf_m", "d_m": "d_m", "alpha_eff": "alpha_eff", "alpha_eff_beta": "alpha_eff_beta",
    "halt_time_s": "halt_time_s", "n_grains": "n_grains", "build.solid_fraction": "solid_fraction",
    "steps": "steps", "dt_s": "dt_s", "wall_s": "wall_s", "particle_steps_per_s": "particle_steps_per_s",
    "diagnostics.correlation.xi_over_H_t": "xi_over_H_t", "diagnostics.correlation.xi_m": "xi_m",
    "diagnostics.force_network.h_s_over_H_t": "h_s_over_H_t",
    "diagnostics.energy.closure_rel": "energy_closure_rel",
    "runout_rule.bin_width_m": "runout_bin_width_m", "runout_rule.threshold": "runout_threshold",
    "version": "version",
}
#: The point's config fields copied into columns (the rest is in `config`).
CONFIG_COLUMNS = ["grain_model", "R_i_over_d", "alpha", "mu_p", "mu_w", "restitution", "conventions",
                  "contact_model", "sphere_build", "floor", "preset"]


class SpecError(Exception):
    pass


def canonical(obj):
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


def point_key(config):
    return hashlib.sha256(canonical(config).encode("utf-8")).hexdigest()[:16]


def load_spec(path):
    with open(path) as f:
        spec = json.load(f)
    if spec.get("schema") != "runout.campaign/1":
        raise SpecError("%s: schema must be \"runout.campaign/1\"" % path)
    for field in ("name", "table", "base", "groups"):
        if field not in spec:
            raise SpecError("%s: missing field %r" % (path, field))
    if not isinstance(spec["groups"], list) or not spec["groups"]:
        raise SpecError("%s: /groups must be a non-empty list" % path)
    names = set()
    for i, g in enumerate(spec["groups"]):
        where = "%s: /groups/%d" % (path, i)
        if not isinstance(g.get("name"), str) or g["name"] in names:
            raise SpecError("%s/name must be a unique string" % where)
        names.add(g["name"])
        for k, v in g.get("axes", {}).items():
            if not isinstance(v, list) or not v:
                raise SpecError("%s/axes/%s must be a non-empty list" % (where, k))
        seeds = g.get("seeds", spec.get("seeds", [1]))
        if not isinstance(seeds, list) or not all(isinstance(s, int) and s >= 0 for s in seeds):
            raise SpecError("%s/seeds must be a list of non-negative integers" % where)
    spec["_dir"] = os.path.dirname(os.path.abspath(path))
    return spec


def repo_path(spec, rel):
    """A path of the spec: relative ones are relative to the repository root."""
    return rel if os.path.isabs(rel) else os.path.join(ROOT, rel)


def points(spec, groups=None, server_dir=None):
    """Every point of the spec as dicts {key, group, seed, config}, seed-major (module doc). `server_dir`
    (the data dir in use; None: every group): only the groups that run on that server. A group with a
    `data_dir` (relative to the repository root) runs on that server only; the others on any server whose
    data dir no group claims (out/campaign/NAME by default, or a --data-dir of one's own)."""
    claimed = {group_dir(spec, g) for g in spec["groups"] if g.get("data_dir")}
    out = []
    for gi, g in enumerate(spec["groups"]):
        if groups and g["name"] not in groups:
            continue
        if server_dir is not None and (group_dir(spec, g) != server_dir if g.get("data_dir")
                                       else server_dir in claimed):
            continue
        axes = list(g.get("axes", {}).items())
        seeds = g.get("seeds", spec.get("seeds", [1]))
        combos = list(itertools.product(*[v for _, v in axes])) if axes else [()]
        for si, seed in enumerate(seeds):
            for pi, combo in enumerate(combos):
                config = dict(spec["base"])
                config.update(g.get("set", {}))
                config.update({k: v for (k, _), v in zip(axes, combo)})
                config["seed"] = seed
                out.append({"order": (si, gi, pi), "group": g["name"], "seed": seed, "config": config,
                            "key": point_key(config)})
    out.sort(key=lambda p: p["order"])
    return out


def read_table(path, columns):
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


def append_row(path, columns, row):
    new = not os.path.exists(path) or os.path.getsize(path) == 0
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, lineterminator="\n")
        if new:
            w.writeheader()
        w.writerow({c: row.get(c, "") for c in columns})
        f.flush()
        os.fsync(f.fileno())


def flatten(obj, prefix=""):
    """Scalar leaves of a JSON object as {dotted.path: value}; lists are left out (profiles, histograms)."""
    out = {}
    for k, v in obj.items():
        path = prefix + k
        if isinstance(v, dict):
            out.update(flatten(v, path + "."))
        elif not isinstance(v, list):
            out[path] = v
    return out


def fmt(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return "" if v is None else str(v)


def row_of(point, job, summary):
    row = {"key": point["key"], "group": point["group"], "seed": point["seed"], "job_id": job["job_id"],
           "finished_at": job.get("finished_at") or "", "config": canonical(point["config"])}
    for c in CONFIG_COLUMNS:
        row[c] = fmt(point["config"].get(c))
    flat = flatten(summary)
    extra = {}
    for path, v in flat.items():
        if path in SUMMARY_COLUMNS:
            row[SUMMARY_COLUMNS[path]] = fmt(v)
        elif path not in CONFIG_COLUMNS + ["seed", "message"]:  # top-level copies of config fields
            extra[path] = v
    row["extra"] = canonical(extra)
    return row


# -- the server -------------------------------------------------------------------------------------------

def data_dir(spec, args):
    return os.path.abspath(args.data_dir or os.path.join(ROOT, "out", "campaign", spec["name"]))


def group_dir(spec, g):
    """The data dir of the server a group is tied to (None: the group names none). Submitting a group to another server would run its points
    twice (the idempotency keys are per store): `collect --top-up` on the default server once queued the
    84 patch points that their own server was already running."""
    d = g.get("data_dir")
    return os.path.abspath(repo_path(spec, d)) if d else None


def endpoint_file(spec, args):
    return os.path.join(data_dir(spec, args), "endpoint")


def client_for(spec, args, quiet=False):
    ep = args.server or os.environ.get("RUNOUT_SERVER")
    if not ep:
        f = endpoint_file(spec, args)
        if not os.path.exists(f):
            raise SpecError("no server: `bench/campaign.py start %s` first, or --server ENDPOINT" % args.spec)
        ep = open(f).read().strip()
    c = runout.Client(ep, timeout_s=10.0, retries=2)
    try:
        c.ping()
    except runout.UnavailableError:
        c.close()
        raise SpecError("the campaign's server %s does not answer (start it: bench/campaign.py start %s)"
                        % (ep, args.spec))
    return c


def cmd_start(spec, args):
    d = data_dir(spec, args)
    os.makedirs(d, mode=0o700, exist_ok=True)
    if os.path.exists(endpoint_file(spec, args)):
        try:
            client_for(spec, args).close()
            print("already running: %s" % open(endpoint_file(spec, args)).read().strip())
            return 0
        except SpecError:
            os.unlink(endpoint_file(spec, args))
    cli = os.path.join(os.path.abspath(args.build), "client", "runout")
    cmd = [cli, "server", "-q", "--bind", "tcp://127.0.0.1:0", "--data-dir", os.path.join(d, "data"),
           "--endpoint-file", endpoint_file(spec, args), "--", "--jobs", str(args.jobs)]
    if not os.path.exists(os.path.join(d, "data")):
        cmd.append("--init")
    log = open(os.path.join(d, "runoutd.log"), "ab")
    # Its own session: the server outlives this script and the shell that ran it (module doc).
    proc = subprocess.Popen(cmd, stdout=log, stderr=log, stdin=subprocess.DEVNULL, start_new_session=True)
    # A new session is a new scheduler autogroup on Linux (kernel.sched_autogroup_enabled, on in Debian's
    # kernels), and CPU time is shared between autogroups before nice counts: `nice -n 19 campaign.py start`
    # alone left the server's jobs an equal share beside an interactive build (measured 2026-12-22: three
    # campaign workers at nice 19 took 33-39 % of a core each while the compiler at nice 0 got 22 %). So the
    # session's group gets this process's niceness too. Best effort: without the file nothing changes.
    try:
        with open("/proc/%d/autogroup" % proc.pid, "w") as f:
            f.write("%d" % os.nice(0))
    except OSError:
        pass
    with open(os.path.join(d, "server.pid"), "w") as f:
        f.write("%d\n" % proc.pid)
    for _ in range(200):
        if os.path.exists(endpoint_file(spec, args)) and os.path.getsize(endpoint_file(spec, args)) > 0:
            break
        if proc.poll() is not None:
            raise SpecError("runoutd exited with %d (log: %s)" % (proc.returncode, log.name))
        time.sleep(0.1)
    print("started runoutd pid %d on %s (data %s, log %s)"
          % (proc.pid, open(endpoint_file(spec, args)).read().strip(), d, log.name))
    return 0


def cmd_stop(spec, args):
    pid_file = os.path.join(data_dir(spec, args), "server.pid")
    if not os.path.exists(pid_file):
        print("no server.pid in %s" % data_dir(spec, args))
        return 0
    pid = int(open(pid_file).read())
    try:
        os.killpg(pid, signal.SIGTERM)
        print("stopped runoutd (process group %d)" % pid)
    except ProcessLookupError:
        print("runoutd %d was not running" % pid)
    os.unlink(pid_file)
    if os.path.exists(endpoint_file(spec, args)):
        os.unlink(endpoint_file(spec, args))
    return 0


# -- submit and collect -----------------------------------------------------------------------------------

def done_keys(spec):
    return {r["key"] for r in read_table(repo_path(spec, spec["table"]), COLUMNS)}


def failed_keys(spec):
    f = spec.get("failures")
    return {r["key"] for r in read_table(repo_path(spec, f), FAILURE_COLUMNS)} if f else set()


def idem(spec, p):
    return "campaign-%s-%s" % (spec["name"], p["key"])


def jobs_file(spec, args):
    return os.path.join(data_dir(spec, args), "jobs.json")


def load_jobs(spec, args):
    """{point key: job id} of the points submitted to the campaign's server (a cache: a lost file is rebuilt
    by resubmitting with the same idempotency keys, which returns the same jobs)."""
    try:
        with open(jobs_file(spec, args)) as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def save_jobs(spec, args, jobs):
    os.makedirs(data_dir(spec, args), mode=0o700, exist_ok=True)
    tmp = jobs_file(spec, args) + ".tmp"
    with open(tmp, "w") as f:
        json.dump(jobs, f, indent=0, sort_keys=True)
    os.replace(tmp, jobs_file(spec, args))


def submit_one(c, spec, p):
    """The job for point p: a new one, or the server's existing one for its idempotency key. None at the
    user's queue quota."""
    try:
        return c.submit(p["config"], idempotency_key=idem(spec, p))
    except runout.QuotaExceededError as e:
        print("quota: %s (the rest follows with `collect --top-up`)" % e, file=sys.stderr)
        return None
    except runout.InvalidRequestError as e:
        raise SpecError("point %s of group %s is refused: %s" % (p["key"], p["group"], e))


def cmd_submit(spec, args):
    done = done_keys(spec) | failed_keys(spec)
    todo = [p for p in points(spec, args.group, data_dir(spec, args)) if p["key"] not in done]
    jobs = load_jobs(spec, args)
    n = 0
    with client_for(spec, args) as c:
        for p in todo[:args.limit or len(todo)]:
            job = submit_one(c, spec, p)
            if job is None:
                break
            jobs[p["key"]] = job["job_id"]
            n += 1
    save_jobs(spec, args, jobs)
    print("submitted %d of %d missing points (%d done or failed)" % (n, len(todo), len(done)))
    return 0


def collect_once(c, spec, args):
    """One pass over the missing points: records the finished jobs; returns (recorded, failed, active,
    not submitted)."""
    done = done_keys(spec)
    failed = failed_keys(spec)
    jobs = load_jobs(spec, args)
    recorded = nfailed = active = unknown = 0
    budget = args.limit or None
    for p in points(spec, args.group, data_dir(spec, args)):
        if p["key"] in done or p["key"] in failed:
            continue
        job = None
        if p["key"] in jobs:
            try:
                job = c.status(jobs[p["key"]])
            except runout.NotFoundError:
                del jobs[p["key"]]  # another store than the one it was submitted to
        if job is None:
            if not args.top_up or budget == 0:
                unknown += 1
                continue
            job = submit_one(c, spec, p)
            if job is None:
                budget = 0
                unknown += 1
                continue
            jobs[p["key"]] = job["job_id"]
            if budget:
                budget -= 1
        state = job["state"]
        if state == "COMPLETED":
            summary = c.result(job["job_id"])["summary"]
            append_row(repo_path(spec, spec["table"]), COLUMNS, row_of(p, job, summary))
            recorded += 1
        elif state in ("FAILED", "CANCELLED") and spec.get("failures"):
            append_row(repo_path(spec, spec["failures"]), FAILURE_COLUMNS,
                       {"key": p["key"], "group": p["group"], "seed": p["seed"], "job_id": job["job_id"],
                        "finished_at": job.get("finished_at") or "",
                        "error": "%s: %s" % (state, job.get("error") or ""), "config": canonical(p["config"])})
            nfailed += 1
        else:
            active += 1
    save_jobs(spec, args, jobs)
    return recorded, nfailed, active, unknown


def cmd_collect(spec, args):
    with client_for(spec, args) as c:
        while True:
            recorded, nfailed, active, unknown = collect_once(c, spec, args)
            print("%s collected %d, failed %d, queued or running %d%s"
                  % (time.strftime("%H:%M:%S"), recorded, nfailed, active,
                     ", not submitted %d" % unknown if unknown else ""), flush=True)
            if not args.wait or active == 0:
                return 0
            time.sleep(args.poll_s)


def cmd_plan(spec, args):
    done = done_keys(spec)
    failed = failed_keys(spec)
    pts = points(spec, args.group)
    for p in pts:
        mark = "done" if p["key"] in done else "FAILED" if p["key"] in failed else "-"
        varying = {k: p["config"][k] for g in spec["groups"] if g["name"] == p["group"]
                   for k in list(g.get("set", {})) + list(g.get("axes", {}))}
        print("%s %-6s %-14s seed %-3d %s" % (p["key"], mark, p["group"], p["seed"], canonical(varying)))
    print("%d points, %d done, %d failed" % (len(pts), sum(p["key"] in done for p in pts),
                                             sum(p["key"] in failed for p in pts)))
    return 0


def cmd_status(spec, args):
    rows = {r["key"]: r for r in read_table(repo_path(spec, spec["table"]), COLUMNS)}
    failed = failed_keys(spec)
    by_group = {}
    for p in points(spec):
        g = by_group.setdefault(p["group"], {"points": 0, "done": 0, "failed": 0, "cpu_s": 0.0})
        g["points"] += 1
        if p["key"] in rows:
            g["done"] += 1
            r = rows[p["key"]]
            threads = json.loads(r["config"]).get("threads", 1) or 1
            g["cpu_s"] += float(r["wall_s"] or 0) * threads
        elif p["key"] in failed:
            g["failed"] += 1
    total = {"points": 0, "done": 0, "failed": 0, "cpu_s": 0.0}
    if args.json:
        print(json.dumps(by_group, indent=1))
        return 0
    print("%-18s %7s %6s %7s %9s" % ("group", "points", "done", "failed", "CPU-h"))
    for name, g in by_group.items():
        print("%-18s %7d %6d %7d %9.2f" % (name, g["points"], g["done"], g["failed"], g["cpu_s"] / 3600))
        for k in total:
            total[k] += g[k]
    print("%-18s %7d %6d %7d %9.2f" % ("total", total["points"], total["done"], total["failed"],
                                       total["cpu_s"] / 3600))
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("command", choices=["plan", "start", "submit", "collect", "status", "stop"])
    ap.add_argument("spec", help="campaign file (runout.campaign/1)")
    ap.add_argument("--server", help="endpoint of a running runoutd (default: the one `start` began)")
    ap.add_argument("--data-dir", help="the campaign's server folder (default out/campaign/NAME)")
    ap.add_argument("--build", default=os.path.join(ROOT, "build", "release"), help="build folder (start)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="concurrent jobs (start)")
    ap.add_argument("--group", action="append", help="only this group (repeatable)")
    ap.add_argument("--limit", type=int, default=0, help="submit at most this many points")
    ap.add_argument("--wait", action="store_true", help="collect until nothing is queued or running")
    ap.add_argument("--top-up", action="store_true",
                    help="collect also submits the points the server does not have yet")
    ap.add_argument("--poll-s", type=float, default=30.0, help="seconds between collect passes (--wait)")
    ap.add_argument("--json", action="store_true", help="status as JSON")
    args = ap.parse_args(argv)
    try:
        spec = load_spec(args.spec)
        return {"plan": cmd_plan, "start": cmd_start, "submit": cmd_submit, "collect": cmd_collect,
                "status": cmd_status, "stop": cmd_stop}[args.command](spec, args)
    except (SpecError, runout.RunoutError) as e:
        print("campaign.py: %s" % e, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
