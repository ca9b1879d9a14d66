"""Curvature: the centrifugal load kappa |u|^2 on curved beds, and its effect on runout."""
import numpy as np
import pytest
from builders import set_release
from landlab import RasterModelGrid
from test_verification import _centre, _plane_bend_flat

from landlab_avalanche import AvalancheFlow

G = 9.81


@pytest.mark.parametrize("curvature", [True, False])
def test_friction_on_a_cylindrical_bend_follows_the_exact_normal_load(curvature):
    """At the bottom of a concave cylinder of radius R, a layer sliding at speed U loses
    speed at tan(delta) (g + U^2 / R) with curvature on, tan(delta) g with it off."""
    R, U, mu, dx = 50.0, 20.0, np.tan(np.radians(20.0)), 0.5
    grid = RasterModelGrid((3, 121), xy_spacing=(dx, 1.0), xy_of_lower_left=(-30.0, 0.0))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x = grid.x_of_node
    grid.add_field("topographic__elevation", R - np.sqrt(R**2 - x**2), at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    set_release(grid, 0.5)
    cos_b = np.sqrt(R**2 - x**2) / R
    u = grid.add_field("avalanche__x_velocity", np.where(grid.status_at_node == 0, U * cos_b, 0.0), at="node")
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, earth_pressure="none", curvature=curvature)
    bottom = grid.nodes[1, 60]
    assert x[bottom] == 0.0
    dt = 0.25 * flow.calc_time_step()
    flow.run_one_step(dt)
    load = G + (U**2 / R if curvature else 0.0)
    deceleration = (U - grid.at_node["avalanche__speed"][bottom]) / dt
    assert deceleration == pytest.approx(mu * load, rel=2e-2)
    assert u[bottom] > 0.0


def test_curvature_stops_a_mass_earlier_after_a_bend():
    """35 deg plane, 100 m bend, flat: the extra normal load in the bend shortens the runout."""
    reached = {}
    for curvature in (False, True):
        grid = _plane_bend_flat()
        x = grid.x_of_node
        h = set_release(grid, np.clip(1.0 - ((x - 60.0) / 5.0) ** 2, 0.0, None))
        flow = AvalancheFlow(grid, basal_friction_angle=20.0, earth_pressure="hydrostatic", curvature=curvature)
        flow.run_until_stopped(200.0)
        reached[curvature] = _centre(h / np.cos(grid.at_node["topographic__slope_angle"]), x)
    assert reached[True] < reached[False] - 5.0
