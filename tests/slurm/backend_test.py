#!/usr/bin/python3
"""runoutd's Slurm backend against a real one-node Slurm (tests/slurm/backend_test.sh starts it).

Checks, each against the real runoutd, sbatch, squeue, scontrol and scancel:
  sweep     a sweep of 20 small jobs completes; every job ran as a Slurm job (manifest backend "slurm"),
            all 20 as tasks 0-19 of one array from one sbatch call (--array=0-19%8, the config's throttle)
  array     a sweep of 4 long jobs (2 run, 2 wait in the array's pending range): cancel of one waiting
            point scancels that task only; an outside scancel of one running task FAILS that point only;
            cancel of the sweep cancels the rest of the array with one scancel of the array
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
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import runout  # noqa: E402
from backend_checks import check, failures  # noqa: E402  (tests/backend_checks.py)
import backend_checks  # noqa: E402


def wait_for(pred, timeout_s, step_s=0.5):
    return backend_checks.wait_for(pred, timeout_s, step_s)


endpoint, data_dir, cluster_dir = sys.argv[1], sys.argv[2], sys.argv[3]


def small(seed):
    return {"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2, "alpha": 1, "t_max_s": 0.02, "seed": seed}


def long_job(seed):
    # Runs until t_max_s (the rest criterion can hardly hold): long enough to be cancelled or lost mid-run.
    return {"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 3, "alpha": 2, "t_max_s": 200.0,
            "stop_ke_fraction": 1e-12, "seed": seed}


def sbatch_calls():
    path = os.path.join(cluster_dir, "sbatch.calls")
    return open(path).read().splitlines() if os.path.exists(path) else []


def slurm_tasks(array_id):
    """{task: state} of an array's tasks as squeue shows them one per line (-r)."""
    out = subprocess.run(["squeue", "--noheader", "-r", "--format=%i %T"], capture_output=True, text=True).stdout
    tasks = {}
    for line in out.splitlines():
        jid, state = line.split()
        if jid.startswith(array_id + "_"):
            tasks[int(jid.split("_")[1])] = state
    return tasks


def slurm_ids(job_id):
    out = subprocess.run(["squeue", "--noheader", "--format=%i %j %T"], capture_output=True, text=True).stdout
    return [line.split()[0] for line in out.splitlines() if line.split()[1].startswith("runout-%s-" % job_id)]


c = runout.Client(endpoint=endpoint, user="tester", server_key=False, timeout_s=30)

start = [line for line in open(os.path.join(cluster_dir, "runoutd.log")).read().splitlines() if "serving on" in line]
check("the start-up line says how many jobs go to Slurm", len(start) == 1
      and "backend slurm: up to 50 jobs submitted to Slurm at once" in start[0], str(start))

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
handles = {}
for i in completed:
    m = json.load(open(os.path.join(data_dir, "runs", i, "attempt-1", "manifest.json")))
    handles[i] = m["backend_job"].split()[1]
arrays = {h.split("_")[0] for h in handles.values()}
tasks = sorted(int(h.split("_")[1]) for h in handles.values() if "_" in h)
check("sweep: the 20 points are tasks 0-19 of one Slurm array", len(arrays) == 1 and tasks == list(range(20)),
      "arrays %s, tasks %s" % (sorted(arrays), tasks))
calls = sbatch_calls()
check("sweep: one sbatch call, --array=0-19%8", len(calls) == 1 and "--array=0-19%8" in calls[0].split(),
      "%d calls: %s" % (len(calls), calls[:3]))

# -- one array: cancel of a point, an outside scancel of a task, cancel of the sweep -----------------
cores = int(subprocess.run(["sinfo", "-h", "-o", "%c"], capture_output=True, text=True).stdout.split()[0])
n_long = cores + 2
sw2 = c.sweep(long_job(400), {"seed": list(range(400, 400 + n_long))})
ids2 = [j["job_id"] for j in sw2["jobs"]]
wait_for(lambda: sum(c.status(i)["state"] == "RUNNING" for i in ids2) == cores, 180)
calls = sbatch_calls()
check("array: the long sweep is one more sbatch --array", len(calls) == 2 and
      ("--array=0-%d%%8" % (n_long - 1)) in calls[-1].split(), str(calls[-1:]))
log_path = os.path.join(cluster_dir, "runoutd.log")
array_line = [line for line in open(log_path).read().splitlines() if "submitted as Slurm array" in line]
array2 = array_line[-1].split()[-1] if array_line else "?"
sts = {i: c.status(i) for i in ids2}
waiting = [i for i in ids2 if sts[i]["state"] == "PENDING"]
runs = [i for i in ids2 if sts[i]["state"] == "RUNNING"]
check("array: %d points run, %d wait in Slurm's queue (claimed, shown PENDING)" % (cores, n_long - cores),
      len(runs) == cores and len(waiting) == n_long - cores and all(sts[i]["attempts"] == 1 for i in ids2),
      str({i: (sts[i]["state"], sts[i]["attempts"]) for i in ids2}))
time.sleep(3)  # three polls of an squeue that shows the waiting tasks as one range "A_[a-b%8]"
check("array: the waiting tasks are not judged lost while pending as a range",
      all(c.status(i)["state"] == "PENDING" and c.status(i)["attempts"] == 1 for i in waiting),
      str([c.status(i) for i in waiting]))
# Which task runs which point: the array's script (in its first task's folder) has one branch per task.
script = ""
for i in ids2:
    path = os.path.join(data_dir, "runs", i, "attempt-1", "slurm-array.sh")
    if os.path.exists(path):
        script = open(path).read()
task_of = {}
for line in script.splitlines():
    head = line.strip().split(")", 1)[0]
    if head.isdigit() and "--job-id" in line:
        task_of[line.split("--job-id ")[1].split()[0].strip("'")] = int(head)
check("array: its script maps tasks 0-%d to the %d points" % (n_long - 1, n_long),
      sorted(task_of) == sorted(ids2) and sorted(task_of.values()) == list(range(n_long)), str(task_of))
if waiting and runs and sorted(task_of) == sorted(ids2):
    w_task = task_of[waiting[0]]
    c.cancel(job_id=waiting[0])
    st = wait_for(lambda: c.status(waiting[0])["state"] == "CANCELLED" and c.status(waiting[0]), 60)
    left = slurm_tasks(array2)
    check("array: cancel of a waiting point: CANCELLED, its task gone, the others still there",
          bool(st) and w_task not in left and all(task_of[i] in left for i in ids2 if i != waiting[0]),
          "task %d, squeue tasks %s, status %s" % (w_task, left, c.status(waiting[0])))
    r_task = task_of[runs[0]]
    subprocess.run(["scancel", "%s_%d" % (array2, r_task)])
    st = wait_for(lambda: c.status(runs[0])["state"] in ("CANCELLED", "FAILED", "COMPLETED") and c.status(runs[0]),
                  60)
    err = (st or {}).get("error") or ""
    check("array: an outside scancel of one task FAILS that point with Slurm's state",
          bool(st) and st["state"] == "FAILED" and "%s_%d" % (array2, r_task) in err and "outside runoutd" in err,
          str(st))
    others = [i for i in ids2 if i not in (waiting[0], runs[0])]
    check("array: the other points are untouched",
          all(c.status(i)["state"] in ("PENDING", "RUNNING") for i in others),
          str({i: c.status(i)["state"] for i in others}))
    c.cancel(sweep_id=sw2["sweep_id"])
    ok = wait_for(lambda: all(c.status(i)["state"] == "CANCELLED" for i in others), 60)
    check("array: cancel of the sweep: the rest CANCELLED", bool(ok), str({i: c.status(i)["state"] for i in others}))
    log = open(log_path).read()
    whole = ("scancel %s: every task" % array2) in log
    check("array: ... by one scancel of the whole array", whole,
          "" if whole else "no 'scancel %s: every task' line in runoutd.log" % array2)
    check("array: ... and Slurm runs none of its tasks", bool(wait_for(lambda: not slurm_tasks(array2), 30)),
          str(slurm_tasks(array2)))

# -- a job waiting in Slurm's queue -----------------------------------------------------------------
# One long job per core holds the node; one more is claimed and submitted (attempts 1) but waits in
# Slurm's queue, and shows PENDING; its cancel is an scancel of a job that never started.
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
