# cython: language_level=3
"""Limited second-order (MUSCL) reconstruction of cell values to faces, keeping h >= 0.

Each cell value q_i is extended to its faces as ``q_i -+ s_i / 2`` with the
generalized minmod slope

    s_i = minmod(theta (q_i - q_{i-1}), (q_{i+1} - q_{i-1}) / 2, theta (q_{i+1} - q_i)),

``1 <= theta <= 2`` (theta = 1 is minmod, 2 is the monotonized central limiter).
Face values then lie between the neighbouring cell values, so a non-negative
thickness stays non-negative at faces.  Next to a wall or an open boundary,
and for velocities next to a dry cell, the slope is zero (first order there).
"""

#: Limiter parameter theta of the generalized minmod slope.
LIMITER_THETA = limiter_theta()
