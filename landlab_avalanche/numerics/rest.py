"""Rest and motion: which cells friction holds at the start of a sub-step (the rest rules)."""
from numba import njit

from ..physics.friction import basal_law
from .cells import _bed_dot, _bed_norm, _bed_pull, _into_walls_removed, _neighbour, _walls
from .codes import (
    AT_REST, B_X, B_Y, CORE, COS_BETA, IN_MOTION, MASS, MOMENTUM_X, MOMENTUM_Y, MOVING, P_XX, P_YY, PUSHED,
)


@njit(cache=True)
def rest_state(U, status, rest, box, spans):
    """``Start`` codes: AT_REST for a wet core cell with zero momentum, IN_MOTION for a moving one, 0 otherwise (see ``_difference``)."""
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            if status[r, c] != CORE or H[r, c] <= 0.0:
                rest[r, c] = 0
            elif QX[r, c] == 0.0 and QY[r, c] == 0.0:
                rest[r, c] = AT_REST
            else:
                rest[r, c] = IN_MOTION


@njit(cache=True, inline="always")  # array arguments, called from parallel loops: see _face_value
def _resting_drive(H, PXX, PYY, status, b_x, b_y, cos_beta, g, k_lo, k_hi, r, c, dx, dy):
    """Largest driving force (per unit horizontal area, m2/s2) on a cell at rest, pressure and gravity.

    The pressure pushes a cell along an axis with its surface slope there:
    the centred difference, ``p H (H_west - H_east) / dx`` (as the flux
    stages apply it; one-sided from the inside at a wall), except at a crest
    along that axis (the cell higher than both neighbours), where the
    centred difference vanishes and the mass is pushed down either side with
    its one-sided slope, ``2 p H (H - H_neighbour) / dx``.  The drive is the
    largest, over the choices of one push per axis (at a peak, a crest along
    both axes, one push at a time), of the force that remains after the
    walls beside the cell have taken what leans on them
    (``_wall_reaction``) and after the material has taken the lateral
    stress that suits it best: at rest the earth-pressure coefficient may lie
    anywhere between ``k_lo`` (active) and ``k_hi`` (passive), 1 for the
    hydrostatic law (``_least_drive``).  So a hair-thin margin cell feels
    the slope of the heap it lies against, the tip of a heap its surface
    slope, a spike of deposited mass collapses unless its active push is
    held, and a wedge on a bed steeper than delta that thickens toward a
    wall or a deposit below it is held.
    """
    h = H[r, c]
    bx = b_x[r, c]
    by = b_y[r, c]
    pull = _bed_pull(h, g, cos_beta[r, c])
    gx = pull * bx
    gy = pull * by
    two_h = 2.0 * h
    east = two_h * PXX[r, c] * (h - _neighbour(H, status, r, c + 1, h)) / dx  # pushes toward each neighbour
    west = two_h * PXX[r, c] * (h - _neighbour(H, status, r, c - 1, h)) / dx
    north = two_h * PYY[r, c] * (h - _neighbour(H, status, r + 1, c, h)) / dy
    south = two_h * PYY[r, c] * (h - _neighbour(H, status, r - 1, c, h)) / dy
    walls = _walls(status, r, c)
    # at a wall the surface continues its slope from the inside (as in ``_difference``)
    if walls[0] and not walls[1]:
        east = -west
    elif walls[1] and not walls[0]:
        west = -east
    if walls[2] and not walls[3]:
        north = -south
    elif walls[3] and not walls[2]:
        south = -north
    crest_x = east > 0.0 and west > 0.0
    crest_y = north > 0.0 and south > 0.0
    if crest_x and crest_y:
        return max(
            max(_least_drive(gx, gy, east, 0.0, k_lo, k_hi, bx, by, walls),
                _least_drive(gx, gy, -west, 0.0, k_lo, k_hi, bx, by, walls)),
            max(_least_drive(gx, gy, 0.0, north, k_lo, k_hi, bx, by, walls),
                _least_drive(gx, gy, 0.0, -south, k_lo, k_hi, bx, by, walls)),
        )
    fx0 = fx1 = 0.5 * (east - west)
    fy0 = fy1 = 0.5 * (north - south)
    if crest_x:
        fx0, fx1 = east, -west
    if crest_y:
        fy0, fy1 = north, -south
    return max(
        _least_drive(gx, gy, fx0, fy0, k_lo, k_hi, bx, by, walls),
        _least_drive(gx, gy, fx1, fy1, k_lo, k_hi, bx, by, walls),
    )


@njit(cache=True)
def _least_drive(gx, gy, fx, fy, k_lo, k_hi, bx, by, walls):
    """Least bed-metric magnitude of gravity (gx, gy) plus K times the push (fx, fy) at K = 1, K in [k_lo, k_hi].

    Each candidate force is taken after the walls beside the cell
    (``walls``: closed east, west, north, south; see ``_wall_reaction``).
    The candidates are the two bounds, K = 1 if it lies between them, and
    the K that minimises the magnitude without the walls.
    """
    fz = bx * fx + by * fy
    gz = bx * gx + by * gy
    ff = fx * fx + fy * fy + fz * fz
    best = _held_norm(gx + k_lo * fx, gy + k_lo * fy, bx, by, walls)
    best = min(best, _held_norm(gx + k_hi * fx, gy + k_hi * fy, bx, by, walls))
    if k_lo < 1.0 < k_hi:
        best = min(best, _held_norm(gx + fx, gy + fy, bx, by, walls))
    if ff > 0.0:
        k = min(max(-(gx * fx + gy * fy + gz * fz) / ff, k_lo), k_hi)
        best = min(best, _held_norm(gx + k * fx, gy + k * fy, bx, by, walls))
    return best


@njit(cache=True)
def _held_norm(fx, fy, bx, by, walls):
    """Bed-metric magnitude of a force on a cell at rest once the walls beside it have taken their part."""
    fx, fy = _into_walls_removed(fx, fy, walls)
    return _bed_norm(fx, fy, bx, by)


@njit(cache=True, error_model="numpy")  # serial: in parallel it gains nothing at 5 m and costs 2 s of compilation
def classify_motion(U, U0, T, status, moving, law, P, g, k_lo, k_hi, thin_layer, dt, dx, dy, box, spans):
    """The state of motion of every cell at the start of a sub-step of ``dt`` seconds.

    ``moving`` is MOVING for a wet cell that has momentum or whose driving force
    at rest (gravity, pressure and the walls' reaction, ``_resting_drive``)
    exceeds what friction can hold, PUSHED for a resting or dry cell next to a
    moving one (it takes up the mass and momentum that reach it), and 0 for a
    cell at rest among cells at rest, whose momentum stays exactly zero.

    Two rules end motion.  A film thinner than ``thin_layer`` (m) is
    deposited: its momentum is zeroed and it gives no mass (it still takes
    up what flows into it).  A moving cell that friction could hold at rest
    stops (its momentum is zeroed) if its speed is what friction less the
    drive takes away within ``dt``, or if its velocity has turned against
    the one it had at the start of the previous sub-step (``QX0``, ``QY0``;
    zeros where unknown): it has passed through zero speed, where friction
    holds it.  (The sub-step applies friction with gravity alone, split from
    the pressure of the flux stages; on a bed steeper than delta a cell held
    by the pressure of the deposit below it would otherwise never reach
    exactly zero speed, but swing about it.)
    """
    H, QX, QY = U[MASS], U[MOMENTUM_X], U[MOMENTUM_Y]
    QX0, QY0 = U0[MOMENTUM_X], U0[MOMENTUM_Y]
    b_x, b_y, cos_beta, PXX, PYY = T[B_X], T[B_Y], T[COS_BETA], T[P_XX], T[P_YY]
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            if status[r, c] != CORE:
                moving[r, c] = 0
                continue
            big_h = H[r, c]
            h = big_h * cos_beta[r, c]
            if big_h <= 0.0 or h < thin_layer:
                QX[r, c] = 0.0
                QY[r, c] = 0.0
                moving[r, c] = 0
                continue
            hold = basal_law(law, P, r, c, h, 0.0, g, g * cos_beta[r, c])[0] * big_h  # per horizontal area, as the drive
            momentum = _bed_norm(QX[r, c], QY[r, c], b_x[r, c], b_y[r, c])
            if momentum > dt * hold:  # too fast for friction to stop within the step
                moving[r, c] = MOVING
                continue
            drive = _resting_drive(H, PXX, PYY, status, b_x, b_y, cos_beta, g, k_lo, k_hi, r, c, dx, dy)
            bx = b_x[r, c]
            by = b_y[r, c]
            turned = _bed_dot(QX[r, c], QY[r, c], QX0[r, c], QY0[r, c], bx, by) < 0.0
            if drive > hold:
                moving[r, c] = MOVING
            elif momentum > dt * (hold - drive) and not turned:
                moving[r, c] = MOVING
            else:
                QX[r, c] = 0.0
                QY[r, c] = 0.0
                moving[r, c] = 0
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            if status[r, c] == CORE and moving[r, c] == 0 and (
                moving[r, c + 1] == MOVING or moving[r, c - 1] == MOVING
                or moving[r + 1, c] == MOVING or moving[r - 1, c] == MOVING
            ):
                moving[r, c] = PUSHED
