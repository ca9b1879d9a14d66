"""The wet region the kernels work on, and the CFL rate of the state."""
import numpy as np
from numba import njit

from .codes import CORE, COS_BETA, MASS, MOMENTUM_X, MOMENTUM_Y, P_XX, P_YY, WET_HALO


@njit(cache=True)
def track_wet_region(U, T, status, moving, FX, FY, g, k_sup, cfl, dx, dy, box):
    """Fit ``box`` = [r0, r1, c0, c1) to the wet core cells plus ``WET_HALO`` cells; (any wet, CFL rate).

    The kernels loop over the box only, so their cost follows the area the
    flow covers, not the grid.  Only the current box is scanned: within a
    step no mass leaves it.  Cells that drop out of the box are dry; their
    state of motion and face fluxes are cleared so that nothing
    stale is read from outside the box later.  The same pass over the wet
    cells gives ``cfl_rate`` of the state (arguments as there), which the
    sub-step needs next.
    """
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    cos_beta, PXX, PYY = T[COS_BETA], T[P_XX], T[P_YY]
    n_rows, n_cols = H.shape
    r_lo, r_hi, c_lo, c_hi = n_rows, -1, n_cols, -1
    rate = 0.0
    cos_min = 1.0
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if H[r, c] > 0.0 and status[r, c] == CORE:
                r_lo = min(r_lo, r)
                r_hi = max(r_hi, r)
                c_lo = min(c_lo, c)
                c_hi = max(c_hi, c)
                rate = max(rate, _wave_rate(H[r, c], QX[r, c], QY[r, c], PXX[r, c], PYY[r, c], k_sup, dx, dy))
                cos_min = min(cos_min, cos_beta[r, c])
    if r_hi < 0:
        n0, n1, n2, n3 = 0, 0, 0, 0
    else:
        rate = max(rate, _acceleration_rate(cos_min, g, cfl, dx, dy))
        n0, n1 = max(r_lo - WET_HALO, 0), min(r_hi + 1 + WET_HALO, n_rows)
        n2, n3 = max(c_lo - WET_HALO, 0), min(c_hi + 1 + WET_HALO, n_cols)
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if n0 <= r < n1 and n2 <= c < n3:
                continue
            moving[r, c] = 0
            for k in range(FX.shape[0]):
                if c < n_cols - 1:
                    FX[k, r, c] = 0.0
                if c > 0:
                    FX[k, r, c - 1] = 0.0
                if r < n_rows - 1:
                    FY[k, r, c] = 0.0
                if r > 0:
                    FY[k, r - 1, c] = 0.0
    box[0], box[1], box[2], box[3] = n0, n1, n2, n3
    return r_hi >= 0, rate


@njit(cache=True)
def cfl_rate(U, T, status, g, k_sup, cfl, dx, dy, box):
    """Rate (1/s) whose inverse times ``cfl`` is the stable step, over wet core cells.

    The larger of the wave-speed rate ``(|u^X| + c_X) / dX + (|u^Y| + c_Y) / dY``
    and the acceleration rate ``sqrt(cfl * g sin(beta) / min(dX, dY))``, which
    keeps a mass starting from rest (or without pressure waves) from crossing
    more than a fraction ``cfl`` of a cell in one step.

    The pressure wave speeds ``c_X = sqrt(2 k_sup p_XX H)`` take K = ``k_sup``,
    the largest value the earth-pressure law can reach, times the cells'
    coefficients at K = 1 (``PXX``, ``PYY``), not the cell's current K: with a
    small strain-rate regularisation K switches between its active and
    passive values (a factor of about 20) from one stage to the next, and a
    step sized by the active K is then unstable.  The step therefore needs
    no evaluation of the law, only the velocities.
    """
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    cos_beta, PXX, PYY = T[COS_BETA], T[P_XX], T[P_YY]
    rate = 0.0
    cos_min = 1.0
    wet = False
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if status[r, c] == CORE and H[r, c] > 0.0:
                rate = max(rate, _wave_rate(H[r, c], QX[r, c], QY[r, c], PXX[r, c], PYY[r, c], k_sup, dx, dy))
                cos_min = min(cos_min, cos_beta[r, c])
                wet = True
    return max(rate, _acceleration_rate(cos_min, g, cfl, dx, dy)) if wet else rate


@njit(cache=True)
def _wave_rate(h, qx, qy, pxx, pyy, k_sup, dx, dy):
    """Wave-speed rate ``(|u^X| + c_X) / dX + (|u^Y| + c_Y) / dY`` of one wet cell (1/s)."""
    ax = abs(qx / h) + np.sqrt(2.0 * k_sup * pxx * h)
    ay = abs(qy / h) + np.sqrt(2.0 * k_sup * pyy * h)
    return ax / dx + ay / dy


@njit(cache=True)
def _acceleration_rate(cos_beta, g, cfl, dx, dy):
    """Acceleration rate ``sqrt(cfl * g sin(beta) / min(dX, dY))`` (1/s).

    It grows with the slope, so the steepest wet cell (smallest cos(beta))
    gives the largest over the wet cells, to the last bit.
    """
    sin_beta = np.sqrt(max(1.0 - cos_beta * cos_beta, 0.0))
    return np.sqrt(cfl * g * sin_beta / min(dx, dy))
