"""Verification against exact solutions (V1-V5): the component reproduces them within stated tolerances."""
import numpy as np
import pytest
from builders import inclined_strip, set_release
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow, analytic


def _centre(weights, coord):
    return float(np.sum(weights * coord) / np.sum(weights))


# --------------------------------------------------------------------------- V1
@pytest.mark.parametrize("axis", ["x", "y"])
@pytest.mark.parametrize("slope, friction, a_ref, s_ref", [(35.0, 25.0, 1.8796, 3.759), (30.0, np.degrees(np.arctan(0.4)), 1.5067, 3.013)])
def test_v1_sliding_strip_follows_exact_law(axis, slope, friction, a_ref, s_ref):
    """A cross-slope-uniform strip between walls: centre of mass and mean velocity at t = 2 s within 0.5 %."""
    grid, s = inclined_strip(1.0, slope, -80.0, 80.0, rows=5, axis=axis)
    a0, h0 = 50.0, 2.0
    assert analytic.parabolic_cap_1d_valid(a0, h0, slope, friction)
    h = set_release(grid, h0 * np.clip(1.0 - (s / a0) ** 2, 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=friction, earth_pressure="hydrostatic")
    s0 = _centre(h, s)
    flow.run_one_step(2.0)
    vel = grid.at_node["avalanche__x_velocity" if axis == "x" else "avalanche__y_velocity"]
    c = np.cos(np.radians(slope))
    travelled = _centre(h, s) - s0
    mean_velocity = _centre(h, vel / c)
    assert analytic.sliding_mass_position(2.0, slope, friction) == pytest.approx(s_ref, abs=1e-3)
    assert travelled == pytest.approx(s_ref, rel=5e-3)
    assert mean_velocity == pytest.approx(2.0 * a_ref, rel=5e-3)


@pytest.mark.parametrize("earth_pressure", ["hydrostatic", "yield_criterion", "savage_hutter"])
def test_v1_thin_pile_on_plane_rotated_to_grid(earth_pressure):
    """A thin wide pile (h0/R = 0.005) on a 35 deg plane whose fall line is 30 deg off the grid's x axis.

    V1 holds for any K: on a plane the pressure forces integrate to zero (the
    deviatoric exchange of a varying K conserves momentum face by face).
    """
    slope, friction, rotation = 35.0, 25.0, np.radians(30.0)
    R, h0, ds = 100.0, 0.5, 5.0
    n = 61
    grid = RasterModelGrid((n, n), xy_spacing=ds, xy_of_lower_left=(-(n // 2) * ds, -(n // 2) * ds))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    down = grid.x_of_node * np.cos(rotation) + grid.y_of_node * np.sin(rotation)
    across = -grid.x_of_node * np.sin(rotation) + grid.y_of_node * np.cos(rotation)
    grid.add_field("topographic__elevation", -np.tan(np.radians(slope)) * down, at="node")
    xi = down / np.cos(np.radians(slope))  # along the fall line, on the bed
    grid.add_zeros("avalanche__flow_depth", at="node")
    h = set_release(grid, h0 * np.clip(1.0 - (xi**2 + across**2) / R**2, 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=friction, earth_pressure=earth_pressure)
    xi0, eta0 = _centre(h, xi), _centre(h, across)
    flow.run_one_step(2.0)
    assert _centre(h, xi) - xi0 == pytest.approx(analytic.sliding_mass_position(2.0, slope, friction), rel=1e-2)
    assert abs(_centre(h, across) - eta0) < 1e-2 * 3.759
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)


# --------------------------------------------------------------------------- V2
def _dam_break_errors(ds, rows=3, theta=22.0, delta=21.0, h0=1.0, t=5.0):
    grid, s = inclined_strip(ds, theta, -100.0, 60.0, rows=rows)
    set_release(grid, np.where(s < 0.0, h0, 0.0))
    flow = AvalancheFlow(grid, basal_friction_angle=delta, earth_pressure="hydrostatic")
    flow.run_one_step(t)
    row = grid.nodes[rows // 2, 1:-1]
    h = grid.at_node["avalanche__flow_depth"][row]
    u = grid.at_node["avalanche__x_velocity"][row] / np.cos(np.radians(theta))
    h_ref, u_ref = analytic.dam_break(s[row], t, h0, theta, delta)
    x_a = analytic.dam_break_fronts(t, h0, theta, delta)[2]
    sel = s[row] >= x_a - 20.0
    e_h = np.abs(h - h_ref)[sel].sum() / np.abs(h_ref)[sel].sum()
    e_q = np.abs(h * u - h_ref * u_ref)[sel].sum() / np.abs(h_ref * u_ref)[sel].sum()
    return e_h, e_q


@pytest.mark.parametrize("rows", [3, 7], ids=["1d-channel", "2d-strip"])
def test_v2_dam_break_on_incline(rows):
    """Mangeney et al. (2000) dam break, 1 m / 22 deg / 21 deg at 5 s: L1 errors and convergence.

    The bounds are about 1.5 times the errors the scheme reaches (h, hu: 1.66 %, 3.13 % on 1 m cells,
    0.78 %, 1.34 % on 0.5 m cells); a first-order reconstruction (3.56 %, 5.27 % and 2.33 %, 3.58 %)
    fails them, not only the convergence ratio.
    """
    e1 = _dam_break_errors(1.0, rows)
    e05 = _dam_break_errors(0.5, rows)
    assert e1[0] <= 0.025 and e1[1] <= 0.047
    assert e05[0] <= 0.012 and e05[1] <= 0.02
    assert e1[0] / e05[0] >= 1.6 and e1[1] / e05[1] >= 1.6


# --------------------------------------------------------------------------- V3
def test_v3_parabolic_cap_spreads_exactly():
    """1D parabolic cap (a0 = 80 m, h0 = 4 m, 35 deg): half-length within 0.5 %, L1 of h within 1 % at 5 s."""
    slope, friction, a0, h0, t = 35.0, 25.0, 80.0, 4.0, 5.0
    assert analytic.parabolic_cap_1d_valid(a0, h0, slope, friction)
    grid, s = inclined_strip(1.0, slope, -110.0, 140.0, rows=3)
    h = set_release(grid, analytic.parabolic_cap_1d(s, 0.0, a0, h0, slope, friction)[0])
    flow = AvalancheFlow(grid, basal_friction_angle=friction, earth_pressure="hydrostatic")
    flow.run_one_step(t)
    centre = _centre(h, s)
    half_length = np.sqrt(5.0 * _centre(h, (s - centre) ** 2))  # a^2 / 5 is the variance of a parabola
    a_ref = analytic.parabolic_cap_1d_half_length(t, a0, h0, slope)
    assert half_length == pytest.approx(a_ref, rel=5e-3)
    h_ref = analytic.parabolic_cap_1d(s, t, a0, h0, slope, friction)[0]
    core = grid.status_at_node == 0
    assert np.abs(h - h_ref)[core].sum() / h_ref[core].sum() <= 1e-2


# --------------------------------------------------------------------------- V4
def _similarity_errors(ds, t=5.0, slope=35.0, friction=25.0, L=80.0, H=4.0):
    c = np.cos(np.radians(slope))
    nx, ny = int(240 / ds) + 1, int(200 / ds) + 1
    grid = RasterModelGrid((ny, nx), xy_spacing=(ds * c, ds), xy_of_lower_left=(-100.0 * c, -100.0))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x, y = grid.x_of_node / c, grid.y_of_node
    grid.add_field("topographic__elevation", -np.tan(np.radians(slope)) * grid.x_of_node, at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    h = set_release(grid, analytic.similarity_solution(x, y, 0.0, L, L, H, slope, friction)[0])
    flow = AvalancheFlow(grid, basal_friction_angle=friction, earth_pressure="hydrostatic")
    flow.run_one_step(t)
    h_ref, u_ref, v_ref = analytic.similarity_solution(x, y, t, L, L, H, slope, friction)
    u = grid.at_node["avalanche__x_velocity"] / c
    v = grid.at_node["avalanche__y_velocity"]
    e_h = np.sqrt(np.sum((h - h_ref) ** 2) / np.sum(h_ref**2))
    q, q_ref = np.hypot(h * u, h * v), np.hypot(h_ref * u_ref, h_ref * v_ref)
    e_q = np.sqrt(np.sum((q - q_ref) ** 2) / np.sum(q_ref**2))
    return e_h, e_q


@pytest.mark.parametrize("ds, tol_h, tol_q", [(5.0, 0.03, 0.04), (2.5, 0.02, 0.03)])
def test_v4_similarity_solution(ds, tol_h, tol_q):
    """Hutter et al. (1993) 2D cap, L = 80 m, H = 4 m, 35/25 deg at 5 s: relative L2 of h and |hu|."""
    e_h, e_q = _similarity_errors(ds)
    assert e_h <= tol_h and e_q <= tol_q


# --------------------------------------------------------------------------- V5
def _plane_bend_flat(ds=1.0, slope=35.0, radius=100.0, x_flat=300.0, length=900.0):
    """Profile z(x): a plane at ``slope`` joined to flat ground at x_flat (m) by a circular bend."""
    t = np.tan(np.radians(slope))
    s = np.sin(np.radians(slope))
    x_b = x_flat - radius * s  # start of the bend
    n = int(length / ds) + 1
    grid = RasterModelGrid((3, n), xy_spacing=(ds, 1.0))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x = grid.x_of_node
    # circle of radius R tangent to the flat at x_flat: z = R - sqrt(R^2 - (x - x_flat)^2)
    z_bend = radius - np.sqrt(np.maximum(radius**2 - (x - x_flat) ** 2, 0.0))
    z_b = radius - np.sqrt(radius**2 - (x_b - x_flat) ** 2)
    z = np.where(x < x_b, z_b + t * (x_b - x), np.where(x < x_flat, z_bend, 0.0))
    grid.add_field("topographic__elevation", z, at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    return grid


def _energy_line_run(earth_pressure, friction=20.0):
    grid = _plane_bend_flat()
    x, z = grid.x_of_node, grid.at_node["topographic__elevation"]
    h = set_release(grid, np.clip(1.0 - ((x - 60.0) / 5.0) ** 2, 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=friction, earth_pressure=earth_pressure)
    weight = h / np.cos(grid.at_node["topographic__slope_angle"])  # volume per horizontal area
    x0, z0 = _centre(weight, x), _centre(weight, z)
    flow.run_until_stopped(200.0)
    assert not np.any(grid.at_node["avalanche__speed"])  # a true stop
    weight = h / np.cos(grid.at_node["topographic__slope_angle"])
    x1, z1 = _centre(weight, x), _centre(weight, z)
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)
    return x0, z0, x1, z1


def test_v5_energy_line_without_pressure():
    """Coulomb friction, no lateral pressure, 35 deg -> bend -> flat: the centre stops on the energy line."""
    friction = 20.0
    x0, z0, x1, z1 = _energy_line_run("none", friction)
    x_line = x0 + (z0 - z1) / np.tan(np.radians(friction))
    assert abs(x1 - x_line) < 1.0  # one cell
    assert analytic.travel_angle(z0, z1, x1 - x0) == pytest.approx(friction, abs=0.1)


@pytest.mark.parametrize("earth_pressure", ["hydrostatic", "yield_criterion"])
def test_v5_pressure_never_carries_the_centre_beyond_the_energy_line(earth_pressure):
    """With lateral pressure the centre stops on the energy line too, from both sides, to 0.1 deg (2.2 m).

    Pressure only stores and gives back the energy 0.5 K g h per unit mass: on this 1 m thin
    release at most 1.4 m of runout (0.5 h / tan(delta), K = 1; the yield criterion's deviatoric
    part only dissipates), and the smooth run forms no strong shock.  The centre ends 0.29 m
    (K = 1) and 0.07 m (yield criterion) beyond the line; one that stops 2.2 m short of it, or
    more, fails.
    """
    friction = 20.0
    x0, z0, x1, z1 = _energy_line_run(earth_pressure, friction)
    assert analytic.travel_angle(z0, z1, x1 - x0) == pytest.approx(friction, abs=0.1)
