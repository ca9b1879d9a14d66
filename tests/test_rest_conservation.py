"""V6: at rest, conservation, symmetry and positivity of the scheme."""
import numpy as np
import pytest
from builders import set_release
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow, analytic


def _plane(shape, slope, spacing=1.0, closed=True):
    grid = RasterModelGrid(shape, xy_spacing=spacing)
    if closed:
        grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_field("topographic__elevation", -np.tan(np.radians(slope)) * grid.x_of_node, at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    return grid


def test_uniform_layer_below_friction_stays_exactly_at_rest():
    """beta = 20 deg < delta = 25 deg: h unchanged and u identically zero for 10^4 steps."""
    grid = _plane((8, 8), 20.0)
    h = set_release(grid, 1.0)
    before = h.copy()
    flow = AvalancheFlow(grid, basal_friction_angle=25.0)
    for _ in range(10_000):
        flow.run_one_step(0.05)
    assert flow.number_of_substeps >= 10_000
    assert np.array_equal(h, before)
    assert not np.any(grid.at_node["avalanche__x_velocity"]) and not np.any(grid.at_node["avalanche__speed"])


def _heap(surface_slope, friction=30.0, n=41, ds=1.0):
    grid = RasterModelGrid((n, n), xy_spacing=ds)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    r = np.hypot(grid.x_of_node - grid.x_of_node.mean(), grid.y_of_node - grid.y_of_node.mean())
    h = set_release(grid, np.clip(5.0 - surface_slope * r, 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=friction, earth_pressure="hydrostatic")
    return grid, h, flow


def test_heap_below_repose_stays_at_rest_and_above_it_moves():
    """A cone on flat ground with surface slope 0.8 tan(delta) rests, margins included; 1.2 tan(delta) moves."""
    mu = np.tan(np.radians(30.0))
    grid, h, flow = _heap(0.8 * mu)
    before = h.copy()
    flow.run_one_step(5.0)
    assert np.array_equal(h, before)
    assert not np.any(grid.at_node["avalanche__speed"])
    grid, h, flow = _heap(1.2 * mu)
    before = h.copy()
    flow.run_one_step(0.5)
    assert np.any(grid.at_node["avalanche__speed"] > 0.0)
    assert not np.array_equal(h, before)


def test_plane_just_above_friction_accelerates_from_first_step():
    """beta = 26 deg, delta = 25 deg: the interior of a uniform layer accelerates at g (sin b - tan d cos b)."""
    grid = _plane((9, 30), 26.0)
    set_release(grid, 1.0)
    flow = AvalancheFlow(grid, basal_friction_angle=25.0, earth_pressure="hydrostatic")
    dt = 0.25 * flow.calc_time_step()
    flow.run_one_step(dt)
    a = analytic.sliding_mass_acceleration(26.0, 25.0)
    speed = grid.at_node["avalanche__speed"].reshape(grid.shape)[2:-2, 3:-3]  # away from the walls
    np.testing.assert_allclose(speed, a * dt, rtol=1e-10)


def test_closed_domain_conserves_volume_over_a_run_to_rest():
    grid = _plane((30, 60), 30.0, spacing=2.0)
    z = grid.at_node["topographic__elevation"]
    z[:] = np.maximum(z, z.min() + 25.0)  # plane onto flat ground
    r = np.hypot(grid.x_of_node - 20.0, grid.y_of_node - 30.0)
    set_release(grid, np.clip(2.0 * (1.0 - (r / 10.0) ** 2), 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=20.0)
    flow.run_until_stopped(200.0)
    assert not np.any(grid.at_node["avalanche__speed"])
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)
    assert flow.volume_out == 0.0


def test_open_boundaries_count_every_bit_of_volume_that_leaves():
    """Mass running off an open east edge: volume in domain + volume out = initial volume."""
    grid = _plane((12, 40), 35.0, spacing=2.0, closed=False)
    grid.set_closed_boundaries_at_grid_edges(False, True, True, True)  # open east edge only
    r = np.hypot(grid.x_of_node - 40.0, grid.y_of_node - 11.0)
    set_release(grid, np.clip(2.0 * (1.0 - (r / 8.0) ** 2), 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=20.0)
    flow.run_one_step(15.0)
    assert flow.volume_out > 0.5 * flow.initial_volume
    assert flow.volume + flow.volume_out == pytest.approx(flow.initial_volume, rel=1e-12)


@pytest.mark.parametrize("earth_pressure", ["yield_criterion", "savage_hutter", "hydrostatic"])
def test_release_symmetric_about_grid_axis_stays_mirror_symmetric(earth_pressure):
    """A channel symmetric about its axis y = y_c: h(y_c + d) = h(y_c - d) to 1e-12 after 10 s."""
    n_rows = 21
    grid = RasterModelGrid((n_rows, 50), xy_spacing=2.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    yc = grid.y_of_node.max() / 2.0
    z = -np.tan(np.radians(32.0)) * grid.x_of_node + 0.02 * (grid.y_of_node - yc) ** 2
    grid.add_field("topographic__elevation", z, at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    r = np.hypot(grid.x_of_node - 20.0, grid.y_of_node - yc)
    h = set_release(grid, np.clip(3.0 * (1.0 - (r / 9.0) ** 2), 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=22.0, earth_pressure=earth_pressure)
    flow.run_one_step(10.0)
    h2 = h.reshape(grid.shape)
    v2 = grid.at_node["avalanche__y_velocity"].reshape(grid.shape)
    assert h2.max() > 0.1
    assert np.max(np.abs(h2 - h2[::-1])) <= 1e-12 * h2.max()
    assert np.max(np.abs(v2 + v2[::-1])) <= 1e-12 * np.abs(grid.at_node["avalanche__speed"]).max()


@pytest.mark.parametrize("earth_pressure", ["yield_criterion", "savage_hutter", "hydrostatic", "none"])
def test_coulomb_avalanche_on_bounded_slope_comes_to_a_true_stop(earth_pressure):
    grid = _plane((15, 40), 30.0, spacing=2.0)
    z = grid.at_node["topographic__elevation"]
    z[:] = np.maximum(z, z.min() + 20.0)
    r = np.hypot(grid.x_of_node - 15.0, grid.y_of_node - 14.0)
    set_release(grid, np.clip(1.5 * (1.0 - (r / 6.0) ** 2), 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=24.0, earth_pressure=earth_pressure)
    t = flow.run_until_stopped(300.0)
    assert t < 300.0
    for name in ("avalanche__x_velocity", "avalanche__y_velocity", "avalanche__speed"):
        assert not np.any(grid.at_node[name])


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(
    seed=st.integers(0, 2**31 - 1),
    shape=st.tuples(st.integers(4, 12), st.integers(4, 12)),
    relief=st.floats(0.0, 5.0),
    friction=st.floats(5.0, 40.0),
    earth_pressure=st.sampled_from(["yield_criterion", "savage_hutter", "hydrostatic", "none"]),
    open_edges=st.booleans(),
)
def test_random_dems_keep_depth_positive_finite_and_mass_balanced(seed, shape, relief, friction, earth_pressure, open_edges):
    rng = np.random.default_rng(seed)
    grid = RasterModelGrid(shape, xy_spacing=1.0)
    if not open_edges:
        grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_field("topographic__elevation", relief * rng.random(grid.number_of_nodes), at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    h = set_release(grid, rng.random(grid.number_of_nodes) * (rng.random(grid.number_of_nodes) < 0.5))
    phi = max(friction, 30.0)
    flow = AvalancheFlow(grid, internal_friction_angle=phi, basal_friction_angle=friction, earth_pressure=earth_pressure)
    for _ in range(5):
        flow.run_one_step(0.2)
        assert np.all(np.isfinite(h)) and np.all(h >= 0.0)
        for name in ("avalanche__x_velocity", "avalanche__y_velocity", "avalanche__speed"):
            assert np.all(np.isfinite(grid.at_node[name]))
    total = flow.volume + flow.volume_out
    assert total == pytest.approx(flow.initial_volume, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("earth_pressure", ["yield_criterion", "hydrostatic"])
def test_release_symmetric_about_the_grid_diagonal_stays_symmetric(earth_pressure):
    """A plane falling along the grid's diagonal: h(x, y) = h(y, x) to 1e-12 after 5 s.

    The X and Y faces (fluxes, the deviatoric exchange of the yield criterion)
    must treat the two axes alike; the bed is tilted to both axes.
    """
    n = 41
    grid = RasterModelGrid((n, n), xy_spacing=2.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x, y = grid.x_of_node, grid.y_of_node
    grid.add_field("topographic__elevation", -np.tan(np.radians(35.0)) * (x + y) / np.sqrt(2.0), at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    h = set_release(grid, np.clip(3.0 * (1.0 - (np.hypot(x - 20.0, y - 20.0) / 10.0) ** 2), 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=25.0, earth_pressure=earth_pressure)
    flow.run_one_step(5.0)
    h2 = h.reshape(grid.shape)
    assert h2.max() > 0.1 and np.count_nonzero(h2) > 100
    assert np.max(np.abs(h2 - h2.T)) <= 1e-12 * h2.max()
