"""Peak fields: maxima of thickness, speed and dynamic pressure, and the thin-film threshold."""
import numpy as np
import pytest
from builders import inclined_strip, set_release

from landlab_avalanche import AvalancheFlow, analytic


@pytest.mark.parametrize("h0, threshold, counted", [(0.005, 0.01, False), (0.005, 0.0, True), (0.05, 0.01, True)])
def test_peak_speed_and_pressure_only_count_flow_above_the_threshold(h0, threshold, counted):
    """A uniform layer sliding on a 35/25 deg plane reaches a t; rho (a t)^2 is its peak pressure."""
    grid, s = inclined_strip(1.0, 35.0, -20.0, 20.0, rows=5)
    set_release(grid, h0)
    flow = AvalancheFlow(grid, basal_friction_angle=25.0, earth_pressure="hydrostatic", density=300.0,
                         peak_threshold=threshold)
    flow.run_one_step(1.0)
    interior = (grid.status_at_node == 0) & (np.abs(s) < 5.0)
    v = analytic.sliding_mass_velocity(1.0, 35.0, 25.0)
    assert grid.at_node["avalanche__max_flow_depth"][interior] == pytest.approx(h0, rel=1e-12)
    if counted:
        np.testing.assert_allclose(grid.at_node["avalanche__max_speed"][interior], v, rtol=1e-9)
        np.testing.assert_allclose(grid.at_node["avalanche__max_pressure"][interior], 300.0 * v**2, rtol=1e-9)
    else:
        assert not np.any(grid.at_node["avalanche__max_speed"]) and not np.any(grid.at_node["avalanche__max_pressure"])


def test_reset_peaks_and_negative_threshold():
    grid, s = inclined_strip(1.0, 35.0, -20.0, 20.0, rows=5)
    set_release(grid, 1.0)
    flow = AvalancheFlow(grid, basal_friction_angle=25.0)
    flow.run_one_step(0.5)
    assert grid.at_node["avalanche__max_speed"].max() > 0.0
    flow.reset_peaks()
    assert not np.any(grid.at_node["avalanche__max_speed"]) and not np.any(grid.at_node["avalanche__max_flow_depth"])
    with pytest.raises(ValueError, match="peak_threshold"):
        AvalancheFlow(grid, peak_threshold=-1.0)


def test_arrival_time_is_first_time_the_front_reaches_a_node():
    """On a frictionless-enough plane the front arrives later further downslope, release nodes at 0."""
    grid, s = inclined_strip(1.0, 35.0, -20.0, 20.0, rows=5)
    h = set_release(grid, np.where(s < -10.0, 1.0, 0.0))
    released = h >= 0.01
    flow = AvalancheFlow(grid, basal_friction_angle=20.0)
    arrival = grid.at_node["avalanche__arrival_time"]
    assert np.all(arrival[released] == 0.0) and np.all(np.isnan(arrival[~released]))
    for _ in range(8):
        flow.run_one_step(0.25)
    centre = grid.nodes[2]
    reached = centre[~np.isnan(arrival[centre])]
    times = arrival[reached]
    assert times.size > np.count_nonzero(released[centre])
    assert np.all(np.diff(times) >= 0.0)  # later downslope
    assert 0.0 < times.max() <= flow.elapsed_time
    # the front runs at least as far as a sliding block, s0 + a t^2 / 2 (pressure only adds to it)
    travelled = analytic.sliding_mass_position(flow.elapsed_time, 35.0, 20.0)
    assert s[reached].max() >= -10.0 + travelled - 1.0  # within one cell
    # arrival time is where the thickness first reaches the threshold: nodes never that thick are NaN
    assert np.all(np.isnan(arrival[grid.at_node["avalanche__max_flow_depth"] < 0.01]))
    flow.reset_peaks()
    assert np.all(np.isnan(arrival))


def _oblique_gully(theta, dx=5.0):
    """A 35 deg slope bending onto flat ground, its fall line at ``theta`` to the grid, with a shallow gully."""
    from landlab import RasterModelGrid

    from landlab_avalanche.examples import plane_to_flat_profile

    grid = RasterModelGrid((90, 150), xy_spacing=dx)
    t = np.radians(theta)
    s = grid.x_of_node * np.cos(t) + grid.y_of_node * np.sin(t)
    n = -grid.x_of_node * np.sin(t) + grid.y_of_node * np.cos(t)
    z = plane_to_flat_profile(s - 50.0) + 0.002 * (n - 150.0) ** 2
    grid.add_field("topographic__elevation", z, at="node")
    return grid, (np.abs(n - 150.0) < 40.0) & (s > 100.0) & (s < 160.0)


@pytest.mark.parametrize("theta", [0.0, 30.0])
def test_peak_maps_describe_the_flow_not_its_films(theta):
    """Voellmy snow (mu 0.155, xi 4000, 200 kg/m3) down a gully, with the run's minimum flowing thickness.

    A film is fed by the flow behind it and braked harder (Voellmy's turbulent
    drag per unit mass grows as 1/h), so nowhere may a layer thinner than 5 cm
    be faster than the flow thicker than 10 cm, and the peak speed is below the
    frictionless bound sqrt(2 g drop).  The area above 1 kPa lies within the
    area the flow reached by ``peak_threshold``.
    """
    from landlab_avalanche.io.release import release_from_mask

    grid, mask = _oblique_gully(theta)
    release_from_mask(grid, mask, 1.0, clip_to_core=True)
    flow = AvalancheFlow(grid, basal_friction="voellmy", voellmy_mu=0.155, voellmy_xi=4000.0, density=200.0,
                         thin_layer=0.01)
    flow.run_until_stopped(120.0, kinetic_energy_fraction=0.01)
    assert flow.stop_reason == "kinetic_energy"
    hmax = grid.at_node["avalanche__max_flow_depth"]
    umax = grid.at_node["avalanche__max_speed"]
    pmax = grid.at_node["avalanche__max_pressure"]
    z = grid.at_node["topographic__elevation"]
    thick, films = hmax >= 0.1, (hmax > 0.0) & (hmax < 0.05)
    assert films.sum() > 20 and thick.sum() > 500  # both kinds of cells are there
    assert umax[films].max() <= umax[thick].max()
    assert umax.max() <= np.sqrt(2.0 * 9.81 * (z[mask].max() - z.min()))
    assert np.all(hmax[pmax > 1e3] >= 0.01)  # the default peak_threshold (m)
    np.testing.assert_allclose(pmax, 200.0 * umax**2, rtol=1e-12)  # both peaks at the same node and time
