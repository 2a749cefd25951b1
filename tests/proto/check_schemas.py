#!/usr/bin/env python3
"""Validates proto/schemas/ against the draft 2020-12 meta-schema, the JSON examples of proto/PROTOCOL.md and
examples/*.json against those schemas, and checks that a few invalid messages are rejected (so this check
can fail). Exit 0 on success, 1 on a failure, 77 (CTest: skipped) without the jsonschema package.

Usage: check_schemas.py [SOURCE_ROOT]
"""
import json
import pathlib
import re
import sys

try:
    import jsonschema
except ImportError:
    print("jsonschema is not installed (apt install python3-jsonschema); skipping", file=sys.stderr)
    sys.exit(77)

ROOT = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[2])
SCHEMAS = ROOT / "proto" / "schemas"


def load_schemas():
    schemas = {}
    for path in sorted(SCHEMAS.glob("*.schema.json")):
        schema = json.loads(path.read_text())
        jsonschema.Draft202012Validator.check_schema(schema)
        schemas[path.name] = schema
    return schemas


def make_validator(schemas, name):
    schema = schemas[name]
    try:  # jsonschema >= 4.18: the referencing library
        import referencing

        resources = [(s["$id"], referencing.Resource.from_contents(s)) for s in schemas.values()]
        registry = referencing.Registry().with_resources(resources)
        return jsonschema.Draft202012Validator(schema, registry=registry)
    except ImportError:  # Debian 12's jsonschema 4.10
        store = {s["$id"]: s for s in schemas.values()}
        resolver = jsonschema.RefResolver.from_schema(schema, store=store)
        return jsonschema.Draft202012Validator(schema, resolver=resolver)


def protocol_examples():
    text = (ROOT / "proto" / "PROTOCOL.md").read_text()
    return [json.loads(block) for block in re.findall(r"```json\n(.*?)```", text, re.S)]


def main():
    schemas = load_schemas()
    expected = {"column_config.schema.json", "common.schema.json", "request.schema.json", "reply.schema.json"}
    failures = []
    if set(schemas) != expected:
        failures.append(f"schemas: expected {sorted(expected)}, found {sorted(schemas)}")
    request = make_validator(schemas, "request.schema.json")
    reply = make_validator(schemas, "reply.schema.json")
    config = make_validator(schemas, "column_config.schema.json")

    examples = protocol_examples()
    if len(examples) < 22:
        failures.append(f"PROTOCOL.md: only {len(examples)} JSON examples")
    for example in examples:
        validator = reply if "ok" in example else request
        for error in validator.iter_errors(example):
            failures.append(f"PROTOCOL.md example {example.get('type')}/{example.get('request_id')}: {error.message}")
    for path in sorted((ROOT / "examples").glob("column-*.json")):
        for error in config.iter_errors(json.loads(path.read_text())):
            failures.append(f"{path.name}: {error.message}")

    # Messages the decoder rejects must not validate either.
    ping = {"type": "ping", "request_id": "r", "user": "alice"}
    job = next(e for e in examples if e.get("type") == "status" and "ok" in e)
    minimal = {"grain_model": "voronoi", "d_m": 0.002, "R_i_m": 0.01, "H_i_m": 0.02}
    invalid = [
        (request, {**ping, "verbose": True}, "unknown request field"),
        (request, {"type": "ping", "request_id": "r"}, "missing user"),
        (request, {**ping, "user": "alice smith"}, "user with a space"),
        (request, {**ping, "type": "launch"}, "unknown request type"),
        (request, {**ping, "type": "submit", "config": minimal}, "submit without idempotency_key"),
        (request, {**ping, "type": "cancel", "job_id": "j-1", "sweep_id": "s-1"}, "cancel with both targets"),
        (request, {**ping, "type": "fetch", "job_id": "j-1", "file": "../x"}, "file name with a path"),
        (request, {**ping, "type": "fetch", "job_id": "j-1", "file": "a", "max_bytes": 4194305}, "chunk too big"),
        (request, {**ping, "type": "sweep", "idempotency_key": "k", "base": minimal, "grid": {"schema": ["x"]}},
         "schema as a sweep axis"),
        (request, {**ping, "type": "sweep", "idempotency_key": "k", "base": minimal, "grid": {"mu_p": [0.1, 0.1]}},
         "repeated grid value"),
        (reply, {**job, "job": {**job["job"], "state": "DONE"}}, "unknown job state"),
        (reply, {**job, "job": {**job["job"], "created_at": "2026-12-13 16:44:02"}}, "timestamp without T and Z"),
        (config, {**minimal, "R_i_over_d": 5}, "both radius forms"),
        (config, {**minimal, "mu_p": 3}, "mu_p out of range"),
        (config, {**minimal, "mu_pp": 0.4}, "unknown config key"),
    ]
    for validator, document, what in invalid:
        if validator.is_valid(document):
            failures.append(f"accepted an invalid document: {what}")

    for f in failures:
        print(f, file=sys.stderr)
    print(f"{len(schemas)} schemas, {len(examples)} examples, {len(invalid)} invalid documents: "
          f"{'FAILED' if failures else 'ok'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
