"""The deviatoric normal stress of the earth-pressure laws, exchanged across faces as internal friction.

Independent references: conservation of momentum (every face exchange leaves
one cell and enters the other), and the continuum property of the laws that
the deviatoric stress only dissipates kinetic energy, which the exchange must
keep for any velocity field and any time step.
"""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landlab_avalanche.numerics import advection, exchange
from landlab_avalanche.numerics.codes import MOVING
from landlab_avalanche.physics.yield_criteria import upsilon_table

CLOSED = 4



def _pack(H, QX, QY, b_x, b_y, cos_beta, PXX, PYY):
    """The packed state U and terrain T the kernels take, from the arrays the tests build."""
    return np.stack([H, QX, QY]), np.stack([b_x, b_y, cos_beta, PXX, PYY])


def _deviatoric_exchange(H, QX, QY, status, moving, b_x, b_y, cos_beta, mu, dx, dy, model, table, gamma0, k_min,
                         k_max, cohesion_length, upsilon_max, cos2_phi, PXX, PYY, dt, FX, FY, box):
    """``exchange.deviatoric_exchange`` on unpacked arrays (it adds to FX, FY only)."""
    U, T = _pack(H, QX, QY, b_x, b_y, cos_beta, PXX, PYY)
    law = (model, gamma0, k_min, k_max, cohesion_length, upsilon_max, cos2_phi)
    spans = np.zeros((H.shape[0], 2), dtype=np.int64)  # the rows of the box span its columns
    spans[box[0]:box[1]] = (box[2], box[3])
    exchange.deviatoric_exchange(U, T, status, moving, FX, FY, mu, table, law, dt, dx, dy, box, spans)


def _deviatoric_exchange_solved(H, QX, QY, status, moving, b_x, b_y, cos_beta, mu, dx, dy, model, table, gamma0,
                                k_min, k_max, cohesion_length, upsilon_max, cos2_phi, PXX, PYY, dt, FX, FY, box,
                                rest, trial, sweeps, warm, shear, drive, *scratch):
    """``exchange.deviatoric_exchange_solved`` on unpacked arrays (it adds to FX, FY and fills the scratch)."""
    U, T = _pack(H, QX, QY, b_x, b_y, cos_beta, PXX, PYY)
    law = (model, gamma0, k_min, k_max, cohesion_length, upsilon_max, cos2_phi)
    forces = np.zeros((2,) + H.shape)  # the cells' pressure forces, as the solver computes them first
    advection.pressure_forces(U, T, status, moving, rest, dx, dy, box, forces)
    return exchange.deviatoric_exchange_solved(
        U, T, status, moving, rest, FX, FY, mu, table, law, dt, dx, dy, box, (trial, sweeps, warm, shear, drive),
        tuple(scratch), forces,
    )

def _p(b, cos_beta):
    """Pressure coefficient at K = 1 along the axis of bed gradient b: 0.5 g cos^2 (1 - b^2 cos^2)."""
    cos2 = cos_beta**2
    return 0.5 * 9.81 * cos2 * (1.0 - b**2 * cos2)


def _random_state(seed, shape, slope):
    """A random wet state on a plane of gradient ``slope`` closed all round: (status, H, QX, QY, b_x, b_y, cos_beta)."""
    rng = np.random.default_rng(seed)
    status = np.zeros(shape, dtype=np.int8)
    status[[0, -1], :] = CLOSED
    status[:, [0, -1]] = CLOSED
    core = status == 0
    H = np.where(core, rng.uniform(0.05, 3.0, shape), 0.0)
    QX = np.where(core, H * rng.normal(0.0, 3.0, shape), 0.0)
    QY = np.where(core, H * rng.normal(0.0, 3.0, shape), 0.0)
    b_x = np.full(shape, slope[0])
    b_y = np.full(shape, slope[1])
    cos_beta = 1.0 / np.sqrt(1.0 + b_x**2 + b_y**2)
    return status, H, QX, QY, b_x, b_y, cos_beta


def _momentum_change(FX, FY, dt, dx, dy, shape):
    """Momentum change of every cell over ``dt`` from the face fluxes: (dQX, dQY, dQZ).

    Component 1 of the face fluxes is the normal momentum, 2 the tangential
    (the shear of the tensor law), 3 the vertical (advect_momentum carries it).
    """
    dQX = np.zeros(shape)
    dQY = np.zeros(shape)
    dQZ = np.zeros(shape)
    dQX[:, 1:-1] = -dt * (FX[1, :, 1:] - FX[1, :, :-1]) / dx
    dQY[1:-1, :] = -dt * (FY[1, 1:, :] - FY[1, :-1, :]) / dy
    dQY[:, 1:-1] -= dt * (FX[2, :, 1:] - FX[2, :, :-1]) / dx
    dQX[1:-1, :] -= dt * (FY[2, 1:, :] - FY[2, :-1, :]) / dy
    dQZ[:, 1:-1] -= dt * (FX[3, :, 1:] - FX[3, :, :-1]) / dx
    return dQX, dQY, dQZ


def _exchange(seed, model, dt, shape=(9, 11), dx=2.0, dy=1.5, slope=(0.3, -0.2)):
    """Random wet state on a closed plane; returns (H, QX, QY, dQX, dQY, dQZ) of one exchange over ``dt``."""
    n_rows, n_cols = shape
    status, H, QX, QY, b_x, b_y, cos_beta = _random_state(seed, shape, slope)
    core = status == 0
    mu = np.full(shape, math.tan(math.radians(25.0)))
    moving = np.where(core, MOVING, 0).astype(np.int8)
    FX = np.zeros((4, n_rows, n_cols - 1))
    FY = np.zeros((4, n_rows - 1, n_cols))
    box = np.array([1, n_rows - 1, 1, n_cols - 1], dtype=np.int64)
    table = upsilon_table(35.0, "matsuoka_nakai")
    cos2_phi = math.cos(math.radians(35.0)) ** 2
    _deviatoric_exchange(
        H, QX, QY, status, moving, b_x, b_y, cos_beta, mu, dx, dy, model, table, 1e-3, 0.05, 20.0,
        0.0, 0.95, cos2_phi, _p(b_x, cos_beta), _p(b_y, cos_beta), dt, FX, FY, box,
    )
    dQX, dQY, dQZ = _momentum_change(FX, FY, dt, dx, dy, shape)
    dQZ[1:-1, :] -= dt * (FY[3, 1:, :] - FY[3, :-1, :]) / dy
    assert np.all(FX[0] == 0.0) and np.all(FY[0] == 0.0)  # no mass moves
    return H, QX, QY, *(np.where(core, d, 0.0) for d in (dQX, dQY, dQZ))


def _flat(shape):
    """PXX, PYY of flat ground: 0.5 g."""
    return np.full(shape, 0.5 * 9.81), np.full(shape, 0.5 * 9.81)


def _assert_conserves_and_dissipates(H, QX, QY, dQX, dQY, dQZ, slope):
    """Momentum kept to round-off, the exchanged 3D momentum tangent to the plane, the bed's kinetic energy not grown."""
    wet = H > 0.0
    scale = np.abs(QX).sum() + np.abs(QY).sum()
    assert abs(dQX.sum()) <= 1e-12 * scale
    assert abs(dQY.sum()) <= 1e-12 * scale
    # the 3D momentum stays tangent to the plane: its vertical part is b_x Q^X + b_y Q^Y
    np.testing.assert_allclose(dQZ, slope[0] * dQX + slope[1] * dQY, atol=1e-12 * scale)
    # kinetic energy on the bed, |M|^2 / (2 H) with M = (Q^X, Q^Y, b_x Q^X + b_y Q^Y): never grows,
    # even with a huge step and on a plane tilted to both axes (X and Y not orthogonal on the bed)

    def energy(qx, qy):
        qz = slope[0] * qx + slope[1] * qy
        return np.sum((qx[wet] ** 2 + qy[wet] ** 2 + qz[wet] ** 2) / H[wet])

    assert energy(QX + dQX, QY + dQY) <= energy(QX, QY) * (1.0 + 1e-14)


@settings(max_examples=40, deadline=None, database=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    model=st.sampled_from([1, 2]),
    dt=st.sampled_from([1e-3, 0.05, 10.0]),
    slope=st.sampled_from([(0.0, 0.0), (0.3, -0.2), (0.8, 0.8), (-1.2, 0.5)]),
)
def test_exchange_conserves_momentum_and_only_dissipates(seed, model, dt, slope):
    H, QX, QY, dQX, dQY, dQZ = _exchange(seed, model, dt, slope=slope)
    assert np.any(dQX != 0.0) and np.any(dQY != 0.0)  # the exchange acts
    _assert_conserves_and_dissipates(H, QX, QY, dQX, dQY, dQZ, slope)


def test_uniform_motion_exchanges_nothing():
    # no relative motion, no deviatoric exchange, whatever the law says about the (zero) strain rate
    rng_state = np.random.default_rng(1)
    shape = (6, 7)
    status = np.zeros(shape, dtype=np.int8)
    status[[0, -1], :] = CLOSED
    status[:, [0, -1]] = CLOSED
    H = np.where(status == 0, rng_state.uniform(0.5, 2.0, shape), 0.0)
    QX, QY = 3.0 * H, -1.0 * H
    FX = np.zeros((4, 6, 6))
    FY = np.zeros((4, 5, 7))
    args = (np.zeros(shape), np.zeros(shape), np.ones(shape), np.full(shape, 0.5), 1.0, 1.0)
    _deviatoric_exchange(
        H, QX, QY, status, np.where(status == 0, 2, 0).astype(np.int8), *args, 1,
        upsilon_table(35.0, "matsuoka_nakai"), 1e-3, 0.05, 20.0, 0.0, 0.95, 0.67, *_flat(shape), 0.1, FX, FY,
        np.array([1, 5, 1, 6], dtype=np.int64),
    )
    assert not FX.any() and not FY.any()


@pytest.mark.parametrize("model", [1, 2])
def test_one_dimensional_compression_pushes_the_slower_cell_with_the_passive_stress(model):
    # two cells converging along x: the faster one is held back, the slower one pushed, by
    # 0.5 g (K_p - 1) H_a H_b dt / dx (no limiter at this small step), K_p the law's passive value
    from landlab_avalanche import (
        earth_pressure_coefficients,
        savage_hutter_coefficients,
    )

    shape = (3, 4)
    status = np.full(shape, CLOSED, dtype=np.int8)
    status[1, 1:3] = 0
    H = np.zeros(shape)
    H[1, 1], H[1, 2] = 1.0, 2.0
    QX = np.zeros(shape)
    QX[1, 1] = 1.0 * H[1, 1]  # u_a = 1 m/s into a cell at rest
    QY = np.zeros(shape)
    FX = np.zeros((4, 3, 3))
    FY = np.zeros((4, 2, 4))
    dt, dx, phi, delta = 1e-4, 1.0, 35.0, 25.0
    _deviatoric_exchange(
        H, QX, QY, status, np.where(status == 0, 2, 0).astype(np.int8), np.zeros(shape), np.zeros(shape),
        np.ones(shape), np.full(shape, math.tan(math.radians(delta))), dx, 1.0, model,
        upsilon_table(phi, "matsuoka_nakai"), 1e-3, 0.05, 20.0, 0.0, 0.95, math.cos(math.radians(phi)) ** 2,
        *_flat(shape), dt, FX, FY, np.array([1, 2, 1, 3], dtype=np.int64),
    )
    if model == 1:
        k = float(earth_pressure_coefficients(-1.0, 0.0, 0.0, 0.0, phi, "matsuoka_nakai", 1e-3)[0])
    else:
        k = float(savage_hutter_coefficients(phi, delta, dudx=-1.0, dvdy=0.0)[0])
    assert k > 1.0
    impulse = 0.5 * 9.81 * (k - 1.0) * H[1, 1] * H[1, 2] * dt / dx
    assert FX[1, 1, 1] * dt / dx == pytest.approx(impulse, rel=1e-12)


def test_the_exchange_never_drives_relative_motion():
    # an x-face that extends (du > 0) while the cells are squeezed along y: the law's K_x > 1 would
    # push the two cells further apart, so nothing is exchanged across that face
    from landlab_avalanche import earth_pressure_coefficients

    shape = (5, 4)
    status = np.full(shape, CLOSED, dtype=np.int8)
    status[1:4, 1:3] = 0
    H = np.where(status == 0, 1.0, 0.0)
    QX = np.zeros(shape)
    QX[2, 2] = 0.1  # u_b - u_a = 0.1 m/s across the face (2, 1) | (2, 2)
    QY = np.zeros(shape)
    QY[1, 1:3], QY[3, 1:3] = 5.0, -5.0  # dv/dy = -5 1/s in both cells
    kx = float(earth_pressure_coefficients(0.1, -5.0, 0.0, 0.0, 35.0, "matsuoka_nakai", 1e-3)[0])
    assert kx > 1.0
    FX = np.zeros((4, 5, 3))
    FY = np.zeros((4, 4, 4))
    _deviatoric_exchange(
        H, QX, QY, status, np.where(status == 0, 2, 0).astype(np.int8), np.zeros(shape), np.zeros(shape),
        np.ones(shape), np.full(shape, 0.5), 1.0, 1.0, 1, upsilon_table(35.0, "matsuoka_nakai"), 1e-3, 0.05,
        20.0, 0.0, 0.95, 0.67, *_flat(shape), 0.01, FX, FY, np.array([1, 4, 1, 3], dtype=np.int64),
    )
    assert FX[1, 2, 1] == 0.0
    assert np.any(FY[1] != 0.0)  # while the squeezed y-faces do exchange


@pytest.mark.parametrize("model", [1, 2])
def test_on_a_plane_tilted_to_both_axes_the_work_is_measured_on_the_bed(model):
    # two cells on a plane with b = (0.8, 0.8): they separate along X on the grid (du^X = +0.5) but
    # approach along the face normal on the bed, (1 + b_x^2) du^X + b_x b_y du^Y = -3.0, because of
    # their opposite Y motion; the exchange must not add kinetic energy on the bed
    shape = (3, 4)
    status = np.full(shape, CLOSED, dtype=np.int8)
    status[1, 1:3] = 0
    H = np.zeros(shape)
    H[1, 1:3] = 1.0
    QX = np.zeros(shape)
    QY = np.zeros(shape)
    QX[1, 2], QY[1, 1], QY[1, 2] = 0.5, 3.0, -3.0
    b = np.full(shape, 0.8)
    cos_beta = 1.0 / np.sqrt(1.0 + 2.0 * 0.8**2)
    cos_beta = np.full(shape, cos_beta)
    FX = np.zeros((4, 3, 3))
    FY = np.zeros((4, 2, 4))
    dt = 1.0
    _deviatoric_exchange(
        H, QX, QY, status, np.where(status == 0, 2, 0).astype(np.int8), b, b, cos_beta,
        np.full(shape, math.tan(math.radians(25.0))), 1.0, 1.0, model, upsilon_table(35.0, "matsuoka_nakai"),
        1e-3, 0.05, 20.0, 0.0, 0.95, math.cos(math.radians(35.0)) ** 2, _p(b, cos_beta), _p(b, cos_beta), dt,
        FX, FY, np.array([1, 2, 1, 3], dtype=np.int64),
    )
    j = FX[1, 1, 1] * dt  # impulse on cell b (dx = 1), normal and tangential
    j_t = FX[2, 1, 1] * dt

    def energy(qx, qy):
        return np.sum(qx**2 + qy**2 + (0.8 * qx + 0.8 * qy) ** 2)

    after = energy(QX[1, 1:3] + np.array([-j, j]), QY[1, 1:3] + np.array([-j_t, j_t]))
    assert after <= energy(QX[1, 1:3], QY[1, 1:3]) * (1.0 + 1e-14)


def test_the_dry_margin_beside_a_flow_is_no_shear():
    # a band of 5 wet rows, translating at 5 m/s and compressing along X, between dry rows: the dry
    # cells' zero velocity must not read as a shear du/dy at the band's edges, so every row gets the
    # same K and the same exchange
    shape = (9, 8)
    status = np.full(shape, CLOSED, dtype=np.int8)
    status[1:8, 1:7] = 0
    H = np.zeros(shape)
    H[2:7, 1:7] = 1.0
    x = np.arange(shape[1], dtype=float)
    QX = np.where(H > 0.0, 5.0 - 0.3 * x, 0.0)
    QY = np.zeros(shape)
    FX = np.zeros((4, 9, 7))
    FY = np.zeros((4, 8, 8))
    _deviatoric_exchange(
        H, QX, QY, status, np.where(H > 0.0, 2, 0).astype(np.int8), np.zeros(shape), np.zeros(shape),
        np.ones(shape), np.full(shape, 0.5), 1.0, 1.0, 1, upsilon_table(35.0, "matsuoka_nakai"), 1e-3, 0.05,
        20.0, 0.0, 0.95, 0.67, *_flat(shape), 1e-4, FX, FY, np.array([1, 8, 1, 7], dtype=np.int64),
    )
    interior = FX[1, 4, 1:6]
    assert np.all(interior > 0.0)
    for row in (2, 3, 5, 6):
        np.testing.assert_allclose(FX[1, row, 1:6], interior, rtol=1e-12)


# ------------------------------------------------------------------ the face impulses solved together
def _solved(seed, model, dt, drive, slope=(0.3, -0.2), shape=(9, 11), dx=2.0, dy=1.5, sweeps=8):
    """One ``deviatoric_exchange_solved`` on a random wet state (trial velocity = the state's).

    Returns (H, QX, QY, dQX, dQY, dQZ, scale factor, (JX, JY, LX, LY, HX, HY, UX, UY)).
    """
    n_rows, n_cols = shape
    status, H, QX, QY, b_x, b_y, cos_beta = _random_state(seed, shape, slope)
    core = status == 0
    moving = np.where(core, MOVING, 0).astype(np.int8)
    FX = np.zeros((4, n_rows, n_cols - 1))
    FY = np.zeros((4, n_rows - 1, n_cols))
    box = np.array([1, n_rows - 1, 1, n_cols - 1], dtype=np.int64)
    scratch = [np.zeros(shape) for _ in range(5)] + [
        np.zeros((2, n_rows, n_cols - 1)) if k % 2 == 0 else np.zeros((2, n_rows - 1, n_cols)) for k in range(8)
    ]
    alpha, _, _ = _deviatoric_exchange_solved(
        H, QX, QY, status, moving, b_x, b_y, cos_beta, np.full(shape, math.tan(math.radians(25.0))), dx, dy,
        model, upsilon_table(35.0, "matsuoka_nakai"), 1e-3, 0.05, 20.0, 0.0, 0.95, math.cos(math.radians(35.0)) ** 2,
        _p(b_x, cos_beta), _p(b_y, cos_beta), dt, FX, FY, box, np.zeros(shape, dtype=np.int8), False, sweeps, False,
        True, drive, *scratch,
    )
    dQX, dQY, dQZ = _momentum_change(FX, FY, dt, dx, dy, shape)
    dQZ[1:-1, :] -= dt * (FY[3, 1:, :] - FY[3, :-1, :]) / dy
    assert np.all(FX[0] == 0.0) and np.all(FY[0] == 0.0)
    arrays = (scratch[5], scratch[6], scratch[7], scratch[8], scratch[9], scratch[10], scratch[2], scratch[3])
    return H, QX, QY, *(np.where(core, d, 0.0) for d in (dQX, dQY, dQZ)), alpha, arrays


@settings(max_examples=40, deadline=None, database=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    model=st.sampled_from([1, 2]),
    dt=st.sampled_from([1e-3, 0.05, 10.0]),
    slope=st.sampled_from([(0.0, 0.0), (0.3, -0.2), (0.8, 0.8), (-1.2, 0.5)]),
    drive=st.booleans(),
)
def test_solved_exchange_conserves_momentum_and_only_dissipates(seed, model, dt, slope, drive):
    H, QX, QY, dQX, dQY, dQZ, alpha, _ = _solved(seed, model, dt, drive, slope=slope)
    # the faces exchange something, unless the energy guard scaled every impulse to zero (alpha = 0)
    assert alpha == 0.0 or (np.any(dQX != 0.0) and np.any(dQY != 0.0))
    _assert_conserves_and_dissipates(H, QX, QY, dQX, dQY, dQZ, slope)


@pytest.mark.parametrize("model", [1, 2], ids=["yield_criterion", "savage_hutter"])
def test_solved_faces_take_the_law_while_they_move_and_stick_where_it_would_reverse_them(model):
    # converged (many sweeps, flat ground): every face component either takes its bound with the
    # relative velocity after the exchange keeping the sign that bound resists, or sticks (relative
    # velocity 0); with the tiny step almost every face takes the law's full stress
    H, QX, QY, dQX, dQY, dQZ, alpha, (JX, JY, LX, LY, HX, HY, UX, UY) = _solved(
        7, model, 1e-3, False, slope=(0.0, 0.0), sweeps=4000
    )
    assert alpha == 1.0
    at_bound = inside = 0
    for J, L, U, axis in ((JX, LX, HX, 1), (JY, LY, HY, 0)):
        for k in range(2):
            V = (UX if axis == 1 else UY) if k == 0 else (UY if axis == 1 else UX)
            dv = np.diff(V, axis=axis)
            dv = dv[:, 1:-1] if axis == 1 else dv[1:-1, :]
            j, lo, hi = (a[k][:, 1:-1] if axis == 1 else a[k][1:-1, :] for a in (J, L, U))
            act = lo != hi
            assert np.all(lo <= 0.0) and np.all(hi >= 0.0)  # a face never drives its relative motion
            lower = act & (j == lo)
            upper = act & (j == hi) & ~lower
            mid = act & ~lower & ~upper
            assert np.all(dv[lower] >= -1e-9) and np.all(dv[upper] <= 1e-9)
            assert np.all(np.abs(dv[mid]) <= 1e-6)
            at_bound += lower.sum() + upper.sum()
            inside += mid.sum()
    assert at_bound > 10 * max(inside, 1)
