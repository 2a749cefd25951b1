"""Test harness for the runout Python package: a real runoutd on a free loopback port with a temporary data
folder (as tests/server/test_python_client.sh), and a loopback proxy that can drop replies.

The endpoint comes from runoutd's first stdout line (it binds port 0), so no fixed port and no sleep.
"""

import json
import os
import select
import shutil
import subprocess
import tempfile
import threading

import zmq

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def sphere_config(**overrides):
    """examples/column-sphere.json with overrides (the tests shrink it: smaller and shorter runs)."""
    with open(os.path.join(REPO, "examples", "column-sphere.json")) as f:
        config = json.load(f)
    config.update(overrides)
    return config


class Runoutd:
    """runoutd on tcp://127.0.0.1:<free port> with a temporary data folder; stop() ends it (SIGTERM)."""

    def __init__(self, runoutd, jobs=2, progress_interval_s=0.2, extra=()):
        self.dir = tempfile.mkdtemp(prefix="runout-pytest-")
        self.data = os.path.join(self.dir, "data")
        self.log = open(os.path.join(self.dir, "stderr"), "wb")
        self.proc = subprocess.Popen(
            [runoutd, "--bind", "tcp://127.0.0.1:0", "--data-dir", self.data,
             "--jobs", str(jobs), "--progress-interval-s", str(progress_interval_s)] + list(extra),
            stdout=subprocess.PIPE, stderr=self.log)
        ready, _, _ = select.select([self.proc.stdout], [], [], 30)
        line = self.proc.stdout.readline().decode().strip() if ready else ""
        if not line.startswith("tcp://"):
            self.stop()
            raise RuntimeError("runoutd did not print its endpoint (got %r)" % line)
        self.endpoint = line

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc.stdout.close()
        self.log.close()
        shutil.rmtree(self.dir, ignore_errors=True)


class DroppingProxy:
    """A ROUTER on a free loopback port that forwards each client message to the server over one DEALER
    and the replies back, except that it drops the first reply to a request of type ``drop_type``.
    ``seen`` lists (type, request_id) of every request that passed."""

    def __init__(self, server_endpoint, drop_type):
        self.ctx = zmq.Context.instance()
        self.front = self.ctx.socket(zmq.ROUTER)
        self.front.setsockopt(zmq.LINGER, 0)
        port = self.front.bind_to_random_port("tcp://127.0.0.1")
        self.endpoint = "tcp://127.0.0.1:%d" % port
        self.back = self.ctx.socket(zmq.DEALER)
        self.back.setsockopt(zmq.LINGER, 0)
        self.back.connect(server_endpoint)
        self.drop_type = drop_type
        self.dropped = 0
        self.seen = []
        self.route = {}  # request_id -> the client's routing id (a retry comes on a new socket)
        self.stopping = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        poller = zmq.Poller()
        poller.register(self.front, zmq.POLLIN)
        poller.register(self.back, zmq.POLLIN)
        types = {}
        while not self.stopping:
            for sock, _ in poller.poll(100):
                if sock is self.front:
                    ident, *frames = self.front.recv_multipart()
                    body = json.loads(frames[1])
                    self.route[body["request_id"]] = ident
                    types[body["request_id"]] = body["type"]
                    self.seen.append((body["type"], body["request_id"]))
                    self.back.send_multipart(frames)
                else:
                    frames = self.back.recv_multipart()
                    rid = json.loads(frames[1]).get("request_id")
                    if types.get(rid) == self.drop_type and self.dropped == 0:
                        self.dropped += 1
                        continue
                    if rid in self.route:
                        self.front.send_multipart([self.route[rid]] + frames)
        self.front.close(0)
        self.back.close(0)

    def stop(self):
        self.stopping = True
        self.thread.join(5)


class GarbageServer:
    """A ROUTER that answers every request with a message that is not the protocol's (no signature)."""

    def __init__(self):
        self.ctx = zmq.Context.instance()
        self.sock = self.ctx.socket(zmq.ROUTER)
        self.sock.setsockopt(zmq.LINGER, 0)
        self.endpoint = "tcp://127.0.0.1:%d" % self.sock.bind_to_random_port("tcp://127.0.0.1")
        self.stopping = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stopping:
            if self.sock.poll(100):
                ident, *_ = self.sock.recv_multipart()
                self.sock.send_multipart([ident, b"HELLO", b"not json"])
        self.sock.close(0)

    def stop(self):
        self.stopping = True
        self.thread.join(5)
