"""Benchmark 9: peak memory of a recorded practitioner's run, the recording streamed to netCDF or kept in memory.

A real-size synthetic case, as a practitioner brings it: the DEM of
``examples.mountain_path`` (439 x 517 nodes at 5 m, a concave slope with a
gully into a run-out zone, nodata margins) written as an ESRI ASCII file with
a UTM .prj and read with ``load_dem``; a release of 1 m (measured vertically)
on its 16 000 highest core nodes; Voellmy friction (mu 0.155, xi 4000 m/s2),
density 200 kg/m3; a snapshot every second for at most 150 s (151 snapshots
if the flow has not stopped). Each mode runs in a fresh child process, which
reports its peak resident memory (VmHWM of /proc/self/status) after building
the component, after the run and after the file is written:

- stream: ``Recorder(flow, interval=1, path=...)``; the file is complete when
  ``run`` returns;
- memory: ``Recorder(flow, interval=1)`` then ``to_netcdf`` (as before).

The figures also give the size of the snapshots in memory (3 float64 arrays
per snapshot) and of the netCDF files. Linux only (/proc). Usage:
    python benchmarks/recorder_memory.py [--rows 439] [--cols 517] [--cell 5] [--release-nodes 16000]
        [--interval 1] [--duration 150]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def _vm(key):
    """A memory figure of this process from /proc/self/status (MB), e.g. VmHWM (peak resident) or VmRSS."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1]) / 1024.0  # kB
    return math.nan


def write_dem(path, rows, cols, cell):
    """The mountain path's DEM as an ESRI ASCII file at ``path`` (nodata -9999), with a UTM zone 32N .prj."""
    from landlab import RasterModelGrid

    from landlab_avalanche.examples import mountain_path
    from landlab_avalanche.io import write_raster

    grid = RasterModelGrid((rows, cols), xy_spacing=cell, xy_of_lower_left=(650000.0, 5200000.0))
    grid.at_grid["crs__wkt"] = "EPSG:32632"
    write_raster(grid, mountain_path(shape=(rows, cols), cell_size=cell).ravel(), path, fmt="asc")
    return path


def practitioner_case(dem, release_nodes):
    """The grid of ``dem`` (load_dem) with 1 m, measured vertically, on its ``release_nodes`` highest core nodes."""
    import numpy as np

    from landlab_avalanche.io import load_dem, release_from_mask

    grid = load_dem(dem)
    z = grid.at_node["topographic__elevation"]
    core = grid.core_nodes
    mask = np.zeros(grid.number_of_nodes, dtype=bool)
    mask[core[np.argsort(-z[core], kind="stable")[:release_nodes]]] = True
    release_from_mask(grid, mask, 1.0, measured="vertical")
    return grid


def _child(mode, dem, release_nodes, interval, duration, path):
    start = time.perf_counter()
    import netCDF4  # noqa: F401  (both modes write with it: its libraries count before the recording)

    from landlab_avalanche import AvalancheFlow
    from landlab_avalanche.io import Recorder

    grid = practitioner_case(dem, release_nodes)
    flow = AvalancheFlow(grid, basal_friction="voellmy", voellmy_mu=0.155, voellmy_xi=4000.0, density=200.0)
    released = int((grid.at_node["avalanche__flow_depth"] > 0.0).sum())
    built = _vm("VmHWM")
    began = time.perf_counter()
    recorder = Recorder(flow, interval=interval, path=path if mode == "stream" else None)
    run = recorder.run(duration, until_stopped=True)
    ran = time.perf_counter()
    after_run = _vm("VmHWM")
    if mode == "memory":
        recorder.to_netcdf(path)
    written = time.perf_counter()
    print(json.dumps({
        "nodes": grid.number_of_nodes, "released_nodes": released, "snapshots": int(recorder.times.size),
        "run": run, "stop_reason": recorder.stop_reason, "substeps": flow.number_of_substeps,
        "hwm_built": built, "hwm_after_run": after_run, "hwm_after_file": _vm("VmHWM"), "rss_end": _vm("VmRSS"),
        "wall_run": ran - began, "wall_file": written - ran, "wall_process": written - start,
        "file_mb": os.path.getsize(path) / 1e6,
    }))


def _run_child(mode, args, dem, path):
    out = subprocess.run(
        [sys.executable, os.path.join(HERE, "recorder_memory.py"), "--child", mode, "--dem", dem,
         "--release-nodes", str(args.release_nodes),
         "--interval", str(args.interval), "--duration", str(args.duration), "--path", path],
        check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=439)
    parser.add_argument("--cols", type=int, default=517)
    parser.add_argument("--cell", type=float, default=5.0)
    parser.add_argument("--release-nodes", type=int, default=16000, help="the highest data nodes released")
    parser.add_argument("--interval", type=float, default=1.0, help="model seconds between snapshots")
    parser.add_argument("--duration", type=float, default=150.0, help="longest run (s); it ends if the flow stops")
    parser.add_argument("--child", choices=("stream", "memory"), help=argparse.SUPPRESS)
    parser.add_argument("--dem", help=argparse.SUPPRESS)
    parser.add_argument("--path", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _child(args.child, args.dem, args.release_nodes, args.interval, args.duration, args.path)
        return None
    from _common import machine, table

    print(f"machine: {machine()}")
    with tempfile.TemporaryDirectory() as folder:
        dem = write_dem(os.path.join(folder, "dem.asc"), args.rows, args.cols, args.cell)
        figures = {mode: _run_child(mode, args, dem, os.path.join(folder, f"{mode}.nc"))
                   for mode in ("stream", "memory")}
    first = figures["stream"]
    snapshot_mb = 3 * first["nodes"] * 8 / 1e6
    print(f"\n{first['nodes']} nodes at {args.cell:g} m, {first['released_nodes']} released, "
          f"{first['snapshots']} snapshots every {args.interval:g} s over {first['run']:.1f} s "
          f"({first['stop_reason']}, {first['substeps']} sub-steps); one snapshot is {snapshot_mb:.2f} MB, "
          f"all of them {snapshot_mb * first['snapshots']:.0f} MB")
    rows = []
    for mode, f in figures.items():
        rows.append((mode, f["hwm_built"], f["hwm_after_run"], f["hwm_after_file"],
                     f["hwm_after_file"] - f["hwm_built"], f["file_mb"], f["wall_run"], f["wall_file"]))
    table("Peak resident memory (VmHWM) of a recorded run, one fresh process per mode",
          ["recording", "after building (MB)", "after the run (MB)", "after the file (MB)",
           "added by recording (MB)", "netCDF (MB)", "run wall (s)", "file wall (s)"], rows)
    stream, memory = figures["stream"], figures["memory"]
    return {
        "nodes": stream["nodes"],
        "released_nodes": stream["released_nodes"],
        "snapshots": stream["snapshots"],
        "snapshots_mb": snapshot_mb * stream["snapshots"],
        "peak_mb": {"stream": stream["hwm_after_file"], "memory": memory["hwm_after_file"]},
        "added_mb": {mode: f["hwm_after_file"] - f["hwm_built"] for mode, f in figures.items()},
        "file_mb": {"stream": stream["file_mb"], "memory": memory["file_mb"]},
        "wall_run": {"stream": stream["wall_run"], "memory": memory["wall_run"]},
    }


if __name__ == "__main__":
    main()
