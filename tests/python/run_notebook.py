#!/usr/bin/python3
"""Runs examples/sweep_notebook.py against a real runoutd (tests/python/harness.py) with a small grid and
checks that it saved a PNG figure. Usage: run_notebook.py RUNOUTD [OUT.png]"""
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402


def main():
    runoutd = sys.argv[1]
    with tempfile.TemporaryDirectory(prefix="runout-notebook-") as d:
        out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(d, "sweep.png")
        env = dict(os.environ, XDG_CONFIG_HOME=d, MPLCONFIGDIR=d)
        for k in ("RUNOUT_KEY", "RUNOUT_SERVER_KEY"):
            env.pop(k, None)
        server = harness.Runoutd(runoutd, jobs=2)
        try:
            r = subprocess.run([sys.executable, os.path.join(harness.REPO, "examples", "sweep_notebook.py"),
                                "--endpoint", server.endpoint, "--user", "notebook", "--out", out,
                                "--timeout-s", "500"],
                               env=env, timeout=560)
        finally:
            server.stop()
        if r.returncode != 0:
            sys.exit("sweep_notebook.py exited %d" % r.returncode)
        with open(out, "rb") as f:
            head = f.read(8)
        if head != b"\x89PNG\r\n\x1a\n" or os.path.getsize(out) < 10000:
            sys.exit("%s is not a PNG figure" % out)
        print("figure:", out, os.path.getsize(out), "bytes")


if __name__ == "__main__":
    main()
