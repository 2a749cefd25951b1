#!/usr/bin/env python3
"""Checks DIR/results.xdmf against DIR/results.h5 (docs/results-format.md, "ParaView"):

1. with xml.etree and h5py: the document is XDMF 2 with a temporal collection "grains" (and "surfaces" for
   sphero-polyhedra) holding one Uniform grid per snapshot at the snapshot's time; every HDF DataItem names
   a dataset of results.h5 whose shape is the item's Dimensions and whose dtype its NumberType/Precision;
   topology sizes match the datasets;
2. when pvpython (ParaView) is installed: opens the file with ParaView's XDMF Reader (XDMFReader) offscreen,
   and at every time step checks the number of points and cells of each block and the point/cell arrays.
   Without pvpython this part is skipped (the CI machine need not have ParaView).

Exit 0 on success, 1 on a failure, 77 (CTest: skipped) without h5py.
Usage: check_xdmf.py DIR        (run by python3)
       pvpython check_xdmf.py --paraview FILE.xdmf EXPECTED.json   (run by part 1 itself)
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET


def paraview_check(xdmf, expected_path):
    """Runs inside pvpython. Prints one line per failure; exit 1 when any."""
    from paraview import simple  # noqa: E402 (only importable under pvpython)
    from paraview import servermanager

    expected = json.loads(pathlib.Path(expected_path).read_text())
    reader = simple.XDMFReader(FileNames=[xdmf])
    reader.UpdatePipelineInformation()
    failures = []
    times = list(reader.TimestepValues) if reader.TimestepValues else []
    if hasattr(times, "__len__") and len(times) != len(expected["times"]):
        failures.append(f"ParaView sees {len(times)} time steps, expected {len(expected['times'])}")
    for k, t in enumerate(expected["times"]):
        reader.UpdatePipeline(t)
        data = servermanager.Fetch(reader)
        blocks = {}
        if data.IsA("vtkCompositeDataSet"):  # several top-level grids: one block each, by grid name
            it = data.NewIterator()
            it.InitTraversal()
            while not it.IsDoneWithTraversal():
                name = it.GetCurrentMetaData().Get(data.NAME()) if it.GetCurrentMetaData() else "?"
                blocks[name] = it.GetCurrentDataObject()
                it.GoToNextItem()
        else:  # a single grid (spheres) comes out as the data set itself
            blocks[next(iter(expected["grids"]))] = data
        for grid, want in expected["grids"].items():
            block = blocks.get(grid)
            if block is None:
                failures.append(f"t={t}: no block {grid!r} (blocks: {sorted(blocks)})")
                continue
            if block.GetNumberOfPoints() != want["points"]:
                failures.append(f"t={t} {grid}: {block.GetNumberOfPoints()} points, expected {want['points']}")
            if block.GetNumberOfCells() != want["cells"]:
                failures.append(f"t={t} {grid}: {block.GetNumberOfCells()} cells, expected {want['cells']}")
            pd = block.GetPointData()
            names = sorted(pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays()))
            if names != sorted(want["point_arrays"]):
                failures.append(f"t={t} {grid}: point arrays {names}, expected {sorted(want['point_arrays'])}")
            cd = block.GetCellData()
            names = sorted(cd.GetArrayName(i) for i in range(cd.GetNumberOfArrays()))
            if names != sorted(want["cell_arrays"]):
                failures.append(f"t={t} {grid}: cell arrays {names}, expected {sorted(want['cell_arrays'])}")
            if grid == "grains":
                bounds = block.GetBounds()
                lo, hi = expected["x_bounds"][k]
                got = [bounds[0], bounds[2], bounds[4]], [bounds[1], bounds[3], bounds[5]]
                if any(abs(a - b) > 1e-9 for a, b in zip(got[0] + got[1], lo + hi)):
                    failures.append(f"t={t} grains: bounds {got}, expected {lo, hi}")
            if grid == "grains" and pd.GetArray("velocity") is not None and pd.GetArray("velocity").GetNumberOfComponents() != 3:
                failures.append(f"t={t}: velocity is not a 3-vector")
    for f in failures:
        print(f)
    print(f"ParaView XDMFReader: {len(expected['times'])} time steps, {'FAILED' if failures else 'ok'}")
    return 1 if failures else 0


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--paraview":
        return paraview_check(sys.argv[2], sys.argv[3])
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        import h5py
        import numpy as np
    except ImportError:
        print("h5py/numpy not installed (apt install python3-h5py); skipping", file=sys.stderr)
        return 77
    folder = pathlib.Path(sys.argv[1])
    xdmf = folder / "results.xdmf"
    failures = []
    root = ET.parse(xdmf).getroot()
    if root.tag != "Xdmf" or root.get("Version") != "2.0":
        failures.append(f"root element {root.tag} version {root.get('Version')}")
    domain = root.find("Domain")
    with h5py.File(folder / "results.h5", "r") as f:
        n = int(f.attrs["n_grains"])
        poly = f.attrs["grain_shape"] == "sphero_polyhedron"
        times = [float(f[f"snapshots/{k:04d}"].attrs["t_s"]) for k in range(int(f["snapshots"].attrs["count"]))]
        grids = {g.get("Name"): g for g in domain.findall("Grid")}
        want = {"grains", "surfaces"} if poly else {"grains"}
        if "floor" in f:  # the rough floor: one static grid beside the temporal ones
            want.add("floor")
        if set(grids) != want:
            failures.append(f"top-level grids {sorted(grids)}, expected {sorted(want)}")
        dtype_of = {("Float", "8"): np.dtype("<f8"), ("Int", "8"): np.dtype("<i8")}
        n_items = 0
        for name, grid in grids.items():
            if name == "floor":
                nf = int(f["floor"].attrs["count"])
                topo = grid.find("Topology")
                if grid.get("GridType") != "Uniform" or grid.find("Time") is not None:
                    failures.append("grid floor: not a Uniform grid without a time")
                if topo.get("TopologyType") != "Polyvertex" or int(topo.get("NumberOfElements")) != nf:
                    failures.append(f"floor: topology {topo.get('TopologyType')} x {topo.get('NumberOfElements')}")
                for item in grid.iter("DataItem"):
                    n_items += 1
                    _, _, path = item.text.strip().partition(":")
                    dims = tuple(int(x) for x in item.get("Dimensions").split())
                    if path not in f or f[path].shape != dims:
                        failures.append(f"floor: {path} missing or not of shape {dims}")
                if sorted(a.get("Name") for a in grid.findall("Attribute")) != ["radius"]:
                    failures.append("floor: attributes are not [radius]")
                continue
            if grid.get("GridType") != "Collection" or grid.get("CollectionType") != "Temporal":
                failures.append(f"grid {name}: not a temporal collection")
            steps = grid.findall("Grid")
            if len(steps) != len(times):
                failures.append(f"grid {name}: {len(steps)} steps for {len(times)} snapshots")
            for k, step in enumerate(steps):
                t = float(step.find("Time").get("Value"))
                if k < len(times) and t != times[k]:
                    failures.append(f"{name}[{k}]: Time {t} != snapshot t_s {times[k]}")
                for item in step.iter("DataItem"):
                    n_items += 1
                    if item.get("Format") != "HDF":
                        failures.append(f"{name}[{k}]: DataItem not HDF")
                        continue
                    file_name, _, path = item.text.strip().partition(":")
                    if file_name != "results.h5":
                        failures.append(f"{name}[{k}]: refers to {file_name}, not results.h5 beside it")
                    if path not in f:
                        failures.append(f"{name}[{k}]: {path} is not in results.h5")
                        continue
                    d = f[path]
                    dims = tuple(int(x) for x in item.get("Dimensions").split())
                    if d.shape != dims:
                        failures.append(f"{name}[{k}]: {path} has shape {d.shape}, DataItem says {dims}")
                    key = (item.get("NumberType"), item.get("Precision"))
                    if dtype_of.get(key) != d.dtype:
                        failures.append(f"{name}[{k}]: {path} is {d.dtype}, DataItem says {key}")
                topo = step.find("Topology")
                count = int(topo.get("NumberOfElements"))
                if name == "grains":
                    if topo.get("TopologyType") != "Polyvertex" or count != n:
                        failures.append(f"grains[{k}]: topology {topo.get('TopologyType')} x {count}")
                    if not step.find("Geometry/DataItem").text.strip().endswith(f"/snapshots/{k:04d}/x"):
                        failures.append(f"grains[{k}]: geometry is not /snapshots/{k:04d}/x")
                else:
                    if topo.get("TopologyType") != "Triangle" or count != f["grains/surface_triangles"].shape[0]:
                        failures.append(f"surfaces[{k}]: topology {topo.get('TopologyType')} x {count}")
                attrs = sorted(a.get("Name") for a in step.findall("Attribute"))
                want_attrs = (["angular_velocity", "id", "mass", "radius", "velocity"] if name == "grains"
                              else ["grain_id", "point_grain_id"])
                if attrs != want_attrs:
                    failures.append(f"{name}[{k}]: attributes {attrs}")
        expected = {"times": times, "grids": {
            "grains": {"points": n, "cells": n, "point_arrays": ["angular_velocity", "id", "mass", "radius", "velocity"],
                       "cell_arrays": []}},
            "x_bounds": [[list(f[f"snapshots/{k:04d}/x"][()].min(axis=0)), list(f[f"snapshots/{k:04d}/x"][()].max(axis=0))]
                         for k in range(len(times))]}
        if "floor" in f:
            nf = int(f["floor"].attrs["count"])
            expected["grids"]["floor"] = {"points": nf, "cells": nf, "point_arrays": ["radius"], "cell_arrays": []}
        if poly:
            expected["grids"]["surfaces"] = {"points": f["grains/surface_points_body"].shape[0],
                                             "cells": f["grains/surface_triangles"].shape[0],
                                             "point_arrays": ["point_grain_id"], "cell_arrays": ["grain_id"]}
    print(f"{xdmf}: {n_items} data items checked against results.h5")

    pvpython = shutil.which("pvpython")
    if not failures and pvpython and times:
        with tempfile.TemporaryDirectory() as tmp:
            exp = pathlib.Path(tmp) / "expected.json"
            exp.write_text(json.dumps(expected))
            env = dict(os.environ, PYTHONPATH="")  # pvpython's own modules, not a venv's
            run = subprocess.run([pvpython, "--force-offscreen-rendering", __file__, "--paraview", str(xdmf), str(exp)],
                                 capture_output=True, text=True, timeout=100, env=env)
            out = run.stdout.strip()
            print(out)
            if run.returncode != 0:
                failures.append(f"pvpython exit {run.returncode}: {run.stderr.strip()[-2000:]}")
    elif not pvpython:
        print("pvpython not found: ParaView part skipped")

    for msg in failures:
        print(msg, file=sys.stderr)
    print(f"{xdmf}: {'FAILED' if failures else 'ok'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
