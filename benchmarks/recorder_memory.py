"""Benchmark 9: peak memory of a recorded practitioner's run, the recording streamed to netCDF or kept in memory.

A real-size synthetic case: a DEM of 439 x 517 nodes at 5 m (a 35 deg slope
that eases into a flat runout zone, in a shallow tilted trough), a release of about
16 000 nodes 1 m thick, Voellmy friction (mu 0.155, xi 4000 m/s2), density
200 kg/m3, a snapshot every second for 150 s (151 snapshots). Each mode runs
in a fresh child process, which reports its peak resident memory (VmHWM of
/proc/self/status) after building the component, after the run and after the
file is written:

- stream: ``Recorder(flow, interval=1, path=...)``; the file is complete when
  ``run`` returns;
- memory: ``Recorder(flow, interval=1)`` then ``to_netcdf`` (as before).

The figures also give the size of the snapshots in memory (3 float64 arrays
per snapshot) and of the netCDF files. Linux only (/proc). Usage:
    python benchmarks/recorder_memory.py [--rows 439] [--cols 517] [--cell 5] [--interval 1] [--duration 150]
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
RELEASE_NODES = 16000


def _vm(key):
    """A memory figure of this process from /proc/self/status (MB), e.g. VmHWM (peak resident) or VmRSS."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1]) / 1024.0  # kB
    return math.nan


def practitioner_case(rows, cols, cell):
    """The grid: a 35 deg slope easing into flat ground along +x, a shallow trough across, a square release."""
    import numpy as np
    from landlab import RasterModelGrid

    grid = RasterModelGrid((rows, cols), xy_spacing=cell)
    grid.set_closed_boundaries_at_grid_edges(False, True, True, True)  # open east edge, walls elsewhere
    x, y = grid.x_of_node, grid.y_of_node
    length, width = (cols - 1) * cell, (rows - 1) * cell
    toe, ease = 0.55 * length, 0.06 * length  # where the slope eases out, and over how far
    # dz/dx = -tan(35 deg) (1 - tanh((x - toe) / ease)) / 2, integrated: steep above the toe, flat below
    u = (x - toe) / ease
    log_cosh = np.abs(u) + np.log1p(np.exp(-2.0 * np.abs(u))) - math.log(2.0)
    z = 0.5 * math.tan(math.radians(35.0)) * (length - x + ease * log_cosh)
    # a shallow trough (100 m up at 1 km off its axis) tilted across by 3 deg, and a release off its axis:
    # no mirror symmetry, which real terrain lacks and which would flatter the compression
    z = z - z.min() + 0.0005 * (y - 0.5 * width) ** 2 / cell + math.tan(math.radians(3.0)) * y
    grid.add_field("topographic__elevation", z, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    side = math.sqrt(RELEASE_NODES) * cell
    x0 = 0.12 * length
    inside = (x >= x0) & (x < x0 + side) & (np.abs(y - 0.6 * width) < 0.5 * side)
    h[inside & (grid.status_at_node == grid.BC_NODE_IS_CORE)] = 1.0
    return grid


def _child(mode, rows, cols, cell, interval, duration, path):
    start = time.perf_counter()
    import netCDF4  # noqa: F401  (both modes write with it: its libraries count before the recording)

    from landlab_avalanche import AvalancheFlow
    from landlab_avalanche.io import Recorder

    grid = practitioner_case(rows, cols, cell)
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


def _run_child(mode, args, path):
    out = subprocess.run(
        [sys.executable, os.path.join(HERE, "recorder_memory.py"), "--child", mode, "--rows", str(args.rows),
         "--cols", str(args.cols), "--cell", str(args.cell), "--interval", str(args.interval),
         "--duration", str(args.duration), "--path", path],
        check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=439)
    parser.add_argument("--cols", type=int, default=517)
    parser.add_argument("--cell", type=float, default=5.0)
    parser.add_argument("--interval", type=float, default=1.0, help="model seconds between snapshots")
    parser.add_argument("--duration", type=float, default=150.0, help="longest run (s); it ends if the flow stops")
    parser.add_argument("--child", choices=("stream", "memory"), help=argparse.SUPPRESS)
    parser.add_argument("--path", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _child(args.child, args.rows, args.cols, args.cell, args.interval, args.duration, args.path)
        return None
    from _common import machine, table

    print(f"machine: {machine()}")
    with tempfile.TemporaryDirectory() as folder:
        figures = {mode: _run_child(mode, args, os.path.join(folder, f"{mode}.nc")) for mode in ("stream", "memory")}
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
