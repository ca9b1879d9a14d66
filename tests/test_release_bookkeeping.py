"""initial_volume follows what the user (or a coupling component) puts in: the balance holds across releases."""
import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheDeposition, AvalancheFlow, AvalancheRelease


def _slope_into_flat():
    """A 30 deg slope onto flat ground, open at the downhill (east) edge, walls elsewhere."""
    grid = RasterModelGrid((10, 40), xy_spacing=4.0)
    grid.set_closed_boundaries_at_grid_edges(False, True, True, True)
    x = grid.x_of_node
    grid.add_field("topographic__elevation", np.tan(np.radians(30.0)) * np.clip(130.0 - x, 0.0, None), at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    return grid


def _field_volume(grid, h):
    """sum of h x bed area over the core nodes, from the fields alone (m3)."""
    core = grid.status_at_node == grid.BC_NODE_IS_CORE
    area = grid.dx * grid.dy / np.cos(grid.at_node["topographic__slope_angle"])
    return float(np.sum((h * area)[core]))


def _balance(flow):
    return flow.volume + flow.volume_out - flow.initial_volume - flow.volume_entrained


def _block(grid, x0, x1, thickness):
    core = grid.status_at_node == grid.BC_NODE_IS_CORE
    y = grid.y_of_node
    return np.where(core & (grid.x_of_node >= x0) & (grid.x_of_node <= x1) & (y >= 12.0) & (y <= 24.0), thickness, 0.0)


def test_a_second_release_is_credited_and_the_balance_holds():
    grid = _slope_into_flat()
    h = grid.at_node["avalanche__flow_depth"]
    h[:] = _block(grid, 20.0, 36.0, 1.5)
    flow = AvalancheFlow(grid, basal_friction_angle=22.0)
    v1 = _field_volume(grid, h)
    assert flow.initial_volume == pytest.approx(v1, rel=1e-14)
    assert flow.run_until_stopped(200.0) < 200.0 and flow.stop_reason == "stopped"
    assert abs(_balance(flow)) <= 1e-12 * v1

    second = _block(grid, 8.0, 24.0, 2.0)
    v2 = _field_volume(grid, second)
    h += second  # the second release, on the slope above the deposit
    flow.run_until_stopped(200.0)
    assert flow.initial_volume == pytest.approx(v1 + v2, rel=1e-12)
    assert flow.volume_out > 0.0  # some of it reached the open edge: the balance has three terms
    assert abs(_balance(flow)) <= 1e-12 * (v1 + v2)

    # taking mass away is booked as well
    grid.at_node["avalanche__x_velocity"][:] = 0.0
    grid.at_node["avalanche__y_velocity"][:] = 0.0
    west = grid.x_of_node < 100.0
    removed = _field_volume(grid, np.where(west, h, 0.0))
    assert removed > 0.0
    before = flow.initial_volume
    h[west] = 0.0
    flow.run_one_step(1.0)
    assert flow.initial_volume == pytest.approx(before - removed, rel=1e-12)
    assert abs(_balance(flow)) <= 1e-12 * (v1 + v2)


def test_terrain_changed_under_standing_mass_keeps_the_balance():
    grid = _slope_into_flat()
    h = grid.at_node["avalanche__flow_depth"]
    h[:] = _block(grid, 140.0, 150.0, 1.0)  # on the flat ground, at rest
    flow = AvalancheFlow(grid, basal_friction_angle=30.0)
    v0 = flow.initial_volume
    grid.at_node["topographic__elevation"] += 0.1 * grid.x_of_node  # tilt it 5.7 deg (less than delta)
    flow.run_one_step(0.5)
    # h is bed-normal and kept: the volume h x bed area grows by 1 / cos(beta)
    expected = v0 / np.cos(np.arctan(0.1))
    assert flow.volume == pytest.approx(expected, rel=1e-12)
    assert abs(_balance(flow)) <= 1e-12 * v0


def test_coupled_releases_and_deposits_keep_the_balance():
    """Release into the flow, run, deposit, release again: each pass books exactly what came and went."""
    grid = RasterModelGrid((10, 24), xy_spacing=5.0)
    grid.set_closed_boundaries_at_grid_edges(False, True, True, True)  # open east edge
    grid.add_field("topographic__elevation", np.tan(np.radians(40.0)) * np.clip(95.0 - grid.x_of_node, 0.0, None), at="node")
    soil = grid.add_ones("soil__depth", at="node")
    release = AvalancheRelease(grid, critical_angle=35.0, min_soil_depth=0.5)
    deposition = AvalancheDeposition(grid, if_moving="deposit")
    flow = AvalancheFlow(grid, basal_friction_angle=25.0)
    assert flow.initial_volume == 0.0
    put_in = released = 0.0
    for _ in range(3):
        release.run_one_step(1.0)
        put_in += release.released_volume
        released += release.released_volume
        flow.run_until_stopped(120.0, kinetic_energy_fraction=1e-3)
        assert flow.initial_volume == pytest.approx(put_in, rel=1e-12)
        assert abs(_balance(flow)) <= 1e-12 * released
        deposited = flow.volume
        deposition.run_one_step(1.0)
        assert deposition.deposited_volume == pytest.approx(deposited, rel=1e-13)
        put_in -= deposition.deposited_volume
        soil[grid.core_nodes] += 0.6
    assert released > 0.0
    flow.run_one_step(0.1)  # reads the emptied fields
    assert flow.volume == 0.0
    # released minus deposited: what the user (the coupling) put in, and what left through the open edge
    assert flow.initial_volume == pytest.approx(put_in, abs=1e-12 * released)
    assert flow.volume_out > 0.0
    assert abs(_balance(flow)) <= 1e-12 * released
