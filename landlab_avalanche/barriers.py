"""Dams and deflecting walls: lines with a crest height that the flow cannot cross below the crest.

:meth:`AvalancheFlow.add_dam <landlab_avalanche.AvalancheFlow.add_dam>` takes a
polyline in map coordinates and a crest height above the ground.  The line
becomes a barrier on every face it crosses (``numerics.dams``): while the
flow's surface on both sides of a face is at or below the crest the face is a
wall, which takes up the momentum across the line (the flow along it slides
on, whatever the line's angle to the grid); above the crest the part of the
flow higher than the crest spills over, as over a weir.  No mass is lost at a dam (the
face fluxes stay conservative) and none is made.  The dams are part of the
set-up, like the DEM: they are placed again when the DEM or the boundaries
change, and a saved state does not hold them.
"""
import math
from typing import NamedTuple

import numpy as np

from .fields import TOPOGRAPHY
from .numerics.codes import CORE
from .numerics.dams import barrier_arrays, faces_crossed, on_core_faces


class Dam(NamedTuple):
    """One dam: its name, vertices (n, 2) in map coordinates (m), crest height above the ground (m), faces it holds."""

    name: str
    xy: np.ndarray
    crest_height: float
    faces: int


class DamMethods:
    """The component's dams (a mixin of :class:`~landlab_avalanche.AvalancheFlow`; see the module's docstring)."""

    def add_dam(self, xy, crest_height, name=None):
        """Put a dam or wall along a line: a barrier on the faces it crosses, up to ``crest_height`` above the ground.

        While the flow's surface on both sides of a face the line crosses is at
        or below the crest, the face is a wall: no mass crosses it and the
        momentum across the line is taken up (the flow along an oblique line
        slides on, as along a smooth wall).  When the surface on either side
        rises above the crest, what lies above the crest spills over the top
        as over a weir.  The crest of a face is the mean bed elevation of its
        two nodes plus ``crest_height``; where two dams cross the same face
        the higher one holds.  On a bed that falls steeply across the line the
        upslope cell's bed can stand well above its face's crest (half the
        fall across a cell): such a stretch of dam holds less than its height.

        Parameters
        ----------
        xy : array_like of shape (n, 2)
            The line's vertices (x, y) in the grid's map coordinates (m), n >= 2.
        crest_height : float
            Height of the crest above the ground (m), finite and >= 0.
        name : str, optional
            The dam's name (default ``"dam N"``).

        Returns
        -------
        int
            The dam's index in :attr:`dams`.

        Examples
        --------
        A block slides down a closed chute onto a 3 m dam across it, on the
        flat ground at its foot; the dam holds all of it:

        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((6, 40), xy_spacing=2.0)
        >>> grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
        >>> x = grid.x_of_node
        >>> _ = grid.add_field("topographic__elevation", np.maximum(0.6 * (40.0 - x), 0.0), at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[(x > 4) & (x < 14) & (grid.status_at_node == 0)] = 1.0
        >>> flow = AvalancheFlow(grid, basal_friction_angle=20.0)
        >>> flow.add_dam([(55.0, -1.0), (55.0, 11.0)], crest_height=3.0, name="dam")
        0
        >>> flow.dams[0].name, flow.dams[0].faces  # the four core rows
        ('dam', 4)
        >>> flow.run_one_step(30.0)
        >>> bool(h[x > 55].max() == 0.0)
        True
        >>> bool(abs(flow.volume - flow.initial_volume) < 1e-12 * flow.initial_volume)
        True
        """
        points = np.asarray(xy, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] < 2:
            raise ValueError(f"xy: must be the line's vertices as an (n, 2) array with n >= 2 (got shape {points.shape})")
        if not np.all(np.isfinite(points)):
            raise ValueError("xy: the vertices must be finite map coordinates (m); some are nan or inf")
        if not np.any(np.any(points[1:] != points[:-1], axis=1)):
            raise ValueError(f"xy: the line has one distinct vertex, {tuple(points[0])}; a dam needs two")
        height = float(crest_height)
        if not math.isfinite(height) or height < 0.0:
            raise ValueError(f"crest_height: must be finite and >= 0 m (got {crest_height!r})")
        name = f"dam {len(self._dams) + 1}" if name is None else str(name)
        grid = self._grid
        fx, fy, *geometry = faces_crossed(points, self._shape, (grid.dy, grid.dx),
                                          (grid.y_of_node[0], grid.x_of_node[0]), normals=True, crossings=True)
        on_x, on_y = on_core_faces(fx, fy, self._status == CORE)
        n_faces = int(np.count_nonzero(on_x) + np.count_nonzero(on_y))
        if n_faces == 0:
            raise ValueError(f"xy: the dam {name!r} crosses no face between two core nodes of the grid")
        self._dams.append(Dam(name, points, height, n_faces))
        self._dam_faces.append((fx, fy, height, *geometry))
        self._place_dams()
        return len(self._dams) - 1

    @property
    def dams(self):
        """The dams and walls (:meth:`add_dam`): name, vertices (m), crest height (m) and the faces each holds."""
        return tuple(self._dams)

    def _place_dams(self):
        """Hand the solver the barriers of the dams on the current DEM and boundaries (none: no barriers)."""
        if not self._dams:
            self._solver.set_dams(None, None, None, None, ())
            return
        z = self._grid.at_node[TOPOGRAPHY].reshape(self._shape)
        barrier, sill, normal, reach, faces = barrier_arrays(self._dam_faces, np.asarray(z, dtype=float),
                                                             self._status == CORE)
        self._solver.set_dams(barrier, sill, normal, reach, faces)
