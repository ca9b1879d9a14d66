"""Compiled kernels of one SSP Runge-Kutta stage of the finite-volume scheme, the CFL step and the Heun average.

Discrete form (horizontal projection with the bed metric)
---------------------------------------------------------
Each core node is a cell of horizontal size dX x dY; fluxes live on the faces
between cells (Landlab's links).  The conserved state of a cell is

    H   = h / cos(beta)          volume per unit horizontal area (m),
    Q^i = H u^i                  (m2/s), i = X, Y,

where h is the bed-normal thickness and u^i are the components of the
bed-parallel velocity vector along the grid's X and Y axes (its vertical
component is ``b_X u^X + b_Y u^Y`` and its magnitude, the speed, is
``|u| = sqrt(u^X^2 + u^Y^2 + (b_X u^X + b_Y u^Y)^2)``).  The equations of the
model in bed coordinates become, on the horizontal grid,

    dH/dt   + d_j (H u^j) = 0
    dQ^i/dt + d_j (Q^i u^j + P^ij) = -H b_i cos^2(beta) (g + b_kl u^k u^l) - F^i

with the depth-integrated pressure tensor

    P^ij = 0.5 * g * cos^2(beta) * g^ij * 0.5 (K_i + K_j) * H^2,

``g^ij = delta_ij - b_i b_j cos^2(beta)`` the inverse bed metric, the first
source term the downslope pull of gravity ``g b_i cos^2(beta)`` plus the
geodesic (Christoffel) term that keeps a mass following a curved bed, and
``F^i`` the basal friction, applied as a pure reduction of the speed
(:mod:`landlab_avalanche.physics.friction`).  On a plane the metric is
constant and this system *is* the bed-coordinate system of the model, for any
orientation of the plane to the grid: the scheme reproduces the
slope-parallel exact solutions.

One sub-step
------------
Sources and friction are split from the fluxes (Strang): half a step of
gravity, curvature and friction (``apply_sources_and_friction``), the flux
update over the whole step by two-stage SSP Runge-Kutta (Heun), then the other
half step of sources and friction.  Applying the sources with the mass held
fixed makes the velocity change of every cell exactly that of the law, also
where the fluxes are filling or draining a cell.

One flux stage (forward Euler):

1. ``cell_velocities``: u = Q / H; below the thin-layer depth the velocity and
   momentum are zero.
2. an earth-pressure kernel fills the pressure-tensor coefficients
   ``P^ij / H^2`` of every cell.
3. ``face_fluxes``: limited reconstruction and the central-upwind flux on every
   face; walls reflect, open boundaries only let mass out.
4. ``advect_momentum``: flux divergence of the momentum; a cell is *moving*
   if it or a neighbour has momentum, or its driving force exceeds friction.
5. ``gate_and_limit_mass``: no mass crosses a face between two cells that are
   not moving, so a mass at rest stays exactly at rest; outgoing mass fluxes of
   a cell are scaled so that it can never empty below zero.
6. ``update_mass``: conservative update of H; the volume leaving through open
   boundaries is returned.
"""
import numpy as np
from numba import njit

from ..physics.earth_pressure import savage_hutter_k, yield_criterion_k
from ..physics.friction import stopping_factor
from .fluxes import central_upwind_flux
from .reconstruct import limited_slope

CORE = 0
CLOSED = 4


@njit(cache=True)
def cell_velocities(H, QX, QY, cos_beta, b_x, b_y, status, thin_layer, UX, UY, UZ):
    """Velocities u = Q / H of core cells (and the vertical component u_z = b_X u^X + b_Y u^Y).

    Below the thin-layer depth the velocity and momentum are zero.
    """
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols):
            if status[r, c] != CORE or H[r, c] * cos_beta[r, c] < thin_layer or H[r, c] <= 0.0:
                QX[r, c] = 0.0
                QY[r, c] = 0.0
                UX[r, c] = 0.0
                UY[r, c] = 0.0
                UZ[r, c] = 0.0
            else:
                UX[r, c] = QX[r, c] / H[r, c]
                UY[r, c] = QY[r, c] / H[r, c]
                UZ[r, c] = b_x[r, c] * UX[r, c] + b_y[r, c] * UY[r, c]


@njit(cache=True, inline="always")
def _wet_core(H, status, r, c):
    return status[r, c] == CORE and H[r, c] > 0.0


@njit(cache=True)
def velocity_gradients(UX, UY, H, status, stretch, r, c, dx, dy):
    """Bed-frame velocity gradients (du/dx, dv/dy, du/dy, dv/dx) at a cell, in 1/s.

    Central differences over wet core neighbours, one-sided where only one is
    wet.  ``stretch = sqrt(g_XX / g_YY)`` converts the cross derivatives of the
    horizontal components to bed-parallel ones.
    """
    e = _wet_core(H, status, r, c + 1)
    w = _wet_core(H, status, r, c - 1)
    n = _wet_core(H, status, r + 1, c)
    s = _wet_core(H, status, r - 1, c)
    if e and w:
        ix, jx, fx = c + 1, c - 1, 0.5 / dx
    elif e:
        ix, jx, fx = c + 1, c, 1.0 / dx
    elif w:
        ix, jx, fx = c, c - 1, 1.0 / dx
    else:
        ix, jx, fx = c, c, 0.0
    if n and s:
        iy, jy, fy = r + 1, r - 1, 0.5 / dy
    elif n:
        iy, jy, fy = r + 1, r, 1.0 / dy
    elif s:
        iy, jy, fy = r, r - 1, 1.0 / dy
    else:
        iy, jy, fy = r, r, 0.0
    dudx = (UX[r, ix] - UX[r, jx]) * fx
    dvdx = (UY[r, ix] - UY[r, jx]) * fx / stretch[r, c]
    dudy = (UX[iy, c] - UX[jy, c]) * fy * stretch[r, c]
    dvdy = (UY[iy, c] - UY[jy, c]) * fy
    return dudx, dvdy, dudy, dvdx


@njit(cache=True, inline="always")
def _store_pressure(r, c, kx, ky, wxx, wyy, wxy, PXX, PYY, PXY):
    PXX[r, c] = wxx[r, c] * kx
    PYY[r, c] = wyy[r, c] * ky
    PXY[r, c] = wxy[r, c] * 0.5 * (kx + ky)


@njit(cache=True)
def pressure_constant(k, H, status, wxx, wyy, wxy, PXX, PYY, PXY):
    """Pressure coefficients with a constant K (hydrostatic: 1, none: 0)."""
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols):
            if status[r, c] == CORE:
                _store_pressure(r, c, k, k, wxx, wyy, wxy, PXX, PYY, PXY)


@njit(cache=True)
def pressure_yield_criterion(
    UX, UY, H, status, stretch, dx, dy, table, gamma0, k_min, k_max, wxx, wyy, wxy, PXX, PYY, PXY
):
    """Pressure coefficients with K from the yield-criterion law, cell by cell."""
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols):
            if status[r, c] != CORE:
                continue
            if H[r, c] > 0.0:
                dudx, dvdy, dudy, dvdx = velocity_gradients(UX, UY, H, status, stretch, r, c, dx, dy)
                kx, ky = yield_criterion_k(2.0 * dudx, 2.0 * dvdy, dudy + dvdx, table, gamma0, k_min, k_max)
            else:
                kx, ky = 1.0, 1.0
            _store_pressure(r, c, kx, ky, wxx, wyy, wxy, PXX, PYY, PXY)


@njit(cache=True)
def pressure_savage_hutter(UX, UY, H, status, stretch, dx, dy, cos2_phi, mu, wxx, wyy, wxy, PXX, PYY, PXY):
    """Pressure coefficients with the Savage-Hutter active/passive K, cell by cell."""
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols):
            if status[r, c] != CORE:
                continue
            dudx, dvdy, dudy, dvdx = velocity_gradients(UX, UY, H, status, stretch, r, c, dx, dy)
            kx, ky = savage_hutter_k(dudx, dvdy, cos2_phi, mu[r, c])
            _store_pressure(r, c, kx, ky, wxx, wyy, wxy, PXX, PYY, PXY)


@njit(cache=True)
def cfl_rate(H, UX, UY, PXX, PYY, cos_beta, status, g, cfl, dx, dy):
    """Rate (1/s) whose inverse times ``cfl`` is the stable step, over wet core cells.

    The larger of the wave-speed rate ``(|u^X| + c_X) / dX + (|u^Y| + c_Y) / dY``
    and the acceleration rate ``sqrt(cfl * g sin(beta) / min(dX, dY))``, which
    keeps a mass starting from rest (or without pressure waves) from crossing
    more than a fraction ``cfl`` of a cell in one step.
    """
    n_rows, n_cols = H.shape
    rate = 0.0
    for r in range(n_rows):
        for c in range(n_cols):
            h = H[r, c]
            if status[r, c] == CORE and h > 0.0:
                ax = abs(UX[r, c]) + np.sqrt(2.0 * PXX[r, c] * h)
                ay = abs(UY[r, c]) + np.sqrt(2.0 * PYY[r, c] * h)
                sin_beta = np.sqrt(max(1.0 - cos_beta[r, c] * cos_beta[r, c], 0.0))
                rate = max(rate, ax / dx + ay / dy, np.sqrt(cfl * g * sin_beta / min(dx, dy)))
    return rate


@njit(cache=True, inline="always")
def _face_value(H, UN, UT, UZ, status, r0, c0, rm, cm, rp, cp, sign):
    """H, u_n, u_t, u_z of cell (r0, c0) reconstructed toward its face in direction ``sign``."""
    h = H[r0, c0]
    if h <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    un = UN[r0, c0]
    ut = UT[r0, c0]
    uz = UZ[r0, c0]
    if status[rm, cm] == CORE and status[rp, cp] == CORE:
        h = h + sign * 0.5 * limited_slope(H[rm, cm], H[r0, c0], H[rp, cp])
        if H[rm, cm] > 0.0 and H[rp, cp] > 0.0:
            un = un + sign * 0.5 * limited_slope(UN[rm, cm], UN[r0, c0], UN[rp, cp])
            ut = ut + sign * 0.5 * limited_slope(UT[rm, cm], UT[r0, c0], UT[rp, cp])
            uz = uz + sign * 0.5 * limited_slope(UZ[rm, cm], UZ[r0, c0], UZ[rp, cp])
    return h, un, ut, uz


@njit(cache=True, inline="always")
def _ghost_normal_velocity(un_core, ghost_status, outward_sign):
    """Normal velocity of the ghost state: a mirror at walls and for inflow, a copy for outflow."""
    if ghost_status != CLOSED and un_core * outward_sign > 0.0:
        return un_core
    return -un_core


@njit(cache=True)
def _riemann(s_l, s_r, l, r):
    """Flux at a face from the two sides' statuses and states; ghost states for non-core sides.

    A side state is (H, u_n, u_t, u_z, P_nn / H^2, P_nt / H^2, P_nz / H^2, b_n),
    with b_n the bed slope along the face normal (for the vertical velocity of a
    mirrored ghost).
    """
    h_l, un_l, ut_l, uz_l, pnn_l, pnt_l, pnz_l, bn_l = l
    h_r, un_r, ut_r, uz_r, pnn_r, pnt_r, pnz_r, bn_r = r
    if s_l != CORE:
        h_l, ut_l, pnn_l, pnt_l, pnz_l = h_r, ut_r, pnn_r, pnt_r, pnz_r
        un_l = _ghost_normal_velocity(un_r, s_l, -1.0)
        uz_l = uz_r + bn_r * (un_l - un_r)
    elif s_r != CORE:
        h_r, ut_r, pnn_r, pnt_r, pnz_r = h_l, ut_l, pnn_l, pnt_l, pnz_l
        un_r = _ghost_normal_velocity(un_l, s_r, 1.0)
        uz_r = uz_l + bn_l * (un_r - un_l)
    c_l = np.sqrt(2.0 * pnn_l * h_l)
    c_r = np.sqrt(2.0 * pnn_r * h_r)
    hl2 = h_l * h_l
    hr2 = h_r * h_r
    f = central_upwind_flux(
        h_l, un_l, ut_l, uz_l, pnn_l * hl2, pnt_l * hl2, pnz_l * hl2, c_l,
        h_r, un_r, ut_r, uz_r, pnn_r * hr2, pnt_r * hr2, pnz_r * hr2, c_r,
    )
    if s_l == CLOSED or s_r == CLOSED:
        return 0.0, f[1], f[2], f[3], f[4], f[5], f[6]
    return f


@njit(cache=True, inline="always")
def _side(H, UN, UT, UZ, status, r0, c0, rm, cm, rp, cp, sign, pnn, pnt, b_n, b_t):
    """State of one side of a face (see ``_riemann``); zeros for a non-core side."""
    if status[r0, c0] != CORE:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    h, un, ut, uz = _face_value(H, UN, UT, UZ, status, r0, c0, rm, cm, rp, cp, sign)
    p_nn = pnn[r0, c0]
    p_nt = pnt[r0, c0]
    bn = b_n[r0, c0]
    return h, un, ut, uz, p_nn, p_nt, bn * p_nn + b_t[r0, c0] * p_nt, bn


@njit(cache=True)
def face_fluxes(H, UX, UY, UZ, PXX, PYY, PXY, b_x, b_y, status, FX, FY):
    """Central-upwind fluxes on all X faces (FX, shape (7, n_rows, n_cols-1)) and Y faces (FY).

    Component 0 is the mass flux; 1, 2, 3 the fluxes of the face-normal,
    tangential and vertical momentum as seen by the cell on the low side of the
    face, 4, 5, 6 as seen by the cell on the high side (they differ by the
    pressure jump at the face, see :mod:`landlab_avalanche.numerics.fluxes`);
    all per unit face length.
    """
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols - 1):
            s_l = status[r, c]
            s_r = status[r, c + 1]
            if (s_l != CORE and s_r != CORE) or (H[r, c] <= 0.0 and H[r, c + 1] <= 0.0):
                FX[:, r, c] = 0.0
                continue
            left = _side(H, UX, UY, UZ, status, r, c, r, c - 1, r, c + 1, 1.0, PXX, PXY, b_x, b_y)
            right = _side(H, UX, UY, UZ, status, r, c + 1, r, c, r, c + 2, -1.0, PXX, PXY, b_x, b_y)
            FX[0, r, c], FX[1, r, c], FX[2, r, c], FX[3, r, c], FX[4, r, c], FX[5, r, c], FX[6, r, c] = _riemann(
                s_l, s_r, left, right
            )
    for r in range(n_rows - 1):
        for c in range(n_cols):
            s_l = status[r, c]
            s_r = status[r + 1, c]
            if (s_l != CORE and s_r != CORE) or (H[r, c] <= 0.0 and H[r + 1, c] <= 0.0):
                FY[:, r, c] = 0.0
                continue
            left = _side(H, UY, UX, UZ, status, r, c, r - 1, c, r + 1, c, 1.0, PYY, PXY, b_y, b_x)
            right = _side(H, UY, UX, UZ, status, r + 1, c, r, c, r + 2, c, -1.0, PYY, PXY, b_y, b_x)
            FY[0, r, c], FY[1, r, c], FY[2, r, c], FY[3, r, c], FY[4, r, c], FY[5, r, c], FY[6, r, c] = _riemann(
                s_l, s_r, left, right
            )


@njit(cache=True, inline="always")
def _bed_pull(h, g, cos_beta):
    """Factor of the downslope pull of gravity along -grad b: -h g cos^2(beta)."""
    return -h * g * cos_beta * cos_beta


@njit(cache=True, inline="always")
def _bed_norm(qx, qy, b_x, b_y):
    """Magnitude of a bed-parallel vector from its horizontal components (bed metric)."""
    q_z = b_x * qx + b_y * qy
    return np.sqrt(qx * qx + qy * qy + q_z * q_z)


@njit(cache=True)
def _resting_drive(H, PXX, PYY, PXY, status, b_x, b_y, cos_beta, g, r, c, dx, dy):
    """Driving force (per unit horizontal area, m2/s2) on a cell at rest, from its own face values.

    The pressure difference across the cell uses the cell's own limited
    reconstruction, so it is bounded by the discrete surface slope; the
    averaged pressure of a face flux would instead push a hair-thin margin
    cell with the weight of its thick neighbour.
    """
    h_e = _face_value(H, H, H, H, status, r, c, r, c - 1, r, c + 1, 1.0)[0]
    h_w = _face_value(H, H, H, H, status, r, c, r, c - 1, r, c + 1, -1.0)[0]
    h_n = _face_value(H, H, H, H, status, r, c, r - 1, c, r + 1, c, 1.0)[0]
    h_s = _face_value(H, H, H, H, status, r, c, r - 1, c, r + 1, c, -1.0)[0]
    d_x = (h_e * h_e - h_w * h_w) / dx
    d_y = (h_n * h_n - h_s * h_s) / dy
    pull = _bed_pull(H[r, c], g, cos_beta[r, c])
    fx = pull * b_x[r, c] - PXX[r, c] * d_x - PXY[r, c] * d_y
    fy = pull * b_y[r, c] - PXY[r, c] * d_x - PYY[r, c] * d_y
    return _bed_norm(fx, fy, b_x[r, c], b_y[r, c])


@njit(cache=True, inline="always")
def _neighbour_has_momentum(QX, QY, r, c):
    return (
        QX[r, c + 1] != 0.0 or QY[r, c + 1] != 0.0 or QX[r, c - 1] != 0.0 or QY[r, c - 1] != 0.0
        or QX[r + 1, c] != 0.0 or QY[r + 1, c] != 0.0 or QX[r - 1, c] != 0.0 or QY[r - 1, c] != 0.0
    )


@njit(cache=True, inline="always")
def _onto_bed(qx, qy, qz, b_x, b_y):
    """Horizontal components of the 3D momentum (qx, qy, qz) turned into the bed's tangent plane.

    The component normal to the bed (taken up by the bed reaction) is removed
    and the magnitude is kept: the bed redirects the mass without doing work.
    """
    j2 = 1.0 + b_x * b_x + b_y * b_y
    normal = (qz - b_x * qx - b_y * qy) / j2  # (M . n) / |n| with n = (-b_x, -b_y, 1)
    tx = qx + normal * b_x
    ty = qy + normal * b_y
    tz = qz - normal
    kept = tx * tx + ty * ty + tz * tz
    if kept <= 0.0:
        return 0.0, 0.0
    scale = np.sqrt((qx * qx + qy * qy + qz * qz) / kept)
    return tx * scale, ty * scale


@njit(cache=True)
def advect_momentum(
    H, QX, QY, PXX, PYY, PXY, FX, FY, status, b_x, b_y, cos_beta, mu, g, dt, dx, dy, moving
):
    """Momentum after the flux divergence alone, and the cells that are moving.

    A wet cell is *moving* if it or a neighbour had momentum, or if the
    driving force on it at rest (its own pressure difference and gravity)
    exceeds what friction can hold.  A cell that is not moving keeps zero
    momentum: friction holds it.
    """
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols):
            if status[r, c] != CORE:
                moving[r, c] = 0
                continue
            h = H[r, c]
            held = False
            if h > 0.0 and QX[r, c] == 0.0 and QY[r, c] == 0.0 and not _neighbour_has_momentum(QX, QY, r, c):
                drive = _resting_drive(H, PXX, PYY, PXY, status, b_x, b_y, cos_beta, g, r, c, dx, dy)
                held = drive <= mu[r, c] * g * cos_beta[r, c] * h
            moving[r, c] = 1 if h > 0.0 and not held else 0
    # update in a second pass: the test above must see the momentum at the start of the stage
    for r in range(n_rows):
        for c in range(n_cols):
            if status[r, c] != CORE or (moving[r, c] == 0 and H[r, c] > 0.0):
                continue
            bx = b_x[r, c]
            by = b_y[r, c]
            qx = QX[r, c] - dt * ((FX[1, r, c] - FX[4, r, c - 1]) / dx + (FY[2, r, c] - FY[5, r - 1, c]) / dy)
            qy = QY[r, c] - dt * ((FX[2, r, c] - FX[5, r, c - 1]) / dx + (FY[1, r, c] - FY[4, r - 1, c]) / dy)
            qz = bx * QX[r, c] + by * QY[r, c]
            qz -= dt * ((FX[3, r, c] - FX[6, r, c - 1]) / dx + (FY[3, r, c] - FY[6, r - 1, c]) / dy)
            QX[r, c], QY[r, c] = _onto_bed(qx, qy, qz, bx, by)


@njit(cache=True)
def apply_sources_and_friction(H, QX, QY, status, b_x, b_y, cos_beta, mu, g, thin_layer, dt):
    """Gravity and Coulomb friction over ``dt``, the mass held fixed.

    The momentum gains ``dt`` times the downslope pull of gravity; friction
    then shrinks its magnitude (bed metric) by ``dt tan(delta) g cos(beta) H``
    without ever reversing it, so a mass it can hold ends exactly at rest.
    Below the thin-layer thickness (m) the momentum stays zero.
    """
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols):
            if status[r, c] != CORE:
                continue
            h = H[r, c]
            if h <= 0.0 or h * cos_beta[r, c] < thin_layer:
                QX[r, c] = 0.0
                QY[r, c] = 0.0
                continue
            pull = dt * _bed_pull(h, g, cos_beta[r, c])
            qx = QX[r, c] + pull * b_x[r, c]
            qy = QY[r, c] + pull * b_y[r, c]
            f = stopping_factor(_bed_norm(qx, qy, b_x[r, c], b_y[r, c]), mu[r, c] * g * cos_beta[r, c] * h, dt)
            QX[r, c] = f * qx
            QY[r, c] = f * qy


@njit(cache=True, inline="always")
def _gated(f_h, s_l, s_r, m_l, m_r):
    """Mass flux after the rest rule (no flux between two cells at rest) and outflow-only open faces."""
    if s_l != CORE:
        m_l = m_r
        if f_h > 0.0:
            return 0.0
    if s_r != CORE:
        m_r = m_l
        if f_h < 0.0:
            return 0.0
    if m_l == 0 and m_r == 0:
        return 0.0
    return f_h


@njit(cache=True, inline="always")
def _limit_face(F, r, c, factor):
    """Scale a face's fluxes by its donor's factor: the momentum goes only with the mass it rides on."""
    if factor < 1.0:
        for k in range(F.shape[0]):
            F[k, r, c] *= factor


@njit(cache=True)
def gate_and_limit_mass(H, FX, FY, status, moving, dt, dx, dy, factor):
    """Apply the rest rule to mass fluxes and scale each cell's outflow so that H stays >= 0.

    Where a donor's outflow is scaled, the momentum fluxes of those faces are
    scaled with it; otherwise a draining cell would hand its neighbour the
    momentum of more mass than it sends, and the thin film would speed up.
    """
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols - 1):
            FX[0, r, c] = _gated(FX[0, r, c], status[r, c], status[r, c + 1], moving[r, c], moving[r, c + 1])
    for r in range(n_rows - 1):
        for c in range(n_cols):
            FY[0, r, c] = _gated(FY[0, r, c], status[r, c], status[r + 1, c], moving[r, c], moving[r + 1, c])
    for r in range(n_rows):
        for c in range(n_cols):
            factor[r, c] = 1.0
            if status[r, c] != CORE:
                continue
            out = (
                max(FX[0, r, c], 0.0) / dx
                + max(-FX[0, r, c - 1], 0.0) / dx
                + max(FY[0, r, c], 0.0) / dy
                + max(-FY[0, r - 1, c], 0.0) / dy
            ) * dt
            if out > H[r, c]:
                factor[r, c] = H[r, c] / out
    for r in range(n_rows):
        for c in range(n_cols - 1):
            _limit_face(FX, r, c, factor[r, c] if FX[0, r, c] > 0.0 else factor[r, c + 1])
    for r in range(n_rows - 1):
        for c in range(n_cols):
            _limit_face(FY, r, c, factor[r, c] if FY[0, r, c] > 0.0 else factor[r + 1, c])


@njit(cache=True)
def update_mass(H, FX, FY, status, dt, dx, dy):
    """Conservative update of H; returns the volume rate (m3/s) leaving through open boundaries."""
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols):
            if status[r, c] == CORE:
                h = H[r, c] - dt * (
                    (FX[0, r, c] - FX[0, r, c - 1]) / dx + (FY[0, r, c] - FY[0, r - 1, c]) / dy
                )
                H[r, c] = h if h > 0.0 else 0.0
    out = 0.0
    for r in range(n_rows):
        for c in range(n_cols - 1):
            if status[r, c] != CORE and status[r, c] != CLOSED:
                out -= FX[0, r, c] * dy
            elif status[r, c + 1] != CORE and status[r, c + 1] != CLOSED:
                out += FX[0, r, c] * dy
    for r in range(n_rows - 1):
        for c in range(n_cols):
            if status[r, c] != CORE and status[r, c] != CLOSED:
                out -= FY[0, r, c] * dx
            elif status[r + 1, c] != CORE and status[r + 1, c] != CLOSED:
                out += FY[0, r, c] * dx
    return out


@njit(cache=True)
def heun_average(H, QX, QY, H0, QX0, QY0, status):
    """Second-order SSP Runge-Kutta combination U = (U0 + U) / 2 on core cells."""
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols):
            if status[r, c] == CORE:
                H[r, c] = 0.5 * (H0[r, c] + H[r, c])
                QX[r, c] = 0.5 * (QX0[r, c] + QX[r, c])
                QY[r, c] = 0.5 * (QY0[r, c] + QY[r, c])


@njit(cache=True)
def update_peaks(H, QX, QY, cos_beta, b_x, b_y, status, density, threshold, max_h, max_speed, max_pressure):
    """Raise the peak thickness (m), speed (m/s) and dynamic pressure rho |u|^2 (Pa) where exceeded.

    Speed and pressure count only where the thickness is at least ``threshold`` (m).
    """
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols):
            if status[r, c] != CORE or H[r, c] <= 0.0:
                continue
            h = H[r, c] * cos_beta[r, c]
            ux = QX[r, c] / H[r, c]
            uy = QY[r, c] / H[r, c]
            uz = b_x[r, c] * ux + b_y[r, c] * uy
            speed2 = ux * ux + uy * uy + uz * uz
            if h > max_h[r, c]:
                max_h[r, c] = h
            if h < threshold:
                continue
            if speed2 > max_speed[r, c] * max_speed[r, c]:
                max_speed[r, c] = np.sqrt(speed2)
            if density * speed2 > max_pressure[r, c]:
                max_pressure[r, c] = density * speed2
