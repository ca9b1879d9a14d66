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


REST = int(Motion.REST)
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


class FacePart(IntEnum):
    """The parts of the packed face arrays of the plastic solve (``plastic.plastic_solve``), one plane each.

    S_*: the face's stress tensor (kept between stages: the warm start), Z_*:
    the projected gradient step, Y_*: FISTA's extrapolated point, all in the
    face's orthonormal bed frame (m3/s2, deviatoric pressure per unit length
    over density); HINT: where the face's yield-set searches start (their
    last answer, an index of the table, kept with the stress: the
    projection's nearest point's and the support point's); TN_*/TT_*: the
    face's traction on the velocities' normal and tangential derivatives; STEP: its FISTA step; SCALE: 0.5 g cos^2(beta) H_f^2
    (the yield set's scale, m3/s2); WEIGHT: its share of the cell area (-);
    A_*, E_*: the face's bed frame (E, rows e1, e2) and E G (G the bed metric),
    fixed by the terrain.
    """

    S_XX = 0
    S_YY = 1
    S_XY = 2
    HINT = 3
    Z_XX = 4
    Z_YY = 5
    Z_XY = 6
    Y_XX = 7
    Y_YY = 8
    Y_XY = 9
    TN_X = 10
    TN_Y = 11
    TT_X = 12
    TT_Y = 13
    STEP = 14
    SCALE = 15
    WEIGHT = 16
    A_11 = 17
    A_12 = 18
    A_21 = 19
    A_22 = 20
    E_11 = 21
    E_12 = 22
    E_21 = 23
    E_22 = 24


class CellPart(IntEnum):
    """The parts of the packed cell arrays of the plastic solve, one plane each (velocities m/s, loads m3/s2).

    USTAR_*: the velocity after the explicit stage; VS_*: the velocity the
    current stress gives; VZ_*: the one the trial stress gives; UY_*: the
    velocity at FISTA's extrapolated point (after the walls); LX_*, LY_*: half
    the tangential tractions of the cell's X and Y faces (the adjoint's
    tangential loads); RHO: the sum of the stencil weights into the cell
    (the Gershgorin bound of the step sizes).
    """

    USTAR_X = 0
    USTAR_Y = 1
    VS_X = 2
    VS_Y = 3
    VZ_X = 4
    VZ_Y = 5
    UY_X = 6
    UY_Y = 7
    LX_X = 8
    LX_Y = 9
    LY_X = 10
    LY_Y = 11
    RHO = 12
