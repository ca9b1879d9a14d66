"""Per-cell helpers of the numba kernels (the exchange and its pressure): velocity, bed products, neighbours, spans.

The compiled (Cython) kernels have theirs in ``_bed.pxd`` and ``advection.pyx``.
"""
from numba import njit

from .codes import CORE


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





@njit(cache=True, inline="always")  # array arguments: see _face_value
def _neighbour(A, status, r, c, own):
    """Value of A at a neighbour; a wall or open boundary node mirrors the cell's own value."""
    return A[r, c] if status[r, c] == CORE else own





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
