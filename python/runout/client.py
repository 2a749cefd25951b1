"""The runoutd client: requests and replies over one ZeroMQ DEALER socket (proto/PROTOCOL.md).

Retries follow the CLI (client/src/transport.cpp): Lazy Pirate (zguide ch. 4). A request without a reply
within ``timeout_s`` is sent again, with the *same* ``request_id``, on a new socket (a DEALER cannot tell a
lost request from a slow server, and a fresh socket drops whatever the old one still queued), at most
``1 + retries`` times; then ``UnavailableError``. ``submit`` and ``sweep`` carry an idempotency key, made
once per call and kept over the retries, so a retried submit whose first reply was lost makes no second job
(the server answers ``duplicate: true`` with the first job). Replies to other request ids are dropped.
"""

import getpass
import itertools
import json
import os
import secrets
import time

import zmq

from . import errors
from .events import Event
from .keys import resolve_curve

__all__ = ["Client", "DEFAULT_ENDPOINT", "SIGNATURE", "TERMINAL_STATES"]

#: frame 0 of every message: the protocol name and major version
SIGNATURE = b"RUNOUT01"
#: the CLI's default when neither an endpoint nor RUNOUT_SERVER is given
DEFAULT_ENDPOINT = "tcp://127.0.0.1:5555"
#: job states no transition leaves (PROTOCOL.md 8)
TERMINAL_STATES = ("COMPLETED", "FAILED", "CANCELLED")
PROTOCOL_VERSION = 1
CLIENT_VERSION = "runout-python 0.1.0"


def _default_user():
    user = os.environ.get("USER")
    if user:
        return user
    try:
        return getpass.getuser()
    except Exception:  # no login name (a container without passwd entry)
        return "user"


def make_idempotency_key(user):
    """A fresh key "<user>-py-<unix ms>-<16 hex digits>": a protocol token (at most 128 characters), unique
    per request with overwhelming probability."""
    return "%s-py-%d-%s" % (user[:64], int(time.time() * 1000), secrets.token_hex(8))


class Client:
    """A connection to one runoutd.

    ``endpoint``: ZeroMQ endpoint (default: env RUNOUT_SERVER, else tcp://127.0.0.1:5555).
    ``user``: who asks (default: $USER). With CURVE, the server serves the key's user and refuses another.
    ``key``, ``server_key``: CURVE keys (runout.keys: a key file path or a KeyPair, and a server key file or
    Z85 string); both None looks in RUNOUT_KEY, RUNOUT_SERVER_KEY and ~/.config/runout/; no server key found
    means plain mode. ``server_key=False`` forces plain mode.
    ``timeout_s``: wait for one reply before retrying [s]; ``retries``: attempts after the first.

    Not thread-safe: one Client per thread. Use as a context manager, or call ``close()``.
    """

    def __init__(self, endpoint=None, user=None, key=None, server_key=None, timeout_s=5.0, retries=3,
                 context=None):
        self.endpoint = endpoint or os.environ.get("RUNOUT_SERVER") or DEFAULT_ENDPOINT
        self.user = user or _default_user()
        self.timeout_s = float(timeout_s)
        self.retries = max(0, int(retries))
        self._curve = resolve_curve(key, server_key)
        self._ctx = context or zmq.Context.instance()
        self._sock = None
        self._ids = itertools.count(1)
        self._prefix = "py%s" % secrets.token_hex(3)
        #: the last reply body (a dict) of a request, e.g. to read ``duplicate`` after submit
        self.last_reply = None

    # -- plumbing ---------------------------------------------------------------------------------------

    @property
    def curve(self):
        """Whether this client connects with CURVE (True) or in plain mode (False)."""
        return self._curve is not None

    def _new_socket(self):
        s = self._ctx.socket(zmq.DEALER)
        # Linger 0: closing a socket drops what it could not send, so an unreachable server never blocks.
        s.setsockopt(zmq.LINGER, 0)
        if self._curve is not None:
            pair, server_public = self._curve
            s.curve_secretkey = pair.secret_key.encode("ascii")
            s.curve_publickey = pair.public_key.encode("ascii")
            s.curve_serverkey = server_public.encode("ascii")
        s.connect(self.endpoint)
        return s

    def _reopen(self):
        if self._sock is not None:
            self._sock.close(0)
        self._sock = self._new_socket()

    def close(self):
        """Closes the socket (unsent messages are dropped)."""
        if self._sock is not None:
            self._sock.close(0)
            self._sock = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    def _next_id(self):
        return "%s-%d" % (self._prefix, next(self._ids))

    def _body(self, body):
        b = {"type": body["type"], "request_id": self._next_id(), "user": self.user}
        b.update({k: v for k, v in body.items() if k != "type" and v is not None})
        return b

    @staticmethod
    def _send(sock, body):
        sock.send_multipart([SIGNATURE, json.dumps(body).encode("utf-8")], flags=zmq.NOBLOCK)

    @staticmethod
    def _decode(frames):
        """(body dict, binary frames) of a received message; raises ProtocolError when unreadable."""
        if frames and frames[0] == b"" and len(frames) > 1:
            frames = frames[1:]  # an empty delimiter (REQ-style) in front
        if len(frames) < 2 or frames[0] != SIGNATURE:
            if frames and frames[0].startswith(b"RUNOUT") and len(frames[0]) == 8:
                raise errors.VersionMismatchError("version_mismatch",
                                                  "server speaks %r, this client RUNOUT01" % frames[0])
            raise errors.ProtocolError("bad_envelope", "reply without the RUNOUT01 signature and a JSON frame")
        try:
            body = json.loads(frames[1].decode("utf-8"))
        except ValueError as e:
            raise errors.ProtocolError("parse_error", "unreadable reply: %s" % e) from None
        if not isinstance(body, dict):
            raise errors.ProtocolError("parse_error", "reply body is not an object")
        return body, frames[2:]

    def _call(self, body):
        """Sends request ``body`` (``type`` and its fields; request_id and user are added) and returns the
        reply body and binary frames; raises the typed error of an error reply. Lazy Pirate: see the module
        doc. Kept public-ish for tests that need a raw request."""
        request = self._body(body)
        attempts = 1 + self.retries
        timeout_ms = max(1, int(self.timeout_s * 1000))
        for attempt in range(attempts):
            if attempt > 0 or self._sock is None:
                self._reopen()
            try:
                self._send(self._sock, request)
            except zmq.Again:
                pass  # a full queue: counts as a lost request, the retry opens a new socket
            deadline = time.monotonic() + timeout_ms / 1000.0
            while True:
                left = int((deadline - time.monotonic()) * 1000)
                if left <= 0 or not self._sock.poll(left, zmq.POLLIN):
                    break
                reply, binary = self._decode(self._sock.recv_multipart())
                if reply.get("request_id") != request["request_id"]:
                    continue  # a late reply to a request given up on
                self.last_reply = reply
                if reply.get("ok") is not True:
                    raise errors.from_reply(reply)
                return reply, binary
        self.close()  # it may hold the unsent request
        raise errors.UnavailableError(
            "unavailable", "no reply from %s after %d attempt%s of %d ms (is runoutd running?)"
            % (self.endpoint, attempts, "" if attempts == 1 else "s", timeout_ms), "", request["request_id"])

    # -- requests ---------------------------------------------------------------------------------------

    def hello(self):
        """Opens a session: the reply dict with ``server_version``, ``user`` (whom the server serves this
        client as) and ``limits`` (``max_message_bytes`` [bytes], ``max_chunk_bytes`` [bytes],
        ``max_sweep_points``, ``max_list_limit``)."""
        return self._call({"type": "hello", "protocol_version": PROTOCOL_VERSION,
                           "client_version": CLIENT_VERSION})[0]

    def ping(self):
        """The server's clock, an ISO-8601 UTC timestamp string."""
        return self._call({"type": "ping"})[0]["server_time"]

    def submit(self, config, idempotency_key=None):
        """Submits one column job; returns its status record (a dict: ``job_id``, ``state``, ``progress``,
        ... as PROTOCOL.md 5.11). ``config`` is a column config dict (docs/config.md; lengths in m, times in
        s). ``idempotency_key`` defaults to a fresh one, kept over the retries of this call; pass your own to
        make a resubmission after a crash of your script harmless. ``self.last_reply["duplicate"]`` says
        whether the key had been used."""
        key = idempotency_key or make_idempotency_key(self.user)
        return self._call({"type": "submit", "config": dict(config), "idempotency_key": key})[0]["job"]

    def sweep(self, base, grid, idempotency_key=None):
        """Submits the cartesian product of ``grid`` (axis -> list of values) over the ``base`` config;
        returns ``{"sweep_id", "jobs": [{"job_id", "point"}...], "duplicate"}`` with the jobs in expansion
        order (axes in byte order of their keys, the last fastest: PROTOCOL.md 5.3)."""
        key = idempotency_key or make_idempotency_key(self.user)
        reply = self._call({"type": "sweep", "base": dict(base), "grid": dict(grid), "idempotency_key": key})[0]
        return {"sweep_id": reply["sweep_id"], "jobs": reply["jobs"], "duplicate": reply.get("duplicate")}

    def status(self, job_id):
        """The job's status record (a dict, PROTOCOL.md 5.11)."""
        return self._call({"type": "status", "job_id": job_id})[0]["job"]

    def list(self, states=None, sweep_id=None, owner=None, limit=None, all_pages=True):
        """Jobs, newest first, as status records. Filters: ``states`` (names), ``sweep_id``, ``owner``
        (another user: admins only). With ``all_pages`` the cursor is followed to the end; otherwise one
        page of at most ``limit`` jobs."""
        jobs, cursor = [], None
        while True:
            reply = self._call({"type": "list", "states": list(states) if states else None, "sweep_id": sweep_id,
                                "owner": owner, "limit": limit, "cursor": cursor})[0]
            jobs.extend(reply["jobs"])
            cursor = reply.get("next_cursor")
            if not all_pages or not cursor:
                return jobs

    def cancel(self, job_id=None, sweep_id=None):
        """Cancels one job or every non-terminal job of a sweep; returns the named jobs as they are now. A
        RUNNING job becomes CANCELLED shortly after (its worker stops at its next check)."""
        if (job_id is None) == (sweep_id is None):
            raise ValueError("cancel: give exactly one of job_id and sweep_id")
        return self._call({"type": "cancel", "job_id": job_id, "sweep_id": sweep_id})[0]["jobs"]

    def result(self, job_id):
        """A COMPLETED job's ``{"job_id", "summary", "files"}``: ``summary`` is its summary.json (README.md,
        "Outputs": ``runout``, ``R_inf_m`` [m], ``alpha_eff``, ``halt_time_s`` [s], ...), ``files`` what
        ``fetch`` can send (``name``, ``size_bytes`` [bytes]). Another state: ConflictError."""
        reply = self._call({"type": "result", "job_id": job_id})[0]
        return {"job_id": reply["job_id"], "summary": reply["summary"], "files": reply["files"]}

    def fetch(self, job_id, file="results.h5", dest=".", chunk_bytes=1 << 20):
        """Downloads one file of a COMPLETED job, chunk by chunk (at most ``chunk_bytes`` [bytes] in flight),
        to ``dest`` (a folder: ``dest/file``; else the file path), written to a temporary name and renamed
        once complete. Returns the path. A chunk whose length is not its ``size_bytes`` is ProtocolError."""
        path = os.path.join(dest, file) if os.path.isdir(dest) else dest
        tmp = "%s.part.%d" % (path, os.getpid())
        offset, total = 0, None
        try:
            with open(tmp, "wb") as out:
                while True:
                    reply, binary = self._call({"type": "fetch", "job_id": job_id, "file": file,
                                                "offset": offset, "max_bytes": int(chunk_bytes)})
                    chunk = binary[0] if binary else None
                    if chunk is None or len(chunk) != reply["size_bytes"] or reply["offset"] != offset:
                        raise errors.ProtocolError("bad_envelope", "fetch reply at offset %d is corrupt" % offset)
                    if total is not None and reply["total_bytes"] != total:
                        raise errors.ProtocolError("bad_envelope", "%s changed size while fetched" % file)
                    total = reply["total_bytes"]
                    out.write(chunk)
                    offset += len(chunk)
                    if reply["eof"]:
                        break
            if offset != total:
                raise errors.ProtocolError("bad_envelope", "%s: got %d of %d bytes" % (file, offset, total))
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        return path

    # -- watching ---------------------------------------------------------------------------------------

    def watch(self, job_id, callback=None, timeout_s=None):
        """Follows a job to a terminal state (PROTOCOL.md 5.6, the Clone pattern).

        Without ``callback``: an iterator of ``Event``s, first the snapshot (``kind`` "snapshot"), then each
        change (``kind`` "state" or "progress") in ``seq`` order; it ends after the terminal state. Each
        event names the phase (``building``, ``settling``, ``collapsing``, ``analysing``) with that phase's
        fraction and ETA [s] when the server sends them (see ``Event``).
        With ``callback``: calls ``callback(event)`` for each and returns the final status record.
        ``timeout_s``: give up after this long [s] with UnavailableError (default: never while the server
        answers). Retries as ``watch`` in the CLI: a quiet stream is answered with ``status`` on the same
        socket; no reply to a watch or status within ``timeout_s`` of the client counts as a failed attempt,
        answered by a new socket and a new watch; after ``1 + retries`` in a row, UnavailableError."""
        gen = self._watch(job_id, timeout_s)
        if callback is None:
            return gen
        last = None
        for ev in gen:
            callback(ev)
            last = ev
        return last.job if last is not None else self.status(job_id)

    def _watch(self, job_id, timeout_s):
        attempts = 1 + self.retries
        wait_ms = max(1, int(self.timeout_s * 1000))
        give_up = None if timeout_s is None else time.monotonic() + float(timeout_s)
        sock = None
        job = None
        failures = 0
        need_watch = True
        watch_rid = status_rid = None
        awaiting_snapshot = status_outstanding = False

        def ask_status():
            nonlocal status_rid, status_outstanding
            body = self._body({"type": "status", "job_id": job_id})
            status_rid, status_outstanding = body["request_id"], True
            self._send(sock, body)

        try:
            while job is None or job["state"] not in TERMINAL_STATES:
                now = time.monotonic()
                if give_up is not None and now >= give_up:
                    raise errors.UnavailableError(
                        "unavailable", "job %s is still %s after %g s" %
                        (job_id, job["state"] if job else "unknown", timeout_s))
                if need_watch:
                    if sock is not None:
                        sock.close(0)
                    sock = self._new_socket()
                    body = self._body({"type": "watch", "job_id": job_id})
                    watch_rid, status_rid = body["request_id"], None
                    awaiting_snapshot, status_outstanding, need_watch = True, False, False
                    self._send(sock, body)
                wait = wait_ms if give_up is None else min(wait_ms, int((give_up - now) * 1000) + 1)
                started = time.monotonic()
                if not sock.poll(wait, zmq.POLLIN):
                    if (time.monotonic() - started) * 1000 < wait_ms:
                        continue  # only the timeout_s bound ran out
                    if awaiting_snapshot or status_outstanding:
                        failures += 1
                        if failures >= attempts:
                            raise errors.UnavailableError(
                                "unavailable", "no reply from %s after %d attempts of %d ms while watching %s"
                                % (self.endpoint, attempts, wait_ms, job_id))
                        need_watch = True
                    else:
                        ask_status()  # a quiet stream: is the job still going, is the server still there?
                    continue
                reply, _ = self._decode(sock.recv_multipart())
                rid = reply.get("request_id")
                if rid != watch_rid and (status_rid is None or rid != status_rid):
                    continue  # an earlier socket's
                if reply.get("ok") is not True:
                    raise errors.from_reply(reply)
                failures = 0
                kind = reply.get("type")
                if kind in ("watch", "status"):
                    if kind == "watch":
                        awaiting_snapshot = False
                    else:
                        status_outstanding = False
                    snap = reply["job"]
                    if job is None or snap["seq"] > job["seq"] or (kind == "watch" and snap["seq"] >= job["seq"]):
                        first = job is None
                        job = snap
                        yield Event.from_job(job, "snapshot" if first else "resync", reply)
                elif kind == "event":
                    if job is None or reply["seq"] <= job["seq"]:
                        continue  # a repeat, or an event before the snapshot
                    if reply["seq"] > job["seq"] + 1:
                        if not status_outstanding:
                            ask_status()  # a gap: events were dropped; resync from a snapshot
                        continue
                    job = dict(job, seq=reply["seq"], state=reply["state"], progress=reply["progress"],
                               error=reply.get("error"))
                    yield Event.from_event(reply, job)
        finally:
            if sock is not None:
                sock.close(0)

    def wait(self, job_id, timeout_s=None, check=False):
        """Watches the job to its end without showing anything; returns its final status record. With
        ``check``, a FAILED or CANCELLED job raises JobError (code ``numerical``/``internal`` or
        ``cancelled``) carrying its ``error``."""
        job = None
        for ev in self._watch(job_id, timeout_s):
            job = ev.job
        if check and job["state"] != "COMPLETED":
            err = job.get("error") or job["state"].lower()
            code = "cancelled" if job["state"] == "CANCELLED" else (
                "numerical" if "numerical" in err.lower() else "internal")
            raise errors.JobError(code, "job %s %s: %s" % (job_id, job["state"], err), "/job_id")
        return job

    # -- tables -----------------------------------------------------------------------------------------

    def sweep_table(self, sweep, wait=False, timeout_s=None):
        """Every job of a sweep as one row each, in job-id order (the sweep's expansion order): ``job_id``,
        ``state``, the grid coordinates (``point.<axis>``; ``sweep`` is a sweep id, or the dict ``sweep()``
        returned, whose points are used when the server's records carry none), then the summary's scalar
        fields (the config's values among them: ``alpha``, ``mu_p``, ...; ``runout``,
        ``R_inf_m`` [m], ``alpha``, ``alpha_eff``, ``halt_time_s`` [s], ``n_grains``, ...; nested objects
        flattened with dots, e.g. ``diagnostics.energy.released_J`` [J]; arrays left out). A job that is not
        COMPLETED has only its id, state and point (and ``error``). With ``wait``, waits for every job first.
        A pandas DataFrame when pandas imports, else a list of dicts."""
        if isinstance(sweep, dict):
            sweep_id = sweep["sweep_id"]
            points = {j["job_id"]: j.get("point") for j in sweep.get("jobs", [])}
        else:
            sweep_id, points = sweep, {}
        jobs = sorted(self.list(sweep_id=sweep_id), key=lambda j: j["job_id"])
        if not jobs:
            raise errors.NotFoundError("not_found", "sweep %s has no job of user %s" % (sweep_id, self.user),
                                       "/sweep_id")
        rows = []
        for j in jobs:
            if wait and j["state"] not in TERMINAL_STATES:
                j = self.wait(j["job_id"], timeout_s=timeout_s)
            row = {"job_id": j["job_id"], "state": j["state"]}
            point = j.get("sweep_point") or points.get(j["job_id"]) or {}
            for k, v in point.items():
                row["point." + k] = v
            if j["state"] == "COMPLETED":
                _flatten(self.result(j["job_id"])["summary"], "", row)
            else:
                row["error"] = j.get("error")
            rows.append(row)
        try:
            import pandas
        except ImportError:
            return rows
        return pandas.DataFrame(rows)


def _flatten(obj, prefix, out):
    for k, v in obj.items():
        name = prefix + k
        if isinstance(v, dict):
            _flatten(v, name + ".", out)
        elif isinstance(v, list):
            continue
        elif name not in out:
            out[name] = v
