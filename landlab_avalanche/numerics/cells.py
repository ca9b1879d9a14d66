"""Per-cell vector helpers on the bed: velocity, bed metric products, the turn onto the bed, the walls' reaction."""
import numpy as np
from numba import njit

from .codes import CLOSED, CORE


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _u(Q, H, r, c):
    """Velocity component Q / H of a cell (m/s), 0 where it is dry.

    Velocities are not stored: every kernel divides where it needs them.
    """
    return Q[r, c] / H[r, c] if H[r, c] > 0.0 else 0.0


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _pxy(PXX, PYY, b_x, b_y, cos_beta, r, c):
    """p_XY of a cell from its p_XX and p_YY: g^XY 0.5 (K_X + K_Y) with K_X = p_XX / g^XX (weights > 0)."""
    cos2 = cos_beta[r, c] * cos_beta[r, c]
    bx = b_x[r, c]
    by = b_y[r, c]
    return -bx * by * cos2 * 0.5 * (PXX[r, c] / (1.0 - bx * bx * cos2) + PYY[r, c] / (1.0 - by * by * cos2))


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


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _neighbour(A, status, r, c, own):
    """Value of A at a neighbour; a wall or open boundary node mirrors the cell's own value."""
    return A[r, c] if status[r, c] == CORE else own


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
def _pair_span(spans, r, r1):
    """Columns [c0, c1) of the faces between rows r and r1 = r + 1: the union of their spans (one may be empty)."""
    a0, a1 = spans[r, 0], spans[r, 1]
    if r1 >= spans.shape[0]:
        return a0, a1
    b0, b1 = spans[r1, 0], spans[r1, 1]
    if a1 <= a0:
        return b0, b1
    if b1 <= b0:
        return a0, a1
    return min(a0, b0), max(a1, b1)
