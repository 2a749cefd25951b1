"""runout: a Python client for runoutd, the granular column collapse service, and a reader of its results.

    import runout
    with runout.Client("tcp://127.0.0.1:5555", user="alice") as c:
        job = c.submit({"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 5, "alpha": 2, "seed": 1})
        for ev in c.watch(job["job_id"]):
            print(ev.state, ev.phase, ev.phase_fraction, ev.phase_eta_s)
        summary = c.result(job["job_id"])["summary"]       # runout, R_inf_m [m], alpha_eff, ...
        res = runout.load_results(c.fetch(job["job_id"], "results.h5"))

The wire protocol is proto/PROTOCOL.md, the results file docs/results-format.md (in the repository).
Units are SI; names carry them (``time_s``, ``R_inf_m``, ``kinetic_energy_J``).
"""

from .client import Client, DEFAULT_ENDPOINT, SIGNATURE, TERMINAL_STATES, make_idempotency_key
from .errors import (ConflictError, ForbiddenError, InvalidRequestError, JobError, KeyFileError,
                     LimitExceededError, NotFoundError, ProtocolError, QuotaExceededError, RunoutError,
                     ServerError,
                     UnavailableError, VersionMismatchError, error_class)
from .events import PHASES, Event
from .keys import KeyPair, load_keypair, load_server_key
from .results import Results, load_results

__version__ = "0.1.0"

__all__ = [
    "Client", "DEFAULT_ENDPOINT", "SIGNATURE", "TERMINAL_STATES", "make_idempotency_key",
    "RunoutError", "InvalidRequestError", "LimitExceededError", "QuotaExceededError", "NotFoundError", "ForbiddenError",
    "ConflictError", "UnavailableError", "VersionMismatchError", "ServerError", "JobError", "ProtocolError",
    "KeyFileError", "error_class", "Event", "PHASES", "KeyPair", "load_keypair", "load_server_key",
    "Results", "load_results", "__version__",
]
