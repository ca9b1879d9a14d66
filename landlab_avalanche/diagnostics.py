"""What a flow holds, from the state of its solver: volumes, centre of mass, kinetic energy, slope angles.

:class:`~landlab_avalanche.AvalancheFlow`'s properties (:attr:`volume`,
:attr:`flowing_volume`, :attr:`centre_of_mass`, :attr:`kinetic_energy`,
:attr:`slope_angle_x`, :attr:`slope_angle_y`) are these functions of its
:class:`~landlab_avalanche.numerics.solver.FlowSolver`.  The solver keeps the
state as volume per horizontal area ``H = h / cos(beta)`` and momentum
``Q = H u``, on cells of ``dx`` by ``dy`` (m); only core cells (status 0)
count.

Examples
--------
>>> import numpy as np
>>> from landlab_avalanche import diagnostics
>>> from landlab_avalanche.numerics.solver import FlowSolver
>>> solver = FlowSolver((3, 4), 2.0, 2.0, 9.81)
>>> solver.status = np.zeros((3, 4), dtype=np.int8)  # every cell a core cell
>>> solver.H[1, 1:3] = 0.5
>>> solver.QX[1, 1] = 0.5 * 2.0  # one of the two cells moves at 2 m/s along x
>>> diagnostics.volume(solver), diagnostics.flowing_volume(solver)
(4.0, 2.0)
>>> diagnostics.kinetic_energy(solver, density=1000.0)  # rho H |u|^2 / 2 x cell area
4000.0
"""
import math

import numpy as np

from .numerics.state import momentum_energy


def volume(solver):
    """Volume in the core cells (m3): the sum of H x cell area.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_avalanche.diagnostics import volume
    >>> from landlab_avalanche.numerics.solver import FlowSolver
    >>> solver = FlowSolver((3, 3), 1.0, 2.0, 9.81)
    >>> solver.status = np.full((3, 3), 4, dtype=np.int8)  # closed ...
    >>> solver.status[1, 1] = 0  # ... but for one core cell
    >>> solver.H[1, 1] = 1.5
    >>> volume(solver)
    3.0
    """
    return float(np.sum(solver.H[solver.status == 0])) * solver.dx * solver.dy


def held_volume(solver):
    """Volume of the whole state (m3): the sum of H x cell area over every cell (H is 0 off the core cells).

    Examples
    --------
    >>> from landlab_avalanche.diagnostics import held_volume
    >>> from landlab_avalanche.numerics.solver import FlowSolver
    >>> solver = FlowSolver((3, 3), 1.0, 2.0, 9.81)
    >>> solver.H[1, 1] = 1.5
    >>> held_volume(solver)
    3.0
    """
    return float(np.sum(solver.H)) * solver.dx * solver.dy


def flowing_volume(solver):
    """Volume in the core cells that have a nonzero velocity (m3).

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_avalanche.diagnostics import flowing_volume
    >>> from landlab_avalanche.numerics.solver import FlowSolver
    >>> solver = FlowSolver((3, 3), 1.0, 1.0, 9.81)
    >>> solver.status = np.zeros((3, 3), dtype=np.int8)
    >>> solver.H[1, :] = 1.0
    >>> solver.QY[1, 2] = -0.1
    >>> flowing_volume(solver)
    1.0
    """
    moving = (solver.status == 0) & ((solver.QX != 0.0) | (solver.QY != 0.0))
    return float(np.sum(solver.H[moving])) * solver.dx * solver.dy


def centre_of_mass(solver, x, y, z):
    """(x, y, z) of the mass (m): the node coordinates ``x``, ``y`` and elevations ``z`` weighted by volume.

    Each cell weighs its volume, H x dx dy; only wet cells count (closed
    nodata nodes may hold NaN elevations).  NaN when there is no mass.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_avalanche.diagnostics import centre_of_mass
    >>> from landlab_avalanche.numerics.solver import FlowSolver
    >>> solver = FlowSolver((1, 3), 1.0, 1.0, 9.81)
    >>> x, y, z = np.array([0.0, 1.0, 2.0]), np.zeros(3), np.array([np.nan, 10.0, 4.0])
    >>> centre_of_mass(solver, x, y, z)
    (nan, nan, nan)
    >>> solver.H[0, 1:] = (1.0, 3.0)
    >>> centre_of_mass(solver, x, y, z)
    (1.75, 0.0, 5.5)
    """
    H = solver.H.ravel()
    wet = H > 0.0
    total = float(H[wet].sum())
    if total <= 0.0:
        return (math.nan, math.nan, math.nan)
    return tuple(float(np.dot(H[wet], q[wet]) / total) for q in (x, y, z))


def kinetic_energy(solver, density):
    """Kinetic energy of the core cells (J): the sum of rho H |u|^2 / 2 x cell area, ``density`` rho (kg/m3).

    |u| is the full bed-parallel speed (with its vertical component on a
    slope).  The sum runs over the solver's wet region only.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_avalanche.diagnostics import kinetic_energy
    >>> from landlab_avalanche.numerics.solver import FlowSolver
    >>> solver = FlowSolver((3, 3), 1.0, 1.0, 9.81)
    >>> solver.status = np.zeros((3, 3), dtype=np.int8)
    >>> solver.H[1, 1], solver.QX[1, 1], solver.QY[1, 1] = 2.0, 6.0, 8.0  # |u| = 5 m/s
    >>> kinetic_energy(solver, 300.0)  # 300 x 2 x 25 / 2
    7500.0
    """
    energy = momentum_energy(solver.U, solver.T, solver.status, solver.box, solver.spans)
    return 0.5 * density * energy * solver.dx * solver.dy


def slope_angles(solver):
    """Angles zeta, theta (rad) of the bed-parallel x and y axes to the horizontal at nodes, positive downhill.

    Returns
    -------
    zeta, theta : ndarray
        One value per node each.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_avalanche.diagnostics import slope_angles
    >>> from landlab_avalanche.numerics.solver import FlowSolver
    >>> solver = FlowSolver((1, 2), 1.0, 1.0, 9.81)
    >>> solver.b_x[:] = -1.0  # a 45 degree plane falling along x
    >>> solver.cos_beta[:] = np.sqrt(0.5)
    >>> zeta, theta = slope_angles(solver)
    >>> np.degrees(zeta).round(12), bool(np.all(theta == 0.0))
    (array([45., 45.]), True)
    """
    b_x, b_y, cos_beta = solver.b_x, solver.b_y, solver.cos_beta
    zeta = np.arcsin(-b_x / np.sqrt(1.0 + b_x**2)).ravel()
    theta = np.arcsin(-b_y * cos_beta / np.sqrt(1.0 + b_x**2)).ravel()
    return zeta, theta
