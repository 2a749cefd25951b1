#!/usr/bin/python3
"""The wall-time limit of a remote attempt (docs/server.md "Remote workers", "Limits"), against a real
runoutd started with --max-job-wall-s 3 (tests/remote/remote_test.sh, its second phase) and a real
runout-worker --connect in a network namespace.

Checks:
  worker   a job that runs past 3 s is stopped by its worker: FAILED in its first attempt, the error naming
           the limit and the worker, within the limit plus the 5 s grace
  server   a worker stopped (SIGSTOP) while it runs a job, so that it cannot stop the run: runoutd tells it
           to stop and FAILS the job 3 + 5 s after it started, the error naming the limit; once the worker
           runs again the job stays FAILED in attempt 1 (nothing requeued, nothing run twice)
Usage: limits_test.py ENDPOINT WORKER_ENDPOINT DIR NS RUNOUT_WORKER KEY DATA_DIR
"""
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


def wait_for(pred, timeout_s, step_s=0.1):
    return backend_checks.wait_for(pred, timeout_s, step_s)


endpoint, worker_ep, tmp, ns, worker_exe, key, data_dir = sys.argv[1:8]
LIMIT_S, GRACE_S = 3.0, 5.0


def long_job(seed):
    # Runs to t_max (the rest criterion can hardly hold): far longer than the 3 s limit.
    return {"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2, "alpha": 1, "t_max_s": 200.0,
            "stop_ke_fraction": 1e-12, "seed": seed}


log_path = os.path.join(tmp, "runoutd-limits.log")
out = open(os.path.join(tmp, "wl.log"), "a")
w = subprocess.Popen(["ip", "netns", "exec", ns, worker_exe, "--connect", worker_ep, "--key", key,
                      "--server-key", os.path.join(data_dir, "server.pub"), "--cores", "1", "--name", "wl",
                      "--work-dir", os.path.join(tmp, "work-wl")], stdout=out, stderr=subprocess.STDOUT)
c = runout.Client(endpoint=endpoint, user="tester", server_key=False, timeout_s=30)
try:
    start = [line for line in open(log_path).read().splitlines() if "runoutd: serving on" in line]
    check("the start-up line says where jobs run, not '0 concurrent jobs'",
          len(start) == 1 and "backend remote: jobs run on connected remote workers; 0 connected (0 cores)" in start[0]
          and "concurrent" not in start[0], str(start))
    joined = wait_for(lambda: "remote worker wl joined" in open(log_path).read(), 30)
    check("the worker joined the limited runoutd", bool(joined))

    # -- worker: the worker stops the run at its limit ---------------------------------------------------
    j = c.submit(long_job(1))["job_id"]
    wait_for(lambda: c.status(j)["state"] == "RUNNING", 60)
    t_run = time.time()
    st = wait_for(lambda: c.status(j)["state"] in runout.TERMINAL_STATES and c.status(j), 60)
    took = time.time() - t_run
    err = (st or {}).get("error") or ""
    check("worker: the job is FAILED by its worker at the limit",
          bool(st) and st["state"] == "FAILED" and st["attempts"] == 1
          and "wall-time limit of 3 s (--max-job-wall-s)" in err and "stopped by its remote worker wl" in err
          and took < LIMIT_S + GRACE_S,
          "%.1f s after RUNNING: %s" % (took, st))

    # -- server: a worker that does not stop it ----------------------------------------------------------
    j = c.submit(long_job(2))["job_id"]
    wait_for(lambda: c.status(j)["state"] == "RUNNING", 60, 0.05)
    t_run = time.time()
    w.send_signal(signal.SIGSTOP)  # well before its own 3 s: it cannot stop the run now
    st = wait_for(lambda: c.status(j)["state"] in runout.TERMINAL_STATES and c.status(j), 60)
    took = time.time() - t_run
    err = (st or {}).get("error") or ""
    check("server: runoutd FAILS the job of a worker that keeps it past the limit + grace",
          bool(st) and st["state"] == "FAILED" and st["attempts"] == 1
          and "wall-time limit of 3 s (--max-job-wall-s)" in err and "stopped by runoutd" in err
          and took >= LIMIT_S + GRACE_S - 0.5,
          "%.1f s after RUNNING: %s" % (took, st))
    w.send_signal(signal.SIGCONT)
    time.sleep(3.0)  # the worker hears the cancel, stops the run, its late messages are dropped
    s = c.status(j)
    wlog = open(os.path.join(tmp, "wl.log")).read()
    check("server: after the worker runs again the job stays FAILED in attempt 1, the worker dropped it",
          s["state"] == "FAILED" and s["attempts"] == 1 and not os.path.isdir(os.path.join(tmp, "work-wl", j + "-1"))
          and ("%s/1: the job ran longer than the wall-time limit" % j) in wlog,
          "%s, work folder %s" % (s, os.listdir(os.path.join(tmp, "work-wl"))))
finally:
    w.send_signal(signal.SIGCONT)
    w.send_signal(signal.SIGTERM)
    try:
        w.wait(timeout=20)
    except subprocess.TimeoutExpired:
        w.kill()

print("limits_test: %d check(s) failed" % len(failures), flush=True)
sys.exit(1 if failures else 0)
