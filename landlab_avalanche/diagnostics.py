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

from .fields import TOPOGRAPHY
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
    """Kinetic energy of the core cells (J): the sum of ``rho H |u|^2 / 2`` x cell area, ``density`` rho (kg/m3).

    ``|u|`` is the full bed-parallel speed (with its vertical component on a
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


class Diagnostics:
    """The diagnostics of :class:`~landlab_avalanche.AvalancheFlow`, as its properties (a mixin of the component).

    They read the component's solver, grid, density and volume bookkeeping
    (set by the component) through the functions above.
    """

    @property
    def volume(self):
        """Volume of flowing and deposited mass in the domain, sum of h x bed area (m3)."""
        return volume(self._solver)

    @property
    def initial_volume(self):
        """Volume put into the domain (m3): at creation, and by every change made to the fields since.

        When the component finds that ``avalanche__flow_depth`` (or the
        velocities, or the terrain under standing mass) changed between two
        calls, it takes the new state and adds the volume that came with it
        (negative if mass was taken away): a second release, mass put in by
        :class:`~landlab_avalanche.coupling.AvalancheRelease`, a deposit
        turned into terrain by :class:`~landlab_avalanche.coupling.AvalancheDeposition`.
        A terrain change keeps the bed-normal thickness, so the volume
        ``h x bed area`` of standing mass follows its new slope, and that
        change is booked here too. Hence at every moment

            ``volume + volume_out + volume_detrained == initial_volume + volume_entrained``

        to round-off, across releases.

        Examples
        --------
        A block at rest on flat ground between walls, then a second one put
        next to it:

        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((6, 6), xy_spacing=2.0)
        >>> grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
        >>> _ = grid.add_zeros("topographic__elevation", at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[14] = 0.5
        >>> flow = AvalancheFlow(grid, basal_friction_angle=30.0)
        >>> flow.initial_volume  # 0.5 m on 4 m2
        2.0
        >>> _ = flow.run_until_stopped(30.0)
        >>> h[21] += 1.0  # the second release
        >>> flow.run_one_step(1.0)
        >>> flow.initial_volume, round(flow.volume, 12)
        (6.0, 6.0)
        """
        return self._initial_volume

    @property
    def volume_entrained(self):
        """Volume taken up from the erodible bed layer since creation (m3).

        ``volume + volume_out + volume_detrained == initial_volume + volume_entrained`` to round-off.
        """
        return self._volume_entrained

    @property
    def volume_detrained(self):
        """Volume that resistance areas detrained from the flow since creation (m3): deposit, no longer flow.

        It lies in ``avalanche__detrained_depth`` (bed-normal thickness);
        ``volume + volume_out + volume_detrained == initial_volume + volume_entrained`` to round-off.
        """
        return self._volume_detrained

    @property
    def volume_out(self):
        """Volume that has left the domain through open boundary nodes (m3)."""
        return self._volume_out

    @property
    def volume_balance_error(self):
        """How far the volume balance is from closing, relative to :attr:`initial_volume` (-; round-off when it holds).

        ``(volume + volume_out + volume_detrained - initial_volume - volume_entrained) / initial_volume``.

        Examples
        --------
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((5, 5), xy_spacing=1.0)
        >>> _ = grid.add_zeros("topographic__elevation", at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[12] = 0.5
        >>> flow = AvalancheFlow(grid, basal_friction_angle=30.0)
        >>> flow.run_one_step(1.0)
        >>> abs(flow.volume_balance_error) < 1e-12
        True
        """
        return (self.volume + self._volume_out + self._volume_detrained - self._initial_volume
                - self._volume_entrained) / self._initial_volume

    @property
    def centre_of_mass(self):
        """(x, y, z) of the mass in the domain (m): x, y and the bed elevation z weighted by volume.

        Each cell weighs its volume, h / cos(beta) x dx dy (the volume per
        horizontal area H times the cell's map area); NaN when the domain
        holds no mass. The :class:`~landlab_avalanche.io.Recorder`'s mass log,
        :func:`~landlab_avalanche.runout.runout` and the built-in example all
        take this one. Like :attr:`volume`, it is the state of the last call.
        """
        grid = self._grid
        return centre_of_mass(self._solver, grid.x_of_node, grid.y_of_node, grid.at_node[TOPOGRAPHY])

    @property
    def flowing_volume(self):
        """Volume of the mass that is moving, in cells with a nonzero velocity (m3)."""
        return flowing_volume(self._solver)

    @property
    def kinetic_energy(self):
        """Kinetic energy of the flow, sum of ``rho h |u|^2 / 2`` x bed area (J)."""
        return kinetic_energy(self._solver, self._density)

    @property
    def slope_angle_x(self):
        """Angle zeta of the bed-parallel x axis to the horizontal at nodes (rad), positive downhill."""
        return slope_angles(self._solver)[0]

    @property
    def slope_angle_y(self):
        """Angle theta of the bed-parallel y axis to the horizontal at nodes (rad), positive downhill."""
        return slope_angles(self._solver)[1]
