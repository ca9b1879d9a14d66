"""The flux stage: limited reconstruction, central-upwind face fluxes, the outflow limiter, mass and momentum updates."""
import numpy as np
from numba import njit, prange

from .cells import _onto_bed, _pair_span, _wall_reaction
from .codes import B_X, B_Y, CLOSED, CORE, COS_BETA, MASS, MOMENTUM_X, MOMENTUM_Y, MOVING, P_XX, P_YY
from .fluxes import central_upwind_flux
from .pressure import pressure_force
from .reconstruct import limited_slope


@njit(cache=True)
def _velocity(h, qn, qt, bn, bt):
    """(u_n, u_t, u_z) of a cell from its state: u = Q / H (0 where dry), u_z = b_n u_n + b_t u_t."""
    if h <= 0.0:
        return 0.0, 0.0, 0.0
    un = qn / h
    ut = qt / h
    return un, ut, bn * un + bt * ut


@njit(cache=True)
def _face_value(h_m, h_0, h_p, qn_m, qn_0, qn_p, qt_m, qt_0, qt_p, bn_m, bn_0, bn_p, bt_m, bt_0, bt_p, limited, sign):
    """H, u_n, u_t, u_z of a cell (values ``*_0``) reconstructed toward its face in direction ``sign``.

    ``*_m`` and ``*_p`` are the values of its neighbours behind and ahead
    along the face normal (H, the momentum components normal and tangential
    to the face, and the bed slopes along them); ``limited`` is False next to
    a boundary (first order there).  The helpers of the kernels take
    scalars, not arrays: numba counts the references of every array passed to
    a function, and those atomic updates cost more than the arithmetic here.
    """
    if h_0 <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    un, ut, uz = _velocity(h_0, qn_0, qt_0, bn_0, bt_0)
    h = h_0
    if limited:
        h = h + sign * 0.5 * limited_slope(h_m, h_0, h_p)
        if h_m > 0.0 and h_p > 0.0:
            un_m, ut_m, uz_m = _velocity(h_m, qn_m, qt_m, bn_m, bt_m)
            un_p, ut_p, uz_p = _velocity(h_p, qn_p, qt_p, bn_p, bt_p)
            un = un + sign * 0.5 * limited_slope(un_m, un, un_p)
            ut = ut + sign * 0.5 * limited_slope(ut_m, ut, ut_p)
            uz = uz + sign * 0.5 * limited_slope(uz_m, uz, uz_p)
    return h, un, ut, uz


@njit(cache=True)
def _ghost_normal_velocity(un_core, ghost_status, outward_sign):
    """Normal velocity of the ghost state: a mirror at walls and for inflow, a copy for outflow."""
    if ghost_status != CLOSED and un_core * outward_sign > 0.0:
        return un_core
    return -un_core


@njit(cache=True)
def _riemann(s_l, s_r, m_l, m_r, l, r):
    """Advective flux at a face from the two sides' statuses, states of motion and face states.

    A side state is (H, u_n, u_t, u_z, P_nn / H^2, b_n), with b_n the bed slope
    along the face normal (for the vertical velocity of a mirrored ghost).  A
    non-core side is a ghost state that moves with its core neighbour.  Between
    two moving cells the flux is central-upwind; where only one side moves, the
    resting side gives nothing and the flux is the moving side's own outflow,
    if it points across the face; between resting cells there is no flux.
    """
    h_l, un_l, ut_l, uz_l, pnn_l, bn_l = l
    h_r, un_r, ut_r, uz_r, pnn_r, bn_r = r
    if s_l != CORE:
        h_l, ut_l, pnn_l, m_l = h_r, ut_r, pnn_r, m_r
        un_l = _ghost_normal_velocity(un_r, s_l, -1.0)
        uz_l = uz_r + bn_r * (un_l - un_r)
    elif s_r != CORE:
        h_r, ut_r, pnn_r, m_r = h_l, ut_l, pnn_l, m_l
        un_r = _ghost_normal_velocity(un_l, s_r, 1.0)
        uz_r = uz_l + bn_l * (un_r - un_l)
    if m_l == MOVING and m_r == MOVING:
        f_h, f_n, f_t, f_z = central_upwind_flux(
            h_l, un_l, ut_l, uz_l, np.sqrt(2.0 * pnn_l * h_l), h_r, un_r, ut_r, uz_r, np.sqrt(2.0 * pnn_r * h_r)
        )
    elif m_l == MOVING and un_l > 0.0:
        f_h = h_l * un_l
        f_n, f_t, f_z = f_h * un_l, f_h * ut_l, f_h * uz_l
    elif m_r == MOVING and un_r < 0.0:
        f_h = h_r * un_r
        f_n, f_t, f_z = f_h * un_r, f_h * ut_r, f_h * uz_r
    else:
        return 0.0, 0.0, 0.0, 0.0
    if s_l == CLOSED or s_r == CLOSED:
        f_h = 0.0
    elif (s_l != CORE and f_h > 0.0) or (s_r != CORE and f_h < 0.0):
        f_h = 0.0  # open boundaries only let mass out
    return f_h, f_n, f_t, f_z


@njit(cache=True, parallel=True)
def face_fluxes(U, T, status, moving, FX, FY, box, spans):
    """Advective fluxes on all X faces (FX, shape (4, n_rows, n_cols-1)) and Y faces (FY).

    Component 0 is the mass flux, 1, 2, 3 the fluxes of the face-normal,
    tangential and vertical momentum, all per unit face length; the pressure
    acts as a force on each cell (``pressure_force``).
    """
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    b_x, b_y, PXX, PYY = T[B_X], T[B_Y], T[P_XX], T[P_YY]
    n_rows, n_cols = H.shape
    for r in prange(max(box[0] - 1, 0), box[1]):
        for axis in range(2):  # X faces of row r, then Y faces between rows r and r + 1 (one inlined body)
            if axis == 0:
                if r < box[0]:
                    continue
                QN, QT, b_n, b_t, P_n, F, dr, dc = QX, QY, b_x, b_y, PXX, FX, 0, 1
                c_lo, c_hi = max(spans[r, 0] - 1, 0), min(spans[r, 1], n_cols - 1)
            else:
                if r >= n_rows - 1:
                    continue
                QN, QT, b_n, b_t, P_n, F, dr, dc = QY, QX, b_y, b_x, PYY, FY, 1, 0
                c_lo, c_hi = _pair_span(spans, r, r + 1)
            rb = r + dr
            rm = max(r - dr, 0)  # the cell before a, and the one after b, along the axis (clipped)
            rp = min(rb + dr, n_rows - 1)
            for c in range(c_lo, c_hi):
                cb = c + dc
                s_l = status[r, c]
                s_r = status[rb, cb]
                if (s_l != CORE and s_r != CORE) or (H[r, c] <= 0.0 and H[rb, cb] <= 0.0):
                    F[0, r, c] = F[1, r, c] = F[2, r, c] = F[3, r, c] = 0.0
                    continue
                cm = max(c - dc, 0)
                cp = min(cb + dc, n_cols - 1)
                left = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
                right = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
                if s_l == CORE:
                    h, un, ut, uz = _face_value(
                        H[rm, cm], H[r, c], H[rb, cb], QN[rm, cm], QN[r, c], QN[rb, cb],
                        QT[rm, cm], QT[r, c], QT[rb, cb], b_n[rm, cm], b_n[r, c], b_n[rb, cb],
                        b_t[rm, cm], b_t[r, c], b_t[rb, cb], status[rm, cm] == CORE and s_r == CORE, 1.0,
                    )
                    left = (h, un, ut, uz, P_n[r, c], b_n[r, c])
                if s_r == CORE:
                    h, un, ut, uz = _face_value(
                        H[r, c], H[rb, cb], H[rp, cp], QN[r, c], QN[rb, cb], QN[rp, cp],
                        QT[r, c], QT[rb, cb], QT[rp, cp], b_n[r, c], b_n[rb, cb], b_n[rp, cp],
                        b_t[r, c], b_t[rb, cb], b_t[rp, cp], s_l == CORE and status[rp, cp] == CORE, -1.0,
                    )
                    right = (h, un, ut, uz, P_n[rb, cb], b_n[rb, cb])
                F[0, r, c], F[1, r, c], F[2, r, c], F[3, r, c] = _riemann(
                    s_l, s_r, moving[r, c], moving[rb, cb], left, right
                )


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _limit_face(F, r, c, factor):
    """Scale a face's fluxes by its donor's factor: the momentum goes only with the mass it rides on."""
    if factor < 1.0:
        for k in range(F.shape[0]):
            F[k, r, c] *= factor


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _outflow_factor(H, FX, FY, status, dt, dx, dy, r, c):
    """Factor (<= 1) that scales a cell's outgoing fluxes so that it cannot empty below zero."""
    if status[r, c] != CORE:
        return 1.0
    out = (
        max(FX[0, r, c], 0.0) / dx
        + max(-FX[0, r, c - 1], 0.0) / dx
        + max(FY[0, r, c], 0.0) / dy
        + max(-FY[0, r - 1, c], 0.0) / dy
    ) * dt
    return H[r, c] / out if out > H[r, c] else 1.0


@njit(cache=True, parallel=True)
def limit_outflow(U, status, FX, FY, factor, dt, dx, dy, box, spans):
    """Scale each cell's outflow so that H stays >= 0.

    Where a donor's outflow is scaled, the momentum fluxes of those faces are
    scaled with it; otherwise a draining cell would hand its neighbour the
    momentum of more mass than it sends, and the thin film would speed up.
    ``factor`` is a float32 scratch array (half the memory of float64): each
    factor is rounded down, so the scaled outflow never exceeds H; mass is
    conserved exactly whatever the factor, since a face's one scaled flux
    leaves one cell and enters the other.  The factors are computed from the
    unscaled fluxes first, then each row scales its own faces (X faces of the
    row and Y faces to the next row), so rows run in parallel.
    """
    H = U[MASS]
    for r in prange(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            f = _outflow_factor(H, FX, FY, status, dt, dx, dy, r, c)
            f32 = np.float32(f)
            if f32 > f:
                f32 = np.nextafter(f32, np.float32(0.0))
            factor[r, c] = f32
    for r in prange(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1] - 1):
            _limit_face(FX, r, c, factor[r, c] if FX[0, r, c] > 0.0 else factor[r, c + 1])
        if r + 1 < box[1]:  # the faces between two cells of the region (a face with a cell outside carries nothing)
            for c in range(max(spans[r, 0], spans[r + 1, 0]), min(spans[r, 1], spans[r + 1, 1])):
                _limit_face(FY, r, c, factor[r, c] if FY[0, r, c] > 0.0 else factor[r + 1, c])


@njit(cache=True)
def update_mass(U, status, FX, FY, dt, dx, dy, box, spans):
    """Conservative update of H; returns the volume rate (m3/s) leaving through open boundaries."""
    H = U[MASS]
    n_rows, n_cols = H.shape
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            if status[r, c] == CORE:
                h = H[r, c] - dt * (
                    (FX[0, r, c] - FX[0, r, c - 1]) / dx + (FY[0, r, c] - FY[0, r - 1, c]) / dy
                )
                H[r, c] = h if h > 0.0 else 0.0
    out = 0.0
    for r in range(box[0], box[1]):
        for c in range(max(spans[r, 0] - 1, 0), min(spans[r, 1], n_cols - 1)):
            if status[r, c] != CORE and status[r, c] != CLOSED:
                out -= FX[0, r, c] * dy
            elif status[r, c + 1] != CORE and status[r, c + 1] != CLOSED:
                out += FX[0, r, c] * dy
    for r in range(max(box[0] - 1, 0), min(box[1], n_rows - 1)):
        c_lo, c_hi = _pair_span(spans, r, r + 1)
        for c in range(c_lo, c_hi):
            if status[r, c] != CORE and status[r, c] != CLOSED:
                out -= FY[0, r, c] * dx
            elif status[r + 1, c] != CORE and status[r + 1, c] != CLOSED:
                out += FY[0, r, c] * dx
    return out


@njit(cache=True, parallel=True)
def advect_momentum(U, T, status, moving, rest, FX, FY, dt, dx, dy, box, spans):
    """Momentum after the fluxes and the pressure force; cells at rest among cells at rest keep zero."""
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    b_x, b_y, cos_beta, PXX, PYY = T[B_X], T[B_Y], T[COS_BETA], T[P_XX], T[P_YY]
    for r in prange(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            if status[r, c] != CORE or moving[r, c] == 0:
                continue
            bx = b_x[r, c]
            by = b_y[r, c]
            fx, fy = (
                pressure_force(H, PXX, PYY, b_x, b_y, cos_beta, status, rest, r, c, dx, dy)
                if H[r, c] > 0.0
                else (0.0, 0.0)
            )
            qx = QX[r, c] + dt * (fx - (FX[1, r, c] - FX[1, r, c - 1]) / dx - (FY[2, r, c] - FY[2, r - 1, c]) / dy)
            qy = QY[r, c] + dt * (fy - (FX[2, r, c] - FX[2, r, c - 1]) / dx - (FY[1, r, c] - FY[1, r - 1, c]) / dy)
            qz = bx * QX[r, c] + by * QY[r, c] + dt * (
                bx * fx + by * fy - (FX[3, r, c] - FX[3, r, c - 1]) / dx - (FY[3, r, c] - FY[3, r - 1, c]) / dy
            )
            qx, qy = _onto_bed(qx, qy, qz, bx, by)
            QX[r, c], QY[r, c] = _wall_reaction(qx, qy, status, r, c)
