#!/usr/bin/python3
"""Writes the seed corpora of the fuzz harnesses (tests/fuzz/corpus/<harness>/) from the protocol's own
examples: the request bodies of proto/PROTOCOL.md, examples/*.json and the small configs the tests use.
Committed with its output, so the seeds can be regenerated after a protocol change:

    /usr/bin/python3 tests/fuzz/make_seeds.py

Seeds are named seed-*; files libFuzzer finds while fuzzing go to build/fuzz/corpus/, never here.
"""
import json
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CORPUS = os.path.join(ROOT, "tests", "fuzz", "corpus")
SEP = b"\x1e"  # fuzz_support.h kFrameSeparator
SIG = b"RUNOUT01"

TINY_SPHERE = {"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2, "alpha": 1, "t_max_s": 0.02, "seed": 1}
SMALL_VORONOI = {"grain_model": "voronoi", "d_m": 0.002, "R_i_over_d": 2.5, "alpha": 1, "t_max_s": 0.05, "seed": 1}
FULL = {"schema": "runout.column/1", "grain_model": "voronoi", "preset": "draft", "d_m": 0.002, "R_i_m": 0.01,
        "H_i_m": 0.02, "kept_fraction": 0.8, "regularity": 0.5, "sphero_radius_rel": 0.05, "density_kg_m3": 2650,
        "restitution": 0.1, "k_n_N_m": 4000, "k_t_ratio": 0.5, "mu_p": 0.4, "mu_w": 0.4, "mu_tube": 0,
        "dt_safety": 0.05, "skin_rel": 0.05, "stop_ke_fraction": 1e-5, "stop_hold_s": 0.05, "t_max_s": 1,
        "settle_s": 0, "sleep_speed_rel": 0.01, "sleep_hold_s": 0.02, "seed": 18446744073709551615,
        "max_grains": 200000, "series_interval_s": 0.005, "snapshot_times_s": [0, 0.05, 0.5],
        "final_snapshot": True, "contact_snapshot_s": 0.1, "correlation_t_s": 0.05, "runout_bin_rel": 1,
        "runout_threshold": 0.05, "alpha_eff_beta": 2, "results_h5": False}
SPHERES = {"grain_model": "sphere", "preset": "reference", "d_m": 0.001, "R_i_over_d": 1000, "alpha": 0.001,
           "polydispersity": 0.5, "mu_roll": 1, "max_grains": 10000000, "seed": 0}


def write(harness, name, data):
    folder = os.path.join(CORPUS, harness)
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "seed-" + name), "wb") as f:
        f.write(data)


def compact(obj):
    return json.dumps(obj, separators=(",", ":")).encode()


def protocol_examples():
    """The JSON examples of PROTOCOL.md: (requests, replies)."""
    with open(os.path.join(ROOT, "proto", "PROTOCOL.md")) as f:
        text = f.read()
    requests, replies = [], []
    for block in re.findall(r"```json\n(.*?)```", text, re.S):
        try:
            body = json.loads(block)
        except ValueError:
            continue
        if isinstance(body, dict) and "type" in body:
            (replies if "ok" in body else requests).append(body)
    return requests, replies


def main():
    requests, replies = protocol_examples()
    if not requests:
        sys.exit("make_seeds.py: no request examples found in PROTOCOL.md")
    # request_decoder: one message per file, frames separated by SEP.
    for i, body in enumerate(requests):
        write("request_decoder", "%02d-%s" % (i, body["type"]), SIG + SEP + compact(body))
    for i, body in enumerate(replies):
        binary = [b"x" * body["size_bytes"]] if body["type"] == "fetch" else []
        write("request_decoder", "reply-%02d-%s" % (i, body["type"]), SEP.join([SIG, compact(body)] + binary))
    submit = {"type": "submit", "request_id": "r", "user": "alice", "idempotency_key": "k", "config": TINY_SPHERE}
    write("request_decoder", "submit-full", SIG + SEP + compact(dict(submit, config=FULL)))
    write("request_decoder", "binary-frame", SEP.join([SIG, compact(submit), b"\x00\x01"]))
    write("request_decoder", "other-version", b"RUNOUT02" + SEP + compact(submit))

    # column_config: config texts.
    for name in ("column-sphere.json", "column-voronoi.json"):
        with open(os.path.join(ROOT, "examples", name), "rb") as f:
            write("column_config", name, f.read())
    for name, cfg in (("tiny-sphere", TINY_SPHERE), ("small-voronoi", SMALL_VORONOI), ("every-field", FULL),
                      ("sphere-extremes", SPHERES)):
        write("column_config", name, json.dumps(cfg, indent=1).encode())

    # handlers: sessions of requests, one per line ("!" lines are scheduler/worker steps; fuzz_handlers.cpp).
    def req(t, **fields):
        return compact(dict({"type": t, "request_id": "q-" + t, "user": "alice"}, **fields))

    sessions = {
        "submit-watch-cancel": [
            req("hello", protocol_version=1, client_version="seed"),
            req("submit", idempotency_key="k1", config=TINY_SPHERE),
            req("status", job_id="j-00000010"), req("watch", job_id="j-00000010"),
            req("cancel", job_id="j-00000010"), req("list", limit=5)],
        "fixture-states": [req("status", job_id="j-%08d" % i) for i in range(1, 10)] +
                          [req("status", user="bob", job_id="j-00000006"), req("status", job_id="j-00000006"),
                           req("watch", job_id="j-00000003"), req("watch", job_id="j-00000001")],
        "result-fetch": [
            req("result", job_id="j-00000001"), req("result", job_id="j-00000002"),
            req("fetch", job_id="j-00000001", file="grains.csv", offset=0, max_bytes=100),
            req("fetch", job_id="j-00000001", file="grains.csv", offset=100),
            req("fetch", job_id="j-00000001", file="summary.json", offset=999999),
            req("fetch", job_id="j-00000001", file=".hidden"), req("fetch", job_id="j-00000001", file="folder"),
            req("fetch", job_id="j-00000001", file="../results/grains.csv"),
            req("fetch", user="bob", job_id="j-00000007", file="summary.json", max_bytes=4194305)],
        "claim-cancel-restart": [
            req("submit", idempotency_key="k2", config=SMALL_VORONOI), b"!claim", b"!claim",
            req("cancel", job_id="j-00000005"), req("cancel", job_id="j-00000003"), b"!stopped",
            req("status", job_id="j-00000003"), b"!restart", req("list", states=["PENDING", "RUNNING"])],
        "sweep-list-cursor": [
            req("sweep", idempotency_key="s1", base={"grain_model": "sphere", "d_m": 0.002, "t_max_s": 0.02},
                grid={"R_i_over_d": [2, 3], "alpha": [1, 2]}),
            req("list", limit=2), req("list", limit=2, cursor="o2"), req("list", sweep_id="s-00000001"),
            req("list", owner="bob"), req("cancel", sweep_id="s-00000001"), req("cancel", sweep_id="s-00000002")],
        "cache-idempotency": [
            req("submit", idempotency_key="k3", config=dict(TINY_SPHERE, seed=5)), b"!complete",
            req("submit", user="bob", idempotency_key="k3", config=dict(TINY_SPHERE, seed=5)),
            req("submit", idempotency_key="k3", config=dict(TINY_SPHERE, seed=6)),
            req("submit", idempotency_key="fixture-1", config=TINY_SPHERE), b"!fail", req("ping")],
        "raw-frames": [SEP.join([SIG, req("ping"), b"bin"]), SEP.join([b"RUNOUT02", req("ping")]),
                       SEP + req("ping"), b"{", req("hello", protocol_version=2)],
    }
    for name, lines in sessions.items():
        write("handlers", name, b"\n".join(lines))
    print("seeds written under", os.path.relpath(CORPUS, ROOT))


if __name__ == "__main__":
    main()
