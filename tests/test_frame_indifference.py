"""Frame indifference of the earth-pressure laws: the law is a tensor law in the bed's frame.

Independent references: the yield-criterion law is isotropic, so its K tensor
turns with the frame (K(R g R^T) = R K(g) R^T, clipping included); the
Savage-Hutter coefficients belong to the local downslope and cross-slope
axes; and a flow on a plane does not care how the grid is laid over it: a
fall line at 90 deg to the grid's x axis is the aligned run with x and y
swapped, and 30 deg is the mirror image of 60 deg.  The rotation difference
of the hydrostatic solver (K = 1) is the yardstick of the grid's own
dependence.
"""
import math
import os
import sys

import numpy as np
import pytest

from landlab_avalanche.numerics import exchange
from landlab_avalanche.physics.earth_pressure import (
    savage_hutter_k,
    yield_criterion_k,
    yield_criterion_tensor,
)
from landlab_avalanche.physics.yield_criteria import upsilon_table

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "benchmarks"))
from frame_indifference import cap_run, channel_run  # noqa: E402

PHI, DELTA = 35.0, 25.0
TABLE = upsilon_table(PHI, "matsuoka_nakai")
COS2_PHI = math.cos(math.radians(PHI)) ** 2
TAN_DELTA = math.tan(math.radians(DELTA))


def _rotation(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def _k_tensor(g, k_min=0.05, k_max=20.0):
    kxx, kyy, kxy = yield_criterion_tensor(g[0, 0], g[1, 1], g[0, 1], TABLE, 1e-3, k_min, k_max, 0.0, 1.0)
    return np.array([[kxx, kxy], [kxy, kyy]])


@pytest.mark.parametrize("k_min, k_max", [(0.05, 20.0), (0.5, 1.5)], ids=["wide-bounds", "clipping"])
def test_yield_criterion_tensor_turns_with_the_frame(k_min, k_max):
    rng = np.random.default_rng(11)
    for _ in range(200):
        a = rng.normal(size=(2, 2))
        g = a + a.T  # a strain rate (1/s)
        k = _k_tensor(g, k_min, k_max)
        for angle in (0.3, math.pi / 6, math.pi / 4, 1.2):
            r = _rotation(angle)
            np.testing.assert_allclose(_k_tensor(r @ g @ r.T, k_min, k_max), r @ k @ r.T, atol=1e-12)
        # principal values within the bounds
        assert np.all(np.linalg.eigvalsh(k) >= k_min - 1e-12) and np.all(np.linalg.eigvalsh(k) <= k_max + 1e-12)


def test_without_shear_the_tensor_is_the_cell_law():
    rng = np.random.default_rng(5)
    for gxx, gyy in rng.normal(size=(100, 2)):
        kxx, kyy, kxy = yield_criterion_tensor(gxx, gyy, 0.0, TABLE, 1e-3, 0.05, 20.0, 0.0, 1.0)
        kx, ky = yield_criterion_k(gxx, gyy, 0.0, TABLE, 1e-3, 0.05, 20.0, 0.0, 1.0)
        assert kxy == 0.0
        assert kxx == pytest.approx(kx, rel=1e-12) and kyy == pytest.approx(ky, rel=1e-12)


def _bed_tensor_of_plane(theta, slope, grad, model):
    """(K - I) in the (downslope, cross-slope) frame from a plane whose fall line is at theta to the grid.

    ``grad`` is the velocity gradient on the bed, d u_a / d s_b in that frame;
    it is turned into horizontal components on the grid, the kernel's
    ``_deviatoric_tensor`` evaluates the law, and its horizontal tensor T is
    read back on the bed, ``(e_a G) T (G e_b)``.
    """
    t = math.tan(math.radians(slope))
    cb = math.cos(math.radians(slope))
    b = -t * np.array([math.cos(theta), math.sin(theta)])
    e = np.array([[math.cos(theta) * cb, math.sin(theta) * cb], [-math.sin(theta), math.cos(theta)]])  # rows: d, c
    ds_dx = np.array([[math.cos(theta) / cb, math.sin(theta) / cb], [-math.sin(theta), math.cos(theta)]])
    d = e.T @ grad @ ds_dx  # d u^j / d X^k
    t_xx, t_yy, t_xy = exchange.deviatoric_tensor(
        d[0, 0], d[0, 1], d[1, 0], d[1, 1], b[0], b[1], model, TABLE, 1e-3, 0.05, 20.0, 0.0, 1.0, COS2_PHI, TAN_DELTA,
    )
    g = np.eye(2) + np.outer(b, b)
    tensor = np.array([[t_xx, t_xy], [t_xy, t_yy]])
    return (e @ g) @ tensor @ (g @ e.T)


@pytest.mark.parametrize("model", [1, 2], ids=["yield_criterion", "savage_hutter"])
def test_the_law_on_a_plane_does_not_depend_on_the_grid(model):
    rng = np.random.default_rng(3)
    for _ in range(50):
        grad = rng.normal(scale=0.5, size=(2, 2))
        ref = _bed_tensor_of_plane(0.0, 35.0, grad, model)
        if model == 1:
            k = _k_tensor(np.array([[2 * grad[0, 0], grad[0, 1] + grad[1, 0]], [grad[0, 1] + grad[1, 0], 2 * grad[1, 1]]]))
        else:  # Savage-Hutter: K_x down the fall line from d u / d x there, K_y across it
            kx, ky = savage_hutter_k(grad[0, 0], grad[1, 1], COS2_PHI, TAN_DELTA)
            k = np.diag([kx, ky])
        np.testing.assert_allclose(ref, k - np.eye(2), atol=1e-12)
        for degrees in (30.0, 45.0, 60.0, 90.0, 160.0):
            np.testing.assert_allclose(_bed_tensor_of_plane(math.radians(degrees), 35.0, grad, model), ref, atol=1e-12)


# ------------------------------------------------------------------ the cap on a plane at angles to the grid
_RUNS = {}


#: "capped": the yield criterion's pointwise law capped face by face (stress_solve="capped"); "yield_criterion"
#: is the default, the law solved implicitly on its yield set
_LAWS = {"capped": ("yield_criterion", {"stress_solve": "capped"})}


def _spread(law, theta, ds=2.0):
    key = (law, theta, ds)
    if key not in _RUNS:
        name, kwargs = _LAWS.get(law, (law, {}))
        _RUNS[key] = cap_run(theta, ds, name, **kwargs)[:2]
    return _RUNS[key]


def _difference(law, theta, ds=2.0):
    """Largest relative difference (-) of the along- and across-slope spreads to the aligned run."""
    a, b = np.array(_spread(law, 0.0, ds)), np.array(_spread(law, theta, ds))
    return float(np.max(np.abs(b / a - 1.0)))


@pytest.mark.parametrize("law", ["hydrostatic", "yield_criterion", "savage_hutter", "capped"])
def test_a_fall_line_along_y_is_the_aligned_run(law):
    # 90 deg swaps the grid's x and y: the same flow; Savage-Hutter's K_x belongs to the fall line,
    # not to the grid's x axis (the law taken on grid axes differs by 5.7 % here)
    assert _difference(law, 90.0) < 1e-4


@pytest.mark.parametrize("law", ["hydrostatic", "yield_criterion", "savage_hutter", "capped"])
def test_thirty_and_sixty_degrees_are_mirror_images(law):
    s30, s60 = np.array(_spread(law, 30.0)), np.array(_spread(law, 60.0))
    np.testing.assert_allclose(s30, s60, rtol=1e-4)


@pytest.mark.parametrize("law, bound", [("capped", 0.038), ("savage_hutter", 0.036), ("yield_criterion", 0.004)])
def test_rotation_difference_reached(law, bound):
    # what the scheme reaches at 2 m cells (a regression bound): the capped yield criterion 3.66 %,
    # Savage-Hutter 3.4 %, the implicit yield set 0.30 % (45 deg, across; along 0.01 %), against
    # 0.18-0.21 % at K = 1
    for theta in (30.0, 45.0, 60.0):
        assert _difference(law, theta) <= bound
    assert _difference("hydrostatic", 45.0) < 0.003


def _within_twice_k_equal_one(law, ds):
    yardstick = max(_difference("hydrostatic", theta, ds) for theta in (30.0, 45.0, 60.0))
    return max(_difference(law, theta, ds) for theta in (30.0, 45.0, 60.0)) <= 2.0 * yardstick


@pytest.mark.parametrize("ds", [
    2.0,
    # measured at 1 m: 0.092 % across at 45 deg against twice K = 1's 0.047 % (0.094 %: met by a hair; 0.095 %
    # with the time step of the largest K, which the implicit solve no longer takes)
    pytest.param(1.0, marks=pytest.mark.slow),
])
def test_rotation_difference_of_the_yield_set_within_twice_that_of_k_equal_one(ds):
    # the law solved on its yield set turns with the plane: measured at 45 deg 0.01 % along and 0.30 % across
    # at 2 m (K = 1: 0.21 % and 0.18 %), 0.03 % and 0.10 % at 1 m (K = 1: 0.03 % and 0.05 %).  (Before the
    # rest test took the inverse metric's cross term p_XY, it held the cap's upslope margin longer when the
    # fall line was oblique to the grid: 1.2 % along at 2 m, 1.0 % at 1 m.)
    assert _within_twice_k_equal_one("yield_criterion", ds)


@pytest.mark.xfail(strict=True, raises=AssertionError, reason="the pointwise laws (issue 11): the face-wise safeguard of the capped yield criterion binds and Savage-Hutter's K switch between the fall line's axes (3.4-3.7 % against K = 1's 0.2 %); the yield set, solved implicitly, passes")
@pytest.mark.parametrize("law", ["savage_hutter", "capped"])
def test_rotation_difference_within_twice_that_of_k_equal_one(law):
    assert _within_twice_k_equal_one(law, 2.0)


# ------------------------------------------------------------------ the shear-dominated case: a channel
_CHANNEL_RUNS = {}


def _channel_difference(law, theta, ds):
    """Largest relative difference (-) of the channel flow's spreads at theta to the aligned run (``channel_run``)."""
    for angle in (0.0, theta):
        if (law, angle, ds) not in _CHANNEL_RUNS:
            name, kwargs = _LAWS.get(law, (law, {}))
            _CHANNEL_RUNS[law, angle, ds] = np.array(channel_run(angle, ds, name, **kwargs)[:2])
    return float(np.max(np.abs(_CHANNEL_RUNS[law, theta, ds] / _CHANNEL_RUNS[law, 0.0, ds] - 1.0)))


@pytest.mark.parametrize("ds, bound", [(2.0, 0.016), (1.0, 0.005)])
def test_channel_flow_turns_with_the_grid_under_the_yield_set(ds, bound):
    # a cap in a parabolic channel: compressed across by the sides while it stretches along, sheared at the
    # edges.  Measured at 30 and 45 deg: the implicit yield set 1.27 % (2 m, across) and 0.32 % (1 m, along),
    # K = 1 0.54 % and 0.17 %, the capped pointwise law 15.9 % and 12.9 %: the case the pointwise law fails
    worst = max(_channel_difference("yield_criterion", theta, ds) for theta in (30.0, 45.0))
    assert worst <= bound
    assert max(_channel_difference("capped", theta, ds) for theta in (30.0, 45.0)) > 5.0 * worst


_TWICE_K1_AT_2M = pytest.mark.xfail(
    strict=True, raises=AssertionError, reason="measured: the channel's across spread at 45 deg differs 2.35 times "
    "as much as K = 1's at 2 m (1.27 % against 0.54 %); the differences lie inside the flow, where it is "
    "compressed across. At 1 m it is 1.9 times (0.32 % against 0.17 %)")


@pytest.mark.parametrize("ds", [pytest.param(2.0, marks=_TWICE_K1_AT_2M), 1.0])
def test_channel_flow_within_twice_the_rotation_difference_of_k_equal_one(ds):
    yardstick = max(_channel_difference("hydrostatic", theta, ds) for theta in (30.0, 45.0))
    assert max(_channel_difference("yield_criterion", theta, ds) for theta in (30.0, 45.0)) <= 2.0 * yardstick


def test_channel_flow_mirror_and_quarter_turn():
    # 90 deg swaps the grid's axes and 60 deg mirrors 30 deg: the same flow to round-off
    assert _channel_difference("yield_criterion", 90.0, 2.0) < 1e-4
    s30, s60 = (np.array(channel_run(theta, 2.0, "yield_criterion")[:2]) for theta in (30.0, 60.0))
    np.testing.assert_allclose(s30, s60, rtol=1e-4)


# ------------------------------------------------------------------ convergence with the cell size
def _observed_orders(values):
    changes = np.diff(values)
    return [math.log2(abs(a / b)) for a, b in zip(changes[:-1], changes[1:])]


@pytest.mark.slow
def test_self_convergence_of_the_cap_at_k_equal_one():
    # the yardstick: the hydrostatic cap converges at about first order or better (4, 2, 1, 0.5 m)
    along = [cap_run(0.0, ds, "hydrostatic")[0] for ds in (4.0, 2.0, 1.0, 0.5)]
    assert min(_observed_orders(along)) > 1.0


@pytest.mark.slow
@pytest.mark.xfail(strict=True, raises=AssertionError, reason="issue 11 target not reached: the yield-criterion cap converges at order < 1")
def test_self_convergence_of_the_cap_under_the_capped_yield_criterion():
    along = [cap_run(0.0, ds, "yield_criterion", stress_solve="capped")[0] for ds in (4.0, 2.0, 1.0, 0.5)]
    assert min(_observed_orders(along)) > 1.0


@pytest.mark.slow
def test_self_convergence_of_the_cap_under_the_implicit_yield_set():
    # the law solved on its yield set converges like K = 1 does, to its own answer (not toward K = 1's)
    along = [cap_run(0.0, ds, "yield_criterion", stress_solve="implicit")[0] for ds in (4.0, 2.0, 1.0, 0.5)]
    assert min(_observed_orders(along)) > 1.0
    k_one = cap_run(0.0, 1.0, "hydrostatic")[0]
    assert along[-1] < 0.8 * k_one


@pytest.mark.parametrize("ds, bound", [(2.0, 1e-3), (1.0, 1e-3)])
def test_v3_cap_under_the_yield_set_follows_its_associated_exact_solution(ds, bound):
    # the implicit solve (stress_solve="implicit"): in the 1-D strip (D_yy = 0) the associated
    # law on the Matsuoka-Nakai section gives K_xx = the section's smallest k1 (0.2217 at phi = 35 deg, an
    # independent dense search of the criterion in tests/test_yield_set.py), so V3 with that K is exact;
    # measured +0.037 % at 2 m, +0.009 % at 1 m (the capped law: +8.3 %, +8.8 %, drifting to K = 1)
    from frame_indifference import cap_1d_half_length

    from landlab_avalanche import analytic
    from landlab_avalanche.physics.yield_set import section_extremes, yield_set_table

    k_active = section_extremes(yield_set_table("matsuoka_nakai", PHI, 0.05, 20.0))[0]
    assert k_active == pytest.approx(0.2217, abs=1e-4)
    exact = analytic.parabolic_cap_1d_half_length(5.0, 80.0, 4.0, 35.0, K=k_active)
    assert cap_1d_half_length(ds, stress_solve="implicit") == pytest.approx(exact, rel=bound)


def test_v3_cap_converges_to_the_associated_solution_not_to_k_equal_one():
    from frame_indifference import cap_1d_half_length

    from landlab_avalanche import analytic
    from landlab_avalanche.physics.yield_set import section_extremes, yield_set_table

    exact = analytic.parabolic_cap_1d_half_length(
        5.0, 80.0, 4.0, 35.0, K=section_extremes(yield_set_table("matsuoka_nakai", PHI, 0.05, 20.0))[0])
    errors = [abs(cap_1d_half_length(ds, stress_solve="implicit") / exact - 1.0) for ds in (2.0, 1.0)]
    assert errors[1] < 0.5 * errors[0]


def test_the_opt_in_face_solve_refuses_dams(monkeypatch):
    # its kernel has no barriers: a dam's faces would pass stress (and the run would look right)
    from landlab import RasterModelGrid

    from landlab_avalanche import AvalancheFlow

    monkeypatch.setattr(exchange, "EXCHANGE_SWEEPS", 8)
    grid = RasterModelGrid((8, 12), xy_spacing=1.0)
    grid.add_field("topographic__elevation", 0.5 * (12.0 - grid.x_of_node), at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")[(grid.x_of_node < 4.0) & (grid.status_at_node == 0)] = 1.0
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, stress_solve="capped")
    flow.add_dam([(6.5, -1.0), (6.5, 9.0)], crest_height=2.0)
    with pytest.raises(ValueError, match="^exchange.EXCHANGE_SWEEPS: the opt-in face solve of the exchange does not "
                       "take dams"):
        flow.run_one_step(1.0)


@pytest.mark.parametrize("ds", [2.0, 1.0])
def test_v3_cap_with_the_faces_solved_follows_its_k_a_solution(ds, monkeypatch):
    # opt-in (exchange.EXCHANGE_SWEEPS > 0): the yield criterion's face impulses solved together in the
    # law's active/passive box (exchange.deviatoric_exchange_solved) instead of capped face by face;
    # reached +0.04 % at 2 m, +0.01 % at 1 m and 0.5 m (capped: +8.3 %, +8.8 %, drifting to K = 1)
    from frame_indifference import cap_1d_half_length

    from landlab_avalanche import analytic

    monkeypatch.setattr(exchange, "EXCHANGE_SWEEPS", 8)
    upsilon = 2.0 * math.sin(math.radians(PHI)) / math.sqrt(3.0 + math.sin(math.radians(PHI)) ** 2)
    exact = analytic.parabolic_cap_1d_half_length(5.0, 80.0, 4.0, 35.0, K=(1.0 - upsilon) / (1.0 + upsilon))
    assert cap_1d_half_length(ds, stress_solve="capped") == pytest.approx(exact, rel=2e-3)
