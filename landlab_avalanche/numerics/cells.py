"""Per-cell helpers of the numba kernels (the deviatoric exchange): velocity, bed products, spans.

The compiled (Cython) kernels have theirs in ``_bed.pxd`` and ``advection.pyx``.
"""
from numba import njit


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _u(Q, H, r, c):
    """Velocity component Q / H of a cell (m/s), 0 where it is dry.

    Velocities are not stored: every kernel divides where it needs them.
    """
    return Q[r, c] / H[r, c] if H[r, c] > 0.0 else 0.0


@njit(cache=True)
def _bed_dot(p_n, p_t, q_n, q_t, b_n, b_t):
    """Scalar product on the bed (metric G = I + b b^T) of two bed vectors given by horizontal components."""
    return p_n * q_n + p_t * q_t + (b_n * p_n + b_t * p_t) * (b_n * q_n + b_t * q_t)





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
