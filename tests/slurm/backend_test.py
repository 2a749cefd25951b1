#!/usr/bin/python3
"""runoutd's Slurm backend against a real one-node Slurm (tests/slurm/backend_test.sh starts it).

Checks, each against the real runoutd, sbatch, squeue, scontrol and scancel:
  sweep     a sweep of 20 small jobs completes; every job ran as a Slurm job (manifest backend "slurm")
  queued    with the node held, a claimed job waiting in Slurm's queue shows PENDING; its cancel scancels it
  cancel    `runout cancel` of a running job: CANCELLED, and Slurm no longer runs it
  scancel   an outside `scancel`: the job FAILED with Slurm's state and "cancelled outside runoutd"
  slurmd    kill -9 of slurmd (and SIGSTOP of the job's worker, as a node that vanished): NODE_FAIL is
            detected and the job requeued as attempt 2, never taken as completed
Usage: backend_test.py ENDPOINT DATA_DIR CLUSTER_DIR
"""
import json
import os
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
import runout  # noqa: E402

endpoint, data_dir, cluster_dir = sys.argv[1], sys.argv[2], sys.argv[3]
failures = []


def check(name, ok, detail=""):
    print(("ok     " if ok else "FAILED ") + name + (": " + detail if detail else ""), flush=True)
    if not ok:
        failures.append(name)


def small(seed):
    return {"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2, "alpha": 1, "t_max_s": 0.02, "seed": seed}


def long_job(seed):
    # Runs until t_max_s (the rest criterion can hardly hold): long enough to be cancelled or lost mid-run.
    return {"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 3, "alpha": 2, "t_max_s": 200.0,
            "stop_ke_fraction": 1e-12, "seed": seed}


def wait_for(pred, timeout_s, step_s=0.5):
    end = time.time() + timeout_s
    while time.time() < end:
        v = pred()
        if v:
            return v
        time.sleep(step_s)
    return None


def slurm_ids(job_id):
    out = subprocess.run(["squeue", "--noheader", "--format=%i %j %T"], capture_output=True, text=True).stdout
    return [line.split()[0] for line in out.splitlines() if line.split()[1].startswith("runout-%s-" % job_id)]


c = runout.Client(endpoint=endpoint, user="tester", server_key=False, timeout_s=30)

# -- sweep of 20 ------------------------------------------------------------------------------------
t0 = time.time()
sw = c.sweep(small(1), {"seed": list(range(1, 21))})
ids = [j["job_id"] for j in sw["jobs"]]
states = {}


def all_done():
    for i in ids:
        if states.get(i) not in ("COMPLETED", "FAILED", "CANCELLED"):
            states[i] = c.status(i)["state"]
    return all(s in ("COMPLETED", "FAILED", "CANCELLED") for s in states.values()) and len(states) == len(ids)


wait_for(all_done, 600, 1.0)
completed = [i for i in ids if states.get(i) == "COMPLETED"]
check("sweep: 20 jobs COMPLETED through Slurm", len(completed) == 20,
      "%d completed in %.0f s, states %s" % (len(completed), time.time() - t0, sorted(set(states.values()))))
backends = set()
for i in completed:
    r = c.result(i)
    m = json.load(open(os.path.join(data_dir, "runs", i, "attempt-1", "manifest.json")))
    backends.add((m["backend"], m["backend_job"].split()[0]))
    if "runout" not in r["summary"] and "R_inf_m" not in r["summary"]:
        check("sweep: result has a summary", False, i)
check("sweep: every job ran as a Slurm job", backends == {("slurm", "slurm")}, str(backends))

# -- a job waiting in Slurm's queue -----------------------------------------------------------------
# One long job per core holds the node; one more is claimed and submitted (attempts 1) but waits in
# Slurm's queue, and shows PENDING; its cancel is an scancel of a job that never started.
cores = int(subprocess.run(["sinfo", "-h", "-o", "%c"], capture_output=True, text=True).stdout.split()[0])
holders = [c.submit(long_job(200 + k))["job_id"] for k in range(cores)]
wait_for(lambda: all(c.status(h)["state"] == "RUNNING" for h in holders), 180)
q = c.submit(long_job(300))["job_id"]
seen = wait_for(lambda: slurm_ids(q) and c.status(q)["attempts"] == 1 and c.status(q), 60, 0.2)
check("queued in Slurm: claimed (attempt 1, a Slurm job) but shown PENDING", bool(seen) and seen["state"] == "PENDING",
      str(seen))
c.cancel(job_id=q)
st = wait_for(lambda: c.status(q)["state"] in ("CANCELLED", "FAILED", "COMPLETED") and c.status(q), 60)
check("queued in Slurm: cancel gives CANCELLED and no Slurm job", bool(st) and st["state"] == "CANCELLED"
      and bool(wait_for(lambda: not slurm_ids(q), 30)), str(st))
for h in holders:
    c.cancel(job_id=h)
wait_for(lambda: all(c.status(h)["state"] == "CANCELLED" for h in holders), 60)

# -- cancel -----------------------------------------------------------------------------------------
j = c.submit(long_job(101))["job_id"]
running = wait_for(lambda: c.status(j)["state"] == "RUNNING" and c.status(j)["progress"]["fraction"] > 0, 180)
check("cancel: the long job runs and reports progress", bool(running), str(c.status(j)))
c.cancel(job_id=j)
st = wait_for(lambda: c.status(j)["state"] in ("CANCELLED", "FAILED", "COMPLETED") and c.status(j), 60)
check("cancel: CANCELLED", bool(st) and st["state"] == "CANCELLED", str(st))
check("cancel: Slurm no longer runs it", bool(wait_for(lambda: not slurm_ids(j), 30)), str(slurm_ids(j)))

# -- outside scancel --------------------------------------------------------------------------------
j = c.submit(long_job(102))["job_id"]
wait_for(lambda: c.status(j)["state"] == "RUNNING" and slurm_ids(j), 180)
sid = slurm_ids(j)
subprocess.run(["scancel"] + sid)
st = wait_for(lambda: c.status(j)["state"] in ("CANCELLED", "FAILED", "COMPLETED") and c.status(j), 60)
check("scancel from outside: FAILED with Slurm's state", bool(st) and st["state"] == "FAILED"
      and "CANCELLED" in (st.get("error") or "") and "outside runoutd" in (st.get("error") or ""), str(st))

# -- killed slurmd ----------------------------------------------------------------------------------
j = c.submit(long_job(103))["job_id"]
wait_for(lambda: c.status(j)["state"] == "RUNNING" and c.status(j)["progress"]["fraction"] > 0, 180)
worker = subprocess.run(["pgrep", "-f", "runout-worker .*--job-id %s " % j], capture_output=True,
                        text=True).stdout.split()
slurmd_pid = int(open(os.path.join(cluster_dir, "run", "slurmd.pid")).read())
t_kill = time.time()
os.kill(slurmd_pid, signal.SIGKILL)
for p in worker:  # the node is gone: its processes stop with it
    os.kill(int(p), signal.SIGSTOP)
st = wait_for(lambda: c.status(j)["attempts"] >= 2 and c.status(j), 180, 1.0)
check("killed slurmd: NODE_FAIL detected and the job requeued as attempt 2", bool(st),
      "%s after %.0f s" % (st, time.time() - t_kill) if st else str(c.status(j)))
if st:
    check("killed slurmd: the requeued job is not terminal", st["state"] in ("PENDING", "RUNNING"), st["state"])
    log = open(os.path.join(cluster_dir, "runoutd.log")).read()
    lost = [line for line in log.splitlines() if j in line and "lost:" in line]
    check("killed slurmd: runoutd saw Slurm's NODE_FAIL", any("NODE_FAIL" in line for line in lost), str(lost))
subprocess.run(["slurmd", "-f", os.environ["SLURM_CONF"]], capture_output=True)
for p in worker:
    try:
        os.kill(int(p), signal.SIGKILL)
    except ProcessLookupError:
        pass
if st:
    again = wait_for(lambda: c.status(j)["state"] == "RUNNING" and c.status(j)["progress"]["fraction"] > 0, 180)
    check("killed slurmd: attempt 2 runs once slurmd is back", bool(again), str(c.status(j)))
c.cancel(job_id=j)
wait_for(lambda: c.status(j)["state"] == "CANCELLED", 60)

print("backend_test: %d check(s) failed: %s" % (len(failures), ", ".join(failures)) if failures
      else "backend_test: all checks held")
sys.exit(1 if failures else 0)
