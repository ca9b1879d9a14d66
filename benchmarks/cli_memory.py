"""Benchmark 10: peak memory of ``landlab-avalanche run CONFIG.toml`` on a real-size DEM, by the number of snapshots.

The DEM is ``examples.mountain_path()`` (439 x 517 nodes of 5 m, nodata
margins, a gully oblique to the grid), written as ESRI ASCII; the release is
the slope rule (28-45 deg above ``--min-elevation`` m, 1 m), snow (200
kg/m3), Voellmy mu 0.155, xi 4000, until 1 % of the peak kinetic energy or
``--max-time``. The same run is recorded every 10 s and every 2 s: the
snapshots are streamed to run.nc, so the peak resident memory should not
grow with their number (the bound checked here, printed beside the figures;
a test runs a shorter form of this case). Each run is its own process;
its peak is the kernel's high-water mark (VmHWM). Usage:
    python benchmarks/cli_memory.py [--max-time 300] [--min-elevation 700] [--intervals 10 2]
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

from _common import machine, table

#: The bound: the peak may grow by at most this much (MiB) from the fewest to the most snapshots.
GROWTH_BOUND_MIB = 64.0

_CHILD = """
import sys
from landlab_avalanche.cli import main
status = main(sys.argv[1:])
with open("/proc/self/status") as f:
    peak = next(float(line.split()[1]) / 1024.0 for line in f if line.startswith("VmHWM:"))
print("PEAK", peak, file=sys.stderr)
sys.exit(status)
"""

_RUN = """\
[dem]
path = "dem.asc"

[release]
slope = {{ min_angle = 28.0, max_angle = 45.0, min_elevation = {min_elevation} }}
thickness = 1.0

[physics]
density = 200.0
basal_friction = "voellmy"
voellmy_mu = 0.155
voellmy_xi = 4000.0

[run]
max_time = {max_time}
output_interval = {interval}

[output]
directory = "out_{interval:g}"
"""


def measure(directory, interval, max_time, min_elevation):
    """(peak MiB, snapshots, netCDF MiB, wall s) of one run in its own process."""
    import xarray as xr

    config = os.path.join(directory, f"run_{interval:g}.toml")
    with open(config, "w") as f:
        f.write(_RUN.format(interval=interval, max_time=max_time, min_elevation=min_elevation))
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", _CHILD, "run", config, "--quiet"], capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(done.stderr[-2000:])
    peak = float(done.stderr.split("PEAK")[-1].split()[0])
    netcdf = os.path.join(directory, f"out_{interval:g}", "run.nc")
    with xr.open_dataset(netcdf) as ds:
        snapshots = ds.sizes["time"]
    return peak, snapshots, os.path.getsize(netcdf) / 2**20, wall


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-time", type=float, default=300.0)
    parser.add_argument("--min-elevation", type=float, default=700.0)
    parser.add_argument("--intervals", type=float, nargs="+", default=[10.0, 2.0])
    args = parser.parse_args(argv)
    from landlab import RasterModelGrid

    from landlab_avalanche.examples import mountain_path
    from landlab_avalanche.io import write_raster

    print(f"machine: {machine()}")
    rows, peaks = [], []
    with tempfile.TemporaryDirectory() as tmp:
        z = mountain_path()
        grid = RasterModelGrid(z.shape, xy_spacing=5.0, xy_of_lower_left=(652000.0, 5201000.0))
        write_raster(grid, z.ravel(), os.path.join(tmp, "dem.asc"))
        for interval in sorted(args.intervals, reverse=True):
            peak, snapshots, size, wall = measure(tmp, interval, args.max_time, args.min_elevation)
            peaks.append(peak)
            rows.append((f"{interval:g} s", snapshots, peak, size, wall))
    table(f"landlab-avalanche run, {z.shape[0]} x {z.shape[1]} nodes of 5 m, snapshots streamed to run.nc",
          ["output interval", "snapshots", "peak resident memory (MiB)", "run.nc (MiB)", "wall (s)"], rows)
    growth = max(peaks) - peaks[0]
    met = "yes" if growth <= GROWTH_BOUND_MIB else "no"
    print(f"\npeak memory growth from {rows[0][1]} to {rows[-1][1]} snapshots: {growth:.1f} MiB "
          f"(bound {GROWTH_BOUND_MIB:g} MiB): {met}")
    return {"peaks_mib": peaks, "snapshots": [r[1] for r in rows], "growth_mib": growth, "met": met == "yes"}


if __name__ == "__main__":
    main()
