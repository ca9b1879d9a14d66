# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""Rest and motion: which cells friction holds at the start of a sub-step (the rest rules).

Compiled with Cython at install (``setup.py``); ``classify_motion`` shares
its rows among OpenMP threads on large flows (``FlowSolver.threads``).
"""
from cython.parallel cimport parallel, prange
from libc.stdint cimport int8_t, int64_t

from ..physics._friction cimport basal_law
from .._compare cimport larger, smaller
from ._bed cimport (
    EAST, NORTH, SOUTH, WEST, Dams, across_dam, barrier_closed, bed_dot, bed_norm, bed_pull, cone_projection, dams_of,
    neighbour, pressure_xy, wall_normals,
)

from .codes import (
    AT_REST, B_X, B_Y, CLOSED, CORE, COS_BETA, IN_MOTION, MASS, MOMENTUM_X, MOMENTUM_Y, MOVING, P_XX, P_YY, PUSHED,
)

cdef int8_t _CORE = CORE, _CLOSED = CLOSED, _MOVING = MOVING, _PUSHED = PUSHED, _AT_REST = AT_REST
cdef int8_t _IN_MOTION = IN_MOTION
cdef Py_ssize_t _MASS = MASS, _MX = MOMENTUM_X, _MY = MOMENTUM_Y, _BX = B_X, _BY = B_Y, _COS = COS_BETA
cdef Py_ssize_t _PXX = P_XX, _PYY = P_YY


def rest_state(const double[:, :, ::1] U, const int8_t[:, ::1] status, int8_t[:, ::1] rest, int64_t[::1] box,
               int64_t[:, ::1] spans):
    """``Start`` codes: AT_REST for a wet core cell with zero momentum, IN_MOTION for a moving one, 0 otherwise (see ``advection._difference``)."""
    cdef Py_ssize_t r, c
    with nogil:
        for r in range(box[0], box[1]):
            for c in range(spans[r, 0], spans[r, 1]):
                if status[r, c] != _CORE or U[_MASS, r, c] <= 0.0:
                    rest[r, c] = 0
                elif U[_MX, r, c] == 0.0 and U[_MY, r, c] == 0.0:
                    rest[r, c] = _AT_REST
                else:
                    rest[r, c] = _IN_MOTION


cdef inline double _held_norm(double fx, double fy, double bx, double by, bint east, bint west, bint north,
                              bint south, const double* nx, const double* ny, int n_dams) noexcept nogil:
    """Bed-metric magnitude of a force on a cell at rest once the walls beside it have taken their part.

    The grid's walls (east, west, north, south) take the force's component
    along their axis (``_bed.wall_reaction``); where a closed dam is beside
    the cell, its walls together (the n_dams normals nx, ny of
    ``_bed.wall_normals``, the grid's among them) take the nearest force in
    the bed metric that pushes into none of them (``_bed.cone_projection``).
    """
    if n_dams > 0:
        fx, fy = cone_projection(fx, fy, nx, ny, n_dams, bx, by)
        return bed_norm(fx, fy, bx, by)
    if (fx > 0.0 and east) or (fx < 0.0 and west):
        fx = 0.0
    if (fy > 0.0 and north) or (fy < 0.0 and south):
        fy = 0.0
    return bed_norm(fx, fy, bx, by)


cdef inline double _least_drive(double gx, double gy, double fx, double fy, double k_lo, double k_hi, double bx,
                                double by, bint east, bint west, bint north, bint south, const double* nx,
                                const double* ny, int n_dams) noexcept nogil:
    """Least bed-metric magnitude of gravity (gx, gy) plus K times the push (fx, fy) at K = 1, K in [k_lo, k_hi].

    Each candidate force is taken after the walls beside the cell
    (closed east, west, north, south; see ``_bed.wall_reaction``).
    The candidates are the two bounds, K = 1 if it lies between them, and
    the K that minimises the magnitude without the walls.
    """
    cdef double fz = bx * fx + by * fy
    cdef double gz = bx * gx + by * gy
    cdef double ff = fx * fx + fy * fy + fz * fz
    cdef double best, k
    best = _held_norm(gx + k_lo * fx, gy + k_lo * fy, bx, by, east, west, north, south, nx, ny, n_dams)
    best = smaller(best, _held_norm(gx + k_hi * fx, gy + k_hi * fy, bx, by, east, west, north, south, nx, ny, n_dams))
    if k_lo < 1.0 < k_hi:
        best = smaller(best, _held_norm(gx + fx, gy + fy, bx, by, east, west, north, south, nx, ny, n_dams))
    if ff > 0.0:
        k = smaller(larger(-(gx * fx + gy * fy + gz * fz) / ff, k_lo), k_hi)
        best = smaller(best, _held_norm(gx + k * fx, gy + k * fy, bx, by, east, west, north, south, nx, ny, n_dams))
    return best


cdef inline double _resting_drive(const double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
                                  double g, double k_lo, double k_hi, Py_ssize_t r, Py_ssize_t c, double dx,
                                  double dy, const Dams* dm) noexcept nogil:
    """Largest driving force (per unit horizontal area, m2/s2) on a cell at rest, pressure and gravity.

    The pressure pushes a cell with the thickness's slope along each axis:
    the centred difference ``(H_west - H_east) / 2 dx`` (as the flux stages
    apply it; one-sided from the inside at a wall), except at a crest along
    that axis (the cell higher than both neighbours), where the centred
    difference vanishes and the mass is pushed down either side with its
    one-sided slope ``(H - H_neighbour) / dx``.  The push is the flux
    stages' ``2 H G^-1``-weighted one, ``2 H (p_XX s_X + p_XY s_Y, p_XY s_X
    + p_YY s_Y)`` for the slopes s (``_bed.pressure_xy``: on a bed falling
    obliquely to the grid the axes are coupled), so the test does not depend
    on how the grid lies on the slope.  The drive is the largest, over the
    choices of one slope per axis (at a peak, a crest along both axes, one
    axis at a time), of the force that remains after the walls beside the
    cell have taken what leans on them (``_bed.wall_reaction``) and after
    the material has taken the lateral stress that suits it best: at rest
    the earth-pressure coefficient may lie anywhere between ``k_lo``
    (active) and ``k_hi`` (passive), 1 for the hydrostatic law
    (``_least_drive``).  So a hair-thin margin cell feels the slope of the
    heap it lies against, the tip of a heap its surface slope, a spike of
    deposited mass collapses unless its active push is held, and a wedge on
    a bed steeper than delta that thickens toward a wall or a deposit below
    it is held.  A closed barrier (``dm``) is a wall; across an open dam the
    neighbour is what the crest lets the cell see (``_bed.across_dam``).
    """
    cdef const double* H = &U[_MASS, 0, 0]
    cdef const int8_t* st = &status[0, 0]
    cdef Py_ssize_t n_cols = U.shape[2]
    cdef double h = U[_MASS, r, c]
    cdef double bx = T[_BX, r, c]
    cdef double by = T[_BY, r, c]
    cdef double pull = bed_pull(h, g, T[_COS, r, c])
    cdef double gx = pull * bx
    cdef double gy = pull * by
    cdef double two_h = 2.0 * h
    cdef double pxx = T[_PXX, r, c], pyy = T[_PYY, r, c]
    cdef double pxy = pressure_xy(pxx, pyy, bx, by, T[_COS, r, c])
    # the thickness's fall toward each neighbour (1 / m of thickness, m)
    cdef Py_ssize_t i = r * n_cols + c
    cdef double east = (h - across_dam(dm, H, i, i + 1, EAST, neighbour(H, st, n_cols, r, c + 1, h))) / dx
    cdef double west = (h - across_dam(dm, H, i, i - 1, WEST, neighbour(H, st, n_cols, r, c - 1, h))) / dx
    cdef double north = (h - across_dam(dm, H, i, i + n_cols, NORTH, neighbour(H, st, n_cols, r + 1, c, h))) / dy
    cdef double south = (h - across_dam(dm, H, i, i - n_cols, SOUTH, neighbour(H, st, n_cols, r - 1, c, h))) / dy
    # what takes up the push: the grid's walls along their axes (g_*), closed dams along their own normals
    cdef bint g_e = status[r, c + 1] == _CLOSED, g_w = status[r, c - 1] == _CLOSED
    cdef bint g_n = status[r + 1, c] == _CLOSED, g_s = status[r - 1, c] == _CLOSED
    # where the surface's slope continues from the inside: any wall, the grid's or a closed dam (w_*)
    cdef bint w_e = g_e or barrier_closed(dm, i, EAST), w_w = g_w or barrier_closed(dm, i, WEST)
    cdef bint w_n = g_n or barrier_closed(dm, i, NORTH), w_s = g_s or barrier_closed(dm, i, SOUTH)
    cdef bint crest_x, crest_y
    cdef double sx0, sx1, sy0, sy1
    cdef double nx[8]
    cdef double ny[8]
    cdef int n_dams = wall_normals(dm, st, n_cols, i, nx, ny)
    # at a wall the surface continues its slope from the inside (as in ``advection._difference``)
    if w_e and not w_w:
        east = -west
    elif w_w and not w_e:
        west = -east
    if w_n and not w_s:
        north = -south
    elif w_s and not w_n:
        south = -north
    crest_x = east > 0.0 and west > 0.0
    crest_y = north > 0.0 and south > 0.0
    if crest_x and crest_y:
        return larger(
            larger(_axis_drive(gx, gy, east, 0.0, two_h, pxx, pxy, pyy, k_lo, k_hi, bx, by, g_e, g_w, g_n, g_s, nx, ny, n_dams),
                   _axis_drive(gx, gy, -west, 0.0, two_h, pxx, pxy, pyy, k_lo, k_hi, bx, by, g_e, g_w, g_n, g_s, nx, ny, n_dams)),
            larger(_axis_drive(gx, gy, 0.0, north, two_h, pxx, pxy, pyy, k_lo, k_hi, bx, by, g_e, g_w, g_n, g_s, nx, ny, n_dams),
                   _axis_drive(gx, gy, 0.0, -south, two_h, pxx, pxy, pyy, k_lo, k_hi, bx, by, g_e, g_w, g_n, g_s, nx, ny, n_dams)),
        )
    sx0 = 0.5 * (east - west)
    sx1 = sx0
    sy0 = 0.5 * (north - south)
    sy1 = sy0
    if crest_x:
        sx0 = east
        sx1 = -west
    if crest_y:
        sy0 = north
        sy1 = -south
    return larger(
        _axis_drive(gx, gy, sx0, sy0, two_h, pxx, pxy, pyy, k_lo, k_hi, bx, by, g_e, g_w, g_n, g_s, nx, ny, n_dams),
        _axis_drive(gx, gy, sx1, sy1, two_h, pxx, pxy, pyy, k_lo, k_hi, bx, by, g_e, g_w, g_n, g_s, nx, ny, n_dams),
    )


cdef inline double _axis_drive(double gx, double gy, double sx, double sy, double two_h, double pxx, double pxy,
                               double pyy, double k_lo, double k_hi, double bx, double by, bint east, bint west,
                               bint north, bint south, const double* nx, const double* ny, int n_dams) noexcept nogil:
    """``_least_drive`` of gravity and the push of the thickness slopes (sx, sy) toward +X and +Y."""
    return _least_drive(gx, gy, two_h * (pxx * sx + pxy * sy), two_h * (pxy * sx + pyy * sy), k_lo, k_hi, bx, by,
                        east, west, north, south, nx, ny, n_dams)


cdef inline void _classify_cell(double[:, :, ::1] U, const double[:, :, ::1] U0, const double[:, :, ::1] T,
                                const int8_t[:, ::1] status, int8_t[:, ::1] moving, int law,
                                const double[:, :, ::1] P, double g, double k_lo, double k_hi, double thin_layer,
                                double dt, double dx, double dy, Py_ssize_t r, Py_ssize_t c,
                                const Dams* dm) noexcept nogil:
    """The first rule of ``classify_motion`` on cell (r, c): MOVING, or at rest (0) with its momentum zeroed."""
    cdef double big_h, h, hold, c0, c2, momentum, drive, bx, by
    cdef bint turned
    if status[r, c] != _CORE:
        moving[r, c] = 0
        return
    big_h = U[_MASS, r, c]
    h = big_h * T[_COS, r, c]
    if big_h <= 0.0 or h < thin_layer:
        U[_MX, r, c] = 0.0
        U[_MY, r, c] = 0.0
        moving[r, c] = 0
        return
    c0, c2 = basal_law(law, P, r, c, h, 0.0, g, g * T[_COS, r, c])
    hold = c0 * big_h  # per horizontal area, as the drive
    momentum = bed_norm(U[_MX, r, c], U[_MY, r, c], T[_BX, r, c], T[_BY, r, c])
    if momentum > dt * hold:  # too fast for friction to stop within the step
        moving[r, c] = _MOVING
        return
    drive = _resting_drive(U, T, status, g, k_lo, k_hi, r, c, dx, dy, dm)
    bx = T[_BX, r, c]
    by = T[_BY, r, c]
    turned = bed_dot(U[_MX, r, c], U[_MY, r, c], U0[_MX, r, c], U0[_MY, r, c], bx, by) < 0.0
    if drive > hold:
        moving[r, c] = _MOVING
    elif momentum > dt * (hold - drive) and not turned:
        moving[r, c] = _MOVING
    else:
        U[_MX, r, c] = 0.0
        U[_MY, r, c] = 0.0
        moving[r, c] = 0


def classify_motion(double[:, :, ::1] U, const double[:, :, ::1] U0, const double[:, :, ::1] T,
                    const int8_t[:, ::1] status, int8_t[:, ::1] moving, int law, const double[:, :, ::1] P, double g,
                    double k_lo, double k_hi, double thin_layer, double dt, double dx, double dy, int64_t[::1] box,
                    int64_t[:, ::1] spans, int threads=1, *, tuple dams=None):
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

    Each cell's rule reads the mass of its neighbours and writes only its
    own state, so the rows are shared among ``threads`` OpenMP threads with
    the same results.  ``dams``: the solver's barriers on faces
    (``FlowSolver.dams``; None without): a closed one is a wall.
    """
    cdef Dams dams_
    cdef const Dams* dm = dams_of(dams, &dams_)
    cdef Py_ssize_t r, c, r0 = box[0], r1 = box[1]
    if threads < 1:
        threads = 1
    with nogil, parallel(num_threads=threads):
        for r in prange(r0, r1, schedule="static"):
            for c in range(spans[r, 0], spans[r, 1]):
                _classify_cell(U, U0, T, status, moving, law, P, g, k_lo, k_hi, thin_layer, dt, dx, dy, r, c, dm)
        for r in prange(r0, r1, schedule="static"):
            for c in range(spans[r, 0], spans[r, 1]):
                if status[r, c] == _CORE and moving[r, c] == 0 and (
                    moving[r, c + 1] == _MOVING or moving[r, c - 1] == _MOVING
                    or moving[r + 1, c] == _MOVING or moving[r - 1, c] == _MOVING
                ):
                    moving[r, c] = _PUSHED
