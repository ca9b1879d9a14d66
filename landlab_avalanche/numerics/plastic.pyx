# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""The implicit stress solve of the yield-criterion law: face stress tensors in the law's yield set, per RK stage.

Compiled with Cython at install (``setup.py``); every pass runs its rows on
OpenMP threads, each row writing only its own faces or cells and the energy
summed row by row in order, so the results do not depend on the number of
threads.

The problem (the documentation's model page, "What is our reading")
-------------------------------------------------------------------
After the explicit stage at K = 1 (``advection.flux_stage``) every wet cell
that may move has its trial velocity u* = Q* / H* and its final mass H* of
the stage.  On every X and Y face between two such cells (the *active*
cells: core, at least ``thin_layer`` thick, not held at rest) the solve
finds a symmetric stress tensor S_f (in the face's orthonormal bed frame
E_f) in the scaled yield set::

    C_f = s_f (K_set - I),    s_f = 0.5 g cos^2(beta_f) H_f^2,

K_set the law's yield set (``physics.yield_set``, H_f the harmonic mean of
the two cells' H), that minimises the kinetic energy after the stage::

    E(S) = 0.5 sum_c H_c |u_c(S)|_G^2,
    u_c(S) = Pi_c(u*_c + dt G_c^-1 F_c(S) / H_c),   F_c = d Phi / d u_c,
    Phi(S, u) = sum_f w_f S_f : D_f(u),

where D_f(u) = sym(E_f G_f grad(u) E_f^T) is the face's strain rate on the
bed (the gradient across the face from its two cells, along it the mean of
their centred derivatives, one-sided or zero where a neighbour along the
face is not active), F the exact adjoint of that stencil (so the stress's
power is exactly what it takes from the kinetic energy), G the bed metric,
w_f the face's share of the cell area (1/2 each for the X and Y faces of an
interior cell; a cell without faces of one family gives the other family its
share) and Pi_c the walls: the bed-metric projection of a cell's velocity
onto the velocities that do not enter a closed neighbour (a wall pushes, never
pulls).  At the minimum every face's stress is the associated law's:
-D_f is in the normal cone of C_f at S_f, i.e. S_f minimises S : D_f over
C_f (maximal dissipation), and a face with D_f = 0 may hold any stress of
the set (a rigid plug, a deposit).  E(S) <= E(0) <= E(u*): the solve never
adds energy, mass is not touched, and every term of F is a difference
(momentum is exchanged, not created, on a plane).

The solver is monotone FISTA (Beck and Teboulle) with per-face steps from a
Gershgorin bound of the Hessian, started from the best of three: the last
stress (the warm start, projected), zero, and the predictor (the associated
law's explicit answer: the support point of the set for D_f of the warm
start's velocity).  A rejected step keeps the stress, so a truncated solve
never adds energy.  The iterations stop after ``max_iter`` or when no
velocity changes by more than ``tol``.
"""
from cython.parallel cimport prange
from libc.math cimport fabs, sqrt, INFINITY
from libc.stdint cimport int8_t, int64_t

import numpy as np

from ..physics._yield_set cimport YieldSet, project_tensor, support_tensor, yield_set_of
from ._bed cimport (
    EAST, NORTH, SOUTH, WEST, Dams, barrier_closed, bed_dot, bed_frame, bed_norm, cone_projection, dams_of,
    wall_normals,
)

from .codes import (
    B_X, B_Y, CLOSED, CORE, COS_BETA, MASS, MOMENTUM_X, MOMENTUM_Y, MOVING, PUSHED, CellPart, FacePart,
)

cdef int8_t _CORE = CORE, _CLOSED = CLOSED, _PUSHED = PUSHED, _MOVING = MOVING
cdef Py_ssize_t _MASS = MASS, _MX = MOMENTUM_X, _MY = MOMENTUM_Y, _BX = B_X, _BY = B_Y, _COS = COS_BETA

cdef enum:
    S_XX = 0
    S_YY = 1
    S_XY = 2
    HINT = 3
    Z_XX = 4
    Y_XX = 7
    TN_X = 10
    TN_Y = 11
    TT_X = 12
    TT_Y = 13
    STEP = 14
    SCALE = 15
    WEIGHT = 16
    A_11 = 17
    A_12 = 18
    A_21 = 19
    A_22 = 20
    E_11 = 21
    E_12 = 22
    E_21 = 23
    E_22 = 24
    N_FACE = 25
    USTAR_X = 0
    USTAR_Y = 1
    VS_X = 2
    VS_Y = 3
    VZ_X = 4
    VZ_Y = 5
    UY_X = 6
    UY_Y = 7
    LX_X = 8
    LX_Y = 9
    LY_X = 10
    LY_Y = 11
    RHO = 12
    N_CELL = 13

# the compile-time parts must be the named ones (codes.FacePart, codes.CellPart)
assert [int(p) for p in FacePart] == list(range(N_FACE)) and FacePart.E_22 == E_22 and FacePart.WEIGHT == WEIGHT
assert FacePart.HINT == HINT and FacePart.Z_XX == Z_XX and FacePart.Y_XX == Y_XX and FacePart.TT_Y == TT_Y
assert [int(p) for p in CellPart] == list(range(N_CELL)) and CellPart.RHO == RHO and CellPart.UY_Y == UY_Y
N_FACE_PARTS, N_CELL_PARTS = N_FACE, N_CELL


cdef struct Solve:
    # the arrays (C-contiguous) and sizes
    double* U           # the state (3, rows, cols)
    const double* T     # the terrain (Terrain parts, rows, cols)
    const int8_t* status
    const Dams* dm      # the barriers on faces (``FlowSolver.dams``; NULL: none): a closed one is a wall
    int8_t* act         # active cells (rows, cols)
    double* C           # cell parts (N_CELL, rows, cols)
    double* FX          # X-face parts (N_FACE, rows, cols - 1)
    double* FY          # Y-face parts (N_FACE, rows - 1, cols)
    double* row_sum     # per-row reductions (rows)
    const double* L     # the stage's loads (sources.stage_loads): gravity's impulse (2) and friction's bound (m2/s)
    Py_ssize_t n_rows, n_cols, plane, plane_x, plane_y
    # the cells [r0, r1) x [c0, c1) the solve reads (the region and a ring); the rows [b0, b1) of the region
    # and their spans (``FlowSolver.spans``; NULL: every row has all columns [c0, c1))
    Py_ssize_t r0, r1, c0, c1, b0, b1
    const int64_t* spans
    double g, dx, dy, dt, thin_layer
    YieldSet ys


# ------------------------------------------------------------------ small helpers
cdef inline Py_ssize_t _lo(const Solve* s, Py_ssize_t r) noexcept nogil:
    """First column the passes visit on row r: its span less one (a ring), or c0; none outside the region's rows."""
    cdef Py_ssize_t c
    if s.spans == NULL:
        return s.c0
    if r < s.b0 or r >= s.b1:
        return s.c0
    c = s.spans[2 * r] - 1
    return c if c > s.c0 else s.c0


cdef inline Py_ssize_t _hi(const Solve* s, Py_ssize_t r) noexcept nogil:
    """One past the last column the passes visit on row r (see ``_lo``): the cells there are dry."""
    cdef Py_ssize_t c
    if s.spans == NULL:
        return s.c1
    if r < s.b0 or r >= s.b1:
        return s.c0
    c = s.spans[2 * r + 1] + 1
    return c if c < s.c1 else s.c1


cdef inline double* _face(const Solve* s, bint xf, Py_ssize_t k, Py_ssize_t r, Py_ssize_t c) noexcept nogil:
    """Pointer to part k of face (r, c) of the X (``xf``) or Y faces."""
    if xf:
        return s.FX + k * s.plane_x + r * (s.n_cols - 1) + c
    return s.FY + k * s.plane_y + r * s.n_cols + c


cdef inline double* _cell(const Solve* s, Py_ssize_t k, Py_ssize_t r, Py_ssize_t c) noexcept nogil:
    return s.C + k * s.plane + r * s.n_cols + c


cdef enum:
    #: ``act`` of a cell: no part of the solve; FREE: its velocity is solved; FIXED: held at rest (velocity 0,
    #: it takes whatever the stress puts on it, as friction decides at the next sub-step's rest test)
    OFF = 0
    FREE = 1
    FIXED = 2


cdef inline bint _on(const Solve* s, Py_ssize_t r, Py_ssize_t c) noexcept nogil:
    """Whether a cell is part of the stencils (free or fixed)."""
    return s.act[r * s.n_cols + c] != OFF


cdef inline bint _free(const Solve* s, Py_ssize_t r, Py_ssize_t c) noexcept nogil:
    return s.act[r * s.n_cols + c] == FREE


cdef inline bint _face_on(const Solve* s, bint xf, Py_ssize_t r, Py_ssize_t c) noexcept nogil:
    """Whether face (r, c) carries stress: between two cells of the stencils, one of them free at least, and no closed barrier."""
    cdef int8_t a = s.act[r * s.n_cols + c], b = s.act[r * s.n_cols + c + 1] if xf else s.act[(r + 1) * s.n_cols + c]
    return (a != OFF and b != OFF and (a == FREE or b == FREE)
            and not barrier_closed(s.dm, r * s.n_cols + c, EAST if xf else NORTH))


cdef inline (double, double, double) _coefficients(const Solve* s, Py_ssize_t r, Py_ssize_t c, bint along_y) noexcept nogil:
    """Weights (behind, own, ahead) of the derivative of an active cell along Y (``along_y``) or X (1/m).

    Centred between active neighbours, one-sided where only one is active, 0 where none is.  A neighbour
    across a closed barrier (a dam) is not one: the velocity on the dam's other side does not strain the cell.
    """
    cdef Py_ssize_t step = s.n_cols if along_y else 1
    cdef Py_ssize_t i = r * s.n_cols + c
    cdef double d = s.dy if along_y else s.dx
    cdef bint behind = s.act[i - step] != 0 and not barrier_closed(s.dm, i, SOUTH if along_y else WEST)
    cdef bint ahead = s.act[i + step] != 0 and not barrier_closed(s.dm, i, NORTH if along_y else EAST)
    if behind and ahead:
        return -0.5 / d, 0.0, 0.5 / d
    if ahead:
        return 0.0, -1.0 / d, 1.0 / d
    if behind:
        return -1.0 / d, 1.0 / d, 0.0
    return 0.0, 0.0, 0.0


cdef inline (double, double) _derivative(const Solve* s, Py_ssize_t kx, Py_ssize_t r, Py_ssize_t c,
                                         bint along_y) noexcept nogil:
    """Derivative along Y or X at an active cell of the velocity in cell parts (kx, kx + 1) (1/s)."""
    cdef double w_m, w_0, w_p
    w_m, w_0, w_p = _coefficients(s, r, c, along_y)
    cdef Py_ssize_t step = s.n_cols if along_y else 1
    cdef Py_ssize_t i = r * s.n_cols + c
    cdef const double* ux = s.C + kx * s.plane
    cdef const double* uy = s.C + (kx + 1) * s.plane
    cdef double dux = w_0 * ux[i], duy = w_0 * uy[i]
    if w_m != 0.0:
        dux = dux + w_m * ux[i - step]
        duy = duy + w_m * uy[i - step]
    if w_p != 0.0:
        dux = dux + w_p * ux[i + step]
        duy = duy + w_p * uy[i + step]
    return dux, duy


cdef inline (double, double, double) _strain(const Solve* s, bint xf, Py_ssize_t kx, Py_ssize_t r,
                                             Py_ssize_t c) noexcept nogil:
    """D_f = sym(E G grad(u) E^T) of an active face (1/s), for the velocity in cell parts (kx, kx + 1)."""
    cdef Py_ssize_t rb = r if xf else r + 1, cb = c + 1 if xf else c
    cdef double dn = s.dx if xf else s.dy
    cdef const double* ux = s.C + kx * s.plane
    cdef const double* uy = s.C + (kx + 1) * s.plane
    cdef Py_ssize_t ia = r * s.n_cols + c, ib = rb * s.n_cols + cb
    cdef double nx = (ux[ib] - ux[ia]) / dn, ny = (uy[ib] - uy[ia]) / dn
    cdef double tax, tay, tbx, tby
    tax, tay = _derivative(s, kx, r, c, xf)
    tbx, tby = _derivative(s, kx, rb, cb, xf)
    cdef double tx = 0.5 * (tax + tbx), ty = 0.5 * (tay + tby)
    cdef double gxx, gxy, gyx, gyy  # grad u: g_jk = d u^j / d X^k
    if xf:
        gxx, gyx, gxy, gyy = nx, ny, tx, ty
    else:
        gxx, gyx, gxy, gyy = tx, ty, nx, ny
    cdef double a11 = _face(s, xf, A_11, r, c)[0], a12 = _face(s, xf, A_12, r, c)[0]
    cdef double a21 = _face(s, xf, A_21, r, c)[0], a22 = _face(s, xf, A_22, r, c)[0]
    cdef double e11 = _face(s, xf, E_11, r, c)[0], e12 = _face(s, xf, E_12, r, c)[0]
    cdef double e21 = _face(s, xf, E_21, r, c)[0], e22 = _face(s, xf, E_22, r, c)[0]
    # A g: its columns are A times the derivatives along X and along Y
    cdef double px1 = a11 * gxx + a12 * gyx, px2 = a21 * gxx + a22 * gyx
    cdef double py1 = a11 * gxy + a12 * gyy, py2 = a21 * gxy + a22 * gyy
    cdef double l11 = px1 * e11 + py1 * e12
    cdef double l12 = px1 * e21 + py1 * e22
    cdef double l21 = px2 * e11 + py2 * e12
    cdef double l22 = px2 * e21 + py2 * e22
    return l11, l22, 0.5 * (l12 + l21)


cdef inline void _traction(const Solve* s, bint xf, Py_ssize_t k, Py_ssize_t r, Py_ssize_t c) noexcept nogil:
    """The face's tractions w A^T S E_X and w A^T S E_Y (S in face parts k, k + 1, k + 2) into TN, TT.

    ``Phi_f = TN . (du/dn) + TT . (mean du/dt)``: TN multiplies the
    derivatives across the face, TT those along it.
    """
    cdef double sxx = _face(s, xf, k, r, c)[0], syy = _face(s, xf, k + 1, r, c)[0], sxy = _face(s, xf, k + 2, r, c)[0]
    cdef double w = _face(s, xf, WEIGHT, r, c)[0]
    cdef double a11 = _face(s, xf, A_11, r, c)[0], a12 = _face(s, xf, A_12, r, c)[0]
    cdef double a21 = _face(s, xf, A_21, r, c)[0], a22 = _face(s, xf, A_22, r, c)[0]
    cdef double e11 = _face(s, xf, E_11, r, c)[0], e12 = _face(s, xf, E_12, r, c)[0]
    cdef double e21 = _face(s, xf, E_21, r, c)[0], e22 = _face(s, xf, E_22, r, c)[0]
    cdef double sx1 = sxx * e11 + sxy * e21, sx2 = sxy * e11 + syy * e21  # S E_X (E_X = (e11, e21))
    cdef double sy1 = sxx * e12 + sxy * e22, sy2 = sxy * e12 + syy * e22  # S E_Y
    cdef double cx1 = w * (a11 * sx1 + a21 * sx2), cx2 = w * (a12 * sx1 + a22 * sx2)  # w A^T S E_X
    cdef double cy1 = w * (a11 * sy1 + a21 * sy2), cy2 = w * (a12 * sy1 + a22 * sy2)
    if xf:
        _face(s, xf, TN_X, r, c)[0] = cx1
        _face(s, xf, TN_Y, r, c)[0] = cx2
        _face(s, xf, TT_X, r, c)[0] = cy1
        _face(s, xf, TT_Y, r, c)[0] = cy2
    else:
        _face(s, xf, TN_X, r, c)[0] = cy1
        _face(s, xf, TN_Y, r, c)[0] = cy2
        _face(s, xf, TT_X, r, c)[0] = cx1
        _face(s, xf, TT_Y, r, c)[0] = cx2


cdef inline (double, double) _wall_projection(const Solve* s, Py_ssize_t r, Py_ssize_t c, double ux,
                                              double uy) noexcept nogil:
    """The nearest velocity (bed metric) of a cell that enters none of its closed neighbours and closed barriers."""
    cdef Py_ssize_t i = r * s.n_cols + c
    cdef bint east = s.status[i + 1] == _CLOSED
    cdef bint west = s.status[i - 1] == _CLOSED
    cdef bint north = s.status[i + s.n_cols] == _CLOSED
    cdef bint south = s.status[i - s.n_cols] == _CLOSED
    cdef double bx = s.T[_BX * s.plane + i], by = s.T[_BY * s.plane + i]
    cdef double nx[8]
    cdef double ny[8]
    cdef int k = wall_normals(s.dm, s.status, s.n_cols, i, nx, ny)
    if k > 0:  # a closed dam beside the cell: its walls are the dam's line (with the grid's own, if any)
        return cone_projection(ux, uy, nx, ny, k, bx, by)
    if not (east or west or north or south):
        return ux, uy
    if _admissible(ux, uy, east, west, north, south):
        return ux, uy
    cdef double q = 1.0 / (1.0 + bx * bx + by * by)  # G^-1 = I - b b^T q
    cdef double ixx = 1.0 - bx * bx * q, ixy = -bx * by * q, iyy = 1.0 - by * by * q
    cdef double best = INFINITY, d, cx, cy, ox = 0.0, oy = 0.0
    # onto u^X = 0 along G^-1 e_X, onto u^Y = 0 along G^-1 e_Y, or the origin
    cx, cy = 0.0, uy - ux * ixy / ixx
    if _admissible(cx, cy, east, west, north, south):
        d = _norm2(ux - cx, uy - cy, bx, by)
        if d < best:
            best, ox, oy = d, cx, cy
    cx, cy = ux - uy * ixy / iyy, 0.0
    if _admissible(cx, cy, east, west, north, south):
        d = _norm2(ux - cx, uy - cy, bx, by)
        if d < best:
            best, ox, oy = d, cx, cy
    d = _norm2(ux, uy, bx, by)
    if d < best:
        ox, oy = 0.0, 0.0
    return ox, oy


cdef inline (double, double) _admissible_velocity(const Solve* s, Py_ssize_t r, Py_ssize_t c, double vx,
                                                  double vy) noexcept nogil:
    """A cell's velocity after the walls (``_wall_projection``) and basal friction (its speed shrunk by the bound).

    Friction is a disc of impulses (radius ``L[2]``, m2/s, from the stage's
    input state) that can stop a cell but never reverse it: the speed loses
    ``L[2] / H`` or all of it.  Both are projections (bed metric), so the
    solve stays the minimum of a convex energy.
    """
    cdef Py_ssize_t i = r * s.n_cols + c
    cdef double ux, uy, bound, speed, f
    ux, uy = _wall_projection(s, r, c, vx, vy)
    bound = s.L[2 * s.plane + i]
    if bound > 0.0:
        bound = bound / s.U[_MASS * s.plane + i]
        speed = bed_norm(ux, uy, s.T[_BX * s.plane + i], s.T[_BY * s.plane + i])
        if speed <= bound:
            return 0.0, 0.0
        f = 1.0 - bound / speed
        return f * ux, f * uy
    return ux, uy


cdef inline double _norm2(double ux, double uy, double bx, double by) noexcept nogil:
    """|u|_G^2 of a bed vector from its horizontal components (``_bed.bed_dot`` of u with itself)."""
    return bed_dot(ux, uy, ux, uy, bx, by)


cdef inline bint _admissible(double ux, double uy, bint east, bint west, bint north, bint south) noexcept nogil:
    return not ((ux > 0.0 and east) or (ux < 0.0 and west) or (uy > 0.0 and north) or (uy < 0.0 and south))


# ------------------------------------------------------------------ passes (one row each)
cdef void _tractions_row(const Solve* s, Py_ssize_t k, Py_ssize_t r) noexcept nogil:
    """TN, TT of row r's X faces and of the Y faces between rows r and r + 1, for the stress in parts k.."""
    cdef Py_ssize_t c
    for c in range(_lo(s, r), _hi(s, r) - 1):
        if _face_on(s, True, r, c):
            _traction(s, True, k, r, c)
    if r + 1 < s.r1:
        for c in range(_lo(s, r), _hi(s, r)):
            if _face_on(s, False, r, c):
                _traction(s, False, k, r, c)


cdef void _loads_row(const Solve* s, Py_ssize_t r) noexcept nogil:
    """Half the tangential tractions of each active cell's faces of each family (LX, LY); 0 elsewhere."""
    cdef Py_ssize_t c
    cdef double lxx, lxy, lyx, lyy
    for c in range(_lo(s, r), _hi(s, r)):
        lxx = lxy = lyx = lyy = 0.0
        if _on(s, r, c):
            if _face_on(s, True, r, c - 1):
                lxx = lxx + _face(s, True, TT_X, r, c - 1)[0]
                lxy = lxy + _face(s, True, TT_Y, r, c - 1)[0]
            if _face_on(s, True, r, c):
                lxx = lxx + _face(s, True, TT_X, r, c)[0]
                lxy = lxy + _face(s, True, TT_Y, r, c)[0]
            if _face_on(s, False, r - 1, c):
                lyx = lyx + _face(s, False, TT_X, r - 1, c)[0]
                lyy = lyy + _face(s, False, TT_Y, r - 1, c)[0]
            if _face_on(s, False, r, c):
                lyx = lyx + _face(s, False, TT_X, r, c)[0]
                lyy = lyy + _face(s, False, TT_Y, r, c)[0]
        _cell(s, LX_X, r, c)[0] = 0.5 * lxx
        _cell(s, LX_Y, r, c)[0] = 0.5 * lxy
        _cell(s, LY_X, r, c)[0] = 0.5 * lyx
        _cell(s, LY_Y, r, c)[0] = 0.5 * lyy


cdef inline (double, double) _force(const Solve* s, Py_ssize_t r, Py_ssize_t c) noexcept nogil:
    """F_c = d Phi / d u_c of an active cell: its faces' normal tractions and its and its neighbours' loads."""
    cdef double fx = 0.0, fy = 0.0, w_m, w_0, w_p, w_x, w_y
    if _face_on(s, True, r, c - 1):
        fx = fx + _face(s, True, TN_X, r, c - 1)[0] / s.dx
        fy = fy + _face(s, True, TN_Y, r, c - 1)[0] / s.dx
    if _face_on(s, True, r, c):
        fx = fx - _face(s, True, TN_X, r, c)[0] / s.dx
        fy = fy - _face(s, True, TN_Y, r, c)[0] / s.dx
    if _face_on(s, False, r - 1, c):
        fx = fx + _face(s, False, TN_X, r - 1, c)[0] / s.dy
        fy = fy + _face(s, False, TN_Y, r - 1, c)[0] / s.dy
    if _face_on(s, False, r, c):
        fx = fx - _face(s, False, TN_X, r, c)[0] / s.dy
        fy = fy - _face(s, False, TN_Y, r, c)[0] / s.dy
    # the tangential loads of the X faces reach the cell through the Y derivatives of itself and of
    # the cells behind and ahead of it along Y (its weight in theirs), and likewise for the Y faces
    w_x, w_0, w_y = _coefficients(s, r, c, True)
    fx = fx + w_0 * _cell(s, LX_X, r, c)[0]
    fy = fy + w_0 * _cell(s, LX_Y, r, c)[0]
    if _on(s, r + 1, c):
        w_m, w_x, w_y = _coefficients(s, r + 1, c, True)
        fx = fx + w_m * _cell(s, LX_X, r + 1, c)[0]
        fy = fy + w_m * _cell(s, LX_Y, r + 1, c)[0]
    if _on(s, r - 1, c):
        w_x, w_y, w_p = _coefficients(s, r - 1, c, True)
        fx = fx + w_p * _cell(s, LX_X, r - 1, c)[0]
        fy = fy + w_p * _cell(s, LX_Y, r - 1, c)[0]
    w_x, w_0, w_y = _coefficients(s, r, c, False)
    fx = fx + w_0 * _cell(s, LY_X, r, c)[0]
    fy = fy + w_0 * _cell(s, LY_Y, r, c)[0]
    if _on(s, r, c + 1):
        w_m, w_x, w_y = _coefficients(s, r, c + 1, False)
        fx = fx + w_m * _cell(s, LY_X, r, c + 1)[0]
        fy = fy + w_m * _cell(s, LY_Y, r, c + 1)[0]
    if _on(s, r, c - 1):
        w_x, w_y, w_p = _coefficients(s, r, c - 1, False)
        fx = fx + w_p * _cell(s, LY_X, r, c - 1)[0]
        fy = fy + w_p * _cell(s, LY_Y, r, c - 1)[0]
    return fx, fy


cdef void _velocity_row(const Solve* s, Py_ssize_t kv, Py_ssize_t r) noexcept nogil:
    """v = u* + dt G^-1 F / H into cell parts (kv, kv + 1) for row r's active cells; row_sum[r] = sum H |Pi v|_G^2."""
    cdef Py_ssize_t c, i
    cdef double fx, fy, bx, by, q, h, vx, vy, px, py, e = 0.0
    for c in range(_lo(s, r), _hi(s, r)):
        if not _free(s, r, c):
            continue
        i = r * s.n_cols + c
        fx, fy = _force(s, r, c)
        bx, by = s.T[_BX * s.plane + i], s.T[_BY * s.plane + i]
        q = (bx * fx + by * fy) / (1.0 + bx * bx + by * by)  # G^-1 F = F - b (b . F) / (1 + |b|^2)
        h = s.U[_MASS * s.plane + i]
        vx = _cell(s, USTAR_X, r, c)[0] + s.dt * (fx - bx * q) / h
        vy = _cell(s, USTAR_Y, r, c)[0] + s.dt * (fy - by * q) / h
        _cell(s, kv, r, c)[0] = vx
        _cell(s, kv + 1, r, c)[0] = vy
        px, py = _admissible_velocity(s, r, c, vx, vy)
        e = e + h * _norm2(px, py, bx, by)
    s.row_sum[r] = e


cdef double _sum_rows(const Solve* s) noexcept nogil:
    cdef Py_ssize_t r
    cdef double e = 0.0
    for r in range(s.r0, s.r1):
        e = e + s.row_sum[r]
    return e


cdef double _velocities_of_tractions(const Solve* s, Py_ssize_t kv, int threads) noexcept nogil:
    """Velocities v(S) into cell parts kv.. of the stress whose tractions TN, TT are set; returns sum H |Pi v|_G^2 (twice E).

    The passes that set a stress (``_project_row``, ``_predict_row``,
    ``_gradient_step_row``) write each face's tractions as they go
    (``_traction``), so no pass re-reads the stress.
    """
    cdef Py_ssize_t r
    for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
        _loads_row(s, r)
    for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
        _velocity_row(s, kv, r)
    return _sum_rows(s)


cdef inline void _project(const Solve* s, bint xf, Py_ssize_t k, Py_ssize_t r, Py_ssize_t c, double sxx, double syy,
                          double sxy) noexcept nogil:
    """The stress (sxx, syy, sxy) projected onto the face's scaled yield set, into face parts k.."""
    cdef double scale = _face(s, xf, SCALE, r, c)[0], kxx, kyy, kxy
    cdef double* foot = _face(s, xf, HINT, r, c)
    cdef Py_ssize_t foot_hint = <Py_ssize_t>foot[0]
    kxx, kyy, kxy = project_tensor(&s.ys, 1.0 + sxx / scale, 1.0 + syy / scale, sxy / scale, &foot_hint)
    foot[0] = <double>foot_hint
    _face(s, xf, k, r, c)[0] = scale * (kxx - 1.0)
    _face(s, xf, k + 1, r, c)[0] = scale * (kyy - 1.0)
    _face(s, xf, k + 2, r, c)[0] = scale * kxy


cdef void _gradient_step_row(const Solve* s, Py_ssize_t r) noexcept nogil:
    """Z = P_C(Y - step dt w D(u_Y)) on row r's active faces (the velocity at Y in UY)."""
    cdef Py_ssize_t c
    cdef int family
    cdef bint xf
    cdef double dxx, dyy, dxy, f
    for family in range(2):
        xf = family == 0
        if not xf and r + 1 >= s.r1:
            break
        for c in range(_lo(s, r), _hi(s, r) - 1 if xf else _hi(s, r)):
            if not _face_on(s, xf, r, c):
                continue
            dxx, dyy, dxy = _strain(s, xf, UY_X, r, c)
            f = _face(s, xf, STEP, r, c)[0] * s.dt * _face(s, xf, WEIGHT, r, c)[0]
            _project(s, xf, Z_XX, r, c, _face(s, xf, Y_XX, r, c)[0] - f * dxx,
                     _face(s, xf, Y_XX + 1, r, c)[0] - f * dyy, _face(s, xf, Y_XX + 2, r, c)[0] - f * dxy)
            _traction(s, xf, Z_XX, r, c)


cdef void _predict_row(const Solve* s, Py_ssize_t r) noexcept nogil:
    """The predictor into Y: the support point of the scaled set for D_f of the velocity in UY (S where D_f = 0)."""
    cdef Py_ssize_t c, k
    cdef int family
    cdef bint xf
    cdef double dxx, dyy, dxy, kxx, kyy, kxy, scale
    cdef Py_ssize_t hint
    for family in range(2):
        xf = family == 0
        if not xf and r + 1 >= s.r1:
            break
        for c in range(_lo(s, r), _hi(s, r) - 1 if xf else _hi(s, r)):
            if not _face_on(s, xf, r, c):
                continue
            dxx, dyy, dxy = _strain(s, xf, UY_X, r, c)
            if dxx == 0.0 and dyy == 0.0 and dxy == 0.0:
                for k in range(3):
                    _face(s, xf, Y_XX + k, r, c)[0] = _face(s, xf, S_XX + k, r, c)[0]
            else:
                hint = <Py_ssize_t>_face(s, xf, HINT, r, c)[0]
                kxx, kyy, kxy = support_tensor(&s.ys, dxx, dyy, dxy, &hint)
                _face(s, xf, HINT, r, c)[0] = <double>hint
                scale = _face(s, xf, SCALE, r, c)[0]
                _face(s, xf, Y_XX, r, c)[0] = scale * (kxx - 1.0)
                _face(s, xf, Y_XX + 1, r, c)[0] = scale * (kyy - 1.0)
                _face(s, xf, Y_XX + 2, r, c)[0] = scale * kxy
            _traction(s, xf, Y_XX, r, c)


cdef void _copy_faces_row(const Solve* s, Py_ssize_t k_from, Py_ssize_t k_to, Py_ssize_t r, bint zero) noexcept nogil:
    """Copy the stress in face parts k_from.. to k_to.. (or set it to 0) on row r's active faces."""
    cdef Py_ssize_t c, k
    cdef int family
    cdef bint xf
    for family in range(2):
        xf = family == 0
        if not xf and r + 1 >= s.r1:
            break
        for c in range(_lo(s, r), _hi(s, r) - 1 if xf else _hi(s, r)):
            if not _face_on(s, xf, r, c):
                continue
            for k in range(3):
                _face(s, xf, k_to + k, r, c)[0] = 0.0 if zero else _face(s, xf, k_from + k, r, c)[0]


cdef void _walls_row(const Solve* s, Py_ssize_t kv, Py_ssize_t ku, Py_ssize_t r) noexcept nogil:
    """Cell parts ku.. = Pi(cell parts kv..) on row r's active cells."""
    cdef Py_ssize_t c
    cdef double ux, uy
    for c in range(_lo(s, r), _hi(s, r)):
        if _free(s, r, c):
            ux, uy = _admissible_velocity(s, r, c, _cell(s, kv, r, c)[0], _cell(s, kv + 1, r, c)[0])
            _cell(s, ku, r, c)[0] = ux
            _cell(s, ku + 1, r, c)[0] = uy


cdef void _fista_cells_row(const Solve* s, Py_ssize_t r, bint accept, double b1, double b2) noexcept nogil:
    """After a trial: VS (the velocity of the kept stress), UY = Pi(v(Y)); row_sum[r] = the largest change of VS."""
    cdef Py_ssize_t c
    cdef double sx, sy, zx, zy, yx, yy, change = 0.0
    for c in range(_lo(s, r), _hi(s, r)):
        if not _free(s, r, c):
            continue
        sx, sy = _cell(s, VS_X, r, c)[0], _cell(s, VS_Y, r, c)[0]
        zx, zy = _cell(s, VZ_X, r, c)[0], _cell(s, VZ_Y, r, c)[0]
        if accept:
            yx, yy = zx + b2 * (zx - sx), zy + b2 * (zy - sy)
            change = max(change, max(fabs(zx - sx), fabs(zy - sy)))
            _cell(s, VS_X, r, c)[0] = zx
            _cell(s, VS_Y, r, c)[0] = zy
        else:
            yx, yy = sx + b1 * (zx - sx), sy + b1 * (zy - sy)
        yx, yy = _admissible_velocity(s, r, c, yx, yy)
        _cell(s, UY_X, r, c)[0] = yx
        _cell(s, UY_Y, r, c)[0] = yy
    s.row_sum[r] = change


cdef void _fista_faces_row(const Solve* s, Py_ssize_t r, bint accept, double b1, double b2) noexcept nogil:
    """After a trial: S (Z if accepted) and FISTA's next point Y on row r's active faces."""
    cdef Py_ssize_t c, k
    cdef int family
    cdef bint xf
    cdef double sk, zk
    for family in range(2):
        xf = family == 0
        if not xf and r + 1 >= s.r1:
            break
        for c in range(_lo(s, r), _hi(s, r) - 1 if xf else _hi(s, r)):
            if not _face_on(s, xf, r, c):
                continue
            for k in range(3):
                sk = _face(s, xf, S_XX + k, r, c)[0]
                zk = _face(s, xf, Z_XX + k, r, c)[0]
                if accept:
                    _face(s, xf, S_XX + k, r, c)[0] = zk
                    _face(s, xf, Y_XX + k, r, c)[0] = zk + b2 * (zk - sk)
                else:
                    _face(s, xf, Y_XX + k, r, c)[0] = sk + b1 * (zk - sk)


# ------------------------------------------------------------------ set-up of a stage
cdef void _activate_row(Solve* s, const int8_t* moving, Py_ssize_t r) noexcept nogil:
    """The cells of row r in the solve (core, wet to thin_layer): FREE if they may move, FIXED if held at rest; u* of the free ones (0 elsewhere)."""
    cdef Py_ssize_t c, i, k
    cdef double h, ux, uy
    for c in range(s.c0, s.c1):
        i = r * s.n_cols + c
        h = s.U[_MASS * s.plane + i]
        s.act[i] = OFF
        if s.status[i] == _CORE and h > 0.0 and h * s.T[_COS * s.plane + i] >= s.thin_layer:
            s.act[i] = FREE if moving[i] == _PUSHED or moving[i] == _MOVING else FIXED
        for k in range(N_CELL):
            s.C[k * s.plane + i] = 0.0
        if s.act[i] == FREE:  # the trial velocity: the explicit stage and gravity
            s.C[USTAR_X * s.plane + i] = (s.U[_MX * s.plane + i] + s.L[i]) / h
            s.C[USTAR_Y * s.plane + i] = (s.U[_MY * s.plane + i] + s.L[s.plane + i]) / h
        elif s.act[i] == OFF and h > 0.0 and (s.L[i] != 0.0 or s.L[s.plane + i] != 0.0 or s.L[2 * s.plane + i] != 0.0):
            # a film (thinner than the solve's layer): gravity, the walls and friction, no stress
            ux, uy = _admissible_velocity(s, r, c, (s.U[_MX * s.plane + i] + s.L[i]) / h,
                                          (s.U[_MY * s.plane + i] + s.L[s.plane + i]) / h)
            s.U[_MX * s.plane + i] = h * ux
            s.U[_MY * s.plane + i] = h * uy


cdef inline double _coverage(const Solve* s, Py_ssize_t r, Py_ssize_t c, bint xf) noexcept nogil:
    """The share of an active cell's area its faces of one family (X: ``xf``) cover: 1, or up to 2 where the other family is missing.

    A neighbour across a closed barrier is missing.
    """
    cdef int n = 0
    cdef Py_ssize_t i = r * s.n_cols + c
    if xf:  # the other family: the cell's Y faces
        n = ((s.act[i - s.n_cols] != 0 and not barrier_closed(s.dm, i, SOUTH))
             + (s.act[i + s.n_cols] != 0 and not barrier_closed(s.dm, i, NORTH)))
    else:
        n = ((s.act[i - 1] != 0 and not barrier_closed(s.dm, i, WEST))
             + (s.act[i + 1] != 0 and not barrier_closed(s.dm, i, EAST)))
    return 2.0 - 0.5 * n


cdef void _faces_row(Solve* s, Py_ssize_t r) noexcept nogil:
    """Scale and weight of row r's active faces; the stress of its other faces 0 (no warm start there)."""
    cdef Py_ssize_t c, rb, cb, k, ia, ib
    cdef int family
    cdef bint xf
    cdef double ha, hb, hf, cos2
    for family in range(2):
        xf = family == 0
        if not xf and r + 1 >= s.r1:
            break
        for c in range(_lo(s, r), _hi(s, r) - 1 if xf else _hi(s, r)):
            if not _face_on(s, xf, r, c):
                for k in range(TT_Y + 1):
                    _face(s, xf, k, r, c)[0] = 0.0
                continue
            rb, cb = (r, c + 1) if xf else (r + 1, c)
            ia, ib = r * s.n_cols + c, rb * s.n_cols + cb
            ha, hb = s.U[_MASS * s.plane + ia], s.U[_MASS * s.plane + ib]
            hf = 2.0 * ha * hb / (ha + hb)
            cos2 = 0.5 * (s.T[_COS * s.plane + ia] * s.T[_COS * s.plane + ia]
                          + s.T[_COS * s.plane + ib] * s.T[_COS * s.plane + ib])
            _face(s, xf, SCALE, r, c)[0] = 0.5 * s.g * cos2 * hf * hf
            _face(s, xf, WEIGHT, r, c)[0] = 0.25 * (_coverage(s, r, c, xf) + _coverage(s, rb, cb, xf))


cdef void _rho_row(const Solve* s, Py_ssize_t r) noexcept nogil:
    """RHO of row r's active cells: the sum over faces of w_f times the absolute weights of the cell in D_f."""
    cdef Py_ssize_t c
    cdef double rho, w_m, w_0, w_p, w_x, w_y
    for c in range(_lo(s, r), _hi(s, r)):
        if not _free(s, r, c):
            continue
        rho = 0.0
        if _face_on(s, True, r, c - 1):
            rho = rho + _face(s, True, WEIGHT, r, c - 1)[0] / s.dx
        if _face_on(s, True, r, c):
            rho = rho + _face(s, True, WEIGHT, r, c)[0] / s.dx
        if _face_on(s, False, r - 1, c):
            rho = rho + _face(s, False, WEIGHT, r - 1, c)[0] / s.dy
        if _face_on(s, False, r, c):
            rho = rho + _face(s, False, WEIGHT, r, c)[0] / s.dy
        # tangential: |weight of this cell in the derivative of cell a| times half the weights of a's faces
        w_x, w_0, w_y = _coefficients(s, r, c, True)
        rho = rho + fabs(w_0) * _half_weights(s, r, c, True)
        w_x, w_0, w_y = _coefficients(s, r, c, False)
        rho = rho + fabs(w_0) * _half_weights(s, r, c, False)
        if _on(s, r + 1, c):
            w_m, w_x, w_y = _coefficients(s, r + 1, c, True)
            rho = rho + fabs(w_m) * _half_weights(s, r + 1, c, True)
        if _on(s, r - 1, c):
            w_x, w_y, w_p = _coefficients(s, r - 1, c, True)
            rho = rho + fabs(w_p) * _half_weights(s, r - 1, c, True)
        if _on(s, r, c + 1):
            w_m, w_x, w_y = _coefficients(s, r, c + 1, False)
            rho = rho + fabs(w_m) * _half_weights(s, r, c + 1, False)
        if _on(s, r, c - 1):
            w_x, w_y, w_p = _coefficients(s, r, c - 1, False)
            rho = rho + fabs(w_p) * _half_weights(s, r, c - 1, False)
        _cell(s, RHO, r, c)[0] = rho


cdef inline double _half_weights(const Solve* s, Py_ssize_t r, Py_ssize_t c, bint x_family) noexcept nogil:
    """Half the summed weights of an active cell's X faces (``x_family``: their tangential derivative is along Y) or Y faces."""
    cdef double w = 0.0
    if x_family:
        if _face_on(s, True, r, c - 1):
            w = w + _face(s, True, WEIGHT, r, c - 1)[0]
        if _face_on(s, True, r, c):
            w = w + _face(s, True, WEIGHT, r, c)[0]
    else:
        if _face_on(s, False, r - 1, c):
            w = w + _face(s, False, WEIGHT, r - 1, c)[0]
        if _face_on(s, False, r, c):
            w = w + _face(s, False, WEIGHT, r, c)[0]
    return 0.5 * w


cdef inline double _reach(const Solve* s, Py_ssize_t r, Py_ssize_t c, double weight) noexcept nogil:
    """weight * RHO / H of a free cell, 0 of a fixed one (infinite mass): a term of a face's Gershgorin sum."""
    if not _free(s, r, c):
        return 0.0
    return weight * _cell(s, RHO, r, c)[0] / s.U[_MASS * s.plane + r * s.n_cols + c]


cdef void _steps_row(const Solve* s, Py_ssize_t r) noexcept nogil:
    """STEP = 1 / (dt^2 w_f sum_k |B_fk| RHO_k / H_k) of row r's active faces (Gershgorin: a safe gradient step)."""
    cdef Py_ssize_t c, rb, cb, tr, tc, k
    cdef int family
    cdef bint xf, along_y
    cdef double dn, total, w_m, w_0, w_p
    cdef Py_ssize_t cells_r[2]
    cdef Py_ssize_t cells_c[2]
    for family in range(2):
        xf = family == 0
        if not xf and r + 1 >= s.r1:
            break
        dn = s.dx if xf else s.dy
        along_y = xf
        tr, tc = (1, 0) if xf else (0, 1)
        for c in range(_lo(s, r), _hi(s, r) - 1 if xf else _hi(s, r)):
            if not _face_on(s, xf, r, c):
                continue
            rb, cb = (r, c + 1) if xf else (r + 1, c)
            total = _reach(s, r, c, 1.0 / dn) + _reach(s, rb, cb, 1.0 / dn)
            cells_r[0], cells_c[0], cells_r[1], cells_c[1] = r, c, rb, cb
            for k in range(2):
                w_m, w_0, w_p = _coefficients(s, cells_r[k], cells_c[k], along_y)
                total = total + _reach(s, cells_r[k], cells_c[k], 0.5 * fabs(w_0))
                if w_m != 0.0:
                    total = total + _reach(s, cells_r[k] - tr, cells_c[k] - tc, 0.5 * fabs(w_m))
                if w_p != 0.0:
                    total = total + _reach(s, cells_r[k] + tr, cells_c[k] + tc, 0.5 * fabs(w_p))
            _face(s, xf, STEP, r, c)[0] = 1.0 / (s.dt * s.dt * _face(s, xf, WEIGHT, r, c)[0] * total)


cdef void _finish_row(Solve* s, const double* mu, double snap, Py_ssize_t r) noexcept nogil:
    """Momentum H Pi(v(S)) of row r's active cells; below ``snap`` mu g cos(beta) dt the cell stops (exact rest)."""
    cdef Py_ssize_t c, i
    cdef double ux, uy, h, bx, by, cosb
    for c in range(_lo(s, r), _hi(s, r)):
        if not _free(s, r, c):
            continue
        i = r * s.n_cols + c
        ux, uy = _admissible_velocity(s, r, c, _cell(s, VS_X, r, c)[0], _cell(s, VS_Y, r, c)[0])
        bx, by, cosb = s.T[_BX * s.plane + i], s.T[_BY * s.plane + i], s.T[_COS * s.plane + i]
        if _norm2(ux, uy, bx, by) < (snap * mu[i] * s.g * cosb * s.dt) ** 2:
            ux, uy = 0.0, 0.0
        h = s.U[_MASS * s.plane + i]
        s.U[_MX * s.plane + i] = h * ux
        s.U[_MY * s.plane + i] = h * uy


cdef Solve _solve_of(double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status, tuple work,
                     box, spans, double g, double dx, double dy, double dt, double thin_layer):
    """The Solve of a state and the solver's ``work`` arrays, on ``box`` and a ring of one cell (None: the grid).

    With ``spans`` (the solver's row spans of the wet region, wet cells dilated by ``codes.WET_HALO``) the
    passes visit each row's span and a ring only: every wet cell, and every cell a wet cell's stencil reads,
    lies there; the cells left out are dry, and ``_activate_row`` marks the whole box out of the solve first.

    The struct points into the arrays, which the caller keeps alive.
    """
    cdef int8_t[:, ::1] act
    cdef double[:, :, ::1] C, FXp, FYp
    cdef double[::1] row_sum
    cdef const double[:, :, ::1] loads
    cdef const int64_t[:, ::1] sp
    act, C, FXp, FYp, row_sum, loads = work
    cdef Solve s
    s.U, s.T, s.status, s.act = &U[0, 0, 0], &T[0, 0, 0], &status[0, 0], &act[0, 0]
    s.dm = NULL
    s.C, s.FX, s.FY, s.row_sum = &C[0, 0, 0], &FXp[0, 0, 0], &FYp[0, 0, 0], &row_sum[0]
    s.L = &loads[0, 0, 0]
    s.n_rows, s.n_cols = U.shape[1], U.shape[2]
    s.plane, s.plane_x, s.plane_y = s.n_rows * s.n_cols, s.n_rows * (s.n_cols - 1), (s.n_rows - 1) * s.n_cols
    s.r0, s.r1, s.c0, s.c1 = 0, s.n_rows, 0, s.n_cols
    s.b0, s.b1, s.spans = 0, s.n_rows, NULL
    if box is not None:
        s.r0 = box[0] - 1 if box[0] > 0 else 0
        s.r1 = box[1] + 1 if box[1] < s.n_rows else s.n_rows
        s.c0 = box[2] - 1 if box[2] > 0 else 0
        s.c1 = box[3] + 1 if box[3] < s.n_cols else s.n_cols
        s.b0, s.b1 = box[0], box[1]
    if spans is not None:
        sp = spans
        s.spans = &sp[0, 0]
    s.g, s.dx, s.dy, s.dt, s.thin_layer = g, dx, dy, dt, thin_layer
    return s


def plastic_solve(double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
                  const int8_t[:, ::1] moving, const double[:, ::1] mu, const double[:, ::1] table,
                  tuple work, tuple parameters, const int64_t[::1] box, const int64_t[:, ::1] spans=None,
                  int threads=1, *, tuple dams=None):
    """Solve the stress of the yield set on the region's faces after an explicit stage, in place on U's momentum.

    Parameters
    ----------
    U, T, status, moving : the solver's state, terrain, node states and ``codes.Motion`` of the cells.
    mu : tan(delta) per cell (-), for the exact-rest threshold.
    table : the yield set's boundary (``physics.yield_set.yield_set_table``).
    work : ``(act, C, FX, FY, row_sum, loads)``: the cells in the solve (int8, rows x cols),
        the cell parts (``codes.CellPart``), the X- and Y-face parts (``codes.FacePart``; the
        stress and the frame are kept between calls), a scratch of one float per row, and the
        stage's gravity and friction (``sources.stage_loads``, from the stage's input state).
    parameters : ``(g, dx, dy, thin_layer, dt, max_iter, tol, relative, snap)``: gravity (m/s2),
        cell sizes (m), the thin-layer depth (m), the stage's step (s), the iteration budget, the
        velocity change (m/s) that ends the iterations, or ``relative`` times the fastest trial
        speed if that is larger, and the exact-rest fraction of one step's friction.
    box : the region's rows and columns (``FlowSolver.box``).
    spans : the region's columns on each row (``FlowSolver.spans``); None: the box's on every row.
    threads : OpenMP threads of the passes.
    dams : the solver's barriers on faces (``FlowSolver.dams``), None without: a closed barrier
        carries no stress and takes up the velocity into it, as a wall.

    Returns
    -------
    (iterations, energy_start, energy_end) : the iterations made and twice the kinetic
        energy per unit cell area (m3/s2, sum of H |u|^2) of the trial velocity and after the solve.
    """
    cdef double g, dx, dy, thin_layer, dt, tol, snap, relative, speed_max
    cdef int max_iter
    cdef Py_ssize_t c, i
    g, dx, dy, thin_layer, dt, max_iter, tol, relative, snap = parameters
    cdef Solve s = _solve_of(U, T, status, work, box, spans, g, dx, dy, dt, thin_layer)
    cdef Dams dams_
    s.dm = dams_of(dams, &dams_)
    s.ys = yield_set_of(table)
    cdef Py_ssize_t r
    cdef int it = 0
    cdef double e_star, e_warm, e_pred, e_best, e_z, t = 1.0, t_next, b1, b2, change
    cdef bint accept
    if threads < 1:
        threads = 1
    with nogil:
        for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
            _activate_row(&s, &moving[0, 0], r)
        for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
            _faces_row(&s, r)
        for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
            _rho_row(&s, r)
        for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
            _steps_row(&s, r)
        # the three starts: zero (u*), the warm start projected, the predictor at its velocity
        for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
            _walls_row(&s, USTAR_X, UY_X, r)
            s.row_sum[r] = _energy_row(&s, UY_X, r)
        e_star = _sum_rows(&s)
        # the velocity change that ends the iterations: ``tol``, or ``relative`` times the fastest trial speed
        speed_max = 0.0
        for r in range(s.r0, s.r1):
            for c in range(_lo(&s, r), _hi(&s, r)):
                if _free(&s, r, c):
                    i = r * s.n_cols + c
                    speed_max = max(speed_max, _norm2(_cell(&s, UY_X, r, c)[0], _cell(&s, UY_Y, r, c)[0],
                                                       s.T[_BX * s.plane + i], s.T[_BY * s.plane + i]))
        tol = max(tol, relative * sqrt(speed_max))
        for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
            _project_row(&s, S_XX, r)
        e_warm = _velocities_of_tractions(&s, VS_X, threads)
        for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
            _walls_row(&s, VS_X, UY_X, r)
        for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
            _predict_row(&s, r)
        e_pred = _velocities_of_tractions(&s, VZ_X, threads)
        e_best = e_warm
        if e_pred < e_best:
            e_best = e_pred
            for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
                _copy_faces_row(&s, Y_XX, S_XX, r, False)
                _copy_cells_row(&s, VZ_X, VS_X, r)
        if e_star < e_best:
            e_best = e_star
            for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
                _copy_faces_row(&s, Y_XX, S_XX, r, True)
                _copy_cells_row(&s, USTAR_X, VS_X, r)
        for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
            _copy_faces_row(&s, S_XX, Y_XX, r, False)
            _walls_row(&s, VS_X, UY_X, r)
        while it < max_iter:
            it += 1
            for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
                _gradient_step_row(&s, r)
            e_z = _velocities_of_tractions(&s, VZ_X, threads)
            accept = e_z <= e_best
            t_next = 0.5 * (1.0 + sqrt(1.0 + 4.0 * t * t))
            b1, b2 = t / t_next, (t - 1.0) / t_next
            t = t_next
            for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
                _fista_cells_row(&s, r, accept, b1, b2)
                _fista_faces_row(&s, r, accept, b1, b2)
            change = 0.0
            for r in range(s.r0, s.r1):
                change = max(change, s.row_sum[r])
            if accept:
                e_best = e_z
                if change < tol:
                    break
        for r in prange(s.r0, s.r1, num_threads=threads, schedule="static"):
            _finish_row(&s, &mu[0, 0], snap, r)
    return it, e_star, e_best


cdef double _energy_row(const Solve* s, Py_ssize_t ku, Py_ssize_t r) noexcept nogil:
    """sum H |u|_G^2 of row r's active cells, u in cell parts ku.."""
    cdef Py_ssize_t c, i
    cdef double e = 0.0
    for c in range(_lo(s, r), _hi(s, r)):
        if _free(s, r, c):
            i = r * s.n_cols + c
            e = e + s.U[_MASS * s.plane + i] * _norm2(
                _cell(s, ku, r, c)[0], _cell(s, ku + 1, r, c)[0], s.T[_BX * s.plane + i], s.T[_BY * s.plane + i])
    return e


cdef void _project_row(const Solve* s, Py_ssize_t k, Py_ssize_t r) noexcept nogil:
    """Project the stress in face parts k.. of row r's active faces onto their scaled sets (in place)."""
    cdef Py_ssize_t c
    cdef int family
    cdef bint xf
    for family in range(2):
        xf = family == 0
        if not xf and r + 1 >= s.r1:
            break
        for c in range(_lo(s, r), _hi(s, r) - 1 if xf else _hi(s, r)):
            if _face_on(s, xf, r, c):
                _project(s, xf, k, r, c, _face(s, xf, k, r, c)[0], _face(s, xf, k + 1, r, c)[0],
                         _face(s, xf, k + 2, r, c)[0])
                _traction(s, xf, k, r, c)


cdef void _copy_cells_row(const Solve* s, Py_ssize_t k_from, Py_ssize_t k_to, Py_ssize_t r) noexcept nogil:
    cdef Py_ssize_t c
    for c in range(_lo(s, r), _hi(s, r)):
        if _free(s, r, c):
            _cell(s, k_to, r, c)[0] = _cell(s, k_from, r, c)[0]
            _cell(s, k_to + 1, r, c)[0] = _cell(s, k_from + 1, r, c)[0]


def face_frames(const double[:, ::1] b_x, const double[:, ::1] b_y, double[:, :, ::1] FX, double[:, :, ::1] FY):
    """The faces' bed frames E (rows e1, e2: horizontal components of an orthonormal bed frame) and A = E G.

    The bed gradient of a face is the mean of its two cells'; e1 is the bed
    direction over the grid's X axis, e2 the bed direction orthogonal to it
    (``E G E^T = I``, G = I + b b^T).  The yield set is isotropic, so the
    choice of frame does not change the solve's result beyond round-off.
    """
    cdef Py_ssize_t n_rows = b_x.shape[0], n_cols = b_x.shape[1], r, c
    cdef double bx, by
    for r in range(n_rows):
        for c in range(n_cols - 1):
            _frame(FX, r, c, 0.5 * (b_x[r, c] + b_x[r, c + 1]), 0.5 * (b_y[r, c] + b_y[r, c + 1]))
    for r in range(n_rows - 1):
        for c in range(n_cols):
            _frame(FY, r, c, 0.5 * (b_x[r, c] + b_x[r + 1, c]), 0.5 * (b_y[r, c] + b_y[r + 1, c]))


cdef void _frame(double[:, :, ::1] F, Py_ssize_t r, Py_ssize_t c, double bx, double by) noexcept:
    cdef double g_xx = 1.0 + bx * bx, g_xy = bx * by, g_yy = 1.0 + by * by
    cdef double e11, e12, e21, e22
    e11, e12, e21, e22 = bed_frame(bx, by, False)
    F[E_11, r, c], F[E_12, r, c], F[E_21, r, c], F[E_22, r, c] = e11, e12, e21, e22
    F[A_11, r, c] = e11 * g_xx + e12 * g_xy
    F[A_12, r, c] = e11 * g_xy + e12 * g_yy
    F[A_21, r, c] = e21 * g_xx + e22 * g_xy
    F[A_22, r, c] = e21 * g_xy + e22 * g_yy


def snap_to_rest(double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
                 const double[:, ::1] mu, double g, double threshold, const int64_t[::1] box):
    """Stop the core cells of ``box`` slower than ``threshold`` mu g cos(beta) (``threshold``: s) (exact rest)."""
    cdef Py_ssize_t r, c
    cdef double h, ux, uy, limit
    with nogil:
        for r in range(box[0], box[1]):
            for c in range(box[2], box[3]):
                h = U[_MASS, r, c]
                if status[r, c] != _CORE or h <= 0.0 or (U[_MX, r, c] == 0.0 and U[_MY, r, c] == 0.0):
                    continue
                ux, uy = U[_MX, r, c] / h, U[_MY, r, c] / h
                limit = threshold * mu[r, c] * g * T[_COS, r, c]
                if _norm2(ux, uy, T[_BX, r, c], T[_BY, r, c]) < limit * limit:
                    U[_MX, r, c] = 0.0
                    U[_MY, r, c] = 0.0


def stencils(double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
             const int8_t[:, ::1] moving, tuple work, double g, double dx, double dy, double thin_layer,
             ux, uy, SX, SY):
    """The solve's strain rates and cell forces from Python, for tests: ``(DX, DY, F, WX, WY)``.

    With the active cells of the state (as ``plastic_solve`` finds them),
    ``DX``, ``DY`` (3, faces) are the strain rates D_f (xx, yy, xy; 1/s) of
    the velocity (``ux``, ``uy``; m/s, rows x cols) on the X and Y faces (0 on
    inactive faces), ``F`` (2, rows, cols) the forces ``d Phi / d u_c`` of the
    face stresses ``SX``, ``SY`` (3, faces; m3/s2) and ``WX``, ``WY`` the
    faces' weights w_f, so that ``sum_c u_c . F_c = sum_f w_f S_f : D_f(u)``.
    ``work`` is the solver's (its face frames set by ``face_frames``).
    """
    act, C, FXp, FYp = work[:4]
    cdef Solve s = _solve_of(U, T, status, work, None, None, g, dx, dy, 1.0, thin_layer)
    cdef Py_ssize_t r, c, k
    cdef int family
    cdef bint xf
    for r in range(s.r0, s.r1):
        _activate_row(&s, &moving[0, 0], r)
    for r in range(s.r0, s.r1):
        _faces_row(&s, r)
    np.asarray(C)[UY_X] = ux
    np.asarray(C)[UY_Y] = uy
    np.asarray(FXp)[S_XX:S_XX + 3] = SX
    np.asarray(FYp)[S_XX:S_XX + 3] = SY
    DX = np.zeros((3, s.n_rows, s.n_cols - 1))
    DY = np.zeros((3, s.n_rows - 1, s.n_cols))
    F = np.zeros((2, s.n_rows, s.n_cols))
    for family in range(2):
        xf = family == 0
        D = DX if xf else DY
        for r in range(s.n_rows if xf else s.n_rows - 1):
            for c in range(s.n_cols - 1 if xf else s.n_cols):
                if _face_on(&s, xf, r, c):
                    D[:, r, c] = _strain(&s, xf, UY_X, r, c)
    for r in range(s.r0, s.r1):
        _tractions_row(&s, S_XX, r)
    for r in range(s.r0, s.r1):
        _loads_row(&s, r)
    for r in range(s.r0, s.r1):
        for c in range(s.c0, s.c1):
            if _free(&s, r, c):
                F[:, r, c] = _force(&s, r, c)
    WX = np.asarray(FXp[WEIGHT]) * _family_mask(act, True)
    WY = np.asarray(FYp[WEIGHT]) * _family_mask(act, False)
    return DX, DY, F, WX, WY


def _family_mask(act, bint xf):
    a = np.asarray(act)
    on, free = a != 0, a == 1
    n_rows, n_cols = a.shape
    if xf:
        return on[:, :n_cols - 1] & on[:, 1:] & (free[:, :n_cols - 1] | free[:, 1:])
    return on[:n_rows - 1] & on[1:] & (free[:n_rows - 1] | free[1:])
