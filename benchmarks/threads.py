"""Benchmark 8: time per sub-step on one OpenMP thread and on all of them, by the size of the wet region.

Where the curves cross is ``numerics.solver.PARALLEL_MIN_CELLS``: below it the
kernels run on one thread, since waking the others costs more than they
save.  Fully wet planes of n x n nodes (default physics); the thread count
is forced by setting that threshold. Usage:
    python benchmarks/threads.py [--sizes 50 100 150 200 300 500] [--steps 20]
"""
import argparse
import time

from _common import machine, table, wet_plane

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.numerics import solver
from landlab_avalanche.numerics.advection import max_threads


def per_substep(n, parallel, steps):
    """Seconds per sub-step on an n x n wet plane, all threads (``parallel``) or one."""
    saved = solver.PARALLEL_MIN_CELLS
    solver.PARALLEL_MIN_CELLS = 0 if parallel else 1 << 62
    try:
        grid = wet_plane(n)
        flow = AvalancheFlow(grid)
        flow.run_one_step(flow.calc_time_step())  # warm up
        before = flow.number_of_substeps
        start = time.perf_counter()
        dt = flow.calc_time_step()
        flow.run_one_step(steps * dt)
        wall = time.perf_counter() - start
        return wall / (flow.number_of_substeps - before)
    finally:
        solver.PARALLEL_MIN_CELLS = saved


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[50, 100, 150, 200, 300, 500])
    parser.add_argument("--steps", type=int, default=20)
    args = parser.parse_args(argv)
    threads = max_threads()
    print(f"machine: {machine()}; OpenMP threads: {threads}; PARALLEL_MIN_CELLS = {solver.PARALLEL_MIN_CELLS}")
    rows, figures = [], {}
    for n in args.sizes:
        one = min(per_substep(n, False, args.steps) for _ in range(3))
        many = min(per_substep(n, True, args.steps) for _ in range(3))
        rows.append((f"{n}^2", n * n, 1e3 * one, 1e3 * many, one / many))
        figures[n] = {"one": one, "all": many, "speedup": one / many}
    table(f"Sub-step time on 1 and {threads} threads (best of 3)",
          ["grid", "cells", "1 thread (ms)", f"{threads} threads (ms)", "speed-up"], rows)
    return {"threads": threads, "parallel_min_cells": solver.PARALLEL_MIN_CELLS, "sizes": figures}


if __name__ == "__main__":
    main()
