#!/usr/bin/python3
"""Submit-to-first-progress latency and end-to-end time of a sweep of N small jobs through one runoutd
(bench/backends_bench.sh starts it with the local or the Slurm backend). Prints one JSON line.

Usage: backends_bench.py ENDPOINT LABEL [N]
"""
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import runout  # noqa: E402

endpoint, label = sys.argv[1], sys.argv[2]
n = int(sys.argv[3]) if len(sys.argv) > 3 else 100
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
    time.sleep(0.05)
lat = sorted(first.values())
states = [st for _, st in done.values()]
print(json.dumps({
    "label": label, "jobs": n, "completed": states.count("COMPLETED"), "failed": states.count("FAILED"),
    "end_to_end_s": round(max(t for t, _ in done.values()), 2) if done else None,
    "first_progress_s": {"min": round(lat[0], 2), "median": round(statistics.median(lat), 2),
                         "max": round(lat[-1], 2)} if lat else None,
}), flush=True)
