#!/usr/bin/python3
"""Submit-to-first-progress latency and end-to-end time of a sweep of N small jobs through one runoutd
(bench/backends_bench.sh starts it with the local, the Slurm or the remote backend). Prints one JSON line.

With --kill-pid PID --kill-at K (remote workers): PID is killed with SIGKILL once K jobs have COMPLETED,
and the line says how many jobs were requeued (attempts > 1), whether every job COMPLETED once (its
manifest's attempt is its last attempt; --data-dir to find the manifests) and none is missing.

Usage: backends_bench.py ENDPOINT LABEL [N] [--kill-pid PID --kill-at K --data-dir DIR]
"""
import json
import os
import signal
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import runout  # noqa: E402

args = sys.argv[1:]
kill_pid = kill_at = data_dir = None
if "--kill-pid" in args:
    i = args.index("--kill-pid")
    kill_pid, kill_at = int(args[i + 1]), int(args[args.index("--kill-at") + 1])
    data_dir = args[args.index("--data-dir") + 1]
    args = args[:i]
endpoint, label = args[0], args[1]
n = int(args[2]) if len(args) > 2 else 100
killed_at_s = None
c = runout.Client(endpoint=endpoint, user="bench", server_key=False, timeout_s=30)
base = {"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2, "alpha": 1, "t_max_s": 0.02, "seed": 1}
t0 = time.time()
sw = c.sweep(base, {"seed": list(range(1, n + 1))})
ids = [j["job_id"] for j in sw["jobs"]]
first = {}   # job -> seconds from submit to its first progress (or its end, if it was quicker than a poll)
done = {}
while len(done) < n and time.time() - t0 < 3600:
    for i in ids:
        if i in done:
            continue
        s = c.status(i)
        now = time.time() - t0
        if i not in first and (s["progress"].get("phase") or s["state"] in ("COMPLETED", "FAILED")):
            first[i] = now
        if s["state"] in ("COMPLETED", "FAILED", "CANCELLED"):
            done[i] = (now, s["state"])
    if kill_pid is not None and killed_at_s is None and sum(1 for _, st in done.values() if st == "COMPLETED") >= kill_at:
        os.kill(kill_pid, signal.SIGKILL)
        killed_at_s = time.time() - t0
    time.sleep(0.05)
lat = sorted(first.values())
states = [st for _, st in done.values()]
fault = None
if kill_pid is not None:
    attempts = {i: c.status(i)["attempts"] for i in ids}
    once = 0
    for i in ids:
        try:
            with open(os.path.join(data_dir, "runs", i, "manifest.json")) as f:
                once += 1 if json.load(f)["attempt"] == attempts[i] else 0
        except (OSError, ValueError, KeyError):
            pass
    fault = {"killed_at_s": round(killed_at_s, 2) if killed_at_s is not None else None,
             "requeued": sum(1 for a in attempts.values() if a > 1), "completed_once": once,
             "missing": n - len(done)}
print(json.dumps({
    "label": label, "fault": fault, "jobs": n, "completed": states.count("COMPLETED"), "failed": states.count("FAILED"),
    "end_to_end_s": round(max(t for t, _ in done.values()), 2) if done else None,
    "first_progress_s": {"min": round(lat[0], 2), "median": round(statistics.median(lat), 2),
                         "max": round(lat[-1], 2)} if lat else None,
}), flush=True)
