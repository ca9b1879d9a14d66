"""Shared pieces of the benchmark scripts: test terrains, timing and table printing."""
import math
import os
import platform
import time

import numpy as np
from landlab import RasterModelGrid

from landlab_avalanche.examples import inclined_plane_to_flat


def machine():
    """One line naming the machine the figures come from."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}"


def table(title, header, rows):
    """Print ``rows`` under ``header`` as a Markdown table."""
    print(f"\n### {title}\n")
    print("| " + " | ".join(header) + " |")
    print("|" + "|".join("---" for _ in header) + "|")
    for row in rows:
        print("| " + " | ".join(_cell(v) for v in row) + " |")


def _cell(value):
    if isinstance(value, float):
        if value == 0.0 or not math.isfinite(value):
            return f"{value:g}"
        if abs(value) >= 1e5 or abs(value) < 1e-2:
            return f"{value:.3g}"
        return f"{value:.3f}" if abs(value) < 10 else f"{value:.1f}"
    return str(value)


def wet_plane(n, slope=30.0, depth=1.0, spacing=5.0):
    """An n x n plane descending toward +x, fully covered by ``depth`` m of flow on its core nodes."""
    grid = RasterModelGrid((n, n), xy_spacing=spacing)
    grid.add_field("topographic__elevation", -math.tan(math.radians(slope)) * grid.x_of_node, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    h[grid.core_nodes] = depth
    return grid


def reference_case(cell_size):
    """The reference avalanche: a 150 m x 150 m x 1 m release on a 35 deg plane 1000 m long into flat
    ground, domain 2500 m x 600 m (east edge open)."""
    bend = 100.0
    return inclined_plane_to_flat(
        cell_size=cell_size, slope_angle=35.0, slope_length=1000.0,
        runout_length=2500.0 - 1000.0 - bend * math.sin(math.radians(35.0)), width=600.0,
        bend_radius=bend, release_size=(150.0, 150.0), release_thickness=1.0,
    )


REFERENCE_FRICTION = math.degrees(math.atan(0.4))  # Coulomb mu = 0.4


def timed(fn, *args, **kwargs):
    """(result, wall seconds) of one call."""
    start = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - start


def cell_updates(grid):
    return int(np.count_nonzero(grid.status_at_node == grid.BC_NODE_IS_CORE))
