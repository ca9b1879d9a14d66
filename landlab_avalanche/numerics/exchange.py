"""The deviatoric stress of the earth-pressure law exchanged across the faces (capped face by face, or solved)."""
import numpy as np
from numba import njit, prange

from ..physics.earth_pressure import savage_hutter_k, yield_criterion_tensor
from .cells import _bed_dot, _pair_span, _u
from .codes import B_X, B_Y, CORE, COS_BETA, MASS, MOMENTUM_X, MOMENTUM_Y, P_XX, P_YY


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
def deviatoric_exchange(U, T, status, moving, FX, FY, mu, table, law, dt, dx, dy, box, spans):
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
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    b_x, b_y, cos_beta, PXX, PYY = T[B_X], T[B_Y], T[COS_BETA], T[P_XX], T[P_YY]
    model, gamma0, k_min, k_max, cohesion_length, upsilon_max, cos2_phi = law
    n_rows, n_cols = H.shape
    for r in prange(box[0], box[1]):
        for axis in range(2):  # X faces of row r, then Y faces between rows r and r + 1 (one inlined call site)
            if axis == 0:
                QN, QT, P_n, b_n, b_t, F, dn, dt_len, dr, dc = QX, QY, PXX, b_x, b_y, FX, dx, dy, 0, 1
                c_lo, c_hi = max(spans[r, 0] - 1, 0), min(spans[r, 1], n_cols - 1)
            else:
                QN, QT, P_n, b_n, b_t, F, dn, dt_len, dr, dc = QY, QX, PYY, b_y, b_x, FY, dy, dx, 1, 0
                c_lo, c_hi = _pair_span(spans, r, r + 1) if r + 1 < n_rows else (0, 0)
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
def deviatoric_exchange_solved(U, T, status, moving, rest, FX, FY, mu, table, law, dt, dx, dy, box, options, scratch, PF):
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
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    b_x, b_y, cos_beta, PXX, PYY = T[B_X], T[B_Y], T[COS_BETA], T[P_XX], T[P_YY]
    model, gamma0, k_min, k_max, cohesion_length, upsilon_max, cos2_phi = law
    trial, sweeps, warm, shear, drive = options
    QSX, QSY, UX, UY, HS, JX, JY, LX, LY, HX, HY, DX, DY = scratch
    n_rows, n_cols = H.shape
    r0, r1, c0, c1 = box[0], box[1], box[2], box[3]
    for r in range(max(r0 - 1, 0), min(r1 + 1, n_rows)):
        for c in range(max(c0 - 1, 0), min(c1 + 1, n_cols)):
            qx, qy, h = QX[r, c], QY[r, c], H[r, c]
            if trial and r0 <= r < r1 and c0 <= c < c1 and status[r, c] == CORE and H[r, c] > 0.0 and moving[r, c] != 0:
                fx, fy = PF[0, r, c], PF[1, r, c]  # advection.pressure_forces of this stage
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
