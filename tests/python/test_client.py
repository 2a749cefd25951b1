#!/usr/bin/python3
"""Tests of the runout Python package (python/runout) against a real runoutd (tests/python/harness.py).

    [RUNOUT_CLI=path/to/runout] test_client.py RUNOUTD [unittest args]

What can fail here: the client's framing and retries against the real server, the phase progress the
engine, worker and server send (at least two distinct settling fractions before the first collapsing
event), the sweep table, exactly one job after a retried submit whose reply was dropped, the mapping of
every error code of proto/PROTOCOL.md 6 to its class, and key loading. CURVE against a server: the class
Curve runs when the runoutd has ``--users`` (issue 13) and is skipped otherwise; without it, the key files
are tested, and that a CURVE client gets no answer from a plain server (the keys are put on the socket).
"""

import json
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import harness  # noqa: E402

if os.environ.get("RUNOUT_TEST_INSTALLED") != "1":
    sys.path.insert(0, os.path.join(harness.REPO, "python"))
import runout  # noqa: E402
import zmq  # noqa: E402

RUNOUTD = None
RUNOUT_CLI = os.environ.get("RUNOUT_CLI")  # the runout CLI, to check `runout watch` too (ctest sets it)
SERVER = None
# Small and quick: 3 d wide, 1.5 R_i high sphere column; t_max bounds a slow machine's run.
SMALL = dict(R_i_over_d=3, alpha=1.5, t_max_s=0.6)


def setUpModule():
    global SERVER
    # No key from the user's real config: plain mode unless a test asks for keys.
    os.environ["XDG_CONFIG_HOME"] = tempfile.mkdtemp(prefix="runout-pytest-xdg-")
    for k in ("RUNOUT_KEY", "RUNOUT_SERVER_KEY", "RUNOUT_SERVER"):
        os.environ.pop(k, None)
    SERVER = harness.Runoutd(RUNOUTD, jobs=2, progress_interval_s=0.2)


def tearDownModule():
    SERVER.stop()
    shutil.rmtree(os.environ["XDG_CONFIG_HOME"], ignore_errors=True)


def client(user, **kw):
    kw.setdefault("timeout_s", 10.0)
    return runout.Client(SERVER.endpoint, user=user, **kw)


class SubmitWatchResultFetch(unittest.TestCase):
    def test_sphere_job_end_to_end(self):
        with client("py-e2e") as c:
            self.assertEqual(c.hello()["user"], "py-e2e")
            self.assertFalse(c.curve)
            job = c.submit(harness.sphere_config(**SMALL))
            self.assertEqual(job["state"], "PENDING")
            self.assertIs(c.last_reply["duplicate"], False)
            events = list(c.watch(job["job_id"], timeout_s=300))
            self.assertEqual(events[0].kind, "snapshot")
            seqs = [e.seq for e in events]
            self.assertEqual(seqs, sorted(set(seqs)), "seq strictly increasing")
            self.assertEqual(events[-1].state, "COMPLETED")
            self.assertTrue(events[-1].terminal)
            phases = [e.phase for e in events if e.phase]
            self.assertIn("collapsing", phases)
            # phases only move forward
            order = [runout.PHASES.index(p) for p in phases]
            self.assertEqual(order, sorted(order), phases)
            self.assertEqual(c.status(job["job_id"])["state"], "COMPLETED")
            self.assertIn(job["job_id"], [j["job_id"] for j in c.list()])

            res = c.result(job["job_id"])
            summary = res["summary"]
            self.assertEqual(summary["grain_model"], "sphere")
            self.assertGreater(summary["runout"], 0.0)
            sizes = {f["name"]: f["size_bytes"] for f in res["files"]}
            with tempfile.TemporaryDirectory() as d:
                path = c.fetch(job["job_id"], "results.h5", dest=d, chunk_bytes=65536)
                self.assertEqual(os.path.getsize(path), sizes["results.h5"])
                self.assertEqual(os.listdir(d), ["results.h5"])  # no temporary left
                r = runout.load_results(path)
            n = summary["n_grains"]
            self.assertEqual(r.attrs["n_grains"], n)
            self.assertEqual(r.grains["mass"].shape, (n,))
            self.assertEqual(r.final["x"].shape, (n, 3))
            self.assertAlmostEqual(r.histogram["R_inf_m"], summary["R_inf_m"], places=12)
            self.assertEqual(int(r.histogram["count"].sum()), n)
            self.assertEqual(r.config["grain_model"], "sphere")
            self.assertEqual(r.units["snapshots/x"], "m")
            if r.series is not None:
                self.assertEqual(r.series["t"].ndim, 1)
            # grains.csv: the final positions, the same as the final snapshot
            with tempfile.TemporaryDirectory() as d:
                csv = c.fetch(job["job_id"], "grains.csv", dest=os.path.join(d, "g.csv"))
                with open(csv) as f:
                    rows = [line.split(",") for line in f if not line.startswith("#")]
            self.assertEqual(len(rows), n)
            self.assertAlmostEqual(float(rows[0][1]), r.final["x"][0, 0], places=12)


class Progress(unittest.TestCase):
    def test_settle_phase_advances_then_collapse(self):
        # settle_s 0.3 (the acceptance value): about 115,000 steps of settling, some seconds of wall time,
        # reported every 0.2 s by the worker and at most twice a second as events by the server.
        with client("py-progress") as c:
            job = c.submit(harness.sphere_config(settle_s=0.3, **SMALL))
            cli = None
            if RUNOUT_CLI:  # `runout watch` on the same job, plain lines (stdout is a pipe)
                cli = subprocess.Popen([RUNOUT_CLI, "--server", SERVER.endpoint, "--user", "py-progress", "watch",
                                        job["job_id"]], stdout=subprocess.PIPE, text=True)
            seen = []
            final = c.watch(job["job_id"], callback=seen.append, timeout_s=300)
        self.assertEqual(final["state"], "COMPLETED")
        if cli is not None:
            out, _ = cli.communicate(timeout=120)
            self.assertEqual(cli.returncode, 0, out)
            phases = re.findall(r" phase=(\w+)(?: phase_fraction=([0-9.]+))?", out)
            first = next(i for i, (p, _) in enumerate(phases) if p == "collapsing")
            cli_settling = [float(f) for p, f in phases[:first] if p == "settling"]
            self.assertGreaterEqual(len(set(cli_settling)), 2, out)
            self.assertIn("phase=analysing", out)
            self.assertTrue(out.rstrip().endswith("COMPLETED"), out)
        phased = [(e.phase, e.phase_fraction) for e in seen if e.phase]
        first_collapse = next(i for i, (p, _) in enumerate(phased) if p == "collapsing")
        settling = [f for p, f in phased[:first_collapse] if p == "settling"]
        self.assertGreaterEqual(len(set(settling)), 2, phased[:first_collapse + 1])
        self.assertEqual(settling, sorted(settling), "settle fraction never goes back")
        self.assertTrue(all(0.0 <= f <= 1.0 for f in settling))
        for e in seen:
            if e.phase == "settling":
                self.assertEqual(e.phase_estimate, "steps")
                self.assertEqual(e.time_s, 0.0)  # time_s counts from release
            if e.phase == "collapsing" and e.state == "RUNNING" and e.phase_fraction < 1.0:
                self.assertIn(e.phase_estimate, ("free_fall", "ke_decay", "stop_hold", "time_limit"))
        # the whole run's fraction never exceeds 1 and ends at 1
        self.assertEqual(seen[-1].fraction, 1.0)


class Sweep(unittest.TestCase):
    def test_sweep_and_table(self):
        with client("py-sweep") as c:
            sw = c.sweep(harness.sphere_config(**SMALL), {"mu_p": [0.3, 0.5]})
            self.assertEqual([j["point"] for j in sw["jobs"]], [{"mu_p": 0.3}, {"mu_p": 0.5}])
            table = c.sweep_table(sw, wait=True, timeout_s=300)
            rows = table.to_dict("records") if hasattr(table, "to_dict") else table
            by_id = c.sweep_table(sw["sweep_id"])
            by_id = by_id.to_dict("records") if hasattr(by_id, "to_dict") else by_id
            self.assertEqual([r["runout"] for r in by_id], [r["runout"] for r in rows])
            self.assertEqual([r["job_id"] for r in rows], [j["job_id"] for j in sw["jobs"]])
            self.assertEqual([r["point.mu_p"] for r in rows], [0.3, 0.5])
            for r in rows:
                self.assertEqual(r["state"], "COMPLETED")
                self.assertGreater(r["runout"], 0.0)
                self.assertIn("alpha_eff", r)
                self.assertIn("diagnostics.energy.released_J", r)
            self.assertEqual([r["mu_p"] for r in rows], [0.3, 0.5])
            # the same key again: the same sweep, nothing new
            again = c.sweep(harness.sphere_config(**SMALL), {"mu_p": [0.3, 0.5]}, idempotency_key="py-sw-1")
            same = c.sweep(harness.sphere_config(**SMALL), {"mu_p": [0.3, 0.5]}, idempotency_key="py-sw-1")
            self.assertEqual(same["sweep_id"], again["sweep_id"])
            self.assertTrue(same["duplicate"])
            c.cancel(sweep_id=again["sweep_id"])


class Retry(unittest.TestCase):
    def test_dropped_submit_reply_makes_one_job(self):
        proxy = harness.DroppingProxy(SERVER.endpoint, "submit")
        try:
            with runout.Client(proxy.endpoint, user="py-retry", timeout_s=2.0, retries=3) as c:
                job = c.submit(harness.sphere_config(**SMALL))
                self.assertTrue(c.last_reply["duplicate"])  # the retry found the first job
        finally:
            proxy.stop()
        self.assertEqual(proxy.dropped, 1)
        submits = [rid for t, rid in proxy.seen if t == "submit"]
        # 2 on an idle machine; a third only if the retry's reply too was slower than timeout_s
        self.assertGreaterEqual(len(submits), 2)
        self.assertEqual(set(submits), {submits[0]}, "a retry sends the same request_id")
        with client("py-retry") as c:
            jobs = c.list()
            self.assertEqual([j["job_id"] for j in jobs], [job["job_id"]])
            try:
                c.cancel(job_id=job["job_id"])
            except runout.ConflictError:
                pass  # it finished first (a small column on an idle machine)


def protocol_codes():
    """The error codes of proto/PROTOCOL.md section 6's table (so a code added there without a class here
    fails this test)."""
    with open(os.path.join(harness.REPO, "proto", "PROTOCOL.md")) as f:
        text = f.read()
    section = text[text.index("## 6. Errors"):text.index("## 7.")]
    return [m for m in re.findall(r"^\| `([a-z_]+)` \|", section, re.M) if m != "ok"]


class Errors(unittest.TestCase):
    def test_every_protocol_code_has_a_family(self):
        codes = protocol_codes()
        self.assertGreaterEqual(len(codes), 19)
        expected = {
            "parse_error": runout.InvalidRequestError, "wrong_type": runout.InvalidRequestError,
            "missing_field": runout.InvalidRequestError, "unknown_field": runout.InvalidRequestError,
            "out_of_range": runout.InvalidRequestError, "invalid_argument": runout.InvalidRequestError,
            "bad_envelope": runout.InvalidRequestError, "unknown_request": runout.InvalidRequestError,
            "limit_exceeded": runout.LimitExceededError, "quota_exceeded": runout.QuotaExceededError,
            "numerical": runout.JobError,
            "cancelled": runout.JobError, "io": runout.ServerError, "internal": runout.ServerError,
            "not_found": runout.NotFoundError, "forbidden": runout.ForbiddenError,
            "conflict": runout.ConflictError, "unavailable": runout.UnavailableError,
            "version_mismatch": runout.VersionMismatchError,
        }
        self.assertEqual(sorted(codes), sorted(expected))
        for code in codes:
            cls = runout.error_class(code)
            self.assertIs(cls, expected[code], code)
            self.assertTrue(issubclass(cls, runout.RunoutError))
        self.assertIs(runout.error_class("a_code_from_the_future"), runout.ServerError)

    def check(self, exc_class, code, path, fn, *args, **kw):
        with self.assertRaises(exc_class) as cm:
            fn(*args, **kw)
        e = cm.exception
        self.assertEqual((e.code, e.path), (code, path), str(e))
        self.assertIsInstance(e, runout.RunoutError)
        return e

    def test_server_errors_map_to_classes(self):
        with client("py-errors") as c:
            e = self.check(runout.InvalidRequestError, "out_of_range", "/config/mu_p",
                           c.submit, harness.sphere_config(mu_p=3.0))
            self.assertIn("allowed", e.message)
            self.check(runout.InvalidRequestError, "unknown_field", "/verbose",
                       c._call, {"type": "status", "job_id": "j-000001", "verbose": True})
            self.check(runout.InvalidRequestError, "unknown_request", "/type", c._call, {"type": "frobnicate"})
            self.check(runout.InvalidRequestError, "invalid_argument", "/job_id", c.status, "../etc")
            self.check(runout.LimitExceededError, "limit_exceeded", "/grid",
                       c.sweep, harness.sphere_config(), {"seed": list(range(1, 1002))})
            self.check(runout.NotFoundError, "not_found", "/job_id", c.status, "j-999999")
            self.check(runout.ForbiddenError, "forbidden", "/owner", c.list, owner="somebody-else")
            c.submit(harness.sphere_config(**SMALL), idempotency_key="py-err-key")
            self.check(runout.ConflictError, "conflict", "/idempotency_key",
                       c.submit, harness.sphere_config(mu_p=0.2, **SMALL), idempotency_key="py-err-key")
            self.check(runout.VersionMismatchError, "version_mismatch", "/protocol_version",
                       c._call, {"type": "hello", "protocol_version": 2})
            for j in c.list():
                c.cancel(job_id=j["job_id"])

    def test_cancelled_job_is_job_error_and_result_conflict(self):
        with client("py-cancel") as c:
            job = c.submit(harness.sphere_config(settle_s=2.0, **SMALL))
            for ev in c.watch(job["job_id"], timeout_s=120):
                if ev.state == "RUNNING":
                    break
            self.check(runout.ConflictError, "conflict", "/job_id", c.result, job["job_id"])
            c.cancel(job_id=job["job_id"])
            e = self.check(runout.JobError, "cancelled", "/job_id", c.wait, job["job_id"], 120, True)
            self.assertIn("CANCELLED", e.message)

    def test_no_server_is_unavailable(self):
        ctx = zmq.Context.instance()
        s = ctx.socket(zmq.ROUTER)
        port = s.bind_to_random_port("tcp://127.0.0.1")
        s.close(0)  # a port that was free a moment ago and has no listener now
        c = runout.Client("tcp://127.0.0.1:%d" % port, user="py-none", timeout_s=0.2, retries=2)
        t0 = time.monotonic()
        e = self.check(runout.UnavailableError, "unavailable", "", c.ping)
        self.assertTrue(e.retryable)
        self.assertIn("3 attempts", e.message)
        # 3 attempts of 0.2 s; zmq's poll may return a fraction of a millisecond early
        self.assertGreaterEqual(time.monotonic() - t0, 0.58)

    def test_unreadable_reply_is_protocol_error(self):
        g = harness.GarbageServer()
        try:
            c = runout.Client(g.endpoint, user="py-garbage", timeout_s=5.0, retries=0)
            self.check(runout.ProtocolError, "bad_envelope", "", c.ping)
            c.close()
        finally:
            g.stop()


class Keys(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="runout-pytest-keys-")
        self.env = {"XDG_CONFIG_HOME": self.dir}
        self.pub, self.sec = (k.decode() for k in zmq.curve_keypair())
        self.spub, _ = (k.decode() for k in zmq.curve_keypair())
        self.addCleanup(shutil.rmtree, self.dir, True)

    def write(self, name, doc, mode):
        os.makedirs(os.path.join(self.dir, "runout"), exist_ok=True)
        path = os.path.join(self.dir, "runout", name)
        with open(path, "w") as f:
            f.write(doc if isinstance(doc, str) else json.dumps(doc))
        os.chmod(path, mode)
        return path

    def test_plain_without_server_key(self):
        self.assertIsNone(runout.keys.resolve_curve(env=self.env))

    def test_default_files_give_curve(self):
        self.write("key.json", {"schema": "runout.key/1", "public_key": self.pub, "secret_key": self.sec}, 0o600)
        self.write("server.pub", {"schema": "runout.key/1", "public_key": self.spub}, 0o644)
        pair, server = runout.keys.resolve_curve(env=self.env)
        self.assertEqual((pair.public_key, pair.secret_key, server), (self.pub, self.sec, self.spub))
        self.assertNotIn(self.sec, repr(pair))

    def test_key_readable_by_others_is_refused(self):
        path = self.write("key.json", {"schema": "runout.key/1", "public_key": self.pub, "secret_key": self.sec},
                          0o644)
        with self.assertRaises(runout.KeyFileError) as cm:
            runout.load_keypair(path)
        self.assertEqual((cm.exception.code, cm.exception.path), ("forbidden", path))
        os.chmod(path, 0o640)
        self.assertRaises(runout.KeyFileError, runout.load_keypair, path)
        os.chmod(path, stat.S_IRUSR | stat.S_IWUSR)
        self.assertEqual(runout.load_keypair(path).secret_key, self.sec)

    def test_malformed_keys(self):
        bad = self.write("key.json", {"schema": "runout.key/1", "public_key": "short", "secret_key": self.sec},
                         0o600)
        self.assertRaises(runout.KeyFileError, runout.load_keypair, bad)
        noschema = self.write("k2.json", {"public_key": self.pub, "secret_key": self.sec}, 0o600)
        self.assertRaises(runout.KeyFileError, runout.load_keypair, noschema)
        self.assertRaises(runout.KeyFileError, runout.load_keypair, os.path.join(self.dir, "missing.json"))
        self.assertRaises(runout.KeyFileError, runout.load_server_key, "not a key")

    def test_server_key_forms_and_environment(self):
        line = self.write("plain.pub", self.spub + "\n", 0o644)
        self.assertEqual(runout.load_server_key(line), self.spub)
        self.assertEqual(runout.load_server_key(self.spub), self.spub)
        keyfile = self.write("mine.json", {"schema": "runout.key/1", "public_key": self.pub,
                                           "secret_key": self.sec}, 0o600)
        env = dict(self.env, RUNOUT_KEY=keyfile, RUNOUT_SERVER_KEY=self.spub)
        pair, server = runout.keys.resolve_curve(env=env)
        self.assertEqual((pair.public_key, server), (self.pub, self.spub))
        self.assertIsNone(runout.keys.resolve_curve(server_key=False, env=env))
        # a client key without any server key is a mistake, not silently plain
        self.assertRaises(runout.KeyFileError, runout.keys.resolve_curve, key=keyfile, env=self.env)

    def test_curve_client_is_not_answered_by_a_plain_server(self):
        keyfile = self.write("key.json", {"schema": "runout.key/1", "public_key": self.pub,
                                          "secret_key": self.sec}, 0o600)
        c = runout.Client(SERVER.endpoint, user="py-curve", key=keyfile, server_key=self.spub, timeout_s=0.3,
                          retries=0)
        self.assertTrue(c.curve)
        s = c._new_socket()
        self.assertEqual(s.getsockopt(zmq.MECHANISM), zmq.CURVE)
        s.close(0)
        self.assertRaises(runout.UnavailableError, c.ping)
        c.close()


class Curve(unittest.TestCase):
    """CURVE against a runoutd that has it (``--users``, issue 13); skipped by a runoutd without it."""

    def test_keys_authenticate_and_name_the_user(self):
        help_text = subprocess.run([RUNOUTD, "--help"], capture_output=True, text=True).stdout
        if "--users" not in help_text:
            self.skipTest("this runoutd has no CURVE (--users)")
        d = tempfile.mkdtemp(prefix="runout-pytest-curve-")
        self.addCleanup(shutil.rmtree, d, True)
        pub, sec = (k.decode() for k in zmq.curve_keypair())
        users = os.path.join(d, "users.json")
        with open(users, "w") as f:
            json.dump({"schema": "runout.users/1", "users": [{"name": "alice", "public_key": pub}]}, f)
        key = os.path.join(d, "key.json")
        fd = os.open(key, os.O_WRONLY | os.O_CREAT, 0o600)
        os.write(fd, json.dumps({"schema": "runout.key/1", "public_key": pub, "secret_key": sec}).encode())
        os.close(fd)
        server = harness.Runoutd(RUNOUTD, jobs=1, extra=["--users", users])
        try:
            server_pub = os.path.join(server.data, "server.pub")
            with runout.Client(server.endpoint, user="alice", key=key, server_key=server_pub, timeout_s=5) as c:
                self.assertTrue(c.curve)
                self.assertEqual(c.hello()["user"], "alice")
                self.assertEqual(c.list(), [])
            with runout.Client(server.endpoint, user="bob", key=key, server_key=server_pub, timeout_s=5) as c:
                with self.assertRaises(runout.ForbiddenError) as cm:
                    c.list()
                self.assertEqual(cm.exception.path, "/user")
            with runout.Client(server.endpoint, user="alice", server_key=False, timeout_s=0.5, retries=0) as c:
                self.assertRaises(runout.UnavailableError, c.ping)  # plain mode gets no handshake
        finally:
            server.stop()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit("usage: test_client.py RUNOUTD [unittest args]")
    RUNOUTD = sys.argv.pop(1)
    unittest.main(verbosity=2)
