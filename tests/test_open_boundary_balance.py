"""Mass balance through open edges on cells with dx != dy.

A face on an X side (east or west) is dy long and one on a Y side (north or
south) is dx long; on square cells a mix-up of the two is invisible, so every
case here has dx != dy.  The volume that leaves must be exactly what is missing
from the domain: ``volume + volume_out == initial_volume`` to round-off.
"""
import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow

# a plane falling toward +X and +Y at once (35 deg, fall line 45 deg off both axes)
SLOPE, AZIMUTH = 35.0, np.radians(45.0)


def _run(spacing, open_sides, t=4.0):
    dx, dy = spacing
    width = 40.0  # m, along each axis: the same extent whatever the spacing
    grid = RasterModelGrid((int(width / dy) + 1, int(width / dx) + 1), xy_spacing=(dx, dy))
    # Landlab's order: right (east), top (north), left (west), bottom (south); True = closed
    grid.set_closed_boundaries_at_grid_edges("east" not in open_sides, "north" not in open_sides, True, True)
    x, y = grid.x_of_node, grid.y_of_node
    down = x * np.cos(AZIMUTH) + y * np.sin(AZIMUTH)
    grid.add_field("topographic__elevation", -np.tan(np.radians(SLOPE)) * down, at="node")
    # a pile up the fall line from the north-east corner, reaching both open edges within t
    r2 = ((x - 24.0) ** 2 + (y - 24.0) ** 2) / 10.0**2
    h = grid.add_field("avalanche__flow_depth", np.clip(1.0 - r2, 0.0, None), at="node")
    h[grid.status_at_node != grid.BC_NODE_IS_CORE] = 0.0
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, earth_pressure="hydrostatic")
    # the initial volume from the grid, independent of the component: sum of h / cos(beta) dX dY
    cos_b = np.cos(np.radians(SLOPE))
    v0 = float(np.sum(h)) / cos_b * dx * dy
    flow.run_one_step(t)
    return flow, v0


@pytest.mark.parametrize("spacing", [(1.0, 2.0), (2.0, 0.5)], ids=["dx1-dy2", "dx2-dy05"])
@pytest.mark.parametrize("open_sides", [("east",), ("north",), ("east", "north")], ids=lambda s: "+".join(s))
def test_volume_leaving_open_edges_balances_on_rectangular_cells(spacing, open_sides):
    flow, v0 = _run(spacing, open_sides)
    assert flow.initial_volume == pytest.approx(v0, rel=1e-12)
    # a good part of the mass has left (the balance below is then a real test of volume_out)
    assert 0.2 * v0 < flow.volume_out < 0.95 * v0
    assert flow.volume + flow.volume_out == pytest.approx(v0, rel=1e-12)
