# Per-cell helpers of the compiled (Cython) kernels: bed-metric products, the walls' reaction, neighbours, spans.
cimport cython
from libc.math cimport fabs, sqrt
from libc.stdint cimport int64_t


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline double bed_norm(double qx, double qy, double b_x, double b_y) noexcept nogil:
    """Magnitude of a bed-parallel vector from its horizontal components (bed metric)."""
    cdef double q_z = b_x * qx + b_y * qy
    return sqrt(qx * qx + qy * qy + q_z * q_z)


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline double bed_pull(double h, double g, double cos_beta) noexcept nogil:
    """Factor of the downslope pull of gravity along -grad b: -h g cos^2(beta)."""
    return -h * g * cos_beta * cos_beta


cdef inline double pressure_xy(double p_xx, double p_yy, double b_x, double b_y, double cos_beta) noexcept nogil:
    """p_XY of a cell from its p_XX and p_YY (``FlowSolver.set_terrain``): g^XY 0.5 (K_X + K_Y), K_X = p_XX / g^XX.

    The pressure's push is G^-1 grad p: on a bed that falls obliquely to the
    grid (b_X b_Y != 0) the inverse metric couples the axes, and the push
    along X takes p_XY times the thickness's slope along Y.
    """
    cdef double cos2 = cos_beta * cos_beta
    return -b_x * b_y * cos2 * 0.5 * (p_xx / (1.0 - b_x * b_x * cos2) + p_yy / (1.0 - b_y * b_y * cos2))


cdef enum:
    #: Landlab's NodeStatus.CLOSED (codes.CLOSED; advection.pyx checks that they agree at import)
    WALL = 4
    #: Landlab's NodeStatus.CORE (codes.CORE, checked likewise)
    CORE_NODE = 0


cdef inline (double, double) wall_reaction(double qx, double qy, const signed char* status, Py_ssize_t n_cols,
                                           Py_ssize_t i) noexcept nogil:
    """A cell's horizontal vector (momentum or force) less its components into closed faces.

    A wall (closed neighbour) takes up whatever a cell pushes or moves into
    it: it can push back with any force but never pull, so the component
    toward it is removed and the component away from it kept.  ``status``
    points to the node states of a C-contiguous (rows, ``n_cols``) grid and
    ``i = r * n_cols + c`` is the cell.
    """
    if (qx > 0.0 and status[i + 1] == WALL) or (qx < 0.0 and status[i - 1] == WALL):
        qx = 0.0
    if (qy > 0.0 and status[i + n_cols] == WALL) or (qy < 0.0 and status[i - n_cols] == WALL):
        qy = 0.0
    return qx, qy


cdef inline double neighbour(const double* A, const signed char* status, Py_ssize_t n_cols, Py_ssize_t r,
                             Py_ssize_t c, double own) noexcept nogil:
    """A (a (rows, ``n_cols``) plane, C-contiguous) at a neighbour; a wall or open boundary node mirrors ``own``."""
    return A[r * n_cols + c] if status[r * n_cols + c] == CORE_NODE else own


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline double bed_dot(double p_n, double p_t, double q_n, double q_t, double b_n, double b_t) noexcept nogil:
    """Scalar product on the bed (metric G = I + b b^T) of two bed vectors given by horizontal components."""
    return p_n * q_n + p_t * q_t + (b_n * p_n + b_t * p_t) * (b_n * q_n + b_t * q_t)


cdef inline (Py_ssize_t, Py_ssize_t) pair_span(const int64_t* spans, Py_ssize_t n_rows, Py_ssize_t r) noexcept nogil:
    """Columns [c0, c1) of the faces between rows r and r + 1: the union of their spans (one may be empty).

    ``spans`` points to the (rows, 2) int64 spans [c0, c1) of the rows, C-contiguous.
    """
    cdef Py_ssize_t a0 = spans[2 * r], a1 = spans[2 * r + 1], b0, b1
    if r + 1 >= n_rows:
        return a0, a1
    b0 = spans[2 * r + 2]
    b1 = spans[2 * r + 3]
    if a1 <= a0:
        return b0, b1
    if b1 <= b0:
        return a0, a1
    return (a0 if a0 < b0 else b0), (a1 if a1 > b1 else b1)


cdef inline (double, double, double, double) bed_frame(double b_x, double b_y, bint downslope) noexcept nogil:
    """Horizontal components (e1_X, e1_Y, e2_X, e2_Y) of an orthonormal frame of the bed's tangent plane.

    A bed-parallel vector with horizontal components (w^X, w^Y) is the 3D
    vector (w^X, w^Y, b_X w^X + b_Y w^Y); lengths and angles are those of
    the 3D vectors (bed metric ``G_ij = delta_ij + b_i b_j``).  With
    ``downslope`` e1 points down the fall line and e2 across it (horizontal);
    on flat ground, or without ``downslope``, e1 is the bed direction over
    the grid's X axis and e2 the one orthogonal to it on the bed.
    """
    cdef double slope2 = b_x * b_x + b_y * b_y, norm, scale, g_xx, f
    if downslope and slope2 > 1e-24:
        norm = sqrt(slope2)
        scale = 1.0 / (norm * sqrt(1.0 + slope2))
        return -b_x * scale, -b_y * scale, -b_y / norm, b_x / norm
    g_xx = 1.0 + b_x * b_x
    f = sqrt(g_xx / (g_xx + b_y * b_y))
    return 1.0 / sqrt(g_xx), 0.0, -b_x * b_y / g_xx * f, f


# ------------------------------------------------------------------ dams: barriers on faces (numerics.dams)
cdef enum:
    #: the sides of a cell, in the order of the planes of a dam's sills (``Dams.sill``)
    EAST = 0
    NORTH = 1
    WEST = 2
    SOUTH = 3
    #: bit ``1 << side`` of a cell's barrier byte: the face on that side is closed now (the flow's surface on
    #: both sides is at or below the dam's crest); bit ``DAM_BIT << side``: a dam stands on that face
    DAM_BIT = 16


cdef struct Dams:
    const unsigned char* bar   # the barrier byte of each cell (rows, cols)
    const double* sill         # (4, rows, cols): the H a cell needs on each side before it spills over the crest
    const double* normal       # (4, rows, cols): the dam's unit normal at the X face (planes 0, 1) and Y face
                               # (2, 3) east and north of a cell, along the face's normal and along the face
    const double* reach        # (4, rows, cols): per side, how far the line lies from the cell's node along the
                               # link to that side (a fraction of the link; ``face_weight``)
    Py_ssize_t plane
    Py_ssize_t n_cols


cdef inline bint barrier_closed(const Dams* dm, Py_ssize_t i, int side) noexcept nogil:
    """Whether the face on ``side`` of cell i is a closed barrier now (False without dams: ``dm`` NULL)."""
    return dm != NULL and (dm.bar[i] & (1 << side)) != 0


cdef inline double _reach_across(const Dams* dm, Py_ssize_t i, int axis) noexcept nogil:
    """The least ``Dams.reach`` of cell i's closed dam faces on the sides across ``axis`` (north and south for
    the X faces, axis 0; east and west for the Y faces), 1 where it has none."""
    cdef int one = NORTH if axis == 0 else EAST, other = SOUTH if axis == 0 else WEST
    cdef double r = 1.0, f
    if barrier_closed(dm, i, one):
        r = dm.reach[one * dm.plane + i]
    if barrier_closed(dm, i, other):
        f = dm.reach[other * dm.plane + i]
        if f < r:
            r = f
    return r


cdef inline double face_weight(const Dams* dm, Py_ssize_t i, Py_ssize_t j, int axis) noexcept nogil:
    """The share of the open face between cells i and j (along ``axis``) that is open, beside a dam's staircase.

    Where a dam oblique to the grid closes a staircase of faces, the cells
    beside it are whole cells, but the line runs through them.  A flow along
    the line crosses the faces between those cells over only part of their
    width: a face of a cell whose closed dam face across the other axis is
    met by the line at ``reach`` of the link (``Dams.reach``) passes that
    share of what it would without the dam.  With the least reach of the
    face's two cells (1 without dams, or away from the line), a uniform flow
    along a straight line at any angle to the grid is steady: every cell
    beside the staircase passes on just what it receives.  The advective
    fluxes, the pressure's differences and the explicit laws' exchange across
    the face all take the weight, so what the flow's pressure does across the
    face matches the mass it moves (the rest of the face is a wall).
    """
    cdef double a, b
    if dm == NULL:
        return 1.0
    a = _reach_across(dm, i, axis)
    b = _reach_across(dm, j, axis)
    return a if a < b else b


cdef inline double above_crest(const Dams* dm, const double* H, Py_ssize_t i, int side) noexcept nogil:
    """The part of cell i's H above the crest of the dam on its ``side`` (0 below it, all of H above the face)."""
    cdef double h = H[i] - dm.sill[side * dm.plane + i]
    if h <= 0.0:
        return 0.0
    return h if h < H[i] else H[i]


cdef inline double across_dam(const Dams* dm, const double* H, Py_ssize_t i, Py_ssize_t j, int side,
                              double value) noexcept nogil:
    """H of the neighbour j on ``side`` of cell i as i's pressure sees it: ``value`` unless a dam stands there.

    Across an open dam the part of the cell's column below the crest leans
    on the dam (as on a wall: its own H) and only the parts above the crest
    meet: ``H_i - above_i + above_j`` (the hydrostatic reconstruction of
    Audusse et al. 2004 at the face).  A closed barrier is a wall and is
    tested apart (``barrier_closed``).
    """
    if dm == NULL or (dm.bar[i] & (DAM_BIT << side)) == 0:
        return value
    return H[i] - above_crest(dm, H, i, side) + above_crest(dm, H, j, (side + 2) % 4)


cdef inline int closed_dam_normals(const Dams* dm, Py_ssize_t i, double* nx, double* ny) noexcept nogil:
    """The dam's outward unit normals (``Dams.normal``) at the closed barriers beside cell i, into nx, ny (4 at most).

    Returns how many: 0 without dams.  A dam's wall is the line, not the
    faces under it, so what a closed face forbids is motion along the
    *dam's* normal there; flow along an oblique dam then slides along its
    staircase of faces as along a smooth wall instead of being stopped at
    each step.
    """
    cdef unsigned char b
    cdef Py_ssize_t p
    cdef int k = 0
    if dm == NULL:
        return 0
    b = dm.bar[i]
    p = dm.plane
    if b & (1 << EAST):
        nx[k], ny[k] = dm.normal[i], dm.normal[p + i]
        k += 1
    if b & (1 << WEST):
        nx[k], ny[k] = -dm.normal[i - 1], -dm.normal[p + i - 1]
        k += 1
    if b & (1 << NORTH):
        nx[k], ny[k] = dm.normal[3 * p + i], dm.normal[2 * p + i]
        k += 1
    if b & (1 << SOUTH):
        nx[k], ny[k] = -dm.normal[3 * p + i - dm.n_cols], -dm.normal[2 * p + i - dm.n_cols]
        k += 1
    return k


cdef inline (double, double) off_normal(double qx, double qy, double nx, double ny, double bx,
                                        double by) noexcept nogil:
    """The nearest vector to (qx, qy) in the bed metric ``G = I + b b^T`` with nothing across the unit normal n.

    ``q - (q . n) G^-1 n / (n . G^-1 n)``, with the bed slopes b_x, b_y: it
    never adds kinetic energy, which taking off the horizontal component
    along n could on a bed sloping obliquely to n.
    """
    cdef double bn = (bx * nx + by * ny) / (1.0 + bx * bx + by * by)
    cdef double gx = nx - bx * bn  # G^-1 n
    cdef double gy = ny - by * bn
    cdef double t = (qx * nx + qy * ny) / (nx * gx + ny * gy)
    return qx - t * gx, qy - t * gy


cdef inline bint outside(double ux, double uy, const double* nx, const double* ny, int k, double tol) noexcept nogil:
    """Whether (ux, uy) points along one of the k normals (nx, ny) by more than ``tol``."""
    cdef int j
    for j in range(k):
        if ux * nx[j] + uy * ny[j] > tol:
            return True
    return False


cdef inline (double, double) cone_projection(double ux, double uy, const double* nx, const double* ny, int k,
                                             double bx, double by) noexcept nogil:
    """The nearest vector (bed metric) to (ux, uy) that points along none of the k unit normals (nx, ny).

    The set is a cone with its apex at zero, so the nearest point is the
    vector itself, its projection onto one of the lines ``u . n = 0``
    (``off_normal``, along ``G^-1 n``), or zero: all of what the vector
    carries across the walls is taken up at once, also in a corner where
    two walls meet at an angle (projecting off one normal after the other
    can push it back across the first).
    """
    cdef double tol = 1e-12 * (fabs(ux) + fabs(uy))
    cdef double best, d, cx, cy, ox = 0.0, oy = 0.0
    cdef int j
    if not outside(ux, uy, nx, ny, k, tol):
        return ux, uy
    best = bed_dot(ux, uy, ux, uy, bx, by)
    for j in range(k):
        cx, cy = off_normal(ux, uy, nx[j], ny[j], bx, by)
        if not outside(cx, cy, nx, ny, k, tol):
            d = bed_dot(ux - cx, uy - cy, ux - cx, uy - cy, bx, by)
            if d < best:
                best, ox, oy = d, cx, cy
    return ox, oy


cdef inline int wall_normals(const Dams* dm, const signed char* status, Py_ssize_t n_cols, Py_ssize_t i, double* nx,
                             double* ny) noexcept nogil:
    """The outward unit normals of the walls beside cell i where a closed dam is one of them, into nx, ny (8 at most).

    The closed dams' normals (``closed_dam_normals``), then the grid's own
    walls (closed neighbours) along their axes.  Returns how many; 0 where
    no closed dam is beside the cell (the grid's walls alone are
    ``wall_reaction``'s).
    """
    cdef int k = closed_dam_normals(dm, i, nx, ny)
    if k == 0:
        return 0
    if status[i + 1] == WALL:
        nx[k], ny[k], k = 1.0, 0.0, k + 1
    if status[i - 1] == WALL:
        nx[k], ny[k], k = -1.0, 0.0, k + 1
    if status[i + n_cols] == WALL:
        nx[k], ny[k], k = 0.0, 1.0, k + 1
    if status[i - n_cols] == WALL:
        nx[k], ny[k], k = 0.0, -1.0, k + 1
    return k


cdef inline (double, double) barrier_reaction(double qx, double qy, const Dams* dm, const signed char* status,
                                              Py_ssize_t n_cols, Py_ssize_t i, double bx, double by) noexcept nogil:
    """``wall_reaction`` with the closed dams beside cell i: what (qx, qy) carries across any wall taken up.

    Where a closed dam is beside the cell, its walls (the dams' lines and
    the grid's closed neighbours, ``wall_normals``) take up together the
    nearest vector in the bed metric (``cone_projection``; ``bx``, ``by``
    the cell's bed slopes); elsewhere ``wall_reaction`` takes up the
    components into the grid's walls.
    """
    cdef double nx[8]
    cdef double ny[8]
    cdef int k = wall_normals(dm, status, n_cols, i, nx, ny)
    if k == 0:
        return wall_reaction(qx, qy, status, n_cols, i)
    return cone_projection(qx, qy, nx, ny, k, bx, by)


cdef inline Dams* dams_of(tuple dams, Dams* out) except? NULL:
    """``out`` filled from a solver's ``dams`` (barrier bytes, sills, normals, reach; ``FlowSolver.dams``), or NULL for None.

    The pointers stay valid while the caller holds ``dams``.
    """
    cdef const unsigned char[:, ::1] bar
    cdef const double[:, :, ::1] sill
    cdef const double[:, :, ::1] normal
    cdef const double[:, :, ::1] reach
    if dams is None:
        return NULL
    bar = dams[0]
    sill = dams[1]
    normal = dams[2]
    reach = dams[3]
    out.bar = &bar[0, 0]
    out.sill = &sill[0, 0, 0]
    out.normal = &normal[0, 0, 0]
    out.reach = &reach[0, 0, 0]
    out.plane = bar.shape[0] * bar.shape[1]
    out.n_cols = bar.shape[1]
    return out
