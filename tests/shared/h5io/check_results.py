#!/usr/bin/env python3
"""Reads DIR/results.h5 strictly by docs/results-format.md (runout.results/1) with h5py: every documented
group, dataset and attribute is present with its dtype and shape, nothing undocumented is there, the values
are sane (finite, positive where they must be, unit quaternions, offsets consistent, surface points equal to
x + R(q) p_body), and they agree with DIR/summary.json and DIR/config.json.

Exit 0 when the file passes, 1 on a failure, 77 (CTest: skipped) without h5py/numpy.
Usage: check_results.py DIR
"""
import json
import math
import pathlib
import sys

try:
    import h5py
    import numpy as np
except ImportError:
    print("h5py/numpy not installed (apt install python3-h5py); skipping", file=sys.stderr)
    sys.exit(77)

F8, I8, U8 = np.dtype("<f8"), np.dtype("<i8"), np.dtype("u1")
STR = "str"

# Root attributes: name -> kind.
ROOT_ATTRS = {
    "schema_version": STR, "config_json": STR, "summary_json": STR, "runout_version": STR,
    "engine_version": STR, "seed": np.dtype("<u8"), "host": STR, "created_at": STR, "run_status": STR,
    "dt_s": F8, "end_time_s": F8, "wall_s": F8, "n_grains": I8, "grain_shape": STR, "units": STR,
}
# Datasets: group -> {name: (dtype, shape with symbols, unit)}.
# Symbols: N grains, V vertices, F faces, R ring entries, T triangles, S snapshots, K/KP bins, M contacts,
# L layers, P pairs, Ts series samples.
GRAINS = {
    "id": (I8, ("N",), "1"), "mass": (F8, ("N",), "kg"), "volume": (F8, ("N",), "m^3"),
    "bound_radius": (F8, ("N",), "m"), "radius": (F8, ("N",), "m"), "inertia": (F8, ("N", 3), "kg m^2"),
}
GRAINS_POLY = {
    "vertex_offset": (I8, ("N+1",), "1"), "vertices": (F8, ("V", 3), "m"), "face_offset": (I8, ("N+1",), "1"),
    "face_vertex_offset": (I8, ("F+1",), "1"), "face_vertices": (I8, ("R",), "1"),
    "surface_points_body": (F8, ("V", 3), "m"), "surface_point_grain": (I8, ("V",), "1"),
    "surface_triangles": (I8, ("T", 3), "1"), "surface_triangle_grain": (I8, ("T",), "1"),
}
SNAPSHOT = {"x": (F8, ("N", 3), "m"), "q": (F8, ("N", 4), "1"), "v": (F8, ("N", 3), "m/s"),
            "omega": (F8, ("N", 3), "1/s")}
SERIES = {k: (F8, ("Ts",), "J") for k in ("ke_trans", "ke_rot", "potential", "elastic", "dissipated_damping",
                                            "dissipated_friction", "dissipated_rolling")}
SERIES.update({"t": (F8, ("Ts",), "s"), "front_radius": (F8, ("Ts",), "m"), "active_contacts": (I8, ("Ts",), "1")})
SERIES_ATTRS = {"count": I8, "has_budget": U8}
BUDGET_ATTRS = {k: F8 for k in ("initial_J", "released_J", "dissipated_J", "max_residual_J", "closure_rel",
                                "damping_fraction", "friction_fraction", "rolling_fraction")}
RUNOUT = {"r": (F8, ("K",), "m"), "P_dm": (F8, ("K",), "1/m"), "count": (I8, ("K",), "1")}
RUNOUT_ATTRS = {"bin_width_m": F8, "threshold": F8, "R_inf_m": F8, "R_i_m": F8, "n_total": I8}
PROFILE = {"r": (F8, ("KP",), "m"), "h": (F8, ("KP",), "m"), "count": (I8, ("KP",), "1")}
CONTACTS = {"i": (I8, ("M",), "1"), "j": (I8, ("M",), "1"), "point": (F8, ("M", 3), "m"),
            "force": (F8, ("M", 3), "N"), "overlap": (F8, ("M",), "m")}
CORRELATION = {"z": (F8, ("KZ",), "m"), "G": (F8, ("KZ",), "1"), "pairs": (I8, ("KZ",), "1")}
CORRELATION_ATTRS = {"t_s": F8, "dt_s": F8, "mean_abs_dz_m": F8, "A": F8, "xi_m": F8, "H_t_m": F8,
                     "xi_over_H_t": F8, "fit_ok": U8}
NETWORK = {"layer_z": (F8, ("L",), "m"), "layer_spanned": (U8, ("L",), "1"), "link_i": (I8, ("P",), "1"),
           "link_j": (I8, ("P",), "1"), "link_force": (F8, ("P",), "N")}
NETWORK_ATTRS = {"t_s": F8, "mean_force_N": F8, "n_links": I8, "n_walls": I8, "n_strong": I8, "h_s_m": F8,
                 "strong_top_m": F8, "H_t_m": F8, "ok": U8, "message": STR}

failures = []


def fail(msg):
    failures.append(msg)


def check_attrs(obj, spec, path, exact=True):
    names = set(obj.attrs.keys())
    for name, kind in spec.items():
        if name not in names:
            fail(f"{path}: missing attribute {name}")
            continue
        value = obj.attrs[name]
        if kind == STR:
            if not isinstance(value, str):
                fail(f"{path}@{name}: expected a variable-length UTF-8 string, got {type(value).__name__}")
            continue
        dtype = obj.attrs.get_id(name).dtype
        if dtype != kind or obj.attrs.get_id(name).shape != ():
            fail(f"{path}@{name}: expected scalar {kind}, got {dtype} {obj.attrs.get_id(name).shape}")
        elif kind == F8 and not math.isfinite(float(value)):
            fail(f"{path}@{name}: not finite ({value})")
    if exact and names - set(spec):
        fail(f"{path}: undocumented attributes {sorted(names - set(spec))}")


def check_datasets(group, spec, path, sizes, exact=True):
    """Checks dtype, shape (binding unknown symbols into `sizes`), unit attribute; returns arrays."""
    out = {}
    for name, (dtype, shape, unit) in spec.items():
        if name not in group:
            fail(f"{path}/{name}: missing")
            continue
        d = group[name]
        if not isinstance(d, h5py.Dataset):
            fail(f"{path}/{name}: not a dataset")
            continue
        if d.dtype != dtype:
            fail(f"{path}/{name}: dtype {d.dtype}, expected {dtype}")
        if len(d.shape) != len(shape):
            fail(f"{path}/{name}: shape {d.shape}, expected rank {len(shape)}")
            continue
        for axis, sym in enumerate(shape):
            if isinstance(sym, int):
                want = sym
            elif sym.endswith("+1"):
                base = sym[:-2]
                if base not in sizes:
                    sizes[base] = d.shape[axis] - 1
                want = sizes[base] + 1
            else:
                want = sizes.setdefault(sym, d.shape[axis])
            if d.shape[axis] != want:
                fail(f"{path}/{name}: axis {axis} is {d.shape[axis]}, expected {sym} = {want}")
        if d.attrs.get("unit") != unit:
            fail(f"{path}/{name}: unit {d.attrs.get('unit')!r}, expected {unit!r}")
        data = d[()]
        if d.dtype.kind == "f" and data.size and not np.all(np.isfinite(data)):
            fail(f"{path}/{name}: non-finite values")
        out[name] = data
    if exact:
        extra = set(group.keys()) - set(spec)
        if extra:
            fail(f"{path}: undocumented members {sorted(extra)}")
    return out


def rotation(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    folder = pathlib.Path(sys.argv[1])
    summary = json.loads((folder / "summary.json").read_text())
    config = json.loads((folder / "config.json").read_text())
    with h5py.File(folder / "results.h5", "r") as f:
        check_attrs(f, ROOT_ATTRS, "/")
        if f.attrs.get("schema_version") != "runout.results/1":
            fail(f"/@schema_version is {f.attrs.get('schema_version')!r}")
        if json.loads(f.attrs["config_json"]) != config:
            fail("/@config_json differs from config.json")
        if f.attrs["config_json"] != (folder / "config.json").read_text():
            fail("/@config_json is not the canonical text of config.json")
        stored_summary = json.loads(f.attrs["summary_json"])
        for key in ("status", "runout", "R_inf_m", "n_grains", "alpha_eff", "diagnostics", "runout_histogram"):
            if stored_summary.get(key) != summary.get(key):
                fail(f"/@summary_json[{key}] differs from summary.json")
        if int(f.attrs["seed"]) != config["seed"]:
            fail("/@seed differs from the config's seed")
        if f.attrs["run_status"] != summary["status"]:
            fail("/@run_status differs from summary.json status")
        if f.attrs["units"] != "SI":
            fail("/@units is not SI")
        n = int(f.attrs["n_grains"])
        if n != summary["n_grains"]:
            fail(f"/@n_grains {n} != summary n_grains {summary['n_grains']}")
        shape = f.attrs["grain_shape"]
        want_shape = "sphere" if config["grain_model"] == "sphere" else "sphero_polyhedron"
        if shape != want_shape:
            fail(f"/@grain_shape {shape!r}, expected {want_shape!r}")
        if not (f.attrs["dt_s"] > 0 and f.attrs["end_time_s"] >= 0 and f.attrs["wall_s"] >= 0):
            fail("/@dt_s, end_time_s or wall_s out of range")

        wanted = {"grains", "snapshots", "runout", "profile"}
        if config["series_interval_s"] > 0:
            wanted.add("series")
        end = float(f.attrs["end_time_s"])
        if 0 <= config["contact_snapshot_s"] <= end:
            wanted.add("contacts")
            wanted.add("force_network")
        if 0 <= config["correlation_t_s"] <= end:
            wanted.add("correlation")
        if config.get("floor", "flat") == "rough":  # the canonical config names the floor only when rough
            wanted.add("floor")
        if set(f.keys()) != wanted:
            fail(f"/: groups {sorted(f.keys())}, expected {sorted(wanted)}")

        sizes = {"N": n}
        g = f["grains"]
        check_attrs(g, {"shape": STR, "count": I8}, "/grains")
        if g.attrs["shape"] != shape or g.attrs["count"] != n:
            fail("/grains@shape or @count disagree with the root")
        spec = dict(GRAINS)
        if shape == "sphero_polyhedron":
            spec.update(GRAINS_POLY)
        gr = check_datasets(g, spec, "/grains", sizes)
        if "id" in gr and not np.array_equal(gr["id"], np.arange(n)):
            fail("/grains/id is not 0..N-1")
        for name in ("mass", "volume", "bound_radius", "radius"):
            if name in gr and not np.all(gr[name] > 0):
                fail(f"/grains/{name}: not all positive")
        if "inertia" in gr and not np.all(gr["inertia"] > 0):
            fail("/grains/inertia: not all positive")
        if "mass" in gr and "volume" in gr:
            rho = gr["mass"] / gr["volume"]
            if not np.allclose(rho, config["density_kg_m3"], rtol=0.05):
                fail(f"/grains: mass/volume {rho.min()}..{rho.max()} is not the density {config['density_kg_m3']}")
        if shape == "sphere" and "radius" in gr and not np.allclose(gr["radius"], gr["bound_radius"]):
            fail("/grains: a sphere's bound radius is its radius")
        if shape == "sphero_polyhedron" and "vertex_offset" in gr:
            vo, fo, fvo, fv = gr["vertex_offset"], gr["face_offset"], gr["face_vertex_offset"], gr["face_vertices"]
            if vo[0] != 0 or vo[-1] != sizes["V"] or np.any(np.diff(vo) < 4):
                fail("/grains/vertex_offset: not 0..V with >= 4 vertices per grain")
            if fo[0] != 0 or fo[-1] != sizes["F"] or np.any(np.diff(fo) < 4):
                fail("/grains/face_offset: not 0..F with >= 4 faces per grain")
            if fvo[0] != 0 or fvo[-1] != len(fv) or np.any(np.diff(fvo) < 3):
                fail("/grains/face_vertex_offset: not 0..R with >= 3 vertices per face")
            for k in range(n):
                ring = fv[fvo[fo[k]]:fvo[fo[k + 1]]]
                if ring.size and (ring.min() < vo[k] or ring.max() >= vo[k + 1]):
                    fail(f"/grains/face_vertices: grain {k} names a vertex of another grain")
                    break
            verts = gr["vertices"]
            for k in range(n):
                r = np.linalg.norm(verts[vo[k]:vo[k + 1]], axis=1).max() + gr["radius"][k]
                if r > gr["bound_radius"][k] * (1 + 1e-9):
                    fail(f"/grains: grain {k} reaches {r} beyond its bound radius {gr['bound_radius'][k]}")
                    break
            tri, tri_grain, pt_grain = gr["surface_triangles"], gr["surface_triangle_grain"], gr["surface_point_grain"]
            if tri.size and (tri.min() < 0 or tri.max() >= sizes["V"]):
                fail("/grains/surface_triangles: index out of range")
            if not np.array_equal(pt_grain[tri[:, 0]], tri_grain):
                fail("/grains/surface_triangle_grain: not the grain of the triangle's points")
            expected_tris = int(np.sum(np.diff(fvo) - 2))
            if sizes["T"] != expected_tris:
                fail(f"/grains/surface_triangles: {sizes['T']} triangles, expected {expected_tris} (fans)")
            offset = np.linalg.norm(gr["surface_points_body"] - verts, axis=1)
            rs = gr["radius"][pt_grain]
            if np.any(offset < rs * (1 - 1e-9)) or np.any(offset > 4 * rs * (1 + 1e-9)):
                fail("/grains/surface_points_body: not moved out by r_s..4 r_s from the core vertices")

        s = f["snapshots"]
        check_attrs(s, {"count": I8}, "/snapshots")
        count = int(s.attrs["count"])
        want = len([t for t in config["snapshot_times_s"] if t <= end]) + (1 if config["final_snapshot"] else 0)
        if count != want:
            fail(f"/snapshots@count {count}, expected {want}")
        names = sorted(k for k in s.keys() if k != "t")
        if names != [f"{k:04d}" for k in range(count)]:
            fail(f"/snapshots: groups {names}")
        ts = check_datasets(s, {"t": (F8, ("S",), "s")}, "/snapshots", {"S": count}, exact=False).get("t")
        if ts is not None and count and np.any(np.diff(ts) < 0):
            fail("/snapshots/t not in time order")
        for k in range(count):
            path = f"/snapshots/{k:04d}"
            snap = s[f"{k:04d}"]
            check_attrs(snap, {"t_s": F8}, path)
            if ts is not None and snap.attrs["t_s"] != ts[k]:
                fail(f"{path}@t_s differs from /snapshots/t[{k}]")
            spec = dict(SNAPSHOT)
            if shape == "sphero_polyhedron":
                spec["surface_points"] = (F8, ("V", 3), "m")
            sd = check_datasets(snap, spec, path, dict(sizes))
            if "q" in sd and not np.allclose(np.linalg.norm(sd["q"], axis=1), 1.0, atol=1e-9):
                fail(f"{path}/q: not unit quaternions")
            if "x" in sd and np.any(sd["x"][:, 2] < -0.01):
                fail(f"{path}/x: a grain below the floor")
            if "surface_points" in sd and "x" in sd:
                body, grain = gr["surface_points_body"], gr["surface_point_grain"]
                world = np.array([sd["x"][grain[v]] + rotation(sd["q"][grain[v]]) @ body[v] for v in range(len(body))])
                if not np.allclose(world, sd["surface_points"], rtol=0, atol=1e-12):
                    fail(f"{path}/surface_points: not x + R(q) surface_points_body")
        if config["final_snapshot"] and count and ts is not None and abs(ts[-1] - end) > 1e-9:
            fail(f"/snapshots: the last one is at {ts[-1]}, not the end time {end}")
        for k, t in enumerate([t for t in config["snapshot_times_s"] if t <= end]):
            if ts is not None and abs(ts[k] - t) > 1e-3:
                fail(f"/snapshots/t[{k}] = {ts[k]}, asked for {t}")

        if "series" in f:
            ser = f["series"]
            has_budget = bool(ser.attrs.get("has_budget", 0))
            check_attrs(ser, {**SERIES_ATTRS, **(BUDGET_ATTRS if has_budget else {})}, "/series")
            sv = check_datasets(ser, SERIES, "/series", {})
            if "t" in sv:
                if ser.attrs["count"] != len(sv["t"]) or len(sv["t"]) < 2:
                    fail("/series@count is not the number of samples (or fewer than 2)")
                if np.any(np.diff(sv["t"]) <= 0):
                    fail("/series/t not strictly increasing")
                dt = np.diff(sv["t"])
                if dt.size and abs(np.median(dt) - config["series_interval_s"]) > 1e-3:
                    fail(f"/series/t spacing {np.median(dt)} is not series_interval_s")
            for name in ("ke_trans", "ke_rot", "elastic", "dissipated_damping", "dissipated_friction",
                         "dissipated_rolling", "front_radius"):
                if name in sv and np.any(sv[name] < -1e-15):
                    fail(f"/series/{name}: negative")
            for name in ("dissipated_damping", "dissipated_friction", "dissipated_rolling"):
                if name in sv and np.any(np.diff(sv[name]) < -1e-12):
                    fail(f"/series/{name}: a cumulative counter decreases")
            if "active_contacts" in sv and np.any(sv["active_contacts"] < 0):
                fail("/series/active_contacts: negative")
            energy = summary["diagnostics"].get("energy")
            if has_budget:
                if energy is None:
                    fail("/series has a budget but summary.json has no diagnostics.energy")
                else:
                    for key in ("released_J", "dissipated_J", "closure_rel", "damping_fraction",
                                "friction_fraction", "rolling_fraction"):
                        if ser.attrs[key] != energy[key]:
                            fail(f"/series@{key} {ser.attrs[key]} != summary {energy[key]}")
                    shares = ser.attrs["damping_fraction"] + ser.attrs["friction_fraction"] + ser.attrs["rolling_fraction"]
                    if ser.attrs["dissipated_J"] > 0 and abs(shares - 1) > 1e-9:
                        fail(f"/series: dissipation fractions sum to {shares}")
                    if "potential" in sv and abs(ser.attrs["released_J"] - (sv["potential"][0] - sv["potential"][-1])) > 1e-12:
                        fail("/series@released_J is not potential[0] - potential[-1]")

        ro = f["runout"]
        check_attrs(ro, RUNOUT_ATTRS, "/runout")
        rv = check_datasets(ro, RUNOUT, "/runout", {})
        bin_w = config["runout_bin_rel"] * config["d_m"]
        if abs(ro.attrs["bin_width_m"] - bin_w) > 1e-15 or ro.attrs["threshold"] != config["runout_threshold"]:
            fail("/runout@bin_width_m or @threshold is not the configured rule")
        if ro.attrs["R_inf_m"] != summary["R_inf_m"] or ro.attrs["R_i_m"] != config["R_i_m"]:
            fail("/runout@R_inf_m or @R_i_m disagrees with summary/config")
        if "count" in rv:
            if rv["count"].sum() != n or ro.attrs["n_total"] != n:
                fail(f"/runout/count sums to {rv['count'].sum()}, not N = {n}")
            if not np.allclose(rv["r"], (np.arange(len(rv["r"])) + 0.5) * bin_w):
                fail("/runout/r: not the bin centres (k + 1/2) dr")
            if np.any(rv["P_dm"] < 0):
                fail("/runout/P_dm negative")
            if list(rv["r"]) != summary["runout_histogram"]["r_m"] or list(rv["P_dm"]) != summary["runout_histogram"]["P_dm"]:
                fail("/runout differs from summary.json runout_histogram")
            pmax = rv["P_dm"].max() if len(rv["P_dm"]) else 0
            above = rv["r"][rv["P_dm"] >= ro.attrs["threshold"] * pmax]
            if len(above) and abs(above.max() - ro.attrs["R_inf_m"]) > 1e-12:
                fail(f"/runout@R_inf_m {ro.attrs['R_inf_m']} is not the outermost bin above threshold ({above.max()})")

        pr = f["profile"]
        check_attrs(pr, {"bin_width_m": F8}, "/profile")
        pv = check_datasets(pr, PROFILE, "/profile", {})
        if abs(pr.attrs["bin_width_m"] - bin_w) > 1e-15:
            fail("/profile@bin_width_m is not the run-out bin width")
        if "h" in pv:
            if np.any(pv["h"] < 0) or (len(pv["h"]) and abs(pv["h"].max() - summary["H_inf_m"]) > 0.5 * config["d_m"]):
                fail(f"/profile/h: negative or its maximum {pv['h'].max()} far from H_inf_m {summary['H_inf_m']}")
            if pv["count"].sum() != n:
                fail("/profile/count does not sum to N")
            if list(pv["r"]) != summary["profile"]["r_m"] or list(pv["h"]) != summary["profile"]["h_m"]:
                fail("/profile differs from summary.json profile")

        if "contacts" in f:
            c = f["contacts"]
            check_attrs(c, {"t_s": F8, "count": I8}, "/contacts")
            cv = check_datasets(c, CONTACTS, "/contacts", {})
            if abs(c.attrs["t_s"] - config["contact_snapshot_s"]) > 1e-3:
                fail(f"/contacts@t_s {c.attrs['t_s']}, asked for {config['contact_snapshot_s']}")
            if "i" in cv:
                if c.attrs["count"] != len(cv["i"]) or len(cv["i"]) == 0:
                    fail("/contacts: count mismatch or no contact at all")
                if np.any(cv["i"] < 0) or np.any(cv["i"] >= n) or np.any(cv["j"] >= n) or np.any(cv["j"] < -2):
                    fail("/contacts/i or j out of range")
                if np.any(cv["overlap"] < 0):
                    fail("/contacts/overlap negative")
        if "force_network" in f:
            fn = f["force_network"]
            check_attrs(fn, NETWORK_ATTRS, "/force_network")
            nv = check_datasets(fn, NETWORK, "/force_network", {})
            d = summary["diagnostics"].get("force_network")
            if d is None:
                fail("/force_network present but summary.json has no diagnostics.force_network")
            else:
                for key in ("t_s", "mean_force_N", "n_links", "n_strong", "h_s_m", "strong_top_m", "H_t_m"):
                    if fn.attrs[key] != d[key]:
                        fail(f"/force_network@{key} {fn.attrs[key]} != summary {d[key]}")
            if "link_force" in nv:
                if fn.attrs["n_links"] != int(np.sum(nv["link_force"] > 0)):
                    fail("/force_network@n_links is not the number of pairs with force > 0")
                if fn.attrs["n_links"] and abs(nv["link_force"][nv["link_force"] > 0].mean() - fn.attrs["mean_force_N"]) > 1e-12 * max(1.0, fn.attrs["mean_force_N"]):
                    fail("/force_network@mean_force_N is not the mean pair force")
                if fn.attrs["n_strong"] != int(np.sum(nv["link_force"] > fn.attrs["mean_force_N"])):
                    fail("/force_network@n_strong is not the number of pairs above the mean")
                if np.any(nv["link_i"] >= nv["link_j"]) or np.any(nv["link_i"] < 0) or np.any(nv["link_j"] >= n):
                    fail("/force_network/link_i < link_j within [0, N) violated")
                if fn.attrs["h_s_m"] < 0 or fn.attrs["h_s_m"] > fn.attrs["H_t_m"] + 1e-12:
                    fail("/force_network@h_s_m outside [0, H_t]")
        if "correlation" in f:
            co = f["correlation"]
            check_attrs(co, CORRELATION_ATTRS, "/correlation")
            zv = check_datasets(co, CORRELATION, "/correlation", {})
            d = summary["diagnostics"].get("correlation")
            if d is None:
                fail("/correlation present but summary.json has no diagnostics.correlation")
            else:
                for key in ("t_s", "xi_m", "A", "H_t_m", "xi_over_H_t"):
                    if d[key] is not None and co.attrs[key] != d[key]:
                        fail(f"/correlation@{key} {co.attrs[key]} != summary {d[key]}")
                if bool(co.attrs["fit_ok"]) != d["ok"]:
                    fail("/correlation@fit_ok != summary ok")
            if "z" in zv:
                if not np.allclose(zv["z"], config["d_m"] * (np.arange(len(zv["z"])) + 1)):
                    fail("/correlation/z: not k d, k = 1..K")
                if np.any(zv["pairs"] < 0) or zv["pairs"].sum() == 0:
                    fail("/correlation/pairs: negative or no pair at all")
            if abs(co.attrs["t_s"] - config["correlation_t_s"]) > 1e-3:
                fail(f"/correlation@t_s {co.attrs['t_s']}, asked for {config['correlation_t_s']}")
            if co.attrs["dt_s"] != f.attrs["dt_s"]:
                fail("/correlation@dt_s is not the solver time step")
            if not (0 < co.attrs["H_t_m"] <= config["H_i_m"] * 1.5):
                fail(f"/correlation@H_t_m {co.attrs['H_t_m']} implausible for H_i {config['H_i_m']}")

        if "floor" in f:  # the rough floor's fixed layer (docs/results-format.md, "/floor")
            fl = f["floor"]
            if fl.attrs["kind"] != "rough":
                fail(f"/floor@kind {fl.attrs['kind']!r}, expected 'rough'")
            count = int(fl.attrs["count"])
            if count != summary["build"]["n_fixed"]:
                fail(f"/floor@count {count} != summary build.n_fixed {summary['build']['n_fixed']}")
            if fl.attrs["extent_m"] != summary["build"]["floor_extent_m"]:
                fail("/floor@extent_m != summary build.floor_extent_m")
            x = fl["x"][()]
            r = fl["radius"][()]
            if x.shape != (count, 3) or r.shape != (count,):
                fail(f"/floor/x {x.shape}, /floor/radius {r.shape}, expected ({count}, 3), ({count},)")
            else:
                if not np.all(r == config["d_m"] / 2):
                    fail("/floor/radius: not d_m / 2")
                if not np.all(x[:, 2] == -r):
                    fail("/floor/x: the tops are not at z = 0")
                if np.any(np.hypot(x[:, 0], x[:, 1]) > fl.attrs["extent_m"]):
                    fail("/floor/x: a site outside extent_m")
                # Hexagonal close packing: every site's nearest neighbour is one diameter away.
                sample = x[:: max(1, count // 50)]
                dist = np.sqrt(((sample[:, None, :] - x[None, :, :]) ** 2).sum(axis=2))
                dist[dist == 0] = np.inf
                if not np.allclose(dist.min(axis=1), 2 * r[0], rtol=1e-12):
                    fail("/floor/x: nearest-neighbour distance is not the sphere diameter")

    for msg in failures:
        print(msg, file=sys.stderr)
    print(f"{folder / 'results.h5'}: {'FAILED (' + str(len(failures)) + ')' if failures else 'ok'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
