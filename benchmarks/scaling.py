"""Benchmark 3: the same avalanche on domains of 1x, 4x and 16x the area around it.

The solver should work on the wet region plus a halo, so the simulation time
should grow far less than the domain. Usage:
    python benchmarks/scaling.py [--cell 5] [--duration 20]
"""
import argparse
import math
import time

import numpy as np
from _common import REFERENCE_FRICTION, machine, table
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow


def case(factor, cell, base=(600.0, 600.0)):
    """A 35 deg plane with a 150 m x 150 m x 1 m release; the domain is ``factor`` times the base area."""
    scale = math.sqrt(factor)
    length, width = base[0] * scale, base[1] * scale
    n_rows, n_cols = int(round(width / cell)) + 1, int(round(length / cell)) + 1
    grid = RasterModelGrid((n_rows, n_cols), xy_spacing=cell)
    x, y = grid.x_of_node, grid.y_of_node
    grid.add_field("topographic__elevation", -math.tan(math.radians(35.0)) * x, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    y_mid = 0.5 * width
    inside = (x >= 50.0) & (x < 50.0 + 150.0 * math.cos(math.radians(35.0))) & (np.abs(y - y_mid) < 75.0)
    h[inside & (grid.status_at_node == grid.BC_NODE_IS_CORE)] = 1.0
    return grid


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cell", type=float, default=5.0)
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args(argv)
    print(f"machine: {machine()}")
    warm = case(1, args.cell)
    AvalancheFlow(warm, basal_friction_angle=REFERENCE_FRICTION).run_one_step(1.0)  # first calls, untimed
    rows, base, figures = [], None, {}
    for factor in (1, 4, 16):
        grid = case(factor, args.cell)
        flow = AvalancheFlow(grid, basal_friction_angle=REFERENCE_FRICTION)
        start = time.perf_counter()
        flow.run_one_step(args.duration)
        wall = time.perf_counter() - start
        base = base or wall
        rows.append((f"{factor}x", grid.number_of_nodes, flow.number_of_substeps, wall, wall / base))
        figures[factor] = {"nodes": grid.number_of_nodes, "simulation": wall, "relative": wall / base}
    table(f"Scaling with domain size ({args.cell:g} m cells, {args.duration:g} s)",
          ["domain", "nodes", "sub-steps", "simulation (s)", "time / time at 1x"], rows)
    return {"domains": figures}


if __name__ == "__main__":
    main()
