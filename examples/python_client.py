#!/usr/bin/python3
"""A minimal runoutd client: submits one column job, polls its status until it is terminal, prints the
run-out. Needs only Debian's python3-zmq. The protocol is proto/PROTOCOL.md: every message is the frame
b"RUNOUT01" then one JSON object; a DEALER socket may pipeline requests, replies carry our request_id.

    python_client.py --endpoint tcp://127.0.0.1:5555 [--user alice] [--config column.json] [--timeout-s 300]
    python_client.py --endpoint-file ~/.local/share/runout/endpoint ...

Exit status: 0 when the job COMPLETED, 1 when it FAILED or was CANCELLED, 2 on a protocol or usage error.
"""
import argparse
import itertools
import json
import sys
import time
import uuid

import zmq

SIGNATURE = b"RUNOUT01"
DEFAULT_CONFIG = {"grain_model": "voronoi", "d_m": 0.002, "R_i_over_d": 2.5, "alpha": 1, "t_max_s": 0.05, "seed": 1}


class Client:
    def __init__(self, endpoint, user, timeout_s=10.0):
        self.ctx = zmq.Context.instance()
        self.sock = self.ctx.socket(zmq.DEALER)
        self.sock.setsockopt(zmq.LINGER, 0)
        self.sock.connect(endpoint)
        self.user = user
        self.timeout_ms = int(timeout_s * 1000)
        self.ids = itertools.count(1)

    def request(self, body):
        body = dict(body, request_id="py-%d" % next(self.ids), user=self.user)
        self.sock.send_multipart([SIGNATURE, json.dumps(body).encode()])
        deadline = time.monotonic() + self.timeout_ms / 1000.0
        while True:
            left = int((deadline - time.monotonic()) * 1000)
            if left <= 0 or not self.sock.poll(left):
                raise TimeoutError("no reply to %s" % body["type"])
            frames = self.sock.recv_multipart()
            if len(frames) < 2 or frames[0] != SIGNATURE:
                continue
            reply = json.loads(frames[1])
            if reply.get("request_id") == body["request_id"]:
                if not reply.get("ok"):
                    err = reply["error"]
                    raise RuntimeError("%s at %r: %s" % (err["code"], err["path"], err["message"]))
                return reply


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--endpoint")
    ap.add_argument("--endpoint-file")
    ap.add_argument("--user", default="alice")
    ap.add_argument("--config", help="a column config JSON file (default: a small Voronoi column)")
    ap.add_argument("--timeout-s", type=float, default=300.0)
    ap.add_argument("--poll-s", type=float, default=0.2)
    args = ap.parse_args()
    endpoint = args.endpoint
    if not endpoint and args.endpoint_file:
        with open(args.endpoint_file) as f:
            endpoint = f.read().strip()
    if not endpoint:
        ap.error("give --endpoint or --endpoint-file")
    config = DEFAULT_CONFIG
    if args.config:
        with open(args.config) as f:
            config = json.load(f)

    client = Client(endpoint, args.user)
    try:
        hello = client.request({"type": "hello", "protocol_version": 1, "client_version": "python_client 0.1"})
        print("server:", hello["server_version"], file=sys.stderr)
        # The idempotency key makes a retried submit harmless: the server answers with the same job.
        job = client.request({"type": "submit", "config": config, "idempotency_key": "py-" + uuid.uuid4().hex})["job"]
        job_id = job["job_id"]
        print("submitted", job_id, file=sys.stderr)
        deadline = time.monotonic() + args.timeout_s
        while job["state"] not in ("COMPLETED", "FAILED", "CANCELLED"):
            if time.monotonic() > deadline:
                print("timed out waiting for", job_id, file=sys.stderr)
                return 2
            time.sleep(args.poll_s)
            job = client.request({"type": "status", "job_id": job_id})["job"]
            p = job["progress"]
            print("  %-9s %5.1f %%  t = %.3f s" % (job["state"], 100 * p["fraction"], p["time_s"]), file=sys.stderr)
        if job["state"] != "COMPLETED":
            print("%s %s: %s" % (job_id, job["state"], job.get("error")), file=sys.stderr)
            return 1
        summary = client.request({"type": "result", "job_id": job_id})["summary"]
        print("job %s run-out %s (R_inf %s m, status %s)" % (job_id, summary.get("runout"), summary.get("R_inf_m"),
                                                              summary.get("status")))
        return 0
    except (RuntimeError, TimeoutError) as e:
        print("error:", e, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
