"""Basal friction laws (Coulomb, Voellmy, Pouliquen-Forterre) against their exact steady and stopping states."""
import numpy as np
import pytest
from builders import inclined_strip, set_release
from hypothesis import given, settings
from hypothesis import strategies as st
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow, analytic
from landlab_avalanche.physics.friction import pouliquen_h_stop, voellmy_steady_speed

G = 9.81


def _open_strip(ds, slope, length, h0):
    """A uniform layer on a strip with a wall at the top and an open bottom end."""
    grid, s = inclined_strip(ds, slope, 0.0, length, rows=3)
    grid.status_at_node[grid.nodes_at_right_edge[1:-1]] = grid.BC_NODE_IS_FIXED_VALUE
    set_release(grid, h0)
    return grid, s


def _speed_near_outlet(grid, s, lo, hi):
    sel = (grid.status_at_node == 0) & (s > lo) & (s < hi)
    return grid.at_node["avalanche__speed"][sel], grid.at_node["avalanche__flow_depth"][sel]


def test_voellmy_steady_uniform_flow():
    """g sin(b) h = mu g cos(b) h + g u^2 / xi: a uniform layer reaches u = sqrt(xi h (sin b - mu cos b))."""
    slope, mu, xi, h0 = 30.0, 0.2, 500.0, 1.0
    grid, s = _open_strip(2.0, slope, 800.0, h0)
    flow = AvalancheFlow(grid, basal_friction="voellmy", voellmy_mu=mu, voellmy_xi=xi, earth_pressure="hydrostatic")
    flow.run_one_step(30.0)
    speed, h = _speed_near_outlet(grid, s, 650.0, 790.0)
    np.testing.assert_allclose(speed, voellmy_steady_speed(h0, slope, mu, xi), rtol=5e-3)
    np.testing.assert_allclose(h, h0, rtol=1e-9)


def test_pouliquen_forterre_steady_froude_follows_h_stop():
    """Steady uniform flow on a slope between delta_1 and delta_2: Fr = beta h / h_stop(theta)."""
    slope, d1, d2, beta, length, h0 = 25.0, 20.9, 32.76, 0.136, 0.2, 1.0
    grid, s = _open_strip(1.0, slope, 300.0, h0)
    flow = AvalancheFlow(
        grid, basal_friction="pouliquen_forterre", pouliquen_delta1=d1, pouliquen_delta2=d2,
        pouliquen_beta=beta, pouliquen_length=length, earth_pressure="hydrostatic",
    )
    flow.run_one_step(40.0)
    speed, h = _speed_near_outlet(grid, s, 220.0, 295.0)
    froude = beta * h0 / pouliquen_h_stop(slope, d1, d2, length)
    assert froude > beta  # the dynamic branch of the law
    np.testing.assert_allclose(speed / np.sqrt(G * np.cos(np.radians(slope)) * h), froude, rtol=5e-3)


def test_pouliquen_forterre_layer_thinner_than_h_stop_stays_at_rest():
    slope, d1, d2, length = 25.0, 20.9, 32.76, 0.2
    h_stop = pouliquen_h_stop(slope, d1, d2, length)
    grid, s = inclined_strip(1.0, slope, 0.0, 40.0, rows=3)
    h = set_release(grid, 0.8 * h_stop)
    before = h.copy()
    flow = AvalancheFlow(grid, basal_friction="pouliquen_forterre", pouliquen_delta1=d1, pouliquen_delta2=d2,
                         pouliquen_length=length, earth_pressure="hydrostatic")
    flow.run_one_step(5.0)
    assert np.array_equal(h, before) and not np.any(grid.at_node["avalanche__speed"])


def test_voellmy_layer_below_its_yield_stress_stops_at_the_exact_time():
    """du/dt = -a_c - g u^2 / (xi h) with a_c = tau_0/(rho h) + mu g cos b - g sin b > 0:
    the layer stops at T = sqrt(xi h / (g a_c)) atan(u0 sqrt(g / (xi h a_c))) and stays at rest."""
    slope, mu, xi, tau0, rho, h0, u0 = 20.0, 0.155, 500.0, 5000.0, 2000.0, 0.5, 5.0
    b = np.radians(slope)
    a_c = tau0 / (rho * h0) + mu * G * np.cos(b) - G * np.sin(b)
    t_stop = np.sqrt(xi * h0 / (G * a_c)) * np.arctan(u0 * np.sqrt(G / (xi * h0 * a_c)))
    grid, s = inclined_strip(1.0, slope, -100.0, 100.0, rows=3)
    set_release(grid, h0)
    u = grid.add_zeros("avalanche__x_velocity", at="node")
    u[grid.at_node["avalanche__flow_depth"] > 0] = u0 * np.cos(b)
    flow = AvalancheFlow(grid, basal_friction="voellmy", voellmy_mu=mu, voellmy_xi=xi, yield_stress=tau0,
                         density=rho, earth_pressure="hydrostatic")
    middle = (grid.status_at_node == 0) & (np.abs(s) < 20.0)
    step, stopped_at = 0.02, None
    while flow.elapsed_time < 3.0:
        flow.run_one_step(step)
        if stopped_at is None and not np.any(grid.at_node["avalanche__speed"][middle]):
            stopped_at = flow.elapsed_time
    assert stopped_at == pytest.approx(t_stop, abs=2 * step)
    assert not np.any(grid.at_node["avalanche__speed"][middle])


@pytest.mark.parametrize(
    "law, kwargs",
    [
        ("voellmy", {"voellmy_mu": np.tan(np.radians(25.0)), "voellmy_xi": 1e15}),
        ("pouliquen_forterre", {"pouliquen_delta1": 25.0, "pouliquen_delta2": 25.0 + 1e-9}),
    ],
)
def test_mu_only_limits_reproduce_the_sliding_mass_law(law, kwargs):
    """V1 with the other laws reduced to a constant friction coefficient tan 25 deg."""
    slope = 35.0
    grid, s = inclined_strip(1.0, slope, -80.0, 80.0, rows=5)
    h = set_release(grid, 2.0 * np.clip(1.0 - (s / 50.0) ** 2, 0.0, None))
    flow = AvalancheFlow(grid, basal_friction=law, earth_pressure="hydrostatic", **kwargs)
    s0 = np.sum(h * s) / np.sum(h)
    flow.run_one_step(2.0)
    assert np.sum(h * s) / np.sum(h) - s0 == pytest.approx(analytic.sliding_mass_position(2.0, slope, 25.0), rel=5e-3)


def test_coefficients_accept_node_arrays_and_field_names():
    """Spatially varying Voellmy mu: the steady speed of each half of the strip follows its own mu."""
    slope, xi, h0 = 30.0, 500.0, 1.0
    grid, s = _open_strip(2.0, slope, 800.0, h0)
    across = grid.y_of_node  # rows 0..2; the core row is y = 1
    mu_field = grid.add_field("friction__voellmy_mu", np.where(s > 700.0, 0.1, 0.2), at="node")
    flow = AvalancheFlow(grid, basal_friction="voellmy", voellmy_mu="friction__voellmy_mu", voellmy_xi=xi,
                         earth_pressure="hydrostatic")
    flow.run_one_step(5.0)
    same = AvalancheFlow(_open_strip(2.0, slope, 800.0, h0)[0], basal_friction="voellmy",
                         voellmy_mu=np.array(mu_field), voellmy_xi=xi, earth_pressure="hydrostatic")
    same.run_one_step(5.0)
    np.testing.assert_array_equal(grid.at_node["avalanche__speed"], same.grid.at_node["avalanche__speed"])
    core = grid.status_at_node == 0
    fast = core & (s > 750.0) & (across == 1.0)
    slow = core & (s > 400.0) & (s < 600.0) & (across == 1.0)
    assert grid.at_node["avalanche__speed"][fast].min() > grid.at_node["avalanche__speed"][slow].max()


@settings(max_examples=20, deadline=None, derandomize=True)
@given(
    law=st.sampled_from(["coulomb", "voellmy", "pouliquen_forterre"]),
    seed=st.integers(0, 2**31 - 1),
    tau0=st.floats(0.0, 2000.0),
)
def test_friction_never_speeds_a_layer_on_flat_ground(law, seed, tau0):
    """No pressure, flat bed, uniform thickness: every cell's speed can only fall, and never reverses."""
    rng = np.random.default_rng(seed)
    grid = RasterModelGrid((8, 8), xy_spacing=1.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    set_release(grid, 0.5)
    core = grid.status_at_node == 0
    u = grid.add_zeros("avalanche__x_velocity", at="node")
    u[core] = rng.normal(0.0, 2.0, core.sum())
    before = np.abs(u).copy()
    sign = np.sign(u).copy()
    flow = AvalancheFlow(grid, basal_friction=law, yield_stress=tau0, earth_pressure="none")
    flow._read_fields()
    flow._solver.sources(0.05)  # the friction step alone, the mass held fixed
    flow._write_fields()
    after = grid.at_node["avalanche__x_velocity"]
    assert np.all(np.abs(after) <= before + 1e-15)
    assert np.all((after == 0.0) | (np.sign(after) == sign))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"basal_friction": "sliding"}, "basal_friction"),
        ({"basal_friction": "voellmy", "voellmy_xi": 0.0}, "voellmy_xi"),
        ({"basal_friction": "voellmy", "voellmy_mu": -0.1}, "voellmy_mu"),
        ({"basal_friction": "voellmy", "yield_stress": -1.0}, "yield_stress"),
        ({"basal_friction": "pouliquen_forterre", "pouliquen_delta1": 30.0, "pouliquen_delta2": 20.0}, "pouliquen_delta2"),
        ({"basal_friction": "pouliquen_forterre", "pouliquen_length": 0.0}, "pouliquen_length"),
        ({"curvature": "yes"}, "curvature"),
    ],
)
def test_bad_friction_parameters_are_named(kwargs, name):
    grid, s = inclined_strip(1.0, 30.0, 0.0, 10.0, rows=3)
    with pytest.raises(ValueError, match=name):
        AvalancheFlow(grid, **kwargs)
