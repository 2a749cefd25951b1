#!/usr/bin/python3
"""runoutd's remote backend with real remote workers in network namespaces (tests/remote/remote_test.sh
makes the namespaces and starts runoutd; this starts the workers and checks).

Checks, each against the real runoutd and runout-worker --connect processes over CURVE on 10.77.0.0/24:
  join       three workers with listed keys join; one with an unlisted key never does
  sweep      a sweep of 6 small jobs completes on the workers (manifest backend "remote", their names)
  bitwise    the files of a remote run equal those of `runout run` of the same config here (bitwise;
             summary.json and the HDF5 attributes without their timing fields)
  cli        `runout result` and `runout watch` of a remote job answer as for a local one
  kill9      kill -9 of the worker running a job: requeued (attempt 2) after the heartbeat timeout and
             completed on another worker, with the same files
  late       a worker stopped (SIGSTOP) past the timeout has its job requeued; when it runs again its
             messages for the old attempt are dropped and logged, and it drops the attempt
  churn      a sweep of 8 while a worker joins and another leaves (SIGTERM: bye): all 8 complete once
  reconnect  the TCP connection of a worker is destroyed mid-upload (ss -K): the upload goes on over
             the new connection, the job completes in its first attempt with the right files
Usage: remote_test.py ENDPOINT WORKER_ENDPOINT DIR NS_PREFIX RUNOUT_WORKER RUNOUT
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


def wait_for(pred, timeout_s, step_s=0.2):
    return backend_checks.wait_for(pred, timeout_s, step_s)


endpoint, worker_ep, tmp, ns_prefix, worker_exe, cli = sys.argv[1:7]
data_dir = os.path.join(tmp, "data")
log_path = os.path.join(tmp, "runoutd.log")
workers = {}  # name -> Popen


def log():
    with open(log_path) as f:
        return f.read()


def small(seed, t_max=0.02):
    c = {"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2, "alpha": 1, "t_max_s": t_max, "seed": seed}
    if t_max > 0.02:
        c["stop_ke_fraction"] = 1e-12  # runs to t_max: long enough to be interrupted mid-run
    return c


def start_worker(name, ns, key, extra=()):
    work = os.path.join(tmp, "work-" + name)
    out = open(os.path.join(tmp, name + ".log"), "a")
    p = subprocess.Popen(["ip", "netns", "exec", ns, worker_exe, "--connect", worker_ep, "--key",
                          os.path.join(tmp, key + ".key"), "--server-key", os.path.join(data_dir, "server.pub"),
                          "--cores", "1", "--name", name, "--work-dir", work] + list(extra),
                         stdout=out, stderr=subprocess.STDOUT)
    workers[name] = p
    return p


def terminal(c, ids, timeout_s):
    states = {}

    def done():
        for i in ids:
            if states.get(i) not in runout.TERMINAL_STATES:
                states[i] = c.status(i)["state"]
        return all(s in runout.TERMINAL_STATES for s in states.values()) and len(states) == len(ids)

    wait_for(done, timeout_s, 0.3)
    return states


def manifest(job_id):
    with open(os.path.join(data_dir, "runs", job_id, "manifest.json")) as f:
        return json.load(f)


def holder(job_id, attempt):
    """The worker whose work folder holds the attempt (it is running it there)."""
    for name in workers:
        if os.path.isdir(os.path.join(tmp, "work-" + name, "%s-%d" % (job_id, attempt))):
            return name
    return None


def same_files(job_id, config, label):
    """Compares the job folder with `runout run` of the same config here."""
    local = os.path.join(tmp, "local-" + label)
    cfg = os.path.join(tmp, "config-" + label + ".json")
    with open(cfg, "w") as f:
        json.dump(config, f)
    subprocess.run([cli, "run", "-q", cfg, "-o", local], check=True, stdout=subprocess.DEVNULL)
    remote = os.path.join(data_dir, "runs", job_id)
    diffs = []
    names = sorted(n for n in os.listdir(local) if not n.startswith("."))
    got = sorted(n for n in os.listdir(remote) if n != "manifest.json" and not n.startswith("."))
    if names != got:
        diffs.append("files %s vs %s" % (got, names))
    for n in names:
        a = open(os.path.join(local, n), "rb").read()
        b = open(os.path.join(remote, n), "rb").read() if os.path.exists(os.path.join(remote, n)) else b""
        if n == "summary.json":
            ja, jb = json.loads(a), json.loads(b)
            for j in (ja, jb):
                for k in ("timing", "wall_s", "particle_steps_per_s"):
                    j.pop(k, None)
            if ja != jb:
                diffs.append(n)
        elif n == "results.h5":
            import h5py
            import numpy as np
            with h5py.File(os.path.join(local, n)) as fa, h5py.File(os.path.join(remote, n)) as fb:
                def walk(ga, gb, path):
                    if set(ga.keys()) != set(gb.keys()):
                        diffs.append(n + path + " members")
                        return
                    for k in set(ga.attrs.keys()) - {"created_at", "wall_s", "summary_json"}:
                        if not np.array_equal(np.asarray(ga.attrs[k]), np.asarray(gb.attrs.get(k))):
                            diffs.append("%s%s@%s" % (n, path, k))
                    for k in ga:
                        if isinstance(ga[k], h5py.Group):
                            walk(ga[k], gb[k], path + "/" + k)
                        elif ga[k].dtype != gb[k].dtype or ga[k][()].tobytes() != gb[k][()].tobytes():
                            diffs.append(n + path + "/" + k)
                walk(fa, fb, "")
        elif a != b:
            diffs.append(n)
    return diffs


c = runout.Client(endpoint=endpoint, user="tester", server_key=False, timeout_s=30)
t_start = time.time()

# -- join ---------------------------------------------------------------------------------------------
for i in (1, 2, 3):
    start_worker("w%d" % i, ns_prefix + str(i), "w%d" % i)
stranger = start_worker("stranger", ns_prefix + "1", "stranger")
joined = wait_for(lambda: all(("remote worker w%d joined" % i) in log() for i in (1, 2, 3)), 30)
time.sleep(1.0)
check("join: three workers with listed keys joined over 10.77.0.0/24", bool(joined))
check("join: a worker with an unlisted key is refused", "unknown worker key" in log()
      and "remote worker stranger joined" not in log())
stranger.kill()
stranger.wait()
del workers["stranger"]

# -- sweep ----------------------------------------------------------------------------------------------
t0 = time.time()
sw = c.sweep(small(1), {"seed": list(range(1, 7))})
ids = [j["job_id"] for j in sw["jobs"]]
states = terminal(c, ids, 90)
done = [i for i in ids if states.get(i) == "COMPLETED"]
check("sweep: 6 jobs COMPLETED on remote workers", len(done) == 6,
      "%d in %.1f s, states %s" % (len(done), time.time() - t0, sorted(set(states.values()))))
hosts = set()
backends = set()
for i in done:
    m = manifest(i)
    hosts.add(m["host"])
    backends.add(m["backend"])
check("sweep: every manifest says backend remote and names a worker, more than one used",
      backends == {"remote"} and hosts <= {"w1", "w2", "w3"} and len(hosts) >= 2, "hosts %s" % sorted(hosts))
leftover = [d for i in ids for d in os.listdir(os.path.join(data_dir, "runs", i)) if d.startswith(".upload")]
check("sweep: no upload folder left in the job folders", not leftover, str(leftover))

# -- bitwise ------------------------------------------------------------------------------------------
if done:
    diffs = same_files(ids[0], small(1), "sweep")
    check("bitwise: the remote run's files equal runout run's of the same config", not diffs, str(diffs))

# -- cli ------------------------------------------------------------------------------------------------
if done:
    base = [cli, "--server", endpoint, "--user", "tester", "--server-key", "none"]
    r = subprocess.run(base + ["result", "--json", ids[0]], capture_output=True, text=True)
    w = subprocess.run(base + ["watch", "-q", "--exit-status", ids[0]], capture_output=True, text=True)
    res = c.result(ids[0])
    names = sorted(f["name"] for f in res["files"])
    check("cli: runout result and runout watch of a remote job", r.returncode == 0 and w.returncode == 0
          and "COMPLETED" in w.stdout and names == ["config.json", "grains.csv", "manifest.json", "results.h5",
                                                   "results.xdmf", "summary.json"],
          "result rc %d, watch rc %d %r, files %s" % (r.returncode, w.returncode, w.stdout.strip(), names))

# -- kill9 ----------------------------------------------------------------------------------------------
long_cfg = small(7, t_max=1.5)
job = c.submit(long_cfg)["job_id"]
running = wait_for(lambda: holder(job, 1) if c.status(job)["progress"].get("phase") else None, 60)
victim = running
if victim:
    time.sleep(0.5)
    workers[victim].send_signal(signal.SIGKILL)
    workers[victim].wait()
    t_kill = time.time()
    st = terminal(c, [job], 120)
    s = c.status(job)
    m = manifest(job) if st.get(job) == "COMPLETED" else {}
    check("kill9: the job of a worker killed with -9 is requeued and completed on another worker",
          st.get(job) == "COMPLETED" and s["attempts"] == 2 and m.get("host") not in (None, victim)
          and m.get("attempt") == 2 and ("remote worker %s" % victim) in log() and "was silent" in log(),
          "state %s attempts %s host %s, %.1f s after the kill" % (st.get(job), s["attempts"], m.get("host"),
                                                                 time.time() - t_kill))
    if st.get(job) == "COMPLETED":
        diffs = same_files(job, long_cfg, "kill9")
        check("kill9: the requeued run's files equal runout run's", not diffs, str(diffs))
    del workers[victim]
    # The worker comes back (a restarted host): it joins as a new worker.
    start_worker(victim + "b", ns_prefix + victim[-1], victim)
    wait_for(lambda: ("remote worker %sb joined" % victim) in log(), 30)
else:
    check("kill9: the long job started on a worker", False, "no worker held it within 60 s")

def late_dropped(job_id):
    """A message of the stopped worker about attempt 1 reached the server and was dropped: its progress
    (no such running attempt) or its heartbeat (a session the server gave up, naming the attempt)."""
    return any("dropped" in line and ("%s/1" % job_id) in line for line in log().splitlines())


# -- late -----------------------------------------------------------------------------------------------
job2 = c.submit(small(8, t_max=1.5))["job_id"]
stopped = wait_for(lambda: holder(job2, 1) if c.status(job2)["progress"].get("phase") else None, 60)
if stopped:
    workers[stopped].send_signal(signal.SIGSTOP)
    requeued = wait_for(lambda: c.status(job2)["attempts"] >= 2, 30)
    workers[stopped].send_signal(signal.SIGCONT)
    st = terminal(c, [job2], 120)
    time.sleep(2.0)
    m = manifest(job2) if st.get(job2) == "COMPLETED" else {}
    wlog = open(os.path.join(tmp, stopped + ".log")).read()
    check("late: a stopped worker's job is requeued; its late messages for attempt 1 are dropped",
          bool(requeued) and st.get(job2) == "COMPLETED" and m.get("attempt") == 2
          and late_dropped(job2) and "dropping 1 attempt" in wlog,
          "requeued %s, state %s, manifest attempt %s, host %s" % (bool(requeued), st.get(job2), m.get("attempt"),
                                                                   m.get("host")))
else:
    check("late: the job started on a worker", False)

# -- churn ----------------------------------------------------------------------------------------------
sw = c.sweep(small(100), {"seed": list(range(100, 108))})
ids3 = [j["job_id"] for j in sw["jobs"]]
wait_for(lambda: sum(1 for i in ids3 if c.status(i)["state"] == "COMPLETED") >= 2, 60)
leaver = sorted(workers)[0]
workers[leaver].send_signal(signal.SIGTERM)
workers[leaver].wait()
del workers[leaver]
start_worker("w4", ns_prefix + "3", "w4")
st = terminal(c, ids3, 120)
attempts = {i: c.status(i)["attempts"] for i in ids3}
manifests_ok = all(st.get(i) == "COMPLETED" and manifest(i)["attempt"] == attempts[i] for i in ids3)
completed_lines = sum(1 for line in log().splitlines()
                      if ("remote worker %s (" % leaver) in line and "left (bye)" in line)
check("churn: a sweep of 8 completes while w4 joins and %s leaves; each job once" % leaver,
      manifests_ok and len(set(ids3)) == 8 and max(attempts.values()) <= 2 and completed_lines == 1,
      "states %s, attempts %s" % (sorted(set(st.values())), sorted(attempts.values())))

# -- reconnect ------------------------------------------------------------------------------------------
# A slow uploader (8 KiB chunks at 16 kB/s: the 58 kB HDF5 file takes about 4 s) whose TCP connection is
# destroyed mid-upload.
for name in list(workers):
    workers[name].send_signal(signal.SIGTERM)
    workers[name].wait()
    del workers[name]
slow = start_worker("slow", ns_prefix + "2", "w2", ["--upload-rate-bytes-s", "16000"])
wait_for(lambda: "remote worker slow joined" in log(), 30)
job3 = c.submit(small(9))["job_id"]
uploading = wait_for(lambda: os.path.isdir(os.path.join(data_dir, "runs", job3, ".upload-1")), 90, 0.1)
time.sleep(1.0)
kill = subprocess.run(["ip", "netns", "exec", ns_prefix + "2", "ss", "-K", "dst", "10.77.0.1"],
                      capture_output=True, text=True)
killed = kill.returncode == 0 and "ESTAB" in kill.stdout
if not uploading or not killed:
    print("skip   reconnect: %s" % ("ss -K cannot destroy sockets here (%s)" % (kill.stderr.strip() or kill.stdout.strip())
                                     if uploading else "the upload was not seen"), flush=True)
    if not uploading:
        failures.append("reconnect")
else:
    st = terminal(c, [job3], 90)
    s = c.status(job3)
    diffs = same_files(job3, small(9), "reconnect") if st.get(job3) == "COMPLETED" else ["not completed"]
    check("reconnect: an upload goes on over the worker's new connection (attempt 1, same files)",
          st.get(job3) == "COMPLETED" and s["attempts"] == 1 and not diffs and "on a new connection" in log(),
          "state %s attempts %s diffs %s" % (st.get(job3), s["attempts"], diffs))

for p in workers.values():
    p.send_signal(signal.SIGTERM)
    p.wait()
print("remote_test: %d check(s) failed, %.0f s" % (len(failures), time.time() - t_start), flush=True)
sys.exit(1 if failures else 0)
