#!/usr/bin/python3
"""Soak benchmark of runoutd: a real server on loopback, many small jobs, pollers and watchers for a long
time, and the server's resident memory (RSS, /proc/PID/status VmRSS) sampled every few seconds. Passes when
the RSS after warm-up (half the run, at most 5 minutes) stays within a tolerance of its smallest value
(default 10 %: a leak per request or per job would grow it without bound), every request got an answer, no
reply was an error and every job COMPLETED (the load phase is followed by a drain of up to --drain-s).

    bench/soak.py [--minutes 30] [--jobs 1000] [--pollers 50] [--watchers 20] [--sample-s 10]
                  [--warmup-s S] [--tolerance 0.10] [--runoutd build/ci/server/runoutd] [--workers 2]
                  [--prefill-jobs 3000]

The full soak of issue 13 is `--minutes 30` (1,000 jobs); CTest runs a 2-minute one (soak_short, 20 jobs).
The jobs are submitted at an even pace over the first 90 % of the run, so the server holds queued, running
and finished jobs throughout; unique seeds, so no job is a cache hit. The server gets a temporary data dir
(removed afterwards unless --keep). Prints a table of the samples and a PASS or FAIL line; exit 0 on pass,
1 on fail, 2 on a usage or start-up error. Needs Debian's python3-zmq (/usr/bin/python3).

Only runoutd's own RSS is sampled: its workers are separate processes that exit with their job. Numbers
depend on the machine and its load (the job throughput much more than the RSS); report them with the
machine's state.
"""
import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

import zmq

SIGNATURE = b"RUNOUT01"
TERMINAL = ("COMPLETED", "FAILED", "CANCELLED")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def tiny_sphere(seed):
    """About a hundred grains for 0.02 s of simulated time: well under a second of CPU per job."""
    return {"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2, "alpha": 1, "t_max_s": 0.02, "seed": seed}


class Stats:
    """Counters shared by all client threads (one lock: the threads spend their time waiting on sockets)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.requests = 0
        self.errors = []  # (request type, error code, message), the first few kept
        self.error_count = 0
        self.timeouts = 0
        self.events = 0
        self.max_latency_s = 0.0

    def add(self, field, n=1):
        with self.lock:
            setattr(self, field, getattr(self, field) + n)

    def request_done(self, latency_s):
        with self.lock:
            self.requests += 1
            self.max_latency_s = max(self.max_latency_s, latency_s)

    def error(self, kind, code, message):
        with self.lock:
            self.error_count += 1
            if len(self.errors) < 10:
                self.errors.append((kind, code, message))


class Client:
    """One DEALER socket (ZeroMQ sockets belong to one thread each)."""

    def __init__(self, ctx, endpoint, user, name, stats, timeout_s):
        self.sock = ctx.socket(zmq.DEALER)
        self.sock.setsockopt(zmq.LINGER, 0)
        self.sock.connect(endpoint)
        self.user = user
        self.name = name
        self.n = 0
        self.stats = stats
        self.timeout_s = timeout_s

    def send(self, body):
        self.n += 1
        body = dict(body, request_id="%s-%d" % (self.name, self.n), user=self.user)
        self.sock.send_multipart([SIGNATURE, json.dumps(body).encode()])
        return body["request_id"]

    def recv(self, timeout_s):
        """One message (the JSON body) or None after timeout_s."""
        if not self.sock.poll(int(timeout_s * 1000)):
            return None
        frames = self.sock.recv_multipart()
        if len(frames) < 2 or frames[0] != SIGNATURE:
            raise RuntimeError("%s: a message without the signature" % self.name)
        return json.loads(frames[1])

    def request(self, body):
        """The reply to body (events of earlier watches are counted and skipped), or None on an error."""
        start = time.monotonic()
        rid = self.send(body)
        deadline = start + self.timeout_s
        while True:
            reply = self.recv(max(0.0, deadline - time.monotonic()))
            if reply is None:
                self.stats.add("timeouts")
                self.stats.error(body["type"], "timeout", "no reply in %.0f s" % self.timeout_s)
                return None
            if reply.get("type") == "event":
                self.stats.add("events")
                continue
            if reply.get("request_id") != rid:
                continue
            self.stats.request_done(time.monotonic() - start)
            if not reply.get("ok"):
                err = reply.get("error", {})
                self.stats.error(body["type"], err.get("code"), err.get("message"))
                return None
            return reply

    def close(self):
        self.sock.close()


class Soak:
    def __init__(self, args, endpoint):
        self.args = args
        self.endpoint = endpoint
        self.ctx = zmq.Context()
        self.stats = Stats()
        self.stop = threading.Event()
        self.jobs_lock = threading.Lock()
        self.job_ids = []  # submitted, in order
        self.submitted_done = threading.Event()

    def known_jobs(self):
        with self.jobs_lock:
            return list(self.job_ids)

    def submitter(self):
        c = Client(self.ctx, self.endpoint, "soak", "sub", self.stats, self.args.timeout_s)
        span = 0.9 * self.args.minutes * 60.0
        start = time.monotonic()
        for i in range(self.args.jobs):
            # Even pace: job i goes at i/N of the first 90 % of the run.
            wait = start + span * i / self.args.jobs - time.monotonic()
            if wait > 0 and self.stop.wait(wait):
                break
            reply = c.request({"type": "submit", "config": tiny_sphere(i + 1), "idempotency_key": "soak-%d" % i})
            if reply is not None:
                with self.jobs_lock:
                    self.job_ids.append(reply["job"]["job_id"])
        self.submitted_done.set()
        c.close()

    def poller(self, k):
        c = Client(self.ctx, self.endpoint, "soak", "poll%d" % k, self.stats, self.args.timeout_s)
        rng = random.Random(k)
        i = 0
        while not self.stop.is_set():
            jobs = self.known_jobs()
            i += 1
            if i % 5 == 0 or not jobs:
                c.request({"type": "list", "limit": 20})
            else:
                c.request({"type": "status", "job_id": rng.choice(jobs)})
            self.stop.wait(self.args.poll_interval_s)
        c.close()

    def watcher(self, k):
        """Watches a RUNNING job (one of the newest jobs when none runs) until its terminal event, then the
        next. A running job sends progress events; a queued one would keep a watcher silent for as long as
        the queue is, which tests nothing."""
        c = Client(self.ctx, self.endpoint, "soak", "watch%d" % k, self.stats, self.args.timeout_s)
        rng = random.Random(1000 + k)
        while not self.stop.is_set():
            jobs = self.known_jobs()
            if not jobs:
                self.stop.wait(0.5)
                continue
            running = c.request({"type": "list", "states": ["RUNNING"], "limit": 10})
            if running and running["jobs"]:
                job_id = rng.choice(running["jobs"])["job_id"]
            else:
                job_id = rng.choice(jobs[-10:])
            reply = c.request({"type": "watch", "job_id": job_id})
            if reply is None or reply["job"]["state"] in TERMINAL:
                self.stop.wait(0.2)
                continue
            rid = "%s-%d" % (c.name, c.n)
            deadline = time.monotonic() + 30.0
            while not self.stop.is_set() and time.monotonic() < deadline:
                msg = c.recv(1.0)
                if msg is None or msg.get("type") != "event" or msg.get("request_id") != rid:
                    continue
                self.stats.add("events")
                if msg.get("state") in TERMINAL:
                    break
        c.close()

    def counts(self, client):
        """Jobs per state of the soak user (pages of list)."""
        counts = {}
        cursor = None
        while True:
            body = {"type": "list", "limit": 1000}
            if cursor:
                body["cursor"] = cursor
            reply = client.request(body)
            if reply is None:
                return None
            for job in reply["jobs"]:
                counts[job["state"]] = counts.get(job["state"], 0) + 1
            cursor = reply.get("next_cursor")
            if not cursor:
                return counts


# The store's SQLite page cache cap (server/store job_store.cpp, kPageCacheKiB): the prefill must make the
# database larger than this, or the cache still grows during the soak.
PAGE_CACHE_BYTES = 2048 * 1024


def prefill(endpoint, n, timeout_s):
    """n finished jobs of user "history" (see the module doc): one real run, then n - 1 cache hits of it.
    Returns the seconds it took."""
    stats = Stats()
    c = Client(zmq.Context.instance(), endpoint, "history", "prefill", stats, timeout_s)
    start = time.monotonic()
    config = tiny_sphere(10 ** 9)
    first = c.request({"type": "submit", "config": config, "idempotency_key": "history-0"})
    if first is None:
        raise RuntimeError("prefill: submit failed: %s" % stats.errors[:1])
    job_id = first["job"]["job_id"]
    deadline = time.monotonic() + 600.0
    while True:
        st = c.request({"type": "status", "job_id": job_id})
        if st is None or st["job"]["state"] in TERMINAL:
            break
        if time.monotonic() > deadline:
            raise RuntimeError("prefill: the first job did not finish in 600 s")
        time.sleep(0.5)
    if st is None or st["job"]["state"] != "COMPLETED":
        raise RuntimeError("prefill: the first job ended %s" % (st and st["job"]["state"]))
    for i in range(1, n):
        r = c.request({"type": "submit", "config": config, "idempotency_key": "history-%d" % i})
        if r is None or r["job"]["state"] != "COMPLETED":
            raise RuntimeError("prefill: resubmit %d was not a cache hit: %s" % (i, r or stats.errors[:1]))
    c.close()
    return time.monotonic() - start


def store_bytes(data_dir):
    """Size of the store's database and its WAL [bytes]."""
    total = 0
    for name in ("runout.sqlite", "runout.sqlite-wal"):
        try:
            total += os.path.getsize(os.path.join(data_dir, name))
        except OSError:
            pass
    return total


def rss_kb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS for pid %d" % pid)


def start_server(args, data_dir):
    cmd = [args.runoutd, "--bind", "tcp://127.0.0.1:0", "--data-dir", data_dir, "--jobs", str(args.workers),
           "--progress-interval-s", str(args.progress_interval_s)]
    log = open(os.path.join(os.path.dirname(data_dir), "runoutd.log"), "w")
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=log, text=True)
    endpoint = proc.stdout.readline().strip()
    if not endpoint.startswith("tcp://"):
        proc.kill()
        raise RuntimeError("runoutd did not print its endpoint (got %r); see %s" % (endpoint, log.name))
    return proc, endpoint, log.name


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=30.0, help="length of the load phase (default 30)")
    ap.add_argument("--jobs", type=int, default=None, help="jobs to submit (default 1000 per 30 minutes)")
    ap.add_argument("--pollers", type=int, default=50)
    ap.add_argument("--watchers", type=int, default=20)
    ap.add_argument("--poll-interval-s", type=float, default=0.1, help="pause between a poller's requests")
    ap.add_argument("--sample-s", type=float, default=10.0, help="RSS sampling period")
    ap.add_argument("--warmup-s", type=float, default=None, help="samples before this are warm-up "
                    "(default: half the run, at most 5 minutes, at least 2 samples)")
    ap.add_argument("--tolerance", type=float, default=0.10, help="allowed max/min - 1 of RSS after warm-up")
    ap.add_argument("--drain-s", type=float, default=180.0, help="after the load phase, wait this long at "
                    "most for the queued jobs to finish")
    ap.add_argument("--timeout-s", type=float, default=30.0, help="a request without reply by then is an error")
    ap.add_argument("--runoutd", default=os.path.join(ROOT, "build", "ci", "server", "runoutd"))
    ap.add_argument("--workers", type=int, default=2, help="runoutd --jobs (concurrent worker processes)")
    ap.add_argument("--progress-interval-s", type=float, default=0.2, help="runoutd --progress-interval-s")
    ap.add_argument("--prefill-jobs", type=int, default=3000, help="finished jobs of another user stored "
                    "before the clock starts, so that the server's bounded caches are full (0: none; see above)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary data dir")
    args = ap.parse_args()
    if args.jobs is None:
        args.jobs = max(1, int(round(1000 * args.minutes / 30.0)))
    if args.minutes <= 0 or args.sample_s <= 0 or args.jobs < 1 or args.pollers < 0 or args.watchers < 0:
        ap.error("--minutes, --sample-s and --jobs must be positive, --pollers and --watchers not negative")
    if args.warmup_s is None:
        # The first minute is start-up (the clients' connections and their buffers, SQLite's page cache
        # filling): half the run, at most 5 minutes, leaves the growth that does not stop to judge.
        args.warmup_s = max(2 * args.sample_s, min(300.0, args.minutes * 60.0 / 2.0))
    if not os.access(args.runoutd, os.X_OK):
        print("soak: no runoutd at %s (build it: cmake --build --preset ci --target runoutd)" % args.runoutd,
              file=sys.stderr)
        return 2

    tmp = tempfile.mkdtemp(prefix="runout-soak-")
    data_dir = os.path.join(tmp, "data")
    proc = None
    try:
        proc, endpoint, log_path = start_server(args, data_dir)
        print("soak: runoutd pid %d at %s, %d workers; %d jobs over %.1f min, %d pollers, %d watchers, RSS every "
              "%.0f s, warm-up %.0f s" % (proc.pid, endpoint, args.workers, args.jobs, args.minutes, args.pollers,
                                          args.watchers, args.sample_s, args.warmup_s), flush=True)
        if args.prefill_jobs > 0:
            secs = prefill(endpoint, args.prefill_jobs, args.timeout_s)
            size = store_bytes(data_dir)
            print("soak: prefill: %d finished jobs of user history in %.0f s; store %.1f MB (page cache cap "
                  "%.1f MB); RSS %.1f MB" % (args.prefill_jobs, secs, size / 1e6, PAGE_CACHE_BYTES / 1e6,
                                             rss_kb(proc.pid) / 1024.0), flush=True)
            if size <= PAGE_CACHE_BYTES:
                raise RuntimeError("prefill left the store at %d bytes, not above the page cache cap %d: raise "
                                   "--prefill-jobs" % (size, PAGE_CACHE_BYTES))
        soak = Soak(args, endpoint)
        threads = [threading.Thread(target=soak.submitter, daemon=True)]
        threads += [threading.Thread(target=soak.poller, args=(k,), daemon=True) for k in range(args.pollers)]
        threads += [threading.Thread(target=soak.watcher, args=(k,), daemon=True) for k in range(args.watchers)]
        start = time.monotonic()
        for t in threads:
            t.start()

        samples = []  # (t_s, rss_kB, requests, events, jobs submitted)
        header = "%8s %10s %10s %9s %9s" % ("t [s]", "RSS [MB]", "requests", "events", "submitted")
        print(header, flush=True)
        end = start + args.minutes * 60.0
        next_sample = start
        while True:
            now = time.monotonic()
            if now >= next_sample:
                if proc.poll() is not None:
                    raise RuntimeError("runoutd exited with %s during the soak; see %s" % (proc.returncode, log_path))
                with soak.stats.lock:
                    row = (now - start, rss_kb(proc.pid), soak.stats.requests, soak.stats.events)
                row += (len(soak.known_jobs()),)
                samples.append(row)
                print("%8.0f %10.1f %10d %9d %9d" % (row[0], row[1] / 1024.0, row[2], row[3], row[4]), flush=True)
                next_sample += args.sample_s
            if now >= end:
                break
            time.sleep(min(next_sample, end) - now if min(next_sample, end) > now else 0)
        soak.stop.set()
        for t in threads:
            t.join(timeout=args.timeout_s + 5)

        # Drain: the queued jobs finish (no more load), then count the states.
        checker = Client(soak.ctx, endpoint, "soak", "check", soak.stats, args.timeout_s)
        drain_end = time.monotonic() + args.drain_s
        counts = None
        while True:
            counts = soak.counts(checker)
            if counts is None or sum(counts.get(s, 0) for s in TERMINAL) >= len(soak.known_jobs()):
                break
            if time.monotonic() >= drain_end:
                break
            time.sleep(2.0)
        ping_start = time.monotonic()
        checker.request({"type": "ping"})
        ping_ms = (time.monotonic() - ping_start) * 1000.0
        checker.close()
        final_rss = rss_kb(proc.pid)

        st = soak.stats
        post = [s for s in samples if s[0] >= args.warmup_s]
        ok = True
        reasons = []
        if len(post) < 2:
            ok = False
            reasons.append("fewer than 2 samples after warm-up (run longer or sample more often)")
            spread = float("nan")
            lo = hi = 0
        else:
            lo = min(s[1] for s in post)
            hi = max(s[1] for s in post)
            spread = hi / lo - 1.0
            if spread > args.tolerance:
                ok = False
                reasons.append("RSS grew %.1f %% after warm-up (allowed %.0f %%)" % (100 * spread, 100 * args.tolerance))
        # The trend, for the report: least-squares slope of the post-warm-up samples.
        slope = 0.0
        if len(post) >= 2:
            mt = sum(s[0] for s in post) / len(post)
            mr = sum(s[1] for s in post) / len(post)
            den = sum((s[0] - mt) ** 2 for s in post)
            slope = sum((s[0] - mt) * (s[1] - mr) for s in post) / den if den > 0 else 0.0
        submitted = len(soak.known_jobs())
        completed = (counts or {}).get("COMPLETED", 0)
        if st.error_count:
            ok = False
            reasons.append("%d error replies or timeouts, first: %s" % (st.error_count, st.errors[:3]))
        if counts is None:
            ok = False
            reasons.append("could not list the jobs at the end")
        elif completed != submitted or submitted != args.jobs:
            ok = False
            reasons.append("%d of %d jobs submitted, %d COMPLETED (states %s)" % (submitted, args.jobs, completed,
                                                                               json.dumps(counts, sort_keys=True)))
        print("soak: %d requests (max latency %.0f ms), %d events, %d of %d jobs COMPLETED, states %s; ping after "
              "the soak %.1f ms; RSS at the end %.1f MB" % (st.requests, 1000 * st.max_latency_s, st.events, completed,
                                                          args.jobs, json.dumps(counts, sort_keys=True), ping_ms,
                                                          final_rss / 1024.0))
        if post:
            print("soak: RSS after warm-up (%d samples from t = %.0f s): %.1f to %.1f MB, spread %.1f %%, trend "
                  "%+.2f MB/h" % (len(post), post[0][0], lo / 1024.0, hi / 1024.0, 100 * spread,
                                  slope * 3600.0 / 1024.0))
        if ok:
            print("soak: PASS: RSS flat within %.0f %% after warm-up (%.1f %%), all %d jobs COMPLETED, no errors"
                  % (100 * args.tolerance, 100 * spread, args.jobs))
            return 0
        print("soak: FAIL: " + "; ".join(reasons))
        return 1
    except (RuntimeError, OSError, zmq.ZMQError) as e:
        print("soak: FAIL: %s" % e)
        return 1
    finally:
        if proc is not None and proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if args.keep:
            print("soak: data dir kept at", data_dir)
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
