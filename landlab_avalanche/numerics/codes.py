"""Named codes of the scheme: node states (Landlab's NodeStatus), states of motion, and the parts of the state."""
from enum import IntEnum

from landlab.grid.nodestatus import NodeStatus

#: Landlab's node states as the kernels test them (compile-time constants):
#: core nodes are cells of the flow, closed nodes are walls, every other
#: state (fixed value, fixed gradient) is an open boundary that mass may leave by.
CORE = int(NodeStatus.CORE)
CLOSED = int(NodeStatus.CLOSED)


class Motion(IntEnum):
    """State of motion of a cell for the stages of one sub-step (``rest.classify_motion``).

    REST: held by friction, its momentum stays exactly zero and it gives no
    mass; PUSHED: at rest next to a moving cell, it may take up momentum;
    MOVING: it moves.
    """

    REST = 0
    PUSHED = 1
    MOVING = 2


class Start(IntEnum):
    """A cell at the start of a sub-step, before gravity acts (``rest.rest_state``; ``pressure._difference`` reads it).

    NONE: dry or not a core cell; AT_REST: wet with zero momentum; IN_MOTION: wet with momentum.
    """

    NONE = 0
    AT_REST = 1
    IN_MOTION = 2


class Part(IntEnum):
    """The parts of the packed state ``U`` (``U[MASS]`` is H = h / cos(beta), m; the momenta H u^X, H u^Y, m2/s)."""

    MASS = 0
    MOMENTUM_X = 1
    MOMENTUM_Y = 2


PUSHED = int(Motion.PUSHED)
MOVING = int(Motion.MOVING)
AT_REST = int(Start.AT_REST)
IN_MOTION = int(Start.IN_MOTION)

#: Cells of dry ground kept around the wet region: mass travels at most one
#: cell per flux stage (CFL <= 0.5), two per step, and the stencils reach one more.
WET_HALO = 3


class Terrain(IntEnum):
    """The parts of the packed terrain ``T``: bed gradient b_X, b_Y (-), cos(beta) (-), pressure coefficients p_XX, p_YY (m/s2)."""

    B_X = 0
    B_Y = 1
    COS_BETA = 2
    P_XX = 3
    P_YY = 4


MASS, MOMENTUM_X, MOMENTUM_Y = int(Part.MASS), int(Part.MOMENTUM_X), int(Part.MOMENTUM_Y)
B_X, B_Y, COS_BETA, P_XX, P_YY = (int(t) for t in Terrain)
