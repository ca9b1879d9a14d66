"""Benchmark 2: the reference avalanche (150 m x 150 m x 1 m on a 35 deg plane into flat ground, 20 s).

Simulation wall time at 5 m and 2.5 m cells (after a one-second run on 50 m
cells, so that first calls are not counted), sub-steps, peak memory, and the
whole process (interpreter start-up, imports, the warm-up run and the case).
Each cell size runs in ``--processes`` fresh processes; the table shows the
best simulation and the best whole process of them, and the largest peak
memory. Usage:
    python benchmarks/reference_case.py [--cells 5 2.5] [--duration 20] [--processes 2]
"""
import argparse
import os
import resource
import subprocess
import sys
import time

from _common import REFERENCE_FRICTION, machine, reference_case, table

HERE = os.path.dirname(os.path.abspath(__file__))


def simulate(cell_size, duration):
    """Build the case and run it; returns (simulation seconds, sub-steps, wet core nodes at the end, volume out)."""
    from landlab_avalanche import AvalancheFlow

    grid = reference_case(cell_size)
    flow = AvalancheFlow(grid, basal_friction_angle=REFERENCE_FRICTION)
    start = time.perf_counter()
    flow.run_one_step(duration)
    wall = time.perf_counter() - start
    wet = int((grid.at_node["avalanche__flow_depth"] > 0.0).sum())
    return wall, flow.number_of_substeps, wet, grid.number_of_nodes


def _peak_rss_mib():
    """Peak resident memory of this process (MiB): VmHWM, which (unlike ru_maxrss) starts afresh at exec."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _child(cell_size, duration):
    t0 = time.perf_counter()
    import landlab_avalanche  # noqa: F401  (imports count in the whole-process time)

    simulate(50.0, 1.0)  # first calls: the whole-process time counts them, the simulation not
    wall, steps, wet, nodes = simulate(cell_size, duration)
    peak = _peak_rss_mib()
    print(f"{wall} {steps} {wet} {nodes} {peak} {time.perf_counter() - t0}")


def whole_process(cell_size, duration):
    """(whole process s, simulation s, sub-steps, wet nodes at end, nodes, peak MiB) of one fresh process."""
    start = time.perf_counter()
    out = subprocess.run(
        [sys.executable, os.path.join(HERE, "reference_case.py"), "--child", str(cell_size), str(duration)],
        check=True, capture_output=True, text=True,
    ).stdout.split()
    total = time.perf_counter() - start
    wall, steps, wet, nodes, peak, _ = (float(v) for v in out)
    return total, wall, int(steps), int(wet), int(nodes), peak


def main(argv=None):
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--child":
        _child(float(sys.argv[2]), float(sys.argv[3]))
        return None
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=float, nargs="+", default=[5.0, 2.5])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--processes", type=int, default=2, help="fresh processes per cell size (best is shown)")
    args = parser.parse_args(argv)
    print(f"machine: {machine()}")
    rows, figures = [], {}
    for cell in args.cells:
        runs = [whole_process(cell, args.duration) for _ in range(args.processes)]
        best = min(runs, key=lambda r: r[1])
        if len({(r[2], r[3]) for r in runs}) > 1:
            print(f"note: the {cell:g} m processes differ in sub-steps or wet nodes: {[(r[2], r[3]) for r in runs]}")
        whole = min(r[0] for r in runs)
        peak = max(r[5] for r in runs)
        rows.append((f"{cell:g} m", best[4], best[1], best[2], best[3], whole, peak))
        figures[cell] = {"simulation": best[1], "substeps": best[2], "wet_nodes": best[3], "nodes": best[4],
                         "whole_process": whole, "peak_mib": peak}
    table(f"Reference case, {args.duration:g} s of flow, Coulomb mu = 0.4 (best of {args.processes} processes)",
          ["cells", "nodes", "simulation (s)", "sub-steps", "wet nodes at end", "whole process (s)",
           "peak memory (MiB)"], rows)
    return {"duration": args.duration, "cells": figures}


if __name__ == "__main__":
    main()
