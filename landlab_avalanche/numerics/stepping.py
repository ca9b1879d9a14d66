"""Compiled kernels of the finite-volume scheme: flux stages, pressure force, sources, CFL step, Heun average.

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
    dQ^i/dt + d_j (Q^i u^j) = -d_j P^ij - H g b_i cos^2(beta) - F^i

with the depth-integrated pressure tensor

    P^ij = 0.5 * g * cos^2(beta) * g^ij * 0.5 (K_i + K_j) * H^2,

``g^ij = delta_ij - b_i b_j cos^2(beta)`` the inverse bed metric,
``g b_i cos^2(beta)`` the downslope pull of gravity and ``F^i`` the basal
friction, applied as a pure reduction of the speed
(:mod:`landlab_avalanche.physics.friction`).  On a plane the metric is
constant and this system *is* the bed-coordinate system of the model, for any
orientation of the plane to the grid: the scheme reproduces the
slope-parallel exact solutions.  On a curved bed the vertical momentum
component ``Q^z = b_X Q^X + b_Y Q^Y`` is advected as well, and each cell's 3D
momentum is turned back into its tangent plane with its magnitude kept: the
bed reaction redirects the mass without doing work, which is what keeps a
mass on a curved bed (the geodesic terms of the equations in (X, Y)).

One sub-step
------------
The state of motion of every cell is decided first, from the state at the
start of the step (``classify_motion``, the rest rules below).  Sources and
friction are then split from the fluxes (Strang): half a step of gravity and
friction (``apply_sources_and_friction``), the flux update over the whole
step by two-stage SSP Runge-Kutta (Heun), then the other half step of
sources and friction.  Applying the sources with the mass held fixed makes
the velocity change of every cell exactly that of the law, also where the
fluxes are filling or draining a cell.

Rest and walls
--------------
A wall (closed node) takes up whatever a cell pushes or moves into it
(``_wall_reaction``): after each stage, with gravity in the sources, and in
the rest test.  A cell at rest stays at rest, its momentum exactly zero and
skipped by the sources, while the largest force on it
(``_resting_drive``: gravity, the pressure from its surface slopes, one-sided
only at a crest, what the walls beside it do not take) is within what
friction holds; a law whose K varies may hold it with any K in
[1 / 1.5, 1.5].  A moving cell that friction could hold stops when its speed
is what friction less that force removes in one step, or when its velocity
has turned since the last step.  A film thinner than ``thin_layer`` is
deposited (no velocity, gives no mass).  Without these rules friction,
applied against gravity alone in the split half steps, cannot hold a cell
that only the pressure of the deposit below keeps from sliding: on a bed
steeper than delta a deposit against a wall would never reach zero speed.

The heaviest kernels (pressure, fluxes, momentum, sources) run their rows
in parallel on numba's threads (``prange``; ``numba.set_num_threads`` or
``NUMBA_NUM_THREADS`` sets how many); each row writes only its own cells, so
the results do not depend on the number of threads.

The kernels work on the wet region only (``track_wet_region``): the cells
of a box around the wet cells with a halo of ``WET_HALO`` dry cells, and the
faces touching them.

One flux stage (forward Euler):

1. ``zero_thin_layers``: below the thin-layer depth the momentum is zero;
   velocities u = Q / H are not stored but divided out where needed (``_u``).
2. (once per terrain) the pressure-tensor coefficients ``p_ij = P^ij / H^2``
   of every cell at K = 1 (0 without lateral pressure): p_XX and p_YY are
   stored, p_XY follows from them.
3. ``classify_motion`` (once per sub-step, before the sources): a cell is
   MOVING if it has momentum or its driving force at rest exceeds friction,
   PUSHED if it rests next to a moving cell, and at rest otherwise.
4. ``face_fluxes``: limited reconstruction and the central-upwind advective
   flux between moving cells; a resting cell gives no mass, so a mass at rest
   stays exactly at rest; walls reflect, open boundaries only let mass out.
5. ``limit_outflow``: a cell's outgoing fluxes are scaled so that it can
   never empty below zero; then, for laws whose K varies,
   ``deviatoric_exchange`` adds the deviatoric stress ``0.5 (K - I) g_z h^2``,
   K the law's tensor in the bed's frame from each face's velocity gradient
   (``_deviatoric_tensor``), its traction on the face as a face flux of
   momentum that acts as internal friction between the two cells (it can
   stop their relative motion, never drive it or reverse it across that face).
6. ``advect_momentum``: flux divergence and pressure force
   (``pressure_force``), the 3D momentum turned into the bed's tangent plane.
7. ``update_mass``: conservative update of H; the volume leaving through open
   boundaries is returned.
"""
import numpy as np
from numba import njit, prange

from ..physics.earth_pressure import savage_hutter_k, yield_criterion_tensor
from ..physics.friction import basal_law, reduced_speed
from .fluxes import central_upwind_flux
from .reconstruct import limited_slope

CORE = 0
CLOSED = 4

#: States of motion of a cell during a stage (see ``advect_momentum``).
PUSHED = 1
MOVING = 2


#: Cells of dry ground kept around the wet region: mass travels at most one
#: cell per flux stage (CFL <= 0.5), two per step, and the stencils reach one more.
WET_HALO = 3

#: ``model`` codes of ``deviatoric_exchange``: the earth-pressure laws whose K varies.
EXCHANGE_MODELS = {"yield_criterion": 1, "savage_hutter": 2}

#: Whether the faces exchange the tangential (shear) part of the deviatoric
#: traction as well as its normal part.  The law is evaluated as a tensor in
#: the bed's frame either way (``_deviatoric_tensor``).  Off: with the
#: face-by-face safeguard of ``_face_impulse`` the shear traction made the
#: result depend more on the grid's orientation, not less (a cap on a 35 deg
#: plane, fall line at 30/45/60 deg to the grid, 2 m cells: the across-slope
#: spread differs from the aligned run by up to 3.7 % with it, 3.5 % without;
#: benchmarks/frame_indifference.py).  A compile-time constant.
EXCHANGE_SHEAR = False

#: ``deviatoric_exchange_solved``: Jacobi sweeps of the face solve (0: the face-by-face cap of
#: ``deviatoric_exchange`` instead); the trial velocity includes the rest of the stage; the solve starts
#: from the last impulses; the shear traction is exchanged; which parts of the traction may drive
#: their relative motion where the law says so (1: normal, 2: tangential; never reversed either way);
#: the extension bound takes the law at a normal strain rate of at least RATE_FLOOR gamma0;
#: Jacobi damping and the relative change that ends the sweeps.  (Shear driving, 2, gives the
#: smallest rotation dependence but fails the shock and rest tests; README, verification.)  Read at each call (Python level),
#: except RATE_FLOOR, JACOBI_DAMPING and SOLVE_TOLERANCE (compile-time constants).
EXCHANGE_SWEEPS = 0  # opt-in: 8 solves the yield criterion's faces (benchmarks/exchange_solve.py measures it)
EXCHANGE_TRIAL = True
EXCHANGE_WARM = True
EXCHANGE_SOLVE_SHEAR = True
EXCHANGE_DRIVE = 0
#: The laws (``EXCHANGE_MODELS`` codes) whose faces are solved; the others keep the cap.
EXCHANGE_SOLVED_MODELS = (1,)
RATE_FLOOR = 10.0
JACOBI_DAMPING = 0.5
SOLVE_TOLERANCE = 1e-10


@njit(cache=True)
def track_wet_region(H, QX, QY, PXX, PYY, cos_beta, status, g, k_sup, cfl, dx, dy, box, moving, FX, FY):
    """Fit ``box`` = [r0, r1, c0, c1) to the wet core cells plus ``WET_HALO`` cells; (any wet, CFL rate).

    The kernels loop over the box only, so their cost follows the area the
    flow covers, not the grid.  Only the current box is scanned: within a
    step no mass leaves it.  Cells that drop out of the box are dry; their
    state of motion and face fluxes are cleared so that nothing
    stale is read from outside the box later.  The same pass over the wet
    cells gives ``cfl_rate`` of the state (arguments as there), which the
    sub-step needs next.
    """
    n_rows, n_cols = H.shape
    r_lo, r_hi, c_lo, c_hi = n_rows, -1, n_cols, -1
    rate = 0.0
    cos_min = 1.0
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if H[r, c] > 0.0 and status[r, c] == CORE:
                r_lo = min(r_lo, r)
                r_hi = max(r_hi, r)
                c_lo = min(c_lo, c)
                c_hi = max(c_hi, c)
                rate = max(rate, _wave_rate(H[r, c], QX[r, c], QY[r, c], PXX[r, c], PYY[r, c], k_sup, dx, dy))
                cos_min = min(cos_min, cos_beta[r, c])
    if r_hi < 0:
        n0, n1, n2, n3 = 0, 0, 0, 0
    else:
        rate = max(rate, _acceleration_rate(cos_min, g, cfl, dx, dy))
        n0, n1 = max(r_lo - WET_HALO, 0), min(r_hi + 1 + WET_HALO, n_rows)
        n2, n3 = max(c_lo - WET_HALO, 0), min(c_hi + 1 + WET_HALO, n_cols)
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if n0 <= r < n1 and n2 <= c < n3:
                continue
            moving[r, c] = 0
            for k in range(FX.shape[0]):
                if c < n_cols - 1:
                    FX[k, r, c] = 0.0
                if c > 0:
                    FX[k, r, c - 1] = 0.0
                if r < n_rows - 1:
                    FY[k, r, c] = 0.0
                if r > 0:
                    FY[k, r - 1, c] = 0.0
    box[0], box[1], box[2], box[3] = n0, n1, n2, n3
    return r_hi >= 0, rate


@njit(cache=True)
def save_state(H, QX, QY, H0, QX0, QY0, box):
    """Copy the state of the cells in ``box`` (the start of a Heun step)."""
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            H0[r, c] = H[r, c]
            QX0[r, c] = QX[r, c]
            QY0[r, c] = QY[r, c]


@njit(cache=True)
def any_momentum(QX, QY, box):
    """True if any cell in ``box`` has momentum (the flow has not stopped)."""
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if QX[r, c] != 0.0 or QY[r, c] != 0.0:
                return True
    return False


@njit(cache=True)
def fields_in_sync(h, u, v, H, QX, QY, cos_beta):
    """True if the fields h, u, v (2-D views) are exactly what the state H, Q gives.

    The component writes h = H cos(beta) and u = Q / H after each call; any
    other value means a user or another component changed a field, and the
    state must be read back from the fields.  (Keeping copies of the fields
    instead would cost three arrays.)
    """
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols):
            big_h = H[r, c]
            if h[r, c] != big_h * cos_beta[r, c]:
                return False
            if big_h > 0.0:
                if u[r, c] != QX[r, c] / big_h or v[r, c] != QY[r, c] / big_h:
                    return False
            elif u[r, c] != 0.0 or v[r, c] != 0.0:
                return False
    return True


@njit(cache=True)
def checksum(z):
    """A 64-bit FNV-1a hash of the bit patterns of a float64 array (detects a changed DEM)."""
    bits = z.ravel().view(np.uint64)
    value = np.uint64(14695981039346656037)
    prime = np.uint64(1099511628211)
    for i in range(bits.size):
        value = (value ^ bits[i]) * prime
    return value


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _u(Q, H, r, c):
    """Velocity component Q / H of a cell (m/s), 0 where it is dry.

    Velocities are not stored: every kernel divides where it needs them.
    """
    return Q[r, c] / H[r, c] if H[r, c] > 0.0 else 0.0


@njit(cache=True)
def zero_thin_layers(H, QX, QY, cos_beta, status, thin_layer, box):
    """Below the thin-layer depth (and outside the core) the momentum, hence the velocity, is zero.

    Returns True if it zeroed any momentum (the CFL rate may then have changed).
    """
    changed = False
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if status[r, c] != CORE or H[r, c] * cos_beta[r, c] < thin_layer or H[r, c] <= 0.0:
                if QX[r, c] != 0.0 or QY[r, c] != 0.0:
                    changed = True
                QX[r, c] = 0.0
                QY[r, c] = 0.0
    return changed


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _pxy(PXX, PYY, b_x, b_y, cos_beta, r, c):
    """p_XY of a cell from its p_XX and p_YY: g^XY 0.5 (K_X + K_Y) with K_X = p_XX / g^XX (weights > 0)."""
    cos2 = cos_beta[r, c] * cos_beta[r, c]
    bx = b_x[r, c]
    by = b_y[r, c]
    return -bx * by * cos2 * 0.5 * (PXX[r, c] / (1.0 - bx * bx * cos2) + PYY[r, c] / (1.0 - by * by * cos2))


@njit(cache=True)
def cfl_rate(H, QX, QY, PXX, PYY, cos_beta, status, g, k_sup, cfl, dx, dy, box):
    """Rate (1/s) whose inverse times ``cfl`` is the stable step, over wet core cells.

    The larger of the wave-speed rate ``(|u^X| + c_X) / dX + (|u^Y| + c_Y) / dY``
    and the acceleration rate ``sqrt(cfl * g sin(beta) / min(dX, dY))``, which
    keeps a mass starting from rest (or without pressure waves) from crossing
    more than a fraction ``cfl`` of a cell in one step.

    The pressure wave speeds ``c_X = sqrt(2 k_sup p_XX H)`` take K = ``k_sup``,
    the largest value the earth-pressure law can reach, times the cells'
    coefficients at K = 1 (``PXX``, ``PYY``), not the cell's current K: with a
    small strain-rate regularisation K switches between its active and
    passive values (a factor of about 20) from one stage to the next, and a
    step sized by the active K is then unstable.  The step therefore needs
    no evaluation of the law, only the velocities.
    """
    rate = 0.0
    cos_min = 1.0
    wet = False
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if status[r, c] == CORE and H[r, c] > 0.0:
                rate = max(rate, _wave_rate(H[r, c], QX[r, c], QY[r, c], PXX[r, c], PYY[r, c], k_sup, dx, dy))
                cos_min = min(cos_min, cos_beta[r, c])
                wet = True
    return max(rate, _acceleration_rate(cos_min, g, cfl, dx, dy)) if wet else rate


@njit(cache=True)
def _wave_rate(h, qx, qy, pxx, pyy, k_sup, dx, dy):
    """Wave-speed rate ``(|u^X| + c_X) / dX + (|u^Y| + c_Y) / dY`` of one wet cell (1/s)."""
    ax = abs(qx / h) + np.sqrt(2.0 * k_sup * pxx * h)
    ay = abs(qy / h) + np.sqrt(2.0 * k_sup * pyy * h)
    return ax / dx + ay / dy


@njit(cache=True)
def _acceleration_rate(cos_beta, g, cfl, dx, dy):
    """Acceleration rate ``sqrt(cfl * g sin(beta) / min(dX, dY))`` (1/s).

    It grows with the slope, so the steepest wet cell (smallest cos(beta))
    gives the largest over the wet cells, to the last bit.
    """
    sin_beta = np.sqrt(max(1.0 - cos_beta * cos_beta, 0.0))
    return np.sqrt(cfl * g * sin_beta / min(dx, dy))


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
def face_fluxes(H, QX, QY, PXX, PYY, b_x, b_y, status, moving, FX, FY, box):
    """Advective fluxes on all X faces (FX, shape (4, n_rows, n_cols-1)) and Y faces (FY).

    Component 0 is the mass flux, 1, 2, 3 the fluxes of the face-normal,
    tangential and vertical momentum, all per unit face length; the pressure
    acts as a force on each cell (``pressure_force``).
    """
    n_rows, n_cols = H.shape
    for r in prange(max(box[0] - 1, 0), box[1]):
        for axis in range(2):  # X faces of row r, then Y faces between rows r and r + 1 (one inlined body)
            if axis == 0:
                if r < box[0]:
                    continue
                QN, QT, b_n, b_t, P_n, F, dr, dc = QX, QY, b_x, b_y, PXX, FX, 0, 1
                c_lo, c_hi = max(box[2] - 1, 0), min(box[3], n_cols - 1)
            else:
                if r >= n_rows - 1:
                    continue
                QN, QT, b_n, b_t, P_n, F, dr, dc = QY, QX, b_y, b_x, PYY, FY, 1, 0
                c_lo, c_hi = box[2], box[3]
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


@njit(cache=True)
def _tangential(qn_0, qt_0, h_0, wet_0, qn, qt, h, qn_1, qt_1, h_1, wet_1, d):
    """Derivatives (1/s) of the two velocity components of a wet cell (``qn``, ``qt``, ``h``) along a face.

    ``*_0`` and ``*_1`` are its neighbours behind and ahead along the face
    (``wet_*``: a wet core cell), ``d`` their spacing.  Centred between wet
    neighbours, one-sided where only one of them is wet, 0 where neither is: a
    dry cell or a wall is no part of the deforming mass, and its zero velocity
    beside a flow is no shear.
    """
    if wet_0 and wet_1:
        return (qn_1 / h_1 - qn_0 / h_0) / (2.0 * d), (qt_1 / h_1 - qt_0 / h_0) / (2.0 * d)
    if wet_1:
        return (qn_1 / h_1 - qn / h) / d, (qt_1 / h_1 - qt / h) / d
    if wet_0:
        return (qn / h - qn_0 / h_0) / d, (qt / h - qt_0 / h_0) / d
    return 0.0, 0.0


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _along_face(QN, QT, H, status, r, c, tangent_r, tangent_c, d):
    """``_tangential`` of cell (r, c), its neighbours read from the arrays."""
    r0, c0, r1, c1 = r - tangent_r, c - tangent_c, r + tangent_r, c + tangent_c
    return _tangential(
        QN[r0, c0], QT[r0, c0], H[r0, c0], status[r0, c0] == CORE and H[r0, c0] > 0.0,
        QN[r, c], QT[r, c], H[r, c],
        QN[r1, c1], QT[r1, c1], H[r1, c1], status[r1, c1] == CORE and H[r1, c1] > 0.0, d,
    )


@njit(cache=True)
def _bed_frame(b_x, b_y, downslope):
    """Horizontal components (e1_X, e1_Y, e2_X, e2_Y) of an orthonormal frame of the bed's tangent plane.

    A bed-parallel vector with horizontal components (w^X, w^Y) is the 3D
    vector (w^X, w^Y, b_X w^X + b_Y w^Y); lengths and angles are those of
    the 3D vectors (bed metric ``G_ij = delta_ij + b_i b_j``).  With
    ``downslope`` e1 points down the fall line and e2 across it (horizontal);
    on flat ground, or without ``downslope``, e1 is the bed direction over
    the grid's X axis and e2 the one orthogonal to it on the bed.
    """
    slope2 = b_x * b_x + b_y * b_y
    if downslope and slope2 > 1e-24:
        norm = np.sqrt(slope2)
        scale = 1.0 / (norm * np.sqrt(1.0 + slope2))
        return -b_x * scale, -b_y * scale, -b_y / norm, b_x / norm
    g_xx = 1.0 + b_x * b_x
    f = np.sqrt(g_xx / (g_xx + b_y * b_y))
    return 1.0 / np.sqrt(g_xx), 0.0, -b_x * b_y / g_xx * f, f


@njit(cache=True, inline="always")  # takes the upsilon table: see _face_value
def _deviatoric_tensor(
    d_xx, d_xy, d_yx, d_yy, b_x, b_y, model, table, gamma0, k_min, k_max, cohesion_ratio, upsilon_max,
    cos2_phi, tan_delta,
):
    """Horizontal components (T^XX, T^YY, T^XY) of the law's K - I as a bed tensor.

    ``d_jk = d u^j / d X^k`` are the horizontal derivatives of the velocity
    components (1/s), ``b_x``, ``b_y`` the bed gradient.  In an orthonormal
    bed frame E (``_bed_frame``; rows e_a) the velocity gradient on bed
    lengths is ``L = E G D E^T`` (G the bed metric, D = d_jk), its strain
    rate ``gd_ab = L_ab + L_ba``; the law gives the tensor K_ab there
    (yield criterion: ``yield_criterion_tensor``, shear included, any frame;
    Savage-Hutter: diagonal in the downslope/cross-slope frame, K_x from
    L_11, K_y from L_22), and ``T = E^T (K - I) E`` carries it back: the
    deviatoric part of the depth-integrated pressure tensor is
    ``P_dev^ij = 0.5 g cos^2(beta) H^2 T^ij`` (at K = I, ``E^T E`` is the
    inverse metric g^ij of ``pressure_force``).
    """
    e1x, e1y, e2x, e2y = _bed_frame(b_x, b_y, model == 2)
    g_xx = 1.0 + b_x * b_x
    g_xy = b_x * b_y
    g_yy = 1.0 + b_y * b_y
    a_xx = g_xx * d_xx + g_xy * d_yx  # A = G D
    a_xy = g_xx * d_xy + g_xy * d_yy
    a_yx = g_xy * d_xx + g_yy * d_yx
    a_yy = g_xy * d_xy + g_yy * d_yy
    l11 = e1x * (a_xx * e1x + a_xy * e1y) + e1y * (a_yx * e1x + a_yy * e1y)  # L = E A E^T
    l12 = e1x * (a_xx * e2x + a_xy * e2y) + e1y * (a_yx * e2x + a_yy * e2y)
    l21 = e2x * (a_xx * e1x + a_xy * e1y) + e2y * (a_yx * e1x + a_yy * e1y)
    l22 = e2x * (a_xx * e2x + a_xy * e2y) + e2y * (a_yx * e2x + a_yy * e2y)
    if model == 1:
        k11, k22, k12 = yield_criterion_tensor(
            2.0 * l11, 2.0 * l22, l12 + l21, table, gamma0, k_min, k_max, cohesion_ratio, upsilon_max
        )
    else:
        k11, k22 = savage_hutter_k(l11, l22, cos2_phi, tan_delta)
        k12 = 0.0
    k11 -= 1.0
    k22 -= 1.0
    t_xx = e1x * e1x * k11 + 2.0 * e1x * e2x * k12 + e2x * e2x * k22
    t_yy = e1y * e1y * k11 + 2.0 * e1y * e2y * k12 + e2y * e2y * k22
    t_xy = e1x * e1y * k11 + (e1x * e2y + e2x * e1y) * k12 + e2x * e2y * k22
    return t_xx, t_yy, t_xy


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _face_impulse(
    QN, QT, H, P_n, b_n, b_t, status, cos_beta, mu, ra, ca, rb, cb, dn, dt_len, tangent_r, tangent_c,
    model, table, gamma0, k_min, k_max, cohesion_length, upsilon_max, cos2_phi, dt, capped=True, normal_rate=np.nan,
):
    """Deviatoric stress impulse (j_n, j_t) (m2/s) across the face from cell a to cell b (b = a + 1 along the axis).

    ``QN``, ``QT`` are the momentum components normal and tangential to the
    face, ``b_n``, ``b_t`` the bed gradients along those axes; (j_n, j_t) are
    the horizontal components of the impulse along them.  The face's
    velocity gradient is that of the bed-parallel velocity: its derivatives
    across the face from the two cells' velocities, those along the face
    from their centred derivatives along it (``_tangential``), averaged.  The
    law is evaluated as a tensor on the bed (``_deviatoric_tensor``) and its
    traction on the face, ``S n`` with
    ``S = 0.5 g cos^2(beta) (K - I) H_a H_b``, is exchanged: its normal part,
    and its tangential (shear) part if ``EXCHANGE_SHEAR``.

    It acts as internal friction between the two cells.  Its work on the
    pair is ``W = J . G . du``, the impulse J times their relative velocity
    du = u_b - u_a on the bed (G the bed metric); the face exchanges only while
    W < 0 (where the law's traction would drive the face's relative motion,
    e.g. lateral pressure at a front that spreads sideways while it
    compresses downslope, it exchanges nothing: a departure from the law,
    which is dissipative in total but not face by face), and J is scaled to at
    most ``0.5 |W| / (|J|_G^2 (1/H_a + 1/H_b))`` of itself, half of what
    would cancel the relative velocity along J.  So each face can stop its
    cells' relative motion but never drive or reverse it, and the exchange
    of all faces together never adds kinetic energy (each cell has four
    faces: by Cauchy-Schwarz the quadratic term of all of them is at most
    ``2 |J|_G^2 (1/H_a + 1/H_b)`` per face, which the half keeps below |W|).
    Cell b gains the impulse, cell a loses it.
    """
    h_a = H[ra, ca]
    h_b = H[rb, cb]
    du = _u(QN, H, rb, cb) - _u(QN, H, ra, ca)
    du_t = _u(QT, H, rb, cb) - _u(QT, H, ra, ca)
    if capped and du == 0.0 and du_t == 0.0:
        return 0.0, 0.0
    dun_a, dvt_a = _along_face(QN, QT, H, status, ra, ca, tangent_r, tangent_c, dt_len)
    dun_b, dvt_b = _along_face(QN, QT, H, status, rb, cb, tangent_r, tangent_c, dt_len)
    d_nn = du / dn if capped else normal_rate  # d u^n / d n
    d_tn = du_t / dn  # d u^t / d n
    d_nt = 0.5 * (dun_a + dun_b)  # d u^n / d t
    d_tt = 0.5 * (dvt_a + dvt_b)  # d u^t / d t
    bn = 0.5 * (b_n[ra, ca] + b_n[rb, cb])
    bt = 0.5 * (b_t[ra, ca] + b_t[rb, cb])
    cos2 = 0.5 * (cos_beta[ra, ca] ** 2 + cos_beta[rb, cb] ** 2)
    ratio = cohesion_length / (np.sqrt(h_a * h_b) * cos2) if model == 1 else 0.0
    tan_delta = 0.5 * (mu[ra, ca] + mu[rb, cb])
    if tangent_r == 1:  # an X face: (n, t) = (X, Y)
        t_xx, t_yy, t_xy = _deviatoric_tensor(
            d_nn, d_nt, d_tn, d_tt, bn, bt, model, table, gamma0, k_min, k_max, ratio, upsilon_max,
            cos2_phi, tan_delta,
        )
        t_nn, t_tn = t_xx, t_xy
    else:  # a Y face: (n, t) = (Y, X)
        t_xx, t_yy, t_xy = _deviatoric_tensor(
            d_tt, d_tn, d_nt, d_nn, bt, bn, model, table, gamma0, k_min, k_max, ratio, upsilon_max,
            cos2_phi, tan_delta,
        )
        t_nn, t_tn = t_yy, t_xy
    # 0.5 g cos^2(beta) of the two cells, from their p_nn = 0.5 g cos^2 g^nn (g^nn = 1 - b_n^2 cos^2 > 0)
    half_g_cos2 = 0.5 * (
        P_n[ra, ca] / (1.0 - b_n[ra, ca] ** 2 * cos_beta[ra, ca] ** 2)
        + P_n[rb, cb] / (1.0 - b_n[rb, cb] ** 2 * cos_beta[rb, cb] ** 2)
    )
    scale = dt * half_g_cos2 * (h_a * h_b) / dn  # grouped: the same bits from either side (mirror symmetry)
    j_n = scale * t_nn
    j_t = scale * t_tn if EXCHANGE_SHEAR or not capped else 0.0
    if not capped:  # the law at the given normal strain rate, whatever its work
        return j_n, j_t
    bj = bn * j_n + bt * j_t
    work = j_n * du + j_t * du_t + bj * (bn * du + bt * du_t)
    if not work < 0.0:  # it would drive the relative motion (or does nothing)
        return 0.0, 0.0
    norm2 = j_n * j_n + j_t * j_t + bj * bj
    alpha = 0.5 * (-work) / (norm2 * (1.0 / h_a + 1.0 / h_b))
    if alpha < 1.0:
        j_n *= alpha
        j_t *= alpha
    return j_n, j_t


@njit(cache=True, parallel=True)
def deviatoric_exchange(
    H, QX, QY, status, moving, b_x, b_y, cos_beta, mu, dx, dy, model, table, gamma0, k_min, k_max,
    cohesion_length, upsilon_max, cos2_phi, PXX, PYY, dt, FX, FY, box,
):
    """Add the deviatoric stress of the earth-pressure law to the face momentum fluxes.

    ``model`` is the law's code in ``EXCHANGE_MODELS``.  The lateral
    pressure tensor ``0.5 K g_z h^2`` is split into its hydrostatic part
    (K = I, in ``pressure_force``) and the deviatoric part
    ``0.5 (K - I) g_z h^2``, a tensor in the bed's frame (``_deviatoric_tensor``),
    which is evaluated on each face between two wet cells with the face's
    velocity gradient and exchanged between them as a flux of momentum, its
    normal component (and its tangential one if ``EXCHANGE_SHEAR``,
    ``_face_impulse``): momentum is
    conserved, and every face only dissipates (the law is dissipative in the
    continuum; the grid keeps that face by face, see ``_face_impulse`` for
    what this drops).  (Cell-centred K with centred differences is not: a
    velocity zig-zag between cells leaves the centred strain rates at zero,
    and K switching between its active and passive values could then feed a
    deposit's creep for ever.)  The vertical momentum flux takes the face's
    mean bed gradient, so the exchanged momentum stays in the bed's plane.
    Run after ``limit_outflow``.

    ``PXX``, ``PYY`` are the cells' pressure coefficients at K = 1 (they give
    0.5 g cos^2(beta)).  This is the one place where the law's K enters the
    scheme (the time step takes its largest value).
    """
    n_rows, n_cols = H.shape
    for r in prange(box[0], box[1]):
        for axis in range(2):  # X faces of row r, then Y faces between rows r and r + 1 (one inlined call site)
            if axis == 0:
                QN, QT, P_n, b_n, b_t, F, dn, dt_len, dr, dc = QX, QY, PXX, b_x, b_y, FX, dx, dy, 0, 1
                c_lo, c_hi = max(box[2] - 1, 0), min(box[3], n_cols - 1)
            else:
                QN, QT, P_n, b_n, b_t, F, dn, dt_len, dr, dc = QY, QX, PYY, b_y, b_x, FY, dy, dx, 1, 0
                c_lo, c_hi = box[2], box[3] if r + 1 < n_rows else box[2]
            rb = r + dr
            for c in range(c_lo, c_hi):
                cb = c + dc
                if not (
                    status[r, c] == CORE and status[rb, cb] == CORE and H[r, c] > 0.0 and H[rb, cb] > 0.0
                    and moving[r, c] != 0 and moving[rb, cb] != 0
                ):
                    continue
                j_n, j_t = _face_impulse(
                    QN, QT, H, P_n, b_n, b_t, status, cos_beta, mu, r, c, rb, cb, dn, dt_len, dc, dr,
                    model, table, gamma0, k_min, k_max, cohesion_length, upsilon_max, cos2_phi, dt,
                )
                if j_n != 0.0 or j_t != 0.0:
                    flux_n = j_n * dn / dt
                    flux_t = j_t * dn / dt
                    F[1, r, c] += flux_n
                    F[2, r, c] += flux_t
                    F[3, r, c] += 0.5 * (b_n[r, c] + b_n[rb, cb]) * flux_n + 0.5 * (b_t[r, c] + b_t[rb, cb]) * flux_t



@njit(cache=True, inline="always")
def _normal_gradient(UN, UT, b_n, b_t, r, c):
    """Normal component (G u)_n of a cell's velocity under its bed metric G = I + b b^T."""
    return UN[r, c] + b_n[r, c] * (b_n[r, c] * UN[r, c] + b_t[r, c] * UT[r, c])



@njit(cache=True)
def _exchanged_velocity(H, HS, QSX, QSY, JX, JY, UX, UY, box):
    """Velocities (UX, UY) of the cells in ``box`` after the face impulses: trial velocity QS / H, mass HS.

    Written as the differences of ``advect_momentum`` (after minus before
    along each axis), so that a mirror image gives the mirror velocities
    to the last bit.
    """
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            h = HS[r, c]
            if h <= 0.0:
                continue
            dqx = (JX[0, r, c - 1] - JX[0, r, c]) + (JY[1, r - 1, c] - JY[1, r, c])
            dqy = (JX[1, r, c - 1] - JX[1, r, c]) + (JY[0, r - 1, c] - JY[0, r, c])
            UX[r, c] = QSX[r, c] / H[r, c] + dqx / h
            UY[r, c] = QSY[r, c] / H[r, c] + dqy / h


@njit(cache=True, error_model="numpy")  # as the NumPy reference: a film's 0 / 0 is no exception
def deviatoric_exchange_solved(
    H, QX, QY, status, moving, b_x, b_y, cos_beta, mu, dx, dy, model, table, gamma0, k_min, k_max,
    cohesion_length, upsilon_max, cos2_phi, PXX, PYY, dt, FX, FY, box, rest, trial, sweeps, warm, shear, drive,
    QSX, QSY, UX, UY, HS, JX, JY, LX, LY, HX, HY, DX, DY,
):
    """``deviatoric_exchange`` with the face impulses solved together instead of capped face by face.

    The trial velocity u* of each cell is the velocity of the stage without
    the exchange (``trial``: after the advective fluxes ``FX``, ``FY`` and
    the pressure force at K = 1; else the velocity at the start of the
    stage).  Each face's impulse J = (j_n, j_t) lies in a box: its normal
    part between the law's impulse at the normal strain rate +s (extension)
    and at -s (compression), s = |d u*_n / d n| (at least ``RATE_FLOOR``
    gamma0), the rest of the gradient from u*, and 0; its tangential part
    (``shear``) between 0 and the law's shear traction at u* where that
    opposes u*'s tangential relative velocity (else 0).  J minimises the
    kinetic energy after the exchange in the box (projected Gauss-Seidel,
    at most ``sweeps`` sweeps, from the last J if ``warm``): a face that
    keeps extending takes the law's active stress, one that keeps being
    compressed the passive one, and one whose relative velocity the law
    would reverse sticks (its stress in between) - the implicit form of the
    rigid-plastic law.  If the sweeps leave the energy above that of u*, all J
    are scaled by the factor in [0, 1] that minimises it, so the exchange
    never adds kinetic energy to u*.  Momentum: every J is a face flux.
    Serial: the result does not depend on the number of threads.  ``QSX``
    ... ``HY`` are scratch (``JX``, ``JY`` kept between calls).
    Returns (scale factor, faces in the law, faces sticking).
    """
    n_rows, n_cols = H.shape
    r0, r1, c0, c1 = box[0], box[1], box[2], box[3]
    for r in range(max(r0 - 1, 0), min(r1 + 1, n_rows)):
        for c in range(max(c0 - 1, 0), min(c1 + 1, n_cols)):
            qx, qy, h = QX[r, c], QY[r, c], H[r, c]
            if trial and r0 <= r < r1 and c0 <= c < c1 and status[r, c] == CORE and H[r, c] > 0.0 and moving[r, c] != 0:
                fx, fy = pressure_force(H, PXX, PYY, b_x, b_y, cos_beta, status, rest, r, c, dx, dy)
                qx += dt * (fx - (FX[1, r, c] - FX[1, r, c - 1]) / dx - (FY[2, r, c] - FY[2, r - 1, c]) / dy)
                qy += dt * (fy - (FX[2, r, c] - FX[2, r, c - 1]) / dx - (FY[1, r, c] - FY[1, r - 1, c]) / dy)
                # a cell that fills in the stage: its trial velocity over the new mass (a film would
                # otherwise take the whole inflow's momentum on its own mass)
                h = max(h, h - dt * ((FX[0, r, c] - FX[0, r, c - 1]) / dx + (FY[0, r, c] - FY[0, r - 1, c]) / dy))
            if not h > 0.0:
                h, qx, qy = 0.0, 0.0, 0.0
            HS[r, c] = h
            UX[r, c] = qx / h if h > 0.0 else 0.0
            UY[r, c] = qy / h if h > 0.0 else 0.0
            # the law reads velocities as Q / H of the stage's start: the trial velocity in those terms
            QSX[r, c] = UX[r, c] * H[r, c]
            QSY[r, c] = UY[r, c] * H[r, c]
    e0 = 0.0
    for r in range(r0, r1):
        for c in range(c0, c1):
            if HS[r, c] > 0.0:
                e0 += HS[r, c] * _bed_dot(UX[r, c], UY[r, c], UX[r, c], UY[r, c], b_x[r, c], b_y[r, c])
    for axis in range(2):
        if axis == 0:
            QN, QT, UN, UT, P_n, b_n, b_t, J, L, U, dn, dt_len, dr, dc = (
                QSX, QSY, UX, UY, PXX, b_x, b_y, JX, LX, HX, dx, dy, 0, 1
            )
        else:
            QN, QT, UN, UT, P_n, b_n, b_t, J, L, U, dn, dt_len, dr, dc = (
                QSY, QSX, UY, UX, PYY, b_y, b_x, JY, LY, HY, dy, dx, 1, 0
            )
        for r in range(r0 - dr if r0 > 0 else r0, min(r1, n_rows - dr)):
            for c in range(c0 - dc if c0 > 0 else c0, min(c1, n_cols - dc)):
                rb, cb = r + dr, c + dc
                lo, hi, j, lo_t, hi_t, j_t = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
                if (
                    status[r, c] == CORE and status[rb, cb] == CORE and HS[r, c] > 0.0 and HS[rb, cb] > 0.0
                    and moving[r, c] != 0 and moving[rb, cb] != 0
                ):
                    du = UN[rb, cb] - UN[r, c]
                    du_t = UT[rb, cb] - UT[r, c]
                    rate = max(abs(du / dn), 1e-9 * gamma0)  # the law has no value at a zero gradient
                    rate_ext = max(rate, RATE_FLOOR * gamma0)
                    j_ext, t_ext = _face_impulse(
                        QN, QT, H, P_n, b_n, b_t, status, cos_beta, mu, r, c, rb, cb, dn, dt_len, dc, dr,
                        model, table, gamma0, k_min, k_max, cohesion_length, upsilon_max, cos2_phi, dt, False, rate_ext,
                    )
                    j_cmp, t_cmp = _face_impulse(
                        QN, QT, H, P_n, b_n, b_t, status, cos_beta, mu, r, c, rb, cb, dn, dt_len, dc, dr,
                        model, table, gamma0, k_min, k_max, cohesion_length, upsilon_max, cos2_phi, dt, False, -rate,
                    )
                    lo = min(j_ext, 0.0)  # extension: the law's stress unless it would drive the face apart
                    hi = max(j_cmp, 0.0)
                    if drive & 1 and du > 0.0 and j_ext > 0.0:
                        lo = hi = j_ext
                    elif drive & 1 and du <= 0.0 and j_cmp < 0.0:
                        lo = hi = j_cmp
                    j = J[0, r, c] if warm and J[0, r, c] != 0.0 else (lo if du > 0.0 else hi)
                    j = min(max(j, lo), hi)
                    if shear:
                        law_t = t_ext if du > 0.0 else t_cmp
                        bn = 0.5 * (b_n[r, c] + b_n[rb, cb])
                        bt = 0.5 * (b_t[r, c] + b_t[rb, cb])
                        if law_t * (du_t + bt * (bn * du + bt * du_t)) < 0.0:
                            lo_t = min(law_t, 0.0)
                            hi_t = max(law_t, 0.0)
                        elif drive & 2:
                            lo_t = hi_t = law_t
                        j_t = J[1, r, c] if warm and J[1, r, c] != 0.0 else law_t
                        j_t = min(max(j_t, lo_t), hi_t)
                L[0, r, c], U[0, r, c], J[0, r, c] = lo, hi, j
                L[1, r, c], U[1, r, c], J[1, r, c] = lo_t, hi_t, j_t
    _exchanged_velocity(H, HS, QSX, QSY, JX, JY, UX, UY, box)
    # projected Jacobi on the kinetic energy, each component of each face in its box, damped by the
    # number of face components that share a cell's velocity (order-free: mirror images stay mirror images)
    for sweep in range(sweeps):
        change = 0.0
        for axis in range(2):
            if axis == 0:
                UN, UT, b_n, b_t, L, U, D, dr, dc = UX, UY, b_x, b_y, LX, HX, DX, 0, 1
            else:
                UN, UT, b_n, b_t, L, U, D, dr, dc = UY, UX, b_y, b_x, LY, HY, DY, 1, 0
            for r in range(r0 - dr if r0 > 0 else r0, min(r1, n_rows - dr)):
                for c in range(c0 - dc if c0 > 0 else c0, min(c1, n_cols - dc)):
                    rb, cb = r + dr, c + dc
                    for k in range(2):
                        D[k, r, c] = 0.0
                        if L[k, r, c] == U[k, r, c]:
                            continue
                        if k == 0:
                            grad = _normal_gradient(UN, UT, b_n, b_t, rb, cb) - _normal_gradient(UN, UT, b_n, b_t, r, c)
                            curv = (1.0 + b_n[rb, cb] ** 2) / HS[rb, cb] + (1.0 + b_n[r, c] ** 2) / HS[r, c]
                        else:
                            grad = _normal_gradient(UT, UN, b_t, b_n, rb, cb) - _normal_gradient(UT, UN, b_t, b_n, r, c)
                            curv = (1.0 + b_t[rb, cb] ** 2) / HS[rb, cb] + (1.0 + b_t[r, c] ** 2) / HS[r, c]
                        D[k, r, c] = -grad / curv
        for axis in range(2):
            if axis == 0:
                J, L, U, D, dr, dc = JX, LX, HX, DX, 0, 1
            else:
                J, L, U, D, dr, dc = JY, LY, HY, DY, 1, 0
            for r in range(r0 - dr if r0 > 0 else r0, min(r1, n_rows - dr)):
                for c in range(c0 - dc if c0 > 0 else c0, min(c1, n_cols - dc)):
                    for k in range(2):
                        lo, hi = L[k, r, c], U[k, r, c]
                        if lo == hi:
                            continue
                        j_old = J[k, r, c]
                        j = min(max(j_old + JACOBI_DAMPING * D[k, r, c], lo), hi)
                        J[k, r, c] = j
                        change = max(change, abs(j - j_old) / (hi - lo))
        _exchanged_velocity(H, HS, QSX, QSY, JX, JY, UX, UY, box)
        if change < SOLVE_TOLERANCE:
            break
    # the energy of the exchange from u*
    e1 = 0.0
    for r in range(r0, r1):
        for c in range(c0, c1):
            if HS[r, c] > 0.0:
                e1 += HS[r, c] * _bed_dot(UX[r, c], UY[r, c], UX[r, c], UY[r, c], b_x[r, c], b_y[r, c])
    alpha = 1.0
    if e1 > e0:
        lin = 0.0
        quad = 0.0
        for r in range(r0, r1):
            for c in range(c0, c1):
                h = HS[r, c]
                if h > 0.0:
                    us, vs = QSX[r, c] / H[r, c], QSY[r, c] / H[r, c]
                    ddx, ddy = UX[r, c] - us, UY[r, c] - vs
                    lin += h * _bed_dot(us, vs, ddx, ddy, b_x[r, c], b_y[r, c])
                    quad += h * _bed_dot(ddx, ddy, ddx, ddy, b_x[r, c], b_y[r, c])
        alpha = min(max(-lin / quad, 0.0), 1.0) if quad > 0.0 else 0.0
    n_law = 0
    n_stick = 0
    for axis in range(2):
        if axis == 0:
            b_n, b_t, J, L, U, F, dn, dr, dc = b_x, b_y, JX, LX, HX, FX, dx, 0, 1
        else:
            b_n, b_t, J, L, U, F, dn, dr, dc = b_y, b_x, JY, LY, HY, FY, dy, 1, 0
        for r in range(r0 - dr if r0 > 0 else r0, min(r1, n_rows - dr)):
            for c in range(c0 - dc if c0 > 0 else c0, min(c1, n_cols - dc)):
                if L[0, r, c] != U[0, r, c]:
                    n_law += 1
                    if L[0, r, c] < J[0, r, c] < U[0, r, c]:
                        n_stick += 1
                j = alpha * J[0, r, c]
                j_t = alpha * J[1, r, c]
                if j != 0.0 or j_t != 0.0:
                    flux_n = j * dn / dt
                    flux_t = j_t * dn / dt
                    F[1, r, c] += flux_n
                    F[2, r, c] += flux_t
                    F[3, r, c] += (
                        0.5 * (b_n[r, c] + b_n[r + dr, c + dc]) * flux_n
                        + 0.5 * (b_t[r, c] + b_t[r + dr, c + dc]) * flux_t
                    )
    return alpha, n_law, n_stick


@njit(cache=True)
def _bed_dot(p_n, p_t, q_n, q_t, b_n, b_t):
    """Scalar product on the bed (metric G = I + b b^T) of two bed vectors given by horizontal components."""
    return p_n * q_n + p_t * q_t + (b_n * p_n + b_t * p_t) * (b_n * q_n + b_t * q_t)


@njit(cache=True)
def _bed_pull(h, g, cos_beta):
    """Factor of the downslope pull of gravity along -grad b: -h g cos^2(beta)."""
    return -h * g * cos_beta * cos_beta


@njit(cache=True)
def _bed_norm(qx, qy, b_x, b_y):
    """Magnitude of a bed-parallel vector from its horizontal components (bed metric)."""
    q_z = b_x * qx + b_y * qy
    return np.sqrt(qx * qx + qy * qy + q_z * q_z)


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _neighbour(A, status, r, c, own):
    """Value of A at a neighbour; a wall or open boundary node mirrors the cell's own value."""
    return A[r, c] if status[r, c] == CORE else own


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _difference(A, status, rest, r, c, rm, cm, rp, cp, d):
    """d A / d(axis) at a cell from its neighbours (rm, cm) and (rp, cp), spacing ``d``.

    Centred, except at a rest-motion interface along the axis (one
    neighbour at rest, ``rest == 1``, the other moving, ``rest == 2``) where
    the resting neighbour is lower than the cell: there it is one-sided toward
    the moving neighbour, so the resting side's face neither holds a crest
    that has formed against released mass nor pulls the mass released next
    to it.  A resting neighbour that is higher (a deposit that flow runs
    into) keeps the centred difference: it pushes back on the flow arriving
    at the shock, which otherwise overfills the cells as they stop and
    leaves one-cell notches in the deposit.
    """
    own = A[r, c]
    closed_m = status[rm, cm] == CLOSED
    closed_p = status[rp, cp] == CLOSED
    if closed_m != closed_p:  # one-sided from the inside at a wall
        return (A[rp, cp] - own) / d if closed_m and status[rp, cp] == CORE else (
            (own - A[rm, cm]) / d if closed_p and status[rm, cm] == CORE else 0.0
        )
    a_m = _neighbour(A, status, rm, cm, own)
    a_p = _neighbour(A, status, rp, cp, own)
    s_m = rest[rm, cm] if status[rm, cm] == CORE else 0
    s_p = rest[rp, cp] if status[rp, cp] == CORE else 0
    if s_m == 1 and s_p == 2 and a_m < own:
        return (a_p - own) / d
    if s_m == 2 and s_p == 1 and a_p < own:
        return (own - a_m) / d
    return (a_p - a_m) / (2.0 * d)


@njit(cache=True, inline="always")  # array arguments, called from parallel loops: see _face_value
def pressure_force(H, PXX, PYY, b_x, b_y, cos_beta, status, rest, r, c, dx, dy):
    """Horizontal components of the pressure force -d_j P^ij on a cell (m2/s2), P^ij = p_ij H^2.

    Written as ``-(2 p_ij H d_j H + H^2 d_j p_ij)`` with centred differences:
    the force per unit mass is then bounded by the discrete surface slope, so
    a hair-thin margin cell is not pushed with the weight of its thick
    neighbour (a heap below repose stays at rest), while a thin cell against a
    thick deposit is held back by it.  On a closed pile with constant K the
    forces sum to zero exactly.

    The coefficients are those at K = 1 (0 without lateral pressure): the
    deviatoric part ``(K - 1)`` of a law whose K varies acts on the faces
    (``deviatoric_exchange``).
    """
    h = H[r, c]
    pxy = _pxy(PXX, PYY, b_x, b_y, cos_beta, r, c)
    dh_x = _difference(H, status, rest, r, c, r, c - 1, r, c + 1, dx)
    dh_y = _difference(H, status, rest, r, c, r - 1, c, r + 1, c, dy)
    pxx = PXX[r, c]
    pyy = PYY[r, c]
    pxx_e = _neighbour(PXX, status, r, c + 1, pxx)
    pxx_w = _neighbour(PXX, status, r, c - 1, pxx)
    pyy_n = _neighbour(PYY, status, r + 1, c, pyy)
    pyy_s = _neighbour(PYY, status, r - 1, c, pyy)
    dpxx_x = (pxx_e - pxx_w) / (2.0 * dx)
    pxy_e = _pxy(PXX, PYY, b_x, b_y, cos_beta, r, c + 1) if status[r, c + 1] == CORE else pxy
    pxy_w = _pxy(PXX, PYY, b_x, b_y, cos_beta, r, c - 1) if status[r, c - 1] == CORE else pxy
    pxy_n = _pxy(PXX, PYY, b_x, b_y, cos_beta, r + 1, c) if status[r + 1, c] == CORE else pxy
    pxy_s = _pxy(PXX, PYY, b_x, b_y, cos_beta, r - 1, c) if status[r - 1, c] == CORE else pxy
    dpxy_x = (pxy_e - pxy_w) / (2.0 * dx)
    dpxy_y = (pxy_n - pxy_s) / (2.0 * dy)
    dpyy_y = (pyy_n - pyy_s) / (2.0 * dy)
    fx = -(2.0 * h * (pxx * dh_x + pxy * dh_y) + h * h * (dpxx_x + dpxy_y))
    fy = -(2.0 * h * (pxy * dh_x + pyy * dh_y) + h * h * (dpxy_x + dpyy_y))
    return fx, fy


@njit(cache=True, inline="always")  # array arguments, called from parallel loops: see _face_value
def _resting_drive(H, PXX, PYY, status, b_x, b_y, cos_beta, g, k_lo, k_hi, r, c, dx, dy):
    """Largest driving force (per unit horizontal area, m2/s2) on a cell at rest, pressure and gravity.

    The pressure pushes a cell along an axis with its surface slope there:
    the centred difference, ``p H (H_west - H_east) / dx`` (as the flux
    stages apply it; one-sided from the inside at a wall), except at a crest
    along that axis (the cell higher than both neighbours), where the
    centred difference vanishes and the mass is pushed down either side with
    its one-sided slope, ``2 p H (H - H_neighbour) / dx``.  The drive is the
    largest, over the choices of one push per axis (at a peak, a crest along
    both axes, one push at a time), of the force that remains after the
    walls beside the cell have taken what leans on them
    (``_wall_reaction``) and after the material has taken the lateral
    stress that suits it best: at rest the earth-pressure coefficient may lie
    anywhere between ``k_lo`` (active) and ``k_hi`` (passive), 1 for the
    hydrostatic law (``_least_drive``).  So a hair-thin margin cell feels
    the slope of the heap it lies against, the tip of a heap its surface
    slope, a spike of deposited mass collapses unless its active push is
    held, and a wedge on a bed steeper than delta that thickens toward a
    wall or a deposit below it is held.
    """
    h = H[r, c]
    bx = b_x[r, c]
    by = b_y[r, c]
    pull = _bed_pull(h, g, cos_beta[r, c])
    gx = pull * bx
    gy = pull * by
    two_h = 2.0 * h
    east = two_h * PXX[r, c] * (h - _neighbour(H, status, r, c + 1, h)) / dx  # pushes toward each neighbour
    west = two_h * PXX[r, c] * (h - _neighbour(H, status, r, c - 1, h)) / dx
    north = two_h * PYY[r, c] * (h - _neighbour(H, status, r + 1, c, h)) / dy
    south = two_h * PYY[r, c] * (h - _neighbour(H, status, r - 1, c, h)) / dy
    walls = _walls(status, r, c)
    # at a wall the surface continues its slope from the inside (as in ``_difference``)
    if walls[0] and not walls[1]:
        east = -west
    elif walls[1] and not walls[0]:
        west = -east
    if walls[2] and not walls[3]:
        north = -south
    elif walls[3] and not walls[2]:
        south = -north
    crest_x = east > 0.0 and west > 0.0
    crest_y = north > 0.0 and south > 0.0
    if crest_x and crest_y:
        return max(
            max(_least_drive(gx, gy, east, 0.0, k_lo, k_hi, bx, by, walls),
                _least_drive(gx, gy, -west, 0.0, k_lo, k_hi, bx, by, walls)),
            max(_least_drive(gx, gy, 0.0, north, k_lo, k_hi, bx, by, walls),
                _least_drive(gx, gy, 0.0, -south, k_lo, k_hi, bx, by, walls)),
        )
    fx0 = fx1 = 0.5 * (east - west)
    fy0 = fy1 = 0.5 * (north - south)
    if crest_x:
        fx0, fx1 = east, -west
    if crest_y:
        fy0, fy1 = north, -south
    return max(
        _least_drive(gx, gy, fx0, fy0, k_lo, k_hi, bx, by, walls),
        _least_drive(gx, gy, fx1, fy1, k_lo, k_hi, bx, by, walls),
    )


@njit(cache=True)
def _least_drive(gx, gy, fx, fy, k_lo, k_hi, bx, by, walls):
    """Least bed-metric magnitude of gravity (gx, gy) plus K times the push (fx, fy) at K = 1, K in [k_lo, k_hi].

    Each candidate force is taken after the walls beside the cell
    (``walls``: closed east, west, north, south; see ``_wall_reaction``).
    The candidates are the two bounds, K = 1 if it lies between them, and
    the K that minimises the magnitude without the walls.
    """
    fz = bx * fx + by * fy
    gz = bx * gx + by * gy
    ff = fx * fx + fy * fy + fz * fz
    best = _held_norm(gx + k_lo * fx, gy + k_lo * fy, bx, by, walls)
    best = min(best, _held_norm(gx + k_hi * fx, gy + k_hi * fy, bx, by, walls))
    if k_lo < 1.0 < k_hi:
        best = min(best, _held_norm(gx + fx, gy + fy, bx, by, walls))
    if ff > 0.0:
        k = min(max(-(gx * fx + gy * fy + gz * fz) / ff, k_lo), k_hi)
        best = min(best, _held_norm(gx + k * fx, gy + k * fy, bx, by, walls))
    return best


@njit(cache=True)
def _held_norm(fx, fy, bx, by, walls):
    """Bed-metric magnitude of a force on a cell at rest once the walls beside it have taken their part."""
    fx, fy = _into_walls_removed(fx, fy, walls)
    return _bed_norm(fx, fy, bx, by)


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _wall_reaction(qx, qy, status, r, c):
    """A horizontal vector (momentum or force) of a cell less its components into closed faces.

    A wall (closed neighbour) takes up whatever a cell pushes or moves into
    it: it can push back with any force but never pull, so the component
    toward it is removed and the component away from it kept.  A deposit
    leaning on a wall is therefore held by it, and no velocity into a closed
    face survives a stage.
    """
    return _into_walls_removed(qx, qy, _walls(status, r, c))


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _walls(status, r, c):
    """Whether the cell's east, west, north and south neighbours are closed."""
    return (status[r, c + 1] == CLOSED, status[r, c - 1] == CLOSED, status[r + 1, c] == CLOSED,
            status[r - 1, c] == CLOSED)


@njit(cache=True)
def _into_walls_removed(qx, qy, walls):
    """(qx, qy) less its components toward the closed sides ``walls`` (east, west, north, south)."""
    east, west, north, south = walls
    if (qx > 0.0 and east) or (qx < 0.0 and west):
        qx = 0.0
    if (qy > 0.0 and north) or (qy < 0.0 and south):
        qy = 0.0
    return qx, qy


@njit(cache=True)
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


@njit(cache=True, error_model="numpy")  # serial: in parallel it gains nothing at 5 m and costs 2 s of compilation
def classify_motion(
    H, QX, QY, QX0, QY0, PXX, PYY, status, b_x, b_y, cos_beta, law, P, g, k_lo, k_hi, thin_layer, dt, dx, dy,
    moving, box,
):
    """The state of motion of every cell at the start of a sub-step of ``dt`` seconds.

    ``moving`` is MOVING for a wet cell that has momentum or whose driving force
    at rest (gravity, pressure and the walls' reaction, ``_resting_drive``)
    exceeds what friction can hold, PUSHED for a resting or dry cell next to a
    moving one (it takes up the mass and momentum that reach it), and 0 for a
    cell at rest among cells at rest, whose momentum stays exactly zero.

    Two rules end motion.  A film thinner than ``thin_layer`` (m) is
    deposited: its momentum is zeroed and it gives no mass (it still takes
    up what flows into it).  A moving cell that friction could hold at rest
    stops (its momentum is zeroed) if its speed is what friction less the
    drive takes away within ``dt``, or if its velocity has turned against
    the one it had at the start of the previous sub-step (``QX0``, ``QY0``;
    zeros where unknown): it has passed through zero speed, where friction
    holds it.  (The sub-step applies friction with gravity alone, split from
    the pressure of the flux stages; on a bed steeper than delta a cell held
    by the pressure of the deposit below it would otherwise never reach
    exactly zero speed, but swing about it.)
    """
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if status[r, c] != CORE:
                moving[r, c] = 0
                continue
            big_h = H[r, c]
            h = big_h * cos_beta[r, c]
            if big_h <= 0.0 or h < thin_layer:
                QX[r, c] = 0.0
                QY[r, c] = 0.0
                moving[r, c] = 0
                continue
            hold = basal_law(law, P, r, c, h, 0.0, g, g * cos_beta[r, c])[0] * big_h  # per horizontal area, as the drive
            momentum = _bed_norm(QX[r, c], QY[r, c], b_x[r, c], b_y[r, c])
            if momentum > dt * hold:  # too fast for friction to stop within the step
                moving[r, c] = MOVING
                continue
            drive = _resting_drive(H, PXX, PYY, status, b_x, b_y, cos_beta, g, k_lo, k_hi, r, c, dx, dy)
            bx = b_x[r, c]
            by = b_y[r, c]
            turned = _bed_dot(QX[r, c], QY[r, c], QX0[r, c], QY0[r, c], bx, by) < 0.0
            if drive > hold:
                moving[r, c] = MOVING
            elif momentum > dt * (hold - drive) and not turned:
                moving[r, c] = MOVING
            else:
                QX[r, c] = 0.0
                QY[r, c] = 0.0
                moving[r, c] = 0
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if status[r, c] == CORE and moving[r, c] == 0 and (
                moving[r, c + 1] == MOVING or moving[r, c - 1] == MOVING
                or moving[r + 1, c] == MOVING or moving[r - 1, c] == MOVING
            ):
                moving[r, c] = PUSHED


@njit(cache=True, parallel=True)
def advect_momentum(H, QX, QY, PXX, PYY, cos_beta, FX, FY, status, b_x, b_y, dt, dx, dy, moving, rest, box):
    """Momentum after the fluxes and the pressure force; cells at rest among cells at rest keep zero."""
    for r in prange(box[0], box[1]):
        for c in range(box[2], box[3]):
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


@njit(cache=True, parallel=True)
def apply_sources_and_friction(
    H, QX, QY, status, b_x, b_y, b_xx, b_xy, b_yy, cos_beta, law, P, g, curvature, thin_layer, dt, moving, box
):
    """Gravity and basal friction over ``dt``, the mass held fixed.

    The momentum gains ``dt`` times the downslope pull of gravity; friction
    (the law with integer code ``law`` and coefficients ``P``, see
    :mod:`landlab_avalanche.physics.friction`) then shrinks its magnitude (bed
    metric) without ever reversing it, so a mass it can hold ends exactly at
    rest.  The bed-normal load is ``g cos(beta)``, plus ``curvature`` times the
    centrifugal ``kappa |u|^2 = cos(beta) b_ij u^i u^j`` (never below zero).
    Below the thin-layer thickness (m) the momentum stays zero.  A cell that
    ``classify_motion`` found held at rest and that has taken up no momentum
    since is left exactly at rest: gravity, the pressure and the walls on it
    are within what friction holds.
    """
    for r in prange(box[0], box[1]):
        for c in range(box[2], box[3]):
            if status[r, c] != CORE or (moving[r, c] != MOVING and QX[r, c] == 0.0 and QY[r, c] == 0.0):
                continue
            big_h = H[r, c]
            cos_b = cos_beta[r, c]
            h = big_h * cos_b
            if big_h <= 0.0 or h < thin_layer:
                QX[r, c] = 0.0
                QY[r, c] = 0.0
                continue
            pull = dt * _bed_pull(big_h, g, cos_b)
            qx, qy = _wall_reaction(QX[r, c] + pull * b_x[r, c], QY[r, c] + pull * b_y[r, c], status, r, c)
            q = _bed_norm(qx, qy, b_x[r, c], b_y[r, c])
            ux = qx / big_h
            uy = qy / big_h
            g_n = g * cos_b
            if curvature > 0.0:  # b_xx, b_xy, b_yy are only allocated with curvature on
                g_n += curvature * cos_b * (b_xx[r, c] * ux * ux + 2.0 * b_xy[r, c] * ux * uy + b_yy[r, c] * uy * uy)
                g_n = max(g_n, 0.0)
            u_star = q / big_h
            speed = u_star
            for _ in range(2):  # exact for laws with speed-independent c0, c2
                c0, c2 = basal_law(law, P, r, c, h, speed, g, g_n)
                speed = reduced_speed(u_star, c0, c2, dt)
            f = speed / u_star if u_star > 0.0 else 0.0
            QX[r, c] = f * qx
            QY[r, c] = f * qy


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
def limit_outflow(H, FX, FY, status, dt, dx, dy, factor, box):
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
    for r in prange(box[0], box[1]):
        for c in range(box[2], box[3]):
            f = _outflow_factor(H, FX, FY, status, dt, dx, dy, r, c)
            f32 = np.float32(f)
            if f32 > f:
                f32 = np.nextafter(f32, np.float32(0.0))
            factor[r, c] = f32
    for r in prange(box[0], box[1]):
        for c in range(box[2], box[3] - 1):
            _limit_face(FX, r, c, factor[r, c] if FX[0, r, c] > 0.0 else factor[r, c + 1])
        if r + 1 < box[1]:
            for c in range(box[2], box[3]):
                _limit_face(FY, r, c, factor[r, c] if FY[0, r, c] > 0.0 else factor[r + 1, c])


@njit(cache=True)
def update_mass(H, FX, FY, status, dt, dx, dy, box):
    """Conservative update of H; returns the volume rate (m3/s) leaving through open boundaries."""
    n_rows, n_cols = H.shape
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if status[r, c] == CORE:
                h = H[r, c] - dt * (
                    (FX[0, r, c] - FX[0, r, c - 1]) / dx + (FY[0, r, c] - FY[0, r - 1, c]) / dy
                )
                H[r, c] = h if h > 0.0 else 0.0
    out = 0.0
    for r in range(box[0], box[1]):
        for c in range(max(box[2] - 1, 0), min(box[3], n_cols - 1)):
            if status[r, c] != CORE and status[r, c] != CLOSED:
                out -= FX[0, r, c] * dy
            elif status[r, c + 1] != CORE and status[r, c + 1] != CLOSED:
                out += FX[0, r, c] * dy
    for r in range(max(box[0] - 1, 0), min(box[1], n_rows - 1)):
        for c in range(box[2], box[3]):
            if status[r, c] != CORE and status[r, c] != CLOSED:
                out -= FY[0, r, c] * dx
            elif status[r + 1, c] != CORE and status[r + 1, c] != CLOSED:
                out += FY[0, r, c] * dx
    return out


@njit(cache=True)
def rest_state(H, QX, QY, status, rest, box):
    """1 for a wet core cell at rest (zero momentum), 2 for a moving one, 0 otherwise (see ``_difference``)."""
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if status[r, c] != CORE or H[r, c] <= 0.0:
                rest[r, c] = 0
            elif QX[r, c] == 0.0 and QY[r, c] == 0.0:
                rest[r, c] = 1
            else:
                rest[r, c] = 2


@njit(cache=True)
def heun_average(H, QX, QY, H0, QX0, QY0, status, box):
    """Second-order SSP Runge-Kutta combination U = (U0 + U) / 2 on core cells."""
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if status[r, c] == CORE:
                H[r, c] = 0.5 * (H0[r, c] + H[r, c])
                QX[r, c] = 0.5 * (QX0[r, c] + QX[r, c])
                QY[r, c] = 0.5 * (QY0[r, c] + QY[r, c])


@njit(cache=True)
def update_peaks(
    H, QX, QY, cos_beta, b_x, b_y, status, density, threshold, time, max_h, max_speed, max_pressure, arrival, box
):
    """Raise the peak thickness (m), speed (m/s) and dynamic pressure rho |u|^2 (Pa) where exceeded.

    Speed and pressure count only where the thickness is at least ``threshold`` (m);
    so does the first arrival: ``arrival`` (s) takes ``time`` where it is still NaN.
    """
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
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
            if np.isnan(arrival[r, c]):
                arrival[r, c] = time
            if speed2 > max_speed[r, c] * max_speed[r, c]:
                max_speed[r, c] = np.sqrt(speed2)
            if density * speed2 > max_pressure[r, c]:
                max_pressure[r, c] = density * speed2


@njit(cache=True)
def momentum_energy(H, QX, QY, b_x, b_y, status, box):
    """Sum over wet core cells of H |u|^2 (m3/s2 per unit area), |u| the bed-parallel speed."""
    total = 0.0
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if status[r, c] == CORE and H[r, c] > 0.0:
                total += _bed_norm(QX[r, c], QY[r, c], b_x[r, c], b_y[r, c]) ** 2 / H[r, c]
    return total


@njit(cache=True)
def entrain(H, QX, QY, erodible, coefficient, status, cos_beta, b_x, b_y, thin_layer, dt, box):
    """Take up erodible bed material at the rate k_e |u| (m/s of bed-normal thickness) over ``dt``.

    Never more than the erodible thickness there; the entrained mass joins
    the flow at rest, so the momentum Q is unchanged and the flow slows.
    Returns the entrained volume per unit horizontal cell area, summed (m).
    """
    total = 0.0
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            k = coefficient[r, c]
            if status[r, c] != CORE or k <= 0.0 or erodible[r, c] <= 0.0 or H[r, c] <= 0.0:
                continue
            cos_b = cos_beta[r, c]
            if H[r, c] * cos_b < thin_layer:
                continue
            speed = _bed_norm(QX[r, c], QY[r, c], b_x[r, c], b_y[r, c]) / H[r, c]
            taken = min(k * speed * dt, erodible[r, c])
            if taken <= 0.0:
                continue
            erodible[r, c] -= taken
            H[r, c] += taken / cos_b
            total += taken / cos_b
    return total
