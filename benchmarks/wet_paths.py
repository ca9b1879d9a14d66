"""Cost per wet cell on paths of any direction: a gully along the grid, the same gully diagonal to it, a split gully.

Usage: python benchmarks/wet_paths.py [--cell M] [--duration S] [--size N]

Each terrain is a 30 deg slope into flat ground, N x N nodes of M m,
carrying a parabolic gully 60 m wide and 6 m deep; the same 1 m release
sits at its head. ``aligned``: the gully runs along the grid's x axis;
``diagonal``: the same gully at 45 deg to the grid; ``split``: a gully
that runs obliquely (30 deg to the grid), bends, and splits into two
branches 250 m apart. The figure that matters is the wall time per
sub-step per wet cell (the mean number of wet core cells over the run):
it should not depend on the path's direction or shape, since the kernels
work on the wet cells plus a halo only. Only the public API is used, so
the script also measures an older checkout (``PYTHONPATH=<worktree>``).
"""
import argparse
import time

import numpy as np
from _common import machine, table
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow


def _gully_depth(distance, width=60.0, depth=6.0):
    """Depth (m) of a parabolic gully at ``distance`` (m) from its axis."""
    return depth * np.clip(1.0 - (distance / (0.5 * width)) ** 2, 0.0, None)


def terrain(kind, size, cell):
    """(grid, release mask) of one of the three paths."""
    grid = RasterModelGrid((size, size), xy_spacing=cell)
    x, y = grid.x_of_node, grid.y_of_node
    extent = (size - 1) * cell
    theta = {"aligned": 0.0, "diagonal": 45.0, "split": 30.0}[kind]
    t = np.radians(theta)
    # along (s) and across (n) the fall line, from a point near the west/south corner
    x0, y0 = (0.1 * extent, 0.5 * extent) if kind == "aligned" else (0.1 * extent, 0.1 * extent)
    s = (x - x0) * np.cos(t) + (y - y0) * np.sin(t)
    n = -(x - x0) * np.sin(t) + (y - y0) * np.cos(t)
    slope_length = 0.55 * extent
    z = np.tan(np.radians(30.0)) * np.clip(slope_length - s, 0.0, None)
    if kind == "split":
        # the axis bends by 20 m per 100 m, then forks at s = 0.25 extent into two branches
        bend = 0.2 * np.clip(s - 0.15 * extent, 0.0, None)
        fork = 0.7 * np.clip(s - 0.25 * extent, 0.0, None)
        d = np.minimum(np.abs(n - bend - fork), np.abs(n - bend + fork))
    else:
        d = np.abs(n)
    z -= _gully_depth(d)
    grid.add_field("topographic__elevation", z, at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    release = (s > 0.0) & (s < 80.0) & (np.abs(n) < 30.0) & (grid.status_at_node == 0)
    return grid, release


def measure(kind, size, cell, duration, chunk=1.0):
    grid, release = terrain(kind, size, cell)
    grid.at_node["avalanche__flow_depth"][release] = 1.0
    flow = AvalancheFlow(grid, basal_friction="voellmy", voellmy_mu=0.2, voellmy_xi=2000.0, thin_layer=0.01)
    flow.run_one_step(0.1)  # compile and warm up outside the timing
    wet_steps = 0.0
    steps0 = flow.number_of_substeps
    wall = 0.0
    t = 0.0
    while t < duration:
        before = flow.number_of_substeps
        start = time.perf_counter()
        flow.run_one_step(chunk)
        wall += time.perf_counter() - start
        wet = np.count_nonzero(grid.at_node["avalanche__flow_depth"] > 0.0)
        wet_steps += wet * (flow.number_of_substeps - before)
        t += chunk
    steps = flow.number_of_substeps - steps0
    mean_wet = wet_steps / max(steps, 1)
    return wall, steps, mean_wet, 1e9 * wall / max(wet_steps, 1.0)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cell", type=float, default=5.0)
    p.add_argument("--size", type=int, default=400)
    p.add_argument("--duration", type=float, default=60.0)
    a = p.parse_args(argv)
    print(f"machine: {machine()}")
    rows = []
    per_cell = {}
    for kind in ("aligned", "diagonal", "split"):
        wall, steps, mean_wet, ns = measure(kind, a.size, a.cell, a.duration)
        per_cell[kind] = ns
        rows.append((kind, wall, steps, mean_wet, ns))
    worst = max(per_cell.values()) / min(per_cell.values())
    table(f"Cost per wet cell, {a.size} x {a.size} nodes of {a.cell:g} m, {a.duration:g} s of flow (Voellmy)",
          ("path", "wall (s)", "sub-steps", "mean wet cells", "ns per sub-step per wet cell"), rows)
    print(f"\nlargest / smallest cost per wet cell: {worst:.2f} (target <= 1.3)")


if __name__ == "__main__":
    main()
