"""Benchmark 1: cell-updates per second on fully wet grids, beside Landlab's OverlandFlow in the same run.

A cell-update is one full time step of one wet cell, all stages. Usage:
    python benchmarks/throughput.py [--sizes 250 500 1000 2000] [--steps 5] [--threads 1 2]
"""
import argparse
import time

import numba
import numpy as np
from _common import cell_updates, machine, table, wet_plane
from landlab.components import OverlandFlow

from landlab_avalanche import AvalancheFlow

EARTH_PRESSURE = ("yield_criterion", "savage_hutter", "hydrostatic")


def avalanche_rate(n, earth_pressure, steps):
    grid = wet_plane(n)
    flow = AvalancheFlow(grid, earth_pressure=earth_pressure)
    flow.run_one_step(flow.calc_time_step())  # compile and warm up
    before = flow.number_of_substeps
    start = time.perf_counter()
    for _ in range(steps):
        flow.run_one_step(flow.calc_time_step())
    wall = time.perf_counter() - start
    taken = flow.number_of_substeps - before
    return cell_updates(grid) * taken / wall, wall / taken


def overland_rate(n, steps):
    grid = wet_plane(n)
    grid.add_field("surface_water__depth", grid.at_node.pop("avalanche__flow_depth") + 0.0, at="node")
    of = OverlandFlow(grid, steep_slopes=True)
    of.overland_flow()
    start = time.perf_counter()
    for _ in range(steps):
        of.overland_flow()
    wall = time.perf_counter() - start
    return cell_updates(grid) * steps / wall, wall / steps


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000])
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args(argv)
    print(f"machine: {machine()}")
    rows, fit = [], {}
    for n in args.sizes:
        of_rate, of_step = overland_rate(n, args.steps)
        for threads in args.threads:
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
            for ep in EARTH_PRESSURE:
                rate, step = avalanche_rate(n, ep, args.steps)
                rows.append((f"{n}^2", threads, ep, rate, step, of_rate, rate / of_rate))
                if ep == "yield_criterion" and threads == max(args.threads):
                    fit[n * n] = step
    table("Throughput (cell-updates per second)",
          ["grid", "threads", "earth pressure", "cell-updates/s", "s per step", "OverlandFlow cell-updates/s",
           "ratio"], rows)
    if len(fit) > 1:
        cells = np.array(sorted(fit))
        exponent = np.polyfit(np.log(cells), np.log([fit[c] for c in cells]), 1)[0]
        print(f"\ntime per step ~ (wet cells)^{exponent:.3f} (default physics, {max(args.threads)} threads)")


if __name__ == "__main__":
    main()
