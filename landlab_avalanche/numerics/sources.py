"""Gravity, basal friction (with curvature) and entrainment over a time step, with the mass held fixed."""
from numba import njit, prange

from ..physics.friction import basal_law, reduced_speed
from .cells import _bed_norm, _bed_pull, _wall_reaction
from .codes import B_X, B_Y, CORE, COS_BETA, MASS, MOMENTUM_X, MOMENTUM_Y, MOVING


@njit(cache=True, parallel=True)
def apply_sources_and_friction(U, T, C, status, moving, law, P, g, curvature, thin_layer, dt, box, spans):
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
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    b_x, b_y, cos_beta = T[B_X], T[B_Y], T[COS_BETA]
    b_xx, b_xy, b_yy = C[0], C[1], C[2]
    for r in prange(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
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


@njit(cache=True)
def entrain(U, T, status, erodible, coefficient, thin_layer, dt, box, spans):
    """Take up erodible bed material at the rate k_e |u| (m/s of bed-normal thickness) over ``dt``.

    Never more than the erodible thickness there; the entrained mass joins
    the flow at rest, so the momentum Q is unchanged and the flow slows.
    Returns the entrained volume per unit horizontal cell area, summed (m).
    """
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    b_x, b_y, cos_beta = T[B_X], T[B_Y], T[COS_BETA]
    total = 0.0
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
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
