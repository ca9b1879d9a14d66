"""Operations on the whole state: saving and averaging stages, the thin-layer rule, sums, peaks, field sync."""
import numpy as np
from numba import njit

from .cells import _bed_norm
from .codes import B_X, B_Y, CORE, COS_BETA, MASS, MOMENTUM_X, MOMENTUM_Y


@njit(cache=True)
def save_state(U, U0, box, spans):
    """Copy the state of the cells in ``box`` (the start of a Heun step)."""
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    H0, QX0, QY0 = U0[MASS], U0[MOMENTUM_X], U0[MOMENTUM_Y]
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            H0[r, c] = H[r, c]
            QX0[r, c] = QX[r, c]
            QY0[r, c] = QY[r, c]


@njit(cache=True)
def heun_average(U, U0, status, box, spans):
    """Second-order SSP Runge-Kutta combination U = (U0 + U) / 2 on core cells."""
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    H0, QX0, QY0 = U0[MASS], U0[MOMENTUM_X], U0[MOMENTUM_Y]
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            if status[r, c] == CORE:
                H[r, c] = 0.5 * (H0[r, c] + H[r, c])
                QX[r, c] = 0.5 * (QX0[r, c] + QX[r, c])
                QY[r, c] = 0.5 * (QY0[r, c] + QY[r, c])


@njit(cache=True)
def any_momentum(U, box, spans):
    """True if any cell in ``box`` has momentum (the flow has not stopped)."""
    QX, QY = U[MOMENTUM_X], U[MOMENTUM_Y]
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            if QX[r, c] != 0.0 or QY[r, c] != 0.0:
                return True
    return False


@njit(cache=True)
def fields_in_sync(h, u, v, U, T):
    """True if the fields h, u, v (2-D views) are exactly what the state H, Q gives.

    The component writes h = H cos(beta) and u = Q / H after each call; any
    other value means a user or another component changed a field, and the
    state must be read back from the fields.  (Keeping copies of the fields
    instead would cost three arrays.)
    """
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    cos_beta = T[COS_BETA]
    n_rows, n_cols = H.shape
    for r in range(n_rows):
        for c in range(n_cols):
            big_h = H[r, c]
            if h[r, c] != big_h * cos_beta[r, c]:
                return False
            if big_h > 0.0:
                if u[r, c] != QX[r, c] / big_h or v[r, c] != QY[r, c] / big_h:
                    return False
            elif u[r, c] != 0.0 or v[r, c] != 0.0:
                return False
    return True


@njit(cache=True)
def checksum(z):
    """A 64-bit FNV-1a hash of the bit patterns of a float64 array (detects a changed DEM)."""
    bits = z.ravel().view(np.uint64)
    value = np.uint64(14695981039346656037)
    prime = np.uint64(1099511628211)
    for i in range(bits.size):
        value = (value ^ bits[i]) * prime
    return value


@njit(cache=True)
def zero_thin_layers(U, T, status, thin_layer, box, spans):
    """Below the thin-layer depth (and outside the core) the momentum, hence the velocity, is zero.

    Returns True if it zeroed any momentum (the CFL rate may then have changed).
    """
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    cos_beta = T[COS_BETA]
    changed = False
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            if status[r, c] != CORE or H[r, c] * cos_beta[r, c] < thin_layer or H[r, c] <= 0.0:
                if QX[r, c] != 0.0 or QY[r, c] != 0.0:
                    changed = True
                QX[r, c] = 0.0
                QY[r, c] = 0.0
    return changed


@njit(cache=True)
def momentum_energy(U, T, status, box, spans):
    """Sum over wet core cells of H |u|^2 (m3/s2 per unit area), |u| the bed-parallel speed."""
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    b_x, b_y = T[B_X], T[B_Y]
    total = 0.0
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            if status[r, c] == CORE and H[r, c] > 0.0:
                total += _bed_norm(QX[r, c], QY[r, c], b_x[r, c], b_y[r, c]) ** 2 / H[r, c]
    return total


@njit(cache=True)
def update_peaks(U, T, status, density, threshold, time, max_h, max_speed, max_pressure, arrival, box, spans):
    """Raise the peak thickness (m), speed (m/s) and dynamic pressure rho |u|^2 (Pa) where exceeded.

    Speed and pressure count only where the thickness is at least ``threshold`` (m);
    so does the first arrival: ``arrival`` (s) takes ``time`` where it is still NaN.
    """
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    b_x, b_y, cos_beta = T[B_X], T[B_Y], T[COS_BETA]
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            if status[r, c] != CORE or H[r, c] <= 0.0:
                continue
            h = H[r, c] * cos_beta[r, c]
            ux = QX[r, c] / H[r, c]
            uy = QY[r, c] / H[r, c]
            uz = b_x[r, c] * ux + b_y[r, c] * uy
            speed2 = ux * ux + uy * uy + uz * uz
            if h > max_h[r, c]:
                max_h[r, c] = h
            if h < threshold:
                continue
            if np.isnan(arrival[r, c]):
                arrival[r, c] = time
            if speed2 > max_speed[r, c] * max_speed[r, c]:
                max_speed[r, c] = np.sqrt(speed2)
            if density * speed2 > max_pressure[r, c]:
                max_pressure[r, c] = density * speed2
