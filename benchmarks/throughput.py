"""Benchmark 1: cell-updates per second on fully wet grids, beside Landlab's OverlandFlow and the bare scheme.

A cell-update is one full time step of one wet cell, all stages. Each run
sets the component's OpenMP thread count (``flow._solver.max_threads``;
at most what OpenMP offers, ``numerics.advection.max_threads()``).
OverlandFlow (numpy, one thread) and the bare scheme of ``scheme_floor.py``
(numba, on the same number of threads, smooth state, no sources) run in the
same process on the same grid size. The bare scheme needs numba, which only
the ``bench`` extra installs; without it its column reads n/a. Usage:
    python benchmarks/throughput.py [--sizes 250 500 1000 2000] [--steps 5] [--threads 1 2]
"""
import argparse
import time

import numpy as np
from _common import cell_updates, machine, table, wet_plane
from landlab.components import OverlandFlow

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.numerics.advection import max_threads

EARTH_PRESSURE = ("yield_criterion", "savage_hutter", "hydrostatic")
NO_FLOOR = "n/a (pip install .[bench])"


def avalanche_rate(n, earth_pressure, steps, threads=None):
    """(cell-updates per second, seconds per step, threads the last sub-step ran on) on an n x n wet plane."""
    grid = wet_plane(n)
    flow = AvalancheFlow(grid, earth_pressure=earth_pressure)
    if threads is not None:
        # the solver takes its thread count from max_threads at every sub-step (one thread below
        # PARALLEL_MIN_CELLS cells); it only does so when max_threads > 1, hence threads as well
        flow._solver.max_threads = threads
        flow._solver.threads = threads
    flow.run_one_step(flow.calc_time_step())  # warm up
    before = flow.number_of_substeps
    start = time.perf_counter()
    for _ in range(steps):
        flow.run_one_step(flow.calc_time_step())
    wall = time.perf_counter() - start
    taken = flow.number_of_substeps - before
    return cell_updates(grid) * taken / wall, wall / taken, flow._solver.threads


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


def _scheme_floor():
    """The scheme_floor module and numba, or None if numba is not installed (imported only when asked)."""
    try:
        import numba
        import scheme_floor
    except ImportError as error:
        if error.name != "numba":
            raise
        return None
    return scheme_floor, numba


def floor_rate(n, steps, threads):
    """Cell-updates per second of the bare scheme on n x n, ``threads`` numba threads; None without numba."""
    floor = _scheme_floor()
    if floor is None:
        return None
    scheme_floor, numba = floor
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    return scheme_floor.floor_rate(n, steps)[0]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000])
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args(argv)
    offered = max_threads()
    print(f"machine: {machine()}; OpenMP threads offered: {offered}")
    asked = sorted(set(args.threads))
    if max(asked) > offered:
        print(f"note: only {offered} OpenMP threads offered; runs asking for more use {offered}")
    rows, fit, figures = [], {}, {}
    for n in args.sizes:
        of_rate, _ = overland_rate(n, args.steps)
        figures[n] = {"overland": of_rate, "threads": {}}
        for threads in asked:
            used = min(threads, offered)
            floor = floor_rate(n, args.steps, used)
            at = figures[n]["threads"][threads] = {"floor": floor}
            for ep in EARTH_PRESSURE:
                rate, step, ran_on = avalanche_rate(n, ep, args.steps, used)
                at[ep] = rate
                label = str(threads) if ran_on == threads else f"{threads} (ran on {ran_on})"
                rows.append((f"{n}^2", label, ep, rate, step, of_rate, rate / of_rate,
                             NO_FLOOR if floor is None else floor, "n/a" if floor is None else rate / floor))
                if ep == "yield_criterion" and threads == max(asked):
                    fit[n * n] = step
    table("Throughput (cell-updates per second)",
          ["grid", "threads", "earth pressure", "cell-updates/s", "s per step", "OverlandFlow cell-updates/s",
           "ratio to OverlandFlow", "bare scheme cell-updates/s", "ratio to bare scheme"], rows)
    exponent = None
    if len(fit) > 1:
        cells = np.array(sorted(fit))
        exponent = float(np.polyfit(np.log(cells), np.log([fit[c] for c in cells]), 1)[0])
        print(f"\ntime per step ~ (wet cells)^{exponent:.3f} (default physics, {max(asked)} threads)")
    return {"sizes": figures, "exponent": exponent, "offered_threads": offered}


if __name__ == "__main__":
    main()
