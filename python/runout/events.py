"""What ``Client.watch`` yields: one Event per change of a job (PROTOCOL.md 5.6).

The progress fields are those of the status record's ``progress`` (PROTOCOL.md 5.11; how they are
estimated: 5.12). The phase fields
(``phase``, ``phase_fraction``, ``phase_eta_s``, ``phase_estimate``, ``phase_time_s``) are additive fields
of protocol 1: an older server does not send them and they are then None.
"""

__all__ = ["Event", "PHASES"]

#: the phases of a run, in order (PROTOCOL.md 5.11): scene build, settling in the tube, collapse after
#: release until the stop rule fires, analysis and output files
PHASES = ("building", "settling", "collapsing", "analysing")


class Event:
    """One step of a watch.

    ``kind``: "snapshot" (the watch reply), "resync" (a status snapshot after a gap or a quiet stream),
    "state" (the job changed state) or "progress" (it advanced). ``job`` is the job's status record as it
    is after this event (a dict), ``raw`` the message as received.
    """

    __slots__ = ("kind", "job_id", "seq", "state", "at", "progress", "error", "job", "raw")

    def __init__(self, kind, job_id, seq, state, at, progress, error, job, raw):
        self.kind = kind
        self.job_id = job_id
        self.seq = seq
        self.state = state
        self.at = at
        self.progress = progress or {}
        self.error = error
        self.job = job
        self.raw = raw

    @classmethod
    def from_job(cls, job, kind, raw):
        return cls(kind, job["job_id"], job["seq"], job["state"], None, job.get("progress"), job.get("error"),
                   job, raw)

    @classmethod
    def from_event(cls, ev, job):
        return cls(ev.get("kind", "progress"), ev["job_id"], ev["seq"], ev["state"], ev.get("at"),
                   ev.get("progress"), ev.get("error"), job, ev)

    @property
    def terminal(self):
        """Whether the job is COMPLETED, FAILED or CANCELLED (the last event of a watch)."""
        return self.state in ("COMPLETED", "FAILED", "CANCELLED")

    @property
    def fraction(self):
        """Share of the whole run done, 0-1 (PROTOCOL.md 5.11: simulated time over its current estimate)."""
        return self.progress.get("fraction")

    @property
    def time_s(self):
        """Simulated time after release reached [s] (0 while building and settling)."""
        return self.progress.get("time_s")

    @property
    def kinetic_energy_J(self):
        """Kinetic energy of all grains [J]."""
        return self.progress.get("kinetic_energy_J")

    @property
    def eta_s(self):
        """Estimated wall time to the end of the simulation [s]; None when unknown."""
        return self.progress.get("eta_s")

    @property
    def phase(self):
        """``building``, ``settling``, ``collapsing`` or ``analysing``; None before the worker's first
        report (PENDING) or from a server that does not send phases. A finished job keeps the last phase
        reported (normally ``analysing`` at 1)."""
        return self.progress.get("phase")

    @property
    def phase_fraction(self):
        """Share of the current phase done, 0-1; None when the phase has no measure (building)."""
        return self.progress.get("phase_fraction")

    @property
    def phase_eta_s(self):
        """Estimated wall time to the end of the current phase [s]; None when unknown."""
        return self.progress.get("phase_eta_s")

    @property
    def phase_estimate(self):
        """How ``phase_fraction`` was estimated (PROTOCOL.md 5.12): ``steps`` (settling: exact step count),
        ``ke_decay`` (collapse: extrapolated kinetic-energy decay to the stop threshold), ``free_fall``
        (collapse before the energy peaks), ``stop_hold`` (at rest, the stop rule's hold running),
        ``time_limit`` (bounded by t_max), ``outputs`` (analysis: output steps done), ``none``."""
        return self.progress.get("phase_estimate")

    @property
    def phase_time_s(self):
        """Simulated time spent in the current phase [s] (settling: since the start of the settle)."""
        return self.progress.get("phase_time_s")

    def __repr__(self):
        p = self.phase or "-"
        pf = "" if self.phase_fraction is None else " %.0f%%" % (100 * self.phase_fraction)
        return "Event(%s %s seq=%s %s %s%s)" % (self.kind, self.job_id, self.seq, self.state, p, pf)
