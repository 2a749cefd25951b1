#!/usr/bin/python3
"""Remote workers across a runoutd restart (docs/server.md "Remote workers"): a runoutd killed with -9
while its remote worker runs a job and another waits, then started again on the same data directory and
worker endpoint (tests/remote/remote_test.sh, its third phase).

Checks:
  rejoin   the worker, whose session the new runoutd does not know, drops the attempt it ran and joins
           again as a new worker (nothing of the old attempt is taken: its token died with the server)
  requeue  the interrupted job is rerun as attempt 2 (the store's recovery, within --max-attempts) and
           COMPLETES; its manifest is attempt 2's; the waiting job completes in attempt 1
  once     each job COMPLETED once, none lost, none added; the old attempt's messages were dropped or
           never sent, and the worker held one attempt of the job at a time
Usage: restart_test.py RUNOUTD CONFIG DATA_DIR DIR NS RUNOUT_WORKER KEY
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


def wait_for(pred, timeout_s, step_s=0.1):
    return backend_checks.wait_for(pred, timeout_s, step_s)


runoutd, config, data_dir, tmp, ns, worker_exe, key = sys.argv[1:8]


def start_server(n):
    ep = os.path.join(tmp, "endpoint-restart-%d" % n)
    log = open(os.path.join(tmp, "runoutd-restart-%d.log" % n), "w")
    p = subprocess.Popen([runoutd, "--bind", "tcp://127.0.0.1:0", "--endpoint-file", ep, "--data-dir", data_dir,
                          "--config", config, "--progress-interval-s", "0.2", "--cancel-grace-s", "2"],
                         stdout=subprocess.DEVNULL, stderr=log)
    if not wait_for(lambda: os.path.exists(ep) and open(ep).read().strip(), 10):
        raise SystemExit("restart_test: runoutd %d did not start" % n)
    return p, open(ep).read().strip(), os.path.join(tmp, "runoutd-restart-%d.log" % n)


def long_job(seed):
    return {"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2, "alpha": 1, "t_max_s": 1.5,
            "stop_ke_fraction": 1e-12, "seed": seed}


def read(path):
    with open(path) as f:
        return f.read()


cfg = json.load(open(config))
server1, ep1, log1 = start_server(1)
worker_ep = cfg["remote"]["listen"]
wlog_path = os.path.join(tmp, "wr.log")
w = subprocess.Popen(["ip", "netns", "exec", ns, worker_exe, "--connect", worker_ep, "--key", key,
                      "--server-key", os.path.join(data_dir, "server.pub"), "--cores", "1", "--name", "wr",
                      "--work-dir", os.path.join(tmp, "work-wr")], stdout=open(wlog_path, "a"),
                     stderr=subprocess.STDOUT)
server2 = None
try:
    check("the worker joined the first runoutd", bool(wait_for(lambda: "remote worker wr joined" in read(log1), 30)))
    c = runout.Client(endpoint=ep1, user="tester", server_key=False, timeout_s=30)
    a = c.submit(long_job(1))["job_id"]
    b = c.submit(long_job(2))["job_id"]  # waits: the worker has one core
    running = wait_for(lambda: c.status(a)["progress"].get("phase") == "collapsing", 120)
    check("job A runs on the worker, B waits", bool(running) and c.status(b)["state"] == "PENDING",
          "%s / %s" % (c.status(a)["state"], c.status(b)["state"]))
    server1.send_signal(signal.SIGKILL)
    server1.wait()
    time.sleep(0.5)
    server2, ep2, log2 = start_server(2)
    c = runout.Client(endpoint=ep2, user="tester", server_key=False, timeout_s=30)
    rejoined = wait_for(lambda: "remote worker wr joined" in read(log2), 30)
    check("rejoin: the worker joins the restarted runoutd as a new worker, dropping its old attempt",
          bool(rejoined) and ("dropping 1 attempt" in read(wlog_path)), read(wlog_path)[-400:])
    done = wait_for(lambda: all(c.status(j)["state"] in runout.TERMINAL_STATES for j in (a, b)), 180, 0.3)
    sa, sb = c.status(a), c.status(b)
    ma = json.load(open(os.path.join(data_dir, "runs", a, "manifest.json"))) if sa["state"] == "COMPLETED" else {}
    check("requeue: the interrupted job completes as attempt 2, its manifest attempt 2's",
          bool(done) and sa["state"] == "COMPLETED" and sa["attempts"] == 2 and ma.get("attempt") == 2
          and ma.get("host") == "wr", "%s attempts %s manifest %s" % (sa["state"], sa["attempts"], ma.get("attempt")))
    check("requeue: the waiting job completes in attempt 1", sb["state"] == "COMPLETED" and sb["attempts"] == 1,
          "%s attempts %s" % (sb["state"], sb["attempts"]))
    ids = sorted(j["job_id"] for j in c.list())
    check("once: the store holds exactly the two jobs", ids == sorted([a, b]), str(ids))
    folders = sorted(os.listdir(os.path.join(tmp, "work-wr")))
    check("once: the worker holds no attempt afterwards (attempt 1 was dropped, not uploaded)", folders == [],
          str(folders))
finally:
    for p in (server2, server1):
        if p is not None and p.poll() is None:
            p.send_signal(signal.SIGTERM)
            p.wait()
    w.send_signal(signal.SIGTERM)
    try:
        w.wait(timeout=20)
    except subprocess.TimeoutExpired:
        w.kill()

print("restart_test: %d check(s) failed" % len(failures), flush=True)
sys.exit(1 if failures else 0)
