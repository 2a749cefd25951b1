"""``load_results``: a job's results.h5 (docs/results-format.md, schema ``runout.results/1``) as numpy arrays.

Everything is read into memory at once (a results file is tens of MB at most for the paper's columns) so
the HDF5 file is closed before the caller gets anything: no handle outlives the call, and the arrays can be
kept, pickled or changed freely. Units are SI as in the file; every dataset's ``unit`` attribute is kept in
``Results.units`` under its path ("series/t" -> "s").
"""

import json

import numpy as np

__all__ = ["Results", "load_results", "SCHEMA"]

SCHEMA = "runout.results/1"


class Results:
    """The content of one results.h5.

    - ``attrs``: root attributes (``run_status``, ``dt_s`` [s], ``end_time_s`` [s], ``n_grains``, ...)
    - ``config``, ``summary``: the job's config.json and summary.json as dicts
    - ``grains``: per-grain constants, name -> array (``mass`` [kg] (N,), ``radius`` [m], ``inertia``
      [kg m^2] (N,3), ...; polyhedra add the core tables)
    - ``snapshots``: list of dicts in time order, each ``t_s`` [s], ``x`` [m] (N,3), ``q`` (N,4) (w,x,y,z),
      ``v`` [m/s] (N,3), ``omega`` [1/s] (N,3) (and ``surface_points`` [m] for polyhedra);
      ``snapshot_times`` [s] the same times as one array
    - ``series``: name -> array (``t`` [s], ``ke_trans``, ``ke_rot``, ``potential`` [J], ...) plus
      ``series_attrs`` (the energy budget); None when the run recorded no series
    - ``histogram``: the run-out histogram ``r`` [m], ``P_dm`` [1/m], ``count``, and its attributes
      (``R_inf_m`` [m], ``bin_width_m`` [m], ``threshold``, ...)
    - ``profile``: ``r`` [m], ``h`` [m], ``count`` and ``bin_width_m``
    - ``contacts``, ``force_network``, ``correlation``: dicts of arrays and attributes, None when absent
    """

    def __init__(self):
        self.path = None
        self.attrs = {}
        self.config = {}
        self.summary = {}
        self.grains = {}
        self.snapshots = []
        self.snapshot_times = np.zeros(0)
        self.series = None
        self.series_attrs = {}
        self.histogram = {}
        self.profile = {}
        self.contacts = None
        self.force_network = None
        self.correlation = None
        self.units = {}

    @property
    def final(self):
        """The last snapshot (the final state when the config's ``final_snapshot`` is true), or None."""
        return self.snapshots[-1] if self.snapshots else None

    def __repr__(self):
        return "Results(%r, %s grains, %d snapshots, status %s)" % (
            self.path, self.attrs.get("n_grains"), len(self.snapshots), self.attrs.get("run_status"))


def _value(v):
    if isinstance(v, bytes):
        return v.decode("utf-8")
    if isinstance(v, np.generic):
        return v.item()
    return v


def _attrs(obj):
    return {k: _value(v) for k, v in obj.attrs.items() if k != "unit"}


def _group(g, prefix, units):
    """The datasets of a group as arrays, plus its attributes (datasets win on a name clash)."""
    out = _attrs(g)
    for name, ds in g.items():
        if hasattr(ds, "shape"):
            out[name] = ds[()]
            if "unit" in ds.attrs:
                units[prefix + name] = _value(ds.attrs["unit"])
    return out


def load_results(path):
    """Reads results.h5 at ``path`` into a ``Results``. Raises ValueError when the file is not
    ``runout.results/1`` (a newer major schema, or not a runout file)."""
    import h5py

    r = Results()
    r.path = str(path)
    with h5py.File(path, "r") as f:
        schema = _value(f.attrs.get("schema_version", b""))
        if schema != SCHEMA:
            raise ValueError("%s: schema_version %r is not %s" % (path, schema, SCHEMA))
        r.attrs = _attrs(f)
        r.config = json.loads(r.attrs.get("config_json", "{}"))
        r.summary = json.loads(r.attrs.get("summary_json", "{}"))
        if "grains" in f:
            r.grains = _group(f["grains"], "grains/", r.units)
        if "snapshots" in f:
            snaps = f["snapshots"]
            names = sorted(k for k in snaps.keys() if k.isdigit())
            for name in names:
                s = _group(snaps[name], "snapshots/", r.units)
                r.snapshots.append(s)
            r.snapshot_times = np.array([s["t_s"] for s in r.snapshots], dtype=float)
        if "series" in f:
            g = f["series"]
            r.series_attrs = _attrs(g)
            r.series = {k: v for k, v in _group(g, "series/", r.units).items() if k not in r.series_attrs}
        if "runout" in f:
            r.histogram = _group(f["runout"], "runout/", r.units)
        if "profile" in f:
            r.profile = _group(f["profile"], "profile/", r.units)
        for name in ("contacts", "force_network", "correlation"):
            if name in f:
                setattr(r, name, _group(f[name], name + "/", r.units))
    return r
