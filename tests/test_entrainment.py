"""Entrainment of an erodible bed layer: rate, depth limit, zero momentum, exact mass balance."""
import numpy as np
import pytest
from builders import inclined_strip, set_release
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow


def _sliding_layer(k, erodible, u0=10.0):
    grid = RasterModelGrid((6, 6), xy_spacing=1.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    set_release(grid, 1.0)
    u = grid.add_zeros("avalanche__x_velocity", at="node")
    u[grid.status_at_node == 0] = u0
    grid.add_field("avalanche__erodible_depth", np.full(grid.number_of_nodes, erodible), at="node")
    flow = AvalancheFlow(grid, basal_friction_angle=10.0, earth_pressure="none", entrainment_coefficient=k)
    return grid, flow


def test_entrained_mass_joins_at_rest_and_at_the_stated_rate():
    """One sub-step: the same momentum as without entrainment, more mass, depth taken = k |u| dt."""
    k = 0.01
    grid_a, with_e = _sliding_layer(k, 1.0)
    grid_b, without = _sliding_layer(0.0, 1.0)
    dt = 0.5 * with_e.calc_time_step()
    with_e.run_one_step(dt)
    without.run_one_step(dt)
    assert with_e.number_of_substeps == 1
    core = grid_a.status_at_node == 0
    h_a, h_b = grid_a.at_node["avalanche__flow_depth"], grid_b.at_node["avalanche__flow_depth"]
    q_a = h_a * grid_a.at_node["avalanche__x_velocity"]
    q_b = h_b * grid_b.at_node["avalanche__x_velocity"]
    np.testing.assert_allclose(q_a[core], q_b[core], rtol=1e-12)
    speed = grid_b.at_node["avalanche__speed"][core]  # the speed the erosion saw
    taken = 1.0 - grid_a.at_node["avalanche__erodible_depth"][core]
    np.testing.assert_allclose(taken, k * speed * dt, rtol=1e-12)
    np.testing.assert_allclose(h_a[core] - h_b[core], taken, rtol=1e-9)


def test_entrainment_is_limited_by_the_erodible_depth_and_mass_balances_exactly():
    grid, s = inclined_strip(1.0, 35.0, -20.0, 120.0, rows=5)
    set_release(grid, np.clip(2.0 * (1.0 - (s / 15.0) ** 2), 0.0, None))
    erodible = grid.add_field("avalanche__erodible_depth", np.where(s > 20.0, 0.05, 0.0), at="node")
    core = grid.status_at_node == 0
    bed_area = grid.dx * grid.dy / np.cos(np.radians(35.0))  # m2 per cell
    available = float(np.sum(erodible[core])) * bed_area
    flow = AvalancheFlow(grid, basal_friction_angle=25.0, entrainment_coefficient=0.05)
    flow.run_one_step(10.0)
    assert np.all(erodible >= 0.0)
    assert 0.0 < flow.volume_entrained <= available * (1 + 1e-12)
    assert np.any(erodible == 0.0)  # some of the layer was taken completely
    assert flow.volume + flow.volume_out == pytest.approx(flow.initial_volume + flow.volume_entrained, rel=1e-12)
    assert flow.volume_entrained == pytest.approx(available - float(np.sum(erodible[core])) * bed_area, rel=1e-9)


def test_bad_erodible_depth_and_coefficient():
    grid, flow = _sliding_layer(0.0, 1.0)
    grid.at_node["avalanche__erodible_depth"][7] = -1.0
    with pytest.raises(ValueError, match="avalanche__erodible_depth"):
        flow.run_one_step(0.1)
    with pytest.raises(ValueError, match="entrainment_coefficient"):
        _sliding_layer(-0.1, 1.0)
