"""Limited second-order (MUSCL) reconstruction of cell values to faces, keeping h >= 0.

Each cell value q_i is extended to its faces as ``q_i -+ s_i / 2`` with the
generalized minmod slope

    s_i = minmod(theta (q_i - q_{i-1}), (q_{i+1} - q_{i-1}) / 2, theta (q_{i+1} - q_i)),

``1 <= theta <= 2`` (theta = 1 is minmod, 2 is the monotonized central limiter).
Face values then lie between the neighbouring cell values, so a non-negative
thickness stays non-negative at faces.  Next to a wall or an open boundary,
and for velocities next to a dry cell, the slope is zero (first order there).
"""
from numba import njit

#: Limiter parameter theta of the generalized minmod slope.
LIMITER_THETA = 1.5


@njit(cache=True)
def minmod3(a, b, c):
    """Smallest-magnitude argument when all three share a sign, else 0."""
    if a > 0.0 and b > 0.0 and c > 0.0:
        return min(a, min(b, c))
    if a < 0.0 and b < 0.0 and c < 0.0:
        return max(a, max(b, c))
    return 0.0


@njit(cache=True)
def limited_slope(q_minus, q_center, q_plus):
    """Generalized minmod slope (per cell, not per metre) of three consecutive values."""
    return minmod3(
        LIMITER_THETA * (q_center - q_minus),
        0.5 * (q_plus - q_minus),
        LIMITER_THETA * (q_plus - q_center),
    )
