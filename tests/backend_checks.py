"""What the backend test scripts (tests/remote/*_test.py, tests/slurm/backend_test.py) share: one printed
line per check and the list of failed ones, and polling with a timeout.

    from backend_checks import check, failures, wait_for
"""

import time

#: Names of the checks that failed, in order; a script exits non-zero when it is not empty.
failures = []


def check(name, ok, detail=""):
    """Prints `ok` or `FAILED`, the check's name and the detail; records a failure."""
    print(("ok     " if ok else "FAILED ") + name + (": " + detail if detail else ""), flush=True)
    if not ok:
        failures.append(name)


def wait_for(pred, timeout_s, step_s=0.2):
    """pred()'s first truthy value within timeout_s, polled every step_s; None when it timed out."""
    end = time.time() + timeout_s
    while time.time() < end:
        v = pred()
        if v:
            return v
        time.sleep(step_s)
    return None
