"""The wet region the kernels work on, and the CFL rate of the state."""
import numpy as np
from numba import njit

from .codes import CORE, COS_BETA, MASS, MOMENTUM_X, MOMENTUM_Y, P_XX, P_YY, WET_HALO


@njit(cache=True)
def track_wet_region(U, T, status, moving, rest, FX, FY, g, k_sup, cfl, dx, dy, box, spans, row_wet):
    """Fit the region the kernels work on to the wet core cells plus ``WET_HALO`` cells; (any wet, CFL rate).

    The region is a span of columns ``spans[r] = [c0, c1)`` for each row r
    of ``box`` = [r0, r1, c0, c1) (its rows, and the columns the spans
    reach): the cells within ``WET_HALO`` cells (along rows, columns and
    diagonals) of a wet cell.  The kernels loop over the spans only, so their
    cost follows the cells the flow covers, whatever its direction across
    the grid (a bounding box would hold a diagonal path's whole square).
    Rows of the box without a span hold the empty span (0, 0).  Only the
    current region is scanned: within a step no mass leaves it.  Cells that
    drop out of the region are dry; their state of motion and face fluxes
    are cleared so that nothing stale is read from outside it later.
    ``row_wet`` (rows, 2) is scratch.  The same pass over the wet cells
    gives ``cfl_rate`` of the state (arguments as there), which the
    sub-step needs next.
    """
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    cos_beta, PXX, PYY = T[COS_BETA], T[P_XX], T[P_YY]
    n_rows, n_cols = H.shape
    r_lo, r_hi = n_rows, -1
    rate = 0.0
    cos_min = 1.0
    old_r0, old_r1 = box[0], box[1]
    for r in range(old_r0, old_r1):  # the wet columns of each row
        lo, hi = n_cols, -1
        for c in range(spans[r, 0], spans[r, 1]):
            if H[r, c] > 0.0 and status[r, c] == CORE:
                lo = min(lo, c)
                hi = max(hi, c)
                rate = max(rate, _wave_rate(H[r, c], QX[r, c], QY[r, c], PXX[r, c], PYY[r, c], k_sup, dx, dy))
                cos_min = min(cos_min, cos_beta[r, c])
        row_wet[r, 0] = lo
        row_wet[r, 1] = hi
        if hi >= 0:
            r_lo = min(r_lo, r)
            r_hi = max(r_hi, r)
    if r_hi < 0:
        n0, n1 = 0, 0
    else:
        rate = max(rate, _acceleration_rate(cos_min, g, cfl, dx, dy))
        n0, n1 = max(r_lo - WET_HALO, 0), min(r_hi + 1 + WET_HALO, n_rows)
    c_min, c_max = n_cols, 0
    for r in range(min(old_r0, n0) if n1 > n0 else old_r0, max(old_r1, n1)):
        new0, new1 = 0, 0
        if n0 <= r < n1:  # the wet columns of the rows within WET_HALO, widened by WET_HALO
            lo, hi = n_cols, -1
            for k in range(max(r - WET_HALO, old_r0), min(r + WET_HALO + 1, old_r1)):
                if row_wet[k, 1] >= 0:
                    lo = min(lo, row_wet[k, 0])
                    hi = max(hi, row_wet[k, 1])
            if hi >= 0:
                new0, new1 = max(lo - WET_HALO, 0), min(hi + 1 + WET_HALO, n_cols)
                c_min = min(c_min, new0)
                c_max = max(c_max, new1)
        if old_r0 <= r < old_r1:  # clear the cells that leave the region
            for c in range(spans[r, 0], spans[r, 1]):
                if new0 <= c < new1:
                    continue
                moving[r, c] = 0
                rest[r, c] = 0
                for k in range(FX.shape[0]):
                    if c < n_cols - 1:
                        FX[k, r, c] = 0.0
                    if c > 0:
                        FX[k, r, c - 1] = 0.0
                    if r < n_rows - 1:
                        FY[k, r, c] = 0.0
                    if r > 0:
                        FY[k, r - 1, c] = 0.0
        spans[r, 0] = new0
        spans[r, 1] = new1
    box[0], box[1] = n0, n1
    box[2], box[3] = (c_min, c_max) if n1 > n0 else (0, 0)
    return r_hi >= 0, rate


@njit(cache=True)
def cfl_rate(U, T, status, g, k_sup, cfl, dx, dy, box, spans):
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
        for c in range(spans[r, 0], spans[r, 1]):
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
