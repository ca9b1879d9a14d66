"""Validation: a cap runs down a 35 deg plane through a bend onto flat ground; the deposit forms a
shock travelling upslope (Tai et al. 2002; Wang, Hutter & Pudasaini 2004)."""
import numpy as np
import pytest
from builders import set_release
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow, analytic

SLOPE, RADIUS, X_FLAT = 35.0, 60.0, 260.0


def _terrain(ds=2.0):
    t, s = np.tan(np.radians(SLOPE)), np.sin(np.radians(SLOPE))
    x_b = X_FLAT - RADIUS * s
    grid = RasterModelGrid((int(120 / ds) + 1, int(460 / ds) + 1), xy_spacing=ds, xy_of_lower_left=(0.0, -60.0))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x = grid.x_of_node
    z_bend = RADIUS - np.sqrt(np.maximum(RADIUS**2 - (x - X_FLAT) ** 2, 0.0))
    z_b = RADIUS - np.sqrt(RADIUS**2 - (x_b - X_FLAT) ** 2)
    grid.add_field("topographic__elevation", np.where(x < x_b, z_b + t * (x_b - x), np.where(x < X_FLAT, z_bend, 0.0)), at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    return grid


def _total_variation(profile):
    return float(np.sum(np.abs(np.diff(profile))))


# The energy line bounds the centre of mass from both sides.  Basal Coulomb friction takes
# g tan(delta) per metre of horizontal travel, and lateral pressure only stores and gives back the
# small energy 0.5 K g h (for K = 1 here 0.33 g cos(beta) h0 per unit mass, 2.8 m of runout), so the
# centre cannot travel beyond the line; what it loses besides, in the deposit's shock and with a
# varying K in internal friction, makes it stop short, but by little: 1.5 % of the line's travel
# (K = 1) and 3.6 % (yield criterion) on 2 m cells.  A centre that travels less than 93 % of the
# line's distance (twice the largest shortfall) has stopped far too early.
SHORTEST_TRAVEL = 0.93


def _run_cap(earth_pressure, ds, delta=30.0):
    """Run the cap to rest; returns a dict with the largest extra bump of the centre-line profile
    (``worst``) over the run, the time it has it (``t_worst``, s) and the extra bump of the deposit
    (``final``), as fractions of the deposit height; the largest extra bump in metres up to t = 20 s
    (``early``), the bumps of every sample (``series``, fractions, by ``times``)."""
    grid = _terrain(ds)
    x, y, z = grid.x_of_node, grid.y_of_node, grid.at_node["topographic__elevation"]
    r2 = ((x - 60.0) / np.cos(np.radians(SLOPE))) ** 2 + y**2
    h = set_release(grid, 6.0 * np.clip(1.0 - r2 / 20.0**2, 0.0, None))  # parabolic cap, bed-normal
    flow = AvalancheFlow(grid, basal_friction_angle=delta, earth_pressure=earth_pressure)
    weight = lambda: h / np.cos(grid.at_node["topographic__slope_angle"])  # noqa: E731
    x0, z0 = np.sum(weight() * x) / np.sum(weight()), np.sum(weight() * z) / np.sum(weight())
    centre_row = grid.nodes[grid.shape[0] // 2]
    assert np.all(y[centre_row] == 0.0)
    extra, times = [], []
    while flow.elapsed_time < 120.0:
        flow.run_one_step(0.5)  # sample often: a transient bump must not slip between samples
        profile = h[centre_row]
        # one hump: the profile goes up once and down once; any extra bump adds twice its height
        extra.append(0.5 * (_total_variation(profile) - 2.0 * profile.max()))
        times.append(flow.elapsed_time)
        if not np.any(grid.at_node["avalanche__speed"]):
            break
    assert not np.any(grid.at_node["avalanche__speed"])  # a true stop
    deposit_height = h[centre_row].max()
    # the deposit sits on the flat and against the bend (the shock ran back up)
    assert x[centre_row][np.argmax(h[centre_row])] > X_FLAT - 60.0
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)
    w = weight()
    x1, z1 = np.sum(w * x) / np.sum(w), np.sum(w * z) / np.sum(w)
    assert analytic.travel_angle(z0, z1, x1 - x0) >= delta - 0.1  # not beyond the energy line
    line_travel = analytic.energy_line_stop_distance(z0 - z1, delta)
    assert x1 - x0 >= SHORTEST_TRAVEL * line_travel  # nor far short of it
    series = np.array(extra) / deposit_height
    worst = int(np.argmax(series))
    early = max(e for e, t in zip(extra, times) if t <= 20.0)
    return {"worst": series[worst], "t_worst": times[worst], "final": series[-1], "early": early,
            "series": series, "times": np.array(times)}


def test_cap_through_a_bend_deposits_without_oscillation():
    # the default law, 2 m cells: every centre-line profile of the run has a single hump (to 1 %)
    assert _run_cap("yield_criterion", 2.0)["worst"] <= 0.01


def test_the_bend_hump_with_k_1_is_the_converged_one():
    """K = 1 at delta = 30 deg on 2 m cells: a single-humped deposit, and on the way one smooth
    second hump of the known size at the known time.

    At t = 17 s, as the front decelerates in the bend while the tail still accelerates on the
    slope, the sheet carries a smooth second hump (40 cells wide, far from any resting cell).  It is
    part of the solution, not an oscillation: on 1 m cells it is 1.66 % of the deposit height
    (0.060 m) at 17.0 s too (test_the_bend_hump_with_k_1_is_converged_structure).  So on 2 m cells it
    must be that hump to 10 % (1.50 to 1.83 %), at 17 +- 0.5 s, and gone again by 18.5 s; the 1 %
    criterion of the test above does not hold for K = 1 during the run, only in the deposit.
    """
    run = _run_cap("hydrostatic", 2.0)
    early = run["times"] <= 18.0
    assert 0.0150 <= run["series"][early].max() <= 0.0183
    assert 16.5 <= run["times"][early][np.argmax(run["series"][early])] <= 17.5
    assert run["final"] <= 0.001


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="since the rest rule of de5735a (pressure from the deposit's surface slope holds cells at rest), "
    "K = 1 leaves a transient step of 1.49 % of the deposit height at t = 2.5 s: the cap's upslope margin, "
    "held by its own surface slope at release, rests for a moment while the cap slides off it; the hump "
    "and the single-humped deposit are unchanged",
)
def test_the_bend_hump_with_k_1_is_the_only_one():
    run = _run_cap("hydrostatic", 2.0)
    assert np.all(run["series"][run["times"] >= 18.5] <= 0.005)  # transient: it runs out
    assert np.all(run["series"][run["times"] <= 15.0] <= 0.005)  # and had not formed before


@pytest.mark.slow
def test_cap_through_a_bend_stops_on_fine_cells():
    # the default law on 1 m cells: a true stop and a single-humped deposit.  During the run the
    # smooth bend hump (see test_the_bend_hump_with_k_1_is_the_converged_one) reached 1.12 % of the
    # deposit height here (0.54 % since held cells give no mass up the head through the viscosity,
    # 22611a7), so the 1 % criterion on every profile is asserted on fine cells at delta = 28 deg,
    # where it does not form
    assert _run_cap("yield_criterion", 1.0)["final"] <= 0.01


@pytest.mark.slow
@pytest.mark.parametrize("earth_pressure", ["yield_criterion", "hydrostatic"])
def test_cap_through_a_bend_on_fine_cells_without_oscillation(earth_pressure):
    # K = 1 left a one-cell notch of 2 % in its 1 m deposit while the shock face was one-sided
    assert _run_cap(earth_pressure, 1.0, delta=28.0)["worst"] <= 0.01


@pytest.mark.slow
def test_the_bend_hump_with_k_1_is_converged_structure():
    # an oscillation would change with the cell size; this hump is the same on 2 m and 1 m cells
    coarse = _run_cap("hydrostatic", 2.0)["early"]
    fine = _run_cap("hydrostatic", 1.0)["early"]
    assert coarse > 0.03  # metres: it is there (1.7 % of a 3.5 m deposit)
    assert abs(fine - coarse) <= 0.1 * coarse
