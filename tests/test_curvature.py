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


# --------------------------------------------------------------------------- beds oblique to the grid
# On a bed z = f(n), n = X cos(phi) + Y sin(phi), the curvature tensor is b_ij = f'' n_i n_j: at an
# angle to the grid its cross term b_XY = f'' cos(phi) sin(phi) carries part of the centrifugal load
# (half of it at 45 deg: kappa |u|^2 = f'' U^2 (cos^4 + 2 cos^2 sin^2 + sin^4)), while a bed along x
# has none.  The same bed, aligned or oblique, is the same physical problem.


@pytest.mark.parametrize("azimuth", [30.0, 45.0])
def test_friction_at_the_bottom_of_an_oblique_cylinder_follows_the_exact_normal_load(azimuth):
    """The cylinder of the test above, its axis at ``azimuth`` + 90 deg to x: the same deceleration."""
    R, U, mu, dx = 50.0, 20.0, np.tan(np.radians(20.0)), 0.5
    phi = np.radians(azimuth)
    grid = RasterModelGrid((41, 41), xy_spacing=dx, xy_of_lower_left=(-10.0, -10.0))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    n = grid.x_of_node * np.cos(phi) + grid.y_of_node * np.sin(phi)  # across the cylinder's axis
    grid.add_field("topographic__elevation", R - np.sqrt(R**2 - n**2), at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    set_release(grid, 0.5)
    core = grid.status_at_node == 0
    cos_b = np.sqrt(R**2 - n**2) / R  # the bed-parallel speed U across the axis, in horizontal components
    grid.add_field("avalanche__x_velocity", np.where(core, U * cos_b * np.cos(phi), 0.0), at="node")
    grid.add_field("avalanche__y_velocity", np.where(core, U * cos_b * np.sin(phi), 0.0), at="node")
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, earth_pressure="none", curvature=True)
    bottom = grid.nodes[20, 20]
    assert n[bottom] == 0.0
    dt = 0.25 * flow.calc_time_step()
    flow.run_one_step(dt)
    deceleration = (U - grid.at_node["avalanche__speed"][bottom]) / dt
    assert deceleration == pytest.approx(mu * (G + U**2 / R), rel=2e-2)


SLOPE, RADIUS, N_FLAT = 35.0, 40.0, 100.0


def _bend_profile(n):
    """A 35 deg plane joined to flat ground at n = N_FLAT (m) by a circular bend of radius RADIUS."""
    t, s = np.tan(np.radians(SLOPE)), np.sin(np.radians(SLOPE))
    n_b = N_FLAT - RADIUS * s
    z_bend = RADIUS - np.sqrt(np.maximum(RADIUS**2 - (n - N_FLAT) ** 2, 0.0))
    z_b = RADIUS - np.sqrt(RADIUS**2 - (n_b - N_FLAT) ** 2)
    return np.where(n < n_b, z_b + t * (n_b - n), np.where(n < N_FLAT, z_bend, 0.0))


def _run_through_oblique_bend(azimuth, curvature=True, ds=2.0):
    """Centre of mass (along, across the fall line; m) and mean speed (m/s) at 8 s and 12 s, and at rest."""
    phi = np.radians(azimuth)
    # the strip 0 <= n <= 170 m, |e| <= 25 m of the bed, inside a grid rotated by -phi against it
    n_c, e_c = np.array([0.0, 0.0, 170.0, 170.0]), np.array([-25.0, 25.0, -25.0, 25.0])
    x_c, y_c = n_c * np.cos(phi) - e_c * np.sin(phi), n_c * np.sin(phi) + e_c * np.cos(phi)
    shape = (int(np.ptp(y_c) / ds) + 1, int(np.ptp(x_c) / ds) + 1)
    grid = RasterModelGrid(shape, xy_spacing=ds, xy_of_lower_left=(x_c.min(), y_c.min()))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x, y = grid.x_of_node, grid.y_of_node
    n, e = x * np.cos(phi) + y * np.sin(phi), -x * np.sin(phi) + y * np.cos(phi)
    grid.add_field("topographic__elevation", _bend_profile(n), at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    c = np.cos(np.radians(SLOPE))
    h = set_release(grid, 2.0 * np.clip(1.0 - (((n - 25.0) / c) ** 2 + e**2) / 10.0**2, 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=25.0, earth_pressure="hydrostatic", curvature=curvature)
    samples = []
    for t in (8.0, 12.0, None):
        if t is None:
            flow.run_until_stopped(100.0)
            assert not np.any(grid.at_node["avalanche__speed"])
        else:
            flow.run_one_step(t - flow.elapsed_time)
        w = h / np.cos(grid.at_node["topographic__slope_angle"])
        samples.append((_centre(w, n), _centre(w, e), _centre(w, grid.at_node["avalanche__speed"])))
    return samples


@pytest.fixture(scope="module")
def aligned_bend():
    return _run_through_oblique_bend(0.0)


@pytest.mark.parametrize("azimuth", [30.0, 45.0])
def test_a_bend_oblique_to_the_grid_slows_and_stops_the_mass_as_one_along_x(aligned_bend, azimuth):
    """35 deg plane, 40 m bend, flat, at 30 / 45 deg to x, against the same bed along x (2 m cells).

    The aligned bed has b_XY = 0, so it is a reference free of the cross term.  Aligned and oblique
    runs agree to 0.07 m in the centre of mass at 8 and 12 s, 0.02 m/s in the mean speed at 8 s and
    0.13 m at rest (the centrifugal load shortens the runout by 11 m); with the cross term of the load
    halved, the oblique mass is 1.4 m (30 deg) / 1.9 m (45 deg) further at 12 s, 0.17 / 0.22 m/s faster
    at 8 s and stops 1.6 / 2.2 m further.
    """
    oblique = _run_through_oblique_bend(azimuth)
    for (n_a, _, _), (n_o, e_o, _) in zip(aligned_bend, oblique):
        assert abs(n_o - n_a) <= 0.3
        assert abs(e_o) <= 0.1  # no drift across the fall line
    assert abs(oblique[0][2] - aligned_bend[0][2]) <= 0.05  # mean speed in the bend at 8 s


def test_the_centrifugal_load_in_the_oblique_bend_matters(aligned_bend):
    """The check above is sensitive: without the load the mass stops 11 m further."""
    free = _run_through_oblique_bend(0.0, curvature=False)
    assert free[2][0] > aligned_bend[2][0] + 5.0
