"""The hydrostatic pressure force of a cell from its surface slopes (the K = 1 part of the earth pressure)."""
from numba import njit

from .cells import _neighbour, _pxy
from .codes import AT_REST, CLOSED, CORE, IN_MOTION


@njit(cache=True, inline="always")  # array arguments: see _face_value
def _difference(A, status, rest, r, c, rm, cm, rp, cp, d):
    """d A / d(axis) at a cell from its neighbours (rm, cm) and (rp, cp), spacing ``d``.

    Centred, except at a rest-motion interface along the axis (one
    neighbour at rest, ``rest == AT_REST``, the other moving, ``rest == IN_MOTION``) where
    the resting neighbour is lower than the cell: there it is one-sided toward
    the moving neighbour, so the resting side's face neither holds a crest
    that has formed against released mass nor pulls the mass released next
    to it.  A resting neighbour that is higher (a deposit that flow runs
    into) keeps the centred difference: it pushes back on the flow arriving
    at the shock, which otherwise overfills the cells as they stop and
    leaves one-cell notches in the deposit.
    """
    own = A[r, c]
    closed_m = status[rm, cm] == CLOSED
    closed_p = status[rp, cp] == CLOSED
    if closed_m != closed_p:  # one-sided from the inside at a wall
        return (A[rp, cp] - own) / d if closed_m and status[rp, cp] == CORE else (
            (own - A[rm, cm]) / d if closed_p and status[rm, cm] == CORE else 0.0
        )
    a_m = _neighbour(A, status, rm, cm, own)
    a_p = _neighbour(A, status, rp, cp, own)
    s_m = rest[rm, cm] if status[rm, cm] == CORE else 0
    s_p = rest[rp, cp] if status[rp, cp] == CORE else 0
    if s_m == AT_REST and s_p == IN_MOTION and a_m < own:
        return (a_p - own) / d
    if s_m == IN_MOTION and s_p == AT_REST and a_p < own:
        return (own - a_m) / d
    return (a_p - a_m) / (2.0 * d)


@njit(cache=True, inline="always")  # array arguments, called from parallel loops: see _face_value
def pressure_force(H, PXX, PYY, b_x, b_y, cos_beta, status, rest, r, c, dx, dy):
    """Horizontal components of the pressure force -d_j P^ij on a cell (m2/s2), P^ij = p_ij H^2.

    Written as ``-(2 p_ij H d_j H + H^2 d_j p_ij)`` with centred differences:
    the force per unit mass is then bounded by the discrete surface slope, so
    a hair-thin margin cell is not pushed with the weight of its thick
    neighbour (a heap below repose stays at rest), while a thin cell against a
    thick deposit is held back by it.  On a closed pile with constant K the
    forces sum to zero exactly.

    The coefficients are those at K = 1 (0 without lateral pressure): the
    deviatoric part ``(K - 1)`` of a law whose K varies acts on the faces
    (``deviatoric_exchange``).
    """
    h = H[r, c]
    pxy = _pxy(PXX, PYY, b_x, b_y, cos_beta, r, c)
    dh_x = _difference(H, status, rest, r, c, r, c - 1, r, c + 1, dx)
    dh_y = _difference(H, status, rest, r, c, r - 1, c, r + 1, c, dy)
    pxx = PXX[r, c]
    pyy = PYY[r, c]
    pxx_e = _neighbour(PXX, status, r, c + 1, pxx)
    pxx_w = _neighbour(PXX, status, r, c - 1, pxx)
    pyy_n = _neighbour(PYY, status, r + 1, c, pyy)
    pyy_s = _neighbour(PYY, status, r - 1, c, pyy)
    dpxx_x = (pxx_e - pxx_w) / (2.0 * dx)
    pxy_e = _pxy(PXX, PYY, b_x, b_y, cos_beta, r, c + 1) if status[r, c + 1] == CORE else pxy
    pxy_w = _pxy(PXX, PYY, b_x, b_y, cos_beta, r, c - 1) if status[r, c - 1] == CORE else pxy
    pxy_n = _pxy(PXX, PYY, b_x, b_y, cos_beta, r + 1, c) if status[r + 1, c] == CORE else pxy
    pxy_s = _pxy(PXX, PYY, b_x, b_y, cos_beta, r - 1, c) if status[r - 1, c] == CORE else pxy
    dpxy_x = (pxy_e - pxy_w) / (2.0 * dx)
    dpxy_y = (pxy_n - pxy_s) / (2.0 * dy)
    dpyy_y = (pyy_n - pyy_s) / (2.0 * dy)
    fx = -(2.0 * h * (pxx * dh_x + pxy * dh_y) + h * h * (dpxx_x + dpxy_y))
    fy = -(2.0 * h * (pxy * dh_x + pyy * dh_y) + h * h * (dpxy_x + dpyy_y))
    return fx, fy
