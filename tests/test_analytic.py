"""Tests for the analytical reference solutions in landlab_avalanche.analytic."""

import math

import numpy as np
import pytest

from landlab_avalanche import analytic
from landlab_avalanche.analytic import (
    dam_break,
    dam_break_fronts,
    energy_line_stop_distance,
    parabolic_cap_1d,
    parabolic_cap_1d_half_length,
    parabolic_cap_1d_valid,
    similarity_scales,
    similarity_solution,
    sliding_mass_acceleration,
    sliding_mass_position,
    sliding_mass_velocity,
    travel_angle,
)

G_EARTH = 9.81


def assert_printed(value, printed, decimals):
    """Assert ``value`` agrees with a reference printed to ``decimals`` places."""
    assert abs(value - printed) < 0.6 * 10.0 ** (-decimals), (value, printed)


# ---------------------------------------------------------------------------
# sliding mass
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "slope, friction, acc, s2",
    [
        (35.0, 25.0, 1.8796, 3.759),
        (30.0, math.degrees(math.atan(0.4)), 1.5067, 3.013),
    ],
)
def test_sliding_mass_reference(slope, friction, acc, s2):
    assert_printed(sliding_mass_acceleration(slope, friction), acc, 4)
    assert_printed(sliding_mass_position(2.0, slope, friction), s2, 3)
    a = sliding_mass_acceleration(slope, friction)
    assert sliding_mass_velocity(2.0, slope, friction) == pytest.approx(2.0 * a)


def test_sliding_mass_kinematics_consistent():
    t = np.linspace(0.0, 10.0, 201)
    s = sliding_mass_position(t, 35.0, 25.0)
    v = sliding_mass_velocity(t, 35.0, 25.0)
    a = sliding_mass_acceleration(35.0, 25.0)
    np.testing.assert_allclose(np.gradient(s, t, edge_order=2), v, rtol=1e-10)
    np.testing.assert_allclose(np.gradient(v, t, edge_order=2), a, rtol=1e-10)
    # v^2 = 2 a s (work-energy)
    np.testing.assert_allclose(v**2, 2.0 * a * s, rtol=1e-12)


def test_sliding_mass_stays_at_rest_when_friction_dominates():
    assert sliding_mass_acceleration(20.0, 30.0) < 0.0
    assert sliding_mass_position(3.0, 20.0, 30.0) == 0.0
    assert sliding_mass_velocity(3.0, 20.0, 30.0) == 0.0


def test_sliding_mass_frictionless_is_free_fall_along_slope():
    a = sliding_mass_acceleration(90.0, 0.0)
    assert a == pytest.approx(G_EARTH)


# ---------------------------------------------------------------------------
# dam break
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "h0, slope, friction, t, ref",
    [
        (20.0, 30.0, 20.0, 10.0, (1.8128, 13.0351, -39.710, 351.343)),
        (1.0, 22.0, 21.0, 5.0, (0.1834, 3.0159, -12.787, 32.451)),
    ],
)
def test_dam_break_fronts_reference(h0, slope, friction, t, ref):
    m, c0, x_a, x_b = dam_break_fronts(t, h0, slope, friction)
    assert_printed(m, ref[0], 4)
    assert_printed(c0, ref[1], 4)
    assert_printed(x_a, ref[2], 3)
    assert_printed(x_b, ref[3], 3)


def test_dam_break_initial_state():
    x = np.array([-10.0, -1e-9, 0.0, 5.0])
    h, u = dam_break(x, 0.0, 3.0, 30.0, 20.0)
    np.testing.assert_array_equal(h, [3.0, 3.0, 0.0, 0.0])
    np.testing.assert_array_equal(u, 0.0)


@pytest.mark.parametrize(
    "h0, slope, friction, t",
    [(20.0, 30.0, 20.0, 10.0), (1.0, 22.0, 21.0, 5.0), (2.0, 0.0, 0.0, 3.0)],
)
def test_dam_break_continuity_at_fronts(h0, slope, friction, t):
    m, c0, x_a, x_b = dam_break_fronts(t, h0, slope, friction)
    tiny = 1e-7 * max(abs(x_a), abs(x_b), 1.0)
    h, u = dam_break(
        [x_a - tiny, x_a + tiny, x_b - tiny, x_b, x_b + tiny], t, h0, slope, friction
    )
    assert h[0] == pytest.approx(h0)
    assert h[1] == pytest.approx(h0, rel=1e-6)
    assert u[0] == pytest.approx(m * t)
    assert u[1] == pytest.approx(m * t, abs=1e-5)
    assert h[2] == pytest.approx(0.0, abs=1e-9)
    assert h[3] == pytest.approx(0.0, abs=1e-12)
    assert h[4] == 0.0
    # the front moves with the flow velocity at the front
    assert u[3] == pytest.approx(m * t + 2.0 * c0)


def test_dam_break_frictionless_horizontal_is_ritter():
    # theta = delta = 0, K = 1: classical Ritter solution
    h0, t = 2.0, 1.5
    c0 = math.sqrt(G_EARTH * h0)
    x = np.linspace(-c0 * t + 1e-6, 2.0 * c0 * t - 1e-6, 50)
    h, u = dam_break(x, t, h0, 0.0, 0.0)
    np.testing.assert_allclose(h, (2.0 * c0 - x / t) ** 2 / (9.0 * G_EARTH))
    np.testing.assert_allclose(u, 2.0 / 3.0 * (x / t + c0))


@pytest.mark.parametrize(
    "h0, slope, friction, K", [(20.0, 30.0, 20.0, 1.0), (1.0, 22.0, 21.0, 0.7)]
)
def test_dam_break_satisfies_pde_in_rarefaction(h0, slope, friction, K):
    t = 4.0
    m, c0, x_a, x_b = dam_break_fronts(t, h0, slope, friction, K=K)
    x = np.linspace(x_a, x_b, 41)[5:-5]
    dx = 1e-3 * (x_b - x_a)
    dt = 1e-4 * t

    def hu(xx, tt):
        h, u = dam_break(xx, tt, h0, slope, friction, K=K)
        return h, u

    h, u = hu(x, t)
    h_tp, u_tp = hu(x, t + dt)
    h_tm, u_tm = hu(x, t - dt)
    h_xp, u_xp = hu(x + dx, t)
    h_xm, u_xm = hu(x - dx, t)

    dh_dt = (h_tp - h_tm) / (2 * dt)
    dq_dx = (h_xp * u_xp - h_xm * u_xm) / (2 * dx)
    # the terms are O(1) in magnitude; their sum vanishes up to FD error
    scale = np.max(np.abs(dh_dt))
    assert scale > 1e-2
    assert np.max(np.abs(dh_dt + dq_dx)) < 1e-5 * scale

    cos_t = math.cos(math.radians(slope))
    du_dt = (u_tp - u_tm) / (2 * dt)
    du_dx = (u_xp - u_xm) / (2 * dx)
    dh_dx = (h_xp - h_xm) / (2 * dx)
    residual = du_dt + u * du_dx + K * G_EARTH * cos_t * dh_dx - m
    assert np.max(np.abs(du_dt)) > 1e-1
    np.testing.assert_allclose(residual, 0.0, atol=1e-6)


def test_dam_break_mass_budget():
    # Mass between x = -L and the front grows by the inflow h0 * m t at x = -L.
    h0, slope, friction, t = 20.0, 30.0, 20.0, 10.0
    m, c0, x_a, x_b = dam_break_fronts(t, h0, slope, friction)
    L = 100.0
    x = np.linspace(-L, x_b + 50.0, 400001)
    h, _ = dam_break(x, t, h0, slope, friction)
    mass = np.sum(0.5 * (h[1:] + h[:-1]) * np.diff(x))
    assert mass == pytest.approx(h0 * L + 0.5 * h0 * m * t**2, rel=1e-6)


def test_dam_break_negative_time_raises():
    with pytest.raises(ValueError):
        dam_break([0.0], -1.0, 1.0, 30.0, 20.0)


# ---------------------------------------------------------------------------
# parabolic cap (1D)
# ---------------------------------------------------------------------------
CAP = dict(a0=80.0, h0=4.0, slope_angle=35.0)


@pytest.mark.parametrize(
    "t, a_ref", [(0.0, 80.0), (1.0, 80.40112), (2.0, 81.59657), (5.0, 89.65909)]
)
def test_cap_half_length_reference(t, a_ref):
    assert_printed(parabolic_cap_1d_half_length(t, **CAP), a_ref, 5)


def test_cap_half_length_vectorized_and_inverts_closed_form():
    t = np.array([0.0, 1e-6, 0.3, 1.0, 5.0, 60.0, 1e4])
    a = parabolic_cap_1d_half_length(t, **CAP)
    assert a.shape == t.shape
    a0, h0 = CAP["a0"], CAP["h0"]
    c = 1.5 * G_EARTH * math.cos(math.radians(35.0)) * 4.0 / 3.0 * h0 * a0
    R = a / a0
    t_back = (
        a0**1.5
        / math.sqrt(2 * c)
        * (np.sqrt(R * (R - 1)) + np.log(np.sqrt(R) + np.sqrt(R - 1)))
    )
    # R - 1 loses digits for tiny t, so compare the closed form away from 0
    np.testing.assert_allclose(t_back[2:], t[2:], rtol=1e-10)
    assert np.all(np.diff(a) > 0.0)
    # small-time expansion a = a0 + c t^2 / (2 a0^2) + O(t^4)
    assert a[1] - a0 == pytest.approx(c * 1e-12 / (2 * a0**2), rel=1e-9)


def test_cap_half_length_satisfies_ode():
    a0, h0 = CAP["a0"], CAP["h0"]
    c = 1.5 * G_EARTH * math.cos(math.radians(35.0)) * 4.0 / 3.0 * h0 * a0
    t = np.array([0.5, 2.0, 5.0, 20.0])
    dt = 1e-2
    a = parabolic_cap_1d_half_length(t, **CAP)
    ap = parabolic_cap_1d_half_length(t + dt, **CAP)
    am = parabolic_cap_1d_half_length(t - dt, **CAP)
    a_dd = (ap - 2.0 * a + am) / dt**2
    np.testing.assert_allclose(a_dd, c / a**2, rtol=1e-5)
    # energy integral a'^2 / 2 = c (1/a0 - 1/a)
    a_d = (ap - am) / (2.0 * dt)
    np.testing.assert_allclose(a_d, np.sqrt(2.0 * c * (1.0 / a0 - 1.0 / a)), rtol=1e-5)


@pytest.mark.parametrize("t", [0.0, 1.0, 5.0, 15.0])
def test_cap_volume_conserved(t):
    a0, h0 = CAP["a0"], CAP["h0"]
    x = np.linspace(-200.0, 500.0, 140001)
    h, _ = parabolic_cap_1d(x, t, a0, h0, 35.0, 25.0, x_c0=10.0)
    volume = np.sum(0.5 * (h[1:] + h[:-1]) * np.diff(x))
    assert volume == pytest.approx(4.0 / 3.0 * h0 * a0, rel=1e-6)


def test_cap_profile_shape_and_centre():
    a0, h0, t, x_c0 = 80.0, 4.0, 5.0, 10.0
    a = parabolic_cap_1d_half_length(t, a0, h0, 35.0)
    acc = sliding_mass_acceleration(35.0, 25.0)
    x_c = x_c0 + sliding_mass_position(t, 35.0, 25.0)
    h, u = parabolic_cap_1d(
        np.array([x_c - a - 1.0, x_c, x_c + a + 1.0]),
        t,
        a0,
        h0,
        35.0,
        25.0,
        x_c0=x_c0,
    )
    assert h[1] == pytest.approx(h0 * a0 / a)
    assert u[1] == pytest.approx(acc * t)
    assert h[0] == 0.0 and h[2] == 0.0
    assert u[0] == 0.0 and u[2] == 0.0


def test_cap_satisfies_pde():
    a0, h0, slope, friction, K = 80.0, 4.0, 35.0, 25.0, 0.8
    t, dt, dx = 5.0, 1e-3, 1e-2
    a = parabolic_cap_1d_half_length(t, a0, h0, slope, K=K)
    x_c = sliding_mass_position(t, slope, friction)
    x = x_c + np.linspace(-0.9, 0.9, 19) * a

    def state(xx, tt):
        return parabolic_cap_1d(xx, tt, a0, h0, slope, friction, K=K)

    h, u = state(x, t)
    h_tp, u_tp = state(x, t + dt)
    h_tm, u_tm = state(x, t - dt)
    h_xp, u_xp = state(x + dx, t)
    h_xm, u_xm = state(x - dx, t)
    mass = (h_tp - h_tm) / (2 * dt) + (h_xp * u_xp - h_xm * u_xm) / (2 * dx)
    np.testing.assert_allclose(mass, 0.0, atol=1e-7)

    sin_z, cos_z = math.sin(math.radians(slope)), math.cos(math.radians(slope))
    tan_d = math.tan(math.radians(friction))
    momentum = (
        (u_tp - u_tm) / (2 * dt)
        + u * (u_xp - u_xm) / (2 * dx)
        + K * G_EARTH * cos_z * (h_xp - h_xm) / (2 * dx)
        - G_EARTH * (sin_z - tan_d * cos_z)
    )
    np.testing.assert_allclose(momentum, 0.0, atol=1e-6)


def test_cap_valid_criterion():
    assert parabolic_cap_1d_valid(80.0, 4.0, 35.0, 25.0)
    assert not parabolic_cap_1d_valid(80.0, 4.0, 35.0, 33.0)
    assert not parabolic_cap_1d_valid(80.0, 4.0, 35.0, 25.0, K=3.0)


@pytest.mark.parametrize("friction, valid", [(25.0, True), (34.0, False)])
def test_cap_valid_matches_rear_velocity(friction, valid):
    a0, h0 = 80.0, 4.0
    assert parabolic_cap_1d_valid(a0, h0, 35.0, friction) is valid
    ts = np.linspace(0.05, 30.0, 60)
    rear_u = []
    for t in ts:
        a = parabolic_cap_1d_half_length(t, a0, h0, 35.0)
        x_rear = sliding_mass_position(t, 35.0, friction) - a * (1.0 - 1e-9)
        _, u = parabolic_cap_1d([x_rear], t, a0, h0, 35.0, friction)
        rear_u.append(u[0])
    assert bool(min(rear_u) >= 0.0) is valid


# ---------------------------------------------------------------------------
# similarity solution (2D)
# ---------------------------------------------------------------------------
SIM = dict(L_x=80.0, L_y=80.0, H=4.0, slope_angle=35.0, friction_angle=25.0)


@pytest.mark.parametrize(
    "t, g_ref, f_ref, centre_ref, hmax_ref",
    [(1.0, 1.00501, 1.00167, 0.940, 3.9734), (5.0, 1.11998, 1.03954, 23.495, 3.4356)],
)
def test_similarity_reference(t, g_ref, f_ref, centre_ref, hmax_ref):
    sc = similarity_scales(t, **SIM)
    assert_printed(sc["g_"], g_ref, 5)
    assert_printed(sc["f"], f_ref, 5)
    assert_printed(sc["centre"], centre_ref, 3)
    assert_printed(sc["h_max"], hmax_ref, 4)


def test_similarity_vector_time_matches_scalar():
    t = np.array([5.0, 0.0, 0.01, 1.0])
    sc = similarity_scales(t, **SIM)
    for i, ti in enumerate(t):
        single = similarity_scales(float(ti), **SIM)
        for key in ("g_", "f", "dg_dtau", "df_dtau", "h_max"):
            assert sc[key][i] == pytest.approx(single[key], rel=1e-13)
    assert sc["g_"][1] == 1.0 and sc["f"][1] == 1.0


def test_similarity_rk4_converged():
    A, B, C, D = analytic._similarity_coefficients(
        80.0, 80.0, 4.0, 35.0, 25.0, 1.0, 1.0
    )
    tau = np.array([0.35, 1.75, 3.0])
    fine = analytic._similarity_shape(tau, A, B, C, D)
    coarse = analytic._similarity_shape(tau, A, B, C, D, dtau=1e-3)
    late_start = analytic._similarity_shape(tau, A, B, C, D, tau_start=0.05)
    for f_, c_, l_ in zip(fine, coarse, late_start):
        np.testing.assert_allclose(c_, f_, rtol=0.0, atol=1e-10)
        np.testing.assert_allclose(l_, f_, rtol=0.0, atol=1e-9)


def test_similarity_shape_satisfies_ode():
    A, B, C, D = 0.57, 0.04, 0.38, 0.09
    tau = np.array([0.3, 1.0, 2.0])
    dtau = 1e-3
    G, Gp, F, Fp = analytic._similarity_shape(tau, A, B, C, D)
    Gs = analytic._similarity_shape(
        np.concatenate([tau - dtau, tau + dtau]), A, B, C, D
    )
    Gm, Gpm, Fm, Fpm = (arr[:3] for arr in Gs)
    Gpl, Gpp, Fpl, Fpp = (arr[3:] for arr in Gs)
    G_dd = (Gpl - 2 * G + Gm) / dtau**2
    F_dd = (Fpl - 2 * F + Fm) / dtau**2
    np.testing.assert_allclose((Gpl - Gm) / (2 * dtau), Gp, rtol=1e-6)
    np.testing.assert_allclose((Fpl - Fm) / (2 * dtau), Fp, rtol=1e-6)
    np.testing.assert_allclose(G_dd, 2 * B / (G**2 * F), rtol=1e-5)
    np.testing.assert_allclose(
        F_dd, 2 * D / (G * F**2) - C * Fp / ((A - C) * tau), rtol=1e-5
    )


def test_similarity_series_start_matches_ode_at_origin():
    A, B, C, D = analytic._similarity_coefficients(
        80.0, 80.0, 4.0, 35.0, 25.0, 1.0, 1.0
    )
    G, Gp, F, Fp = analytic._similarity_shape(np.array([1e-3]), A, B, C, D)
    assert G[0] == pytest.approx(1.0 + B * 1e-6, rel=1e-12)
    assert F[0] == pytest.approx(1.0 + D * (A - C) / A * 1e-6, rel=1e-12)


@pytest.mark.parametrize("t", [1.0, 5.0])
def test_similarity_volume_conserved(t):
    L_x, L_y, H = 80.0, 60.0, 4.0
    sc = similarity_scales(t, L_x, L_y, H, 35.0, 25.0)
    n = 801
    x = sc["centre"] + np.linspace(-1.0, 1.0, n) * sc["a"] * 1.01
    y = np.linspace(-1.0, 1.0, n) * sc["b"] * 1.01
    X, Y = np.meshgrid(x, y, indexing="ij")
    h, _, _ = similarity_solution(X, Y, t, L_x, L_y, H, 35.0, 25.0)
    dx, dy = x[1] - x[0], y[1] - y[0]
    volume = np.sum(h) * dx * dy
    assert volume == pytest.approx(0.5 * math.pi * H * L_x * L_y, rel=1e-4)


def test_similarity_initial_state():
    x = np.array([0.0, 40.0, 0.0, 90.0])
    y = np.array([0.0, 0.0, 40.0, 0.0])
    h, u, v = similarity_solution(x, y, 0.0, **SIM)
    np.testing.assert_allclose(h, [4.0, 3.0, 3.0, 0.0])
    np.testing.assert_allclose(u, 0.0, atol=1e-15)
    np.testing.assert_allclose(v, 0.0, atol=1e-15)


def test_similarity_satisfies_mass_equation_anisotropic():
    # L_x != L_y exercises the velocity scaling of v
    L_x, L_y, H, slope, friction = 80.0, 50.0, 4.0, 35.0, 25.0
    t, dt, d = 4.0, 1e-3, 1e-2
    sc = similarity_scales(t, L_x, L_y, H, slope, friction, K_x=0.9, K_y=1.2)
    xs = sc["centre"] + np.array([-0.5, 0.0, 0.3, 0.6]) * sc["a"]
    ys = np.array([-0.4, 0.0, 0.2, 0.5]) * sc["b"]
    X, Y = np.meshgrid(xs, ys, indexing="ij")

    def state(xx, yy, tt):
        return similarity_solution(
            xx, yy, tt, L_x, L_y, H, slope, friction, K_x=0.9, K_y=1.2
        )

    h, u, v = state(X, Y, t)
    h_tp = state(X, Y, t + dt)[0]
    h_tm = state(X, Y, t - dt)[0]
    h_xp, u_xp, _ = state(X + d, Y, t)
    h_xm, u_xm, _ = state(X - d, Y, t)
    h_yp, _, v_yp = state(X, Y + d, t)
    h_ym, _, v_ym = state(X, Y - d, t)
    residual = (
        (h_tp - h_tm) / (2 * dt)
        + (h_xp * u_xp - h_xm * u_xm) / (2 * d)
        + (h_yp * v_yp - h_ym * v_ym) / (2 * d)
    )
    scale = np.max(np.abs((h_yp * v_yp - h_ym * v_ym) / (2 * d)))
    assert scale > 1e-3
    np.testing.assert_allclose(residual, 0.0, atol=1e-6)

    # x-momentum with earth pressure K_x and Coulomb friction
    sin_z, cos_z = math.sin(math.radians(slope)), math.cos(math.radians(slope))
    tan_d = math.tan(math.radians(friction))
    u_tp = state(X, Y, t + dt)[1]
    u_tm = state(X, Y, t - dt)[1]
    momentum = (
        (u_tp - u_tm) / (2 * dt)
        + u * (u_xp - u_xm) / (2 * d)
        + 0.9 * G_EARTH * cos_z * (h_xp - h_xm) / (2 * d)
        - G_EARTH * (sin_z - tan_d * cos_z)
    )
    np.testing.assert_allclose(momentum, 0.0, atol=1e-5)


def test_similarity_rejects_non_accelerating_mass():
    with pytest.raises(ValueError):
        similarity_scales(1.0, 80.0, 80.0, 4.0, 25.0, 30.0)


# ---------------------------------------------------------------------------
# energy line
# ---------------------------------------------------------------------------
def test_travel_angle():
    assert travel_angle(100.0, 0.0, 100.0) == pytest.approx(45.0)
    assert travel_angle(1000.0, 500.0, 500.0 / math.tan(math.radians(20.0))) == (
        pytest.approx(20.0)
    )
    np.testing.assert_allclose(
        travel_angle(np.array([10.0, 20.0]), 0.0, 10.0),
        [45.0, math.degrees(math.atan(2.0))],
    )
    with pytest.raises(ValueError):
        travel_angle(10.0, 0.0, 0.0)


def test_energy_line_stop_distance():
    assert energy_line_stop_distance(100.0, 45.0) == pytest.approx(100.0)
    assert energy_line_stop_distance(300.0, 20.0) == pytest.approx(
        300.0 / math.tan(math.radians(20.0))
    )
    d = energy_line_stop_distance(250.0, 28.0)
    assert travel_angle(250.0, 0.0, d) == pytest.approx(28.0)
    with pytest.raises(ValueError):
        energy_line_stop_distance(100.0, 0.0)


@pytest.mark.parametrize("slope, friction", [(35.0, 25.0), (45.0, 30.0), (60.0, 10.0)])
def test_energy_line_matches_slope_then_flat_kinematics(slope, friction):
    # Block slides from rest down a plane of vertical drop Hd, then continues
    # (same speed) on flat ground decelerating at g tan(delta).
    drop = 200.0
    beta = math.radians(slope)
    length = drop / math.sin(beta)
    a = sliding_mass_acceleration(slope, friction)
    t_bottom = math.sqrt(2.0 * length / a)
    assert sliding_mass_position(t_bottom, slope, friction) == pytest.approx(length)
    speed = sliding_mass_velocity(t_bottom, slope, friction)
    flat = speed**2 / (2.0 * G_EARTH * math.tan(math.radians(friction)))
    total = length * math.cos(beta) + flat
    assert energy_line_stop_distance(drop, friction) == pytest.approx(total)
