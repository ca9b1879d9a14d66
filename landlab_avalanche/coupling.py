"""Couple AvalancheFlow to landscape evolution: a slope-triggered release and the deposit of a stopped flow.

Examples
--------
The loop: a soil-mantled slope steeper than 35 degrees above a flat floor,
walled all round.  Each pass releases the soil on the over-steep part, runs
the avalanche until it has (nearly) stopped and turns the deposit back into
terrain; between passes the landscape evolves (here new soil is produced on
the slope; erosion and diffusion components go in the same place).  A film
left on a bed steeper than the basal friction angle creeps on for a long
time, so the run ends when the kinetic energy has fallen to 1e-3 of its peak
and the deposition takes the flow as it is (``if_moving="deposit"``):

>>> import numpy as np
>>> from landlab import RasterModelGrid
>>> from landlab_avalanche import AvalancheDeposition, AvalancheFlow, AvalancheRelease
>>> grid = RasterModelGrid((8, 16), xy_spacing=5.0)
>>> grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
>>> z = grid.add_field("topographic__elevation", np.tan(np.radians(40.0)) * np.clip(40.0 - grid.x_of_node, 0.0, None), at="node")
>>> soil = grid.add_ones("soil__depth", at="node")
>>> release = AvalancheRelease(grid, critical_angle=35.0, min_soil_depth=0.5)
>>> flow = AvalancheFlow(grid, basal_friction_angle=25.0)
>>> deposition = AvalancheDeposition(grid, if_moving="deposit")
>>> budget = []
>>> for _ in range(3):
...     before = float(np.sum(z[grid.core_nodes]))
...     release.run_one_step(1.0)
...     _ = flow.run_until_stopped(300.0, kinetic_energy_fraction=1e-3)
...     deposition.run_one_step(1.0)
...     change = (float(np.sum(z[grid.core_nodes])) - before) * grid.dx * grid.dy
...     budget.append((round(release.released_volume), bool(abs(change) <= 1e-9 * deposition.deposited_volume)))
...     soil[grid.core_nodes] += 0.3  # soil production (z = bedrock + soil is unchanged)

The first pass releases the soil of the 6 x 7 steep core nodes (1 m each on
25 m2); the second finds only 0.3 m there, too thin; the third releases
the 0.6 m grown since on the nodes still steeper than 35 degrees.  The
terrain volume is unchanged (walls: nothing leaves):

>>> budget
[(1050, True), (0, True), (540, True)]
>>> float(np.max(grid.at_node["avalanche__flow_depth"]))  # all of it is terrain again
0.0

With open boundaries add ``flow.volume_out`` (per avalanche: its increase
during the run) to the change of terrain volume.  With entrainment
(``entrainment_coefficient > 0``) call ``deposition.make_soil_erodible()``
between the release and the run, so that the flow can take up the soil left
on its path; the deposition takes the eroded bed out of the terrain, and
``deposition.eroded_volume`` equals the increase of ``flow.volume_entrained``.
Run the landscape components only after the deposition: the flow's volume is
measured on the DEM it ran over.
"""
import math

import numpy as np
from landlab import Component, RasterModelGrid

from ._validation import acute_angle as _angle
from ._validation import as_number, show, warn_if_radians
from ._validation import positive as _positive
from ._inputs import core_mask
from .component import AvalancheFlow
from .numerics.terrain import bed_geometry
from .fields import DETRAINED_DEPTH, ERODIBLE_DEPTH, FLOW_DEPTH, SOIL_DEPTH, SPEED, TOPOGRAPHY, X_VELOCITY, Y_VELOCITY

_Z = TOPOGRAPHY
_SOIL = SOIL_DEPTH
_DEPTH = FLOW_DEPTH
_U = X_VELOCITY
_V = Y_VELOCITY
_SPEED = SPEED
_ERODIBLE = ERODIBLE_DEPTH

_Z_INFO = {
    "dtype": float,
    "intent": "inout",
    "optional": False,
    "units": "m",
    "mapping": "node",
    "doc": "Land surface topographic elevation",
}
_SOIL_DOC = "Depth of soil or weathered bedrock"  # Landlab's own definition of soil__depth


def _flow_info(name, intent="inout", optional=True):
    """AvalancheFlow's entry for ``name`` (from Landlab's public accessors of a component's fields), with this component's intent."""
    return {
        "dtype": AvalancheFlow.var_type(name), "intent": intent, "optional": optional,
        "units": AvalancheFlow.var_units(name), "mapping": AvalancheFlow.var_loc(name),
        "doc": AvalancheFlow.var_definition(name),
    }


def _check_raster(grid, component):
    if not isinstance(grid, RasterModelGrid):
        raise ValueError(f"grid: {component} works on a RasterModelGrid only (got {type(grid).__name__})")


def _check_dt(dt):
    return _positive("dt", dt, "s")


def _field(grid, name, where, nonnegative=False):
    """The node field ``name``, checked float64, finite (and >= 0) on the nodes ``where``."""
    values = grid.at_node[name]
    if values.dtype != np.float64:
        raise ValueError(f"{name}: must be float64 (got {values.dtype}); convert it with .astype(float)")
    bad = where & ~np.isfinite(values)
    if np.any(bad):
        node = np.flatnonzero(bad)[0]
        raise ValueError(f"{name}: must be finite (found {values[node]} at node {node})")
    if nonnegative:
        bad = where & (values < 0.0)
        if np.any(bad):
            node = np.flatnonzero(bad)[0]
            raise ValueError(f"{name}: must be >= 0 m (found {values[node]} at node {node})")
    return values


def _ensure(grid, name, units):
    if name not in grid.at_node:
        grid.add_zeros(name, at="node", units=units)


def bed_cos_beta(grid, elevation=None):
    """cos(beta) of the bed at every node, computed exactly as AvalancheFlow computes it.

    AvalancheFlow keeps its state as H = h / cos(beta), the volume per unit
    horizontal area, with cos(beta) from central differences of the DEM that
    skip closed nodes (:func:`landlab_avalanche.numerics.terrain.bed_geometry`).
    A bed-normal thickness written as ``h = H * bed_cos_beta(grid)`` therefore
    carries the volume H per horizontal area into the flow, to round-off.

    Parameters
    ----------
    grid : RasterModelGrid
        The grid; its node status decides which neighbours enter the differences.
    elevation : array_like, optional
        Node elevations (m); ``topographic__elevation`` by default.

    Returns
    -------
    ndarray
        cos(beta) (-) at every node, in (0, 1].

    Examples
    --------
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.coupling import bed_cos_beta
    >>> grid = RasterModelGrid((3, 4))
    >>> c = bed_cos_beta(grid, 0.75 * grid.x_of_node)  # a 3-in-4 plane: cos = 0.8
    >>> bool(np.allclose(c, 0.8, rtol=1e-15))
    True
    """
    z = grid.at_node[_Z] if elevation is None else np.asarray(elevation, dtype=float)
    status = np.asarray(grid.status_at_node).reshape(grid.shape)
    geo = bed_geometry(z.reshape(grid.shape), status, float(grid.dx), float(grid.dy))
    return geo["cos_beta"].ravel()


class AvalancheRelease(Component):
    r"""Release the soil of over-steep slopes as an avalanche (an instantaneous trigger).

    At every core node where the local slope exceeds ``critical_angle`` and
    ``soil__depth`` is at least ``min_soil_depth`` (and > 0), a vertical
    thickness ``d = release_fraction * soil__depth`` is taken out of
    ``soil__depth`` and ``topographic__elevation`` and put into the flow
    ``avalanche__flow_depth``.  The slope of the trigger is Landlab's
    :meth:`~landlab.RasterModelGrid.calc_slope_at_node` of the DEM before the
    release, compared in degrees.

    The flow holds the bed-normal thickness h, and :class:`AvalancheFlow`
    reads its volume per horizontal area as H = h / cos(beta), with beta drawn
    from the DEM it sees at its next step: the lowered terrain.  The release
    therefore writes ``h = cos(beta') * (H_old + d)``, where cos(beta') is
    computed exactly as AvalancheFlow computes it (:func:`bed_cos_beta`) on the
    lowered DEM and ``H_old = h_old / cos(beta)`` is the flow already there,
    measured on the DEM before the release.  So the flow's H grows by exactly d
    (to round-off) and the released volume ``sum(d) dx dy`` is the volume the
    flow gains; flow already present elsewhere keeps its H even where the
    lowering changes the slope.  The released mass starts at rest: where it
    joins moving flow, the velocity is scaled by ``H_old / (H_old + d)`` so the
    momentum is unchanged.

    Only core nodes release.  The trigger is instantaneous: ``run_one_step``
    checks ``dt`` but does not use it.

    Parameters
    ----------
    grid : RasterModelGrid
        The grid, with ``topographic__elevation`` and ``soil__depth``.
    critical_angle : float, optional
        Slope angle (deg), in (0, 90), that a node must exceed to release.
    min_soil_depth : float, optional
        Least ``soil__depth`` (m), >= 0, that a node must hold to release.
    release_fraction : float, optional
        Fraction (-), in (0, 1], of the soil of a releasing node that goes.

    Examples
    --------
    A 1 m soil on a ramp that is 45 degrees steep for x < 20 m and 20 degrees
    beyond (the node at the break sees about 32 degrees): only the steep core
    nodes release, and what they lose is in the flow.

    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche import AvalancheFlow, AvalancheRelease
    >>> grid = RasterModelGrid((5, 9), xy_spacing=5.0)
    >>> x = grid.x_of_node
    >>> z = grid.add_field("topographic__elevation", np.where(x < 20.0, 20.0 - x, 0.0) + np.tan(np.radians(20.0)) * np.clip(40.0 - x, None, 20.0), at="node")
    >>> soil = grid.add_ones("soil__depth", at="node")
    >>> release = AvalancheRelease(grid, critical_angle=35.0, min_soil_depth=0.5)
    >>> release.run_one_step(1.0)
    >>> sorted(set(x[release.released_nodes].tolist()))
    [5.0, 10.0, 15.0]
    >>> release.released_volume  # 9 nodes x 1 m x 25 m2
    225.0
    >>> flow = AvalancheFlow(grid)
    >>> round(flow.volume / release.released_volume, 12)
    1.0
    """

    _name = "AvalancheRelease"

    _unit_agnostic = False

    _cite_as = AvalancheFlow.cite_as  # a class property of Landlab components

    _info = {
        _Z: dict(_Z_INFO),
        _SOIL: {
            "dtype": float,
            "intent": "inout",
            "optional": False,
            "units": "m",
            "mapping": "node",
            "doc": _SOIL_DOC,
        },
        _DEPTH: _flow_info(_DEPTH),
        _U: _flow_info(_U),
        _V: _flow_info(_V),
    }

    def __init__(self, grid, *, critical_angle=35.0, min_soil_depth=0.1, release_fraction=1.0):
        _check_raster(grid, "AvalancheRelease")
        super().__init__(grid)
        for name in (_DEPTH, _U, _V):
            _ensure(grid, name, self._info[name]["units"])
        self.critical_angle = critical_angle
        self.min_soil_depth = min_soil_depth
        self.release_fraction = release_fraction
        self._released_volume = 0.0
        self._released_nodes = np.zeros(0, dtype=int)

    # ------------------------------------------------------------- parameters
    @property
    def critical_angle(self):
        """Slope angle (deg) above which soil releases."""
        return self._critical_angle

    @critical_angle.setter
    def critical_angle(self, value):
        self._critical_angle = _angle("critical_angle", value)
        warn_if_radians("critical_angle", self._critical_angle)

    @property
    def min_soil_depth(self):
        """Least soil depth (m) that releases."""
        return self._min_soil_depth

    @min_soil_depth.setter
    def min_soil_depth(self, value):
        self._min_soil_depth = _positive("min_soil_depth", value, "m", allow_zero=True)

    @property
    def release_fraction(self):
        """Fraction (-) of the soil of a releasing node that is released."""
        return self._release_fraction

    @release_fraction.setter
    def release_fraction(self, value):
        value = as_number("release_fraction", value, "(-)")
        if not (math.isfinite(value) and 0.0 < value <= 1.0):
            raise ValueError(f"release_fraction: must lie in (0, 1] (got {value})")
        self._release_fraction = value

    # ------------------------------------------------------------- results
    @property
    def released_volume(self):
        """Volume (m3) released by the last call, ``sum(d) dx dy``."""
        return self._released_volume

    @property
    def released_nodes(self):
        """Ids of the nodes that released in the last call (a copy)."""
        return self._released_nodes.copy()

    # ------------------------------------------------------------- the trigger
    def unstable_nodes(self):
        """Ids of the core nodes that meet the release criterion now (nothing is changed).

        Returns
        -------
        ndarray of int
            Core nodes steeper than ``critical_angle`` with ``soil__depth`` >=
            ``min_soil_depth`` and > 0.
        """
        grid = self._grid
        core = core_mask(self._grid)
        active = grid.status_at_node != grid.BC_NODE_IS_CLOSED
        z = _field(grid, _Z, active)
        soil = _field(grid, _SOIL, core, nonnegative=True)
        slope = np.degrees(np.asarray(grid.calc_slope_at_node(elevs=z)))
        unstable = core & (slope > self._critical_angle) & (soil >= self._min_soil_depth) & (soil > 0.0)
        return np.flatnonzero(unstable)

    def run_one_step(self, dt):
        """Release the soil wherever the criterion holds.

        Parameters
        ----------
        dt : float
            Duration (s), finite and > 0; not used: the trigger is instantaneous.
        """
        _check_dt(dt)
        grid = self._grid
        core = core_mask(self._grid)
        h = _field(grid, _DEPTH, np.ones(grid.number_of_nodes, dtype=bool), nonnegative=True)
        velocities = [_field(grid, name, np.ones(grid.number_of_nodes, dtype=bool)) for name in (_U, _V)]
        nodes = self.unstable_nodes()
        self._released_nodes = nodes
        self._released_volume = 0.0
        if nodes.size == 0:
            return
        z = grid.at_node[_Z]
        soil = grid.at_node[_SOIL]
        d = np.zeros(grid.number_of_nodes)
        d[nodes] = soil[nodes] if self._release_fraction == 1.0 else self._release_fraction * soil[nodes]

        cos_old = bed_cos_beta(grid)
        H_old = np.where(core, h / cos_old, 0.0)
        soil[nodes] = 0.0 if self._release_fraction == 1.0 else soil[nodes] - d[nodes]
        z[nodes] -= d[nodes]
        cos_new = bed_cos_beta(grid)

        # the flow gains exactly d; flow already there keeps its H where the slope changed
        touched = core & ((d > 0.0) | ((h > 0.0) & (cos_new != cos_old)))
        H_new = H_old + d
        h[touched] = cos_new[touched] * H_new[touched]
        joined = (d > 0.0) & (H_old > 0.0)
        for vel in velocities:
            vel[joined] *= H_old[joined] / H_new[joined]
        self._released_volume = float(np.sum(d[nodes])) * float(grid.dx) * float(grid.dy)


class AvalancheDeposition(Component):
    r"""Turn a stopped avalanche into terrain: the deposit raises the DEM, the eroded bed lowers it.

    The flow's volume per horizontal area, H = h / cos(beta) with cos(beta)
    computed from the current DEM exactly as :class:`AvalancheFlow` computes
    it (:func:`bed_cos_beta`), is added to ``topographic__elevation`` and to
    ``soil__depth`` at every core node; the flow is then emptied (h, u, v and
    ``avalanche__speed`` set to 0).  The deposited volume is ``sum(H) dx dy``,
    the flow's :attr:`~AvalancheFlow.volume`.

    Entrainment (``entrainment_coefficient > 0`` in AvalancheFlow) takes a
    bed-normal thickness ``taken`` out of ``avalanche__erodible_depth`` and
    adds ``taken / cos(beta)`` to the flow's H.  This component keeps a copy
    of the erodible layer (the reference, taken at creation, after every
    deposit and by :meth:`reset_erodible_reference`), and lowers the terrain
    by the same vertical amount the flow gained, ``(reference - now) /
    cos(beta)``, before the deposit goes on: the eroded layer is taken to be
    part of the DEM.  The snow that resistance areas detrained from the flow
    (``avalanche__detrained_depth``) is deposited with it, and that field set
    to zero.  The eroded thickness comes out of ``soil__depth`` first
    and out of the bedrock below once the soil is gone.  With the DEM left
    alone from the flow's run to the deposit, the volume of terrain plus flow is then
    conserved to round-off across release, flow and deposition, apart from
    the flow's :attr:`~AvalancheFlow.volume_out` (mass that left through open
    boundaries).  A layer that grew since the reference raises a ValueError:
    call :meth:`reset_erodible_reference` after setting the layer, or let
    :meth:`make_soil_erodible` set it from the soil.

    Boundary nodes hold no flow (AvalancheFlow's rule); flow on them raises a
    ValueError.  ``soil__depth``, the velocity fields, ``avalanche__speed``
    and ``avalanche__erodible_depth`` are created as zeros if missing.

    Parameters
    ----------
    grid : RasterModelGrid
        The grid, with ``topographic__elevation`` and ``avalanche__flow_depth``.
    if_moving : {"raise", "skip", "deposit"}, optional
        What to do when some velocity is not zero (the flow has not stopped,
        e.g. after ``run_until_stopped`` hit ``max_time`` or stopped on a
        kinetic-energy fraction): raise a ValueError, leave everything
        unchanged (:attr:`deposited` is then False), or deposit anyway (the
        mass is conserved, its kinetic energy is dropped).

    Examples
    --------
    A resting flow of bed-normal thickness 0.8 m on a 3-in-4 plane (cos beta
    = 0.8) raises the terrain by H = 1 m:

    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche import AvalancheDeposition
    >>> grid = RasterModelGrid((4, 5), xy_spacing=2.0)
    >>> z = grid.add_field("topographic__elevation", 0.75 * grid.x_of_node, at="node")
    >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
    >>> h[grid.core_nodes] = 0.8
    >>> deposition = AvalancheDeposition(grid)
    >>> deposition.run_one_step(1.0)
    >>> bool(np.allclose(z[grid.core_nodes] - 0.75 * grid.x_of_node[grid.core_nodes], 1.0, rtol=1e-14))
    True
    >>> round(deposition.deposited_volume, 9)  # 6 nodes x 1 m x 4 m2
    24.0
    >>> float(h.max()), float(grid.at_node["soil__depth"].max())
    (0.0, 1.0)
    """

    _name = "AvalancheDeposition"

    _unit_agnostic = False

    _cite_as = AvalancheFlow.cite_as  # a class property of Landlab components

    _info = {
        _Z: dict(_Z_INFO),
        _DEPTH: _flow_info(_DEPTH, optional=False),
        _SOIL: {
            "dtype": float,
            "intent": "inout",
            "optional": True,
            "units": "m",
            "mapping": "node",
            "doc": _SOIL_DOC,
        },
        _U: _flow_info(_U),
        _V: _flow_info(_V),
        _SPEED: _flow_info(_SPEED),
        _ERODIBLE: _flow_info(_ERODIBLE),
    }

    _MOVING = ("raise", "skip", "deposit")

    def __init__(self, grid, *, if_moving="raise"):
        _check_raster(grid, "AvalancheDeposition")
        super().__init__(grid)
        for name in (_SOIL, _U, _V, _SPEED, _ERODIBLE):
            _ensure(grid, name, self._info[name]["units"])
        self.if_moving = if_moving
        self._deposited_volume = 0.0
        self._eroded_volume = 0.0
        self._deposited = False
        self.reset_erodible_reference()

    @property
    def if_moving(self):
        """What happens when the flow has not stopped: "raise", "skip" or "deposit"."""
        return self._if_moving

    @if_moving.setter
    def if_moving(self, value):
        if not isinstance(value, str) or value not in self._MOVING:
            raise ValueError(f"if_moving: unknown value {show(value)}; valid values are {', '.join(self._MOVING)}")
        self._if_moving = value

    @property
    def deposited_volume(self):
        """Volume (m3) of flow turned into terrain by the last call, ``sum(H) dx dy``."""
        return self._deposited_volume

    @property
    def eroded_volume(self):
        """Volume (m3) of entrained bed taken out of the terrain by the last call."""
        return self._eroded_volume

    @property
    def deposited(self):
        """Whether the last call deposited (False when it skipped a moving flow)."""
        return self._deposited

    @property
    def erodible_reference(self):
        """The erodible layer (m, bed-normal) that entrainment is measured from (a copy)."""
        return self._erodible_ref.copy()

    def reset_erodible_reference(self):
        """Take the current ``avalanche__erodible_depth`` as the layer before entrainment.

        Call it after changing the layer yourself (before the flow runs);
        any decrease from it at the next deposit counts as entrained bed.
        """
        core = core_mask(self._grid)
        self._erodible_ref = _field(self._grid, _ERODIBLE, core, nonnegative=True).copy()

    def make_soil_erodible(self):
        """Set ``avalanche__erodible_depth`` to the soil, as a bed-normal thickness, and reset the reference.

        At core nodes the layer becomes ``soil__depth * cos(beta)`` on the
        current DEM (elsewhere 0), so that the flow can entrain at most the
        soil there.  Call it after the release and before the flow runs.
        """
        grid = self._grid
        core = core_mask(self._grid)
        soil = _field(grid, _SOIL, core, nonnegative=True)
        erodible = grid.at_node[_ERODIBLE]
        erodible[:] = np.where(core, soil * bed_cos_beta(grid), 0.0)
        self.reset_erodible_reference()

    def run_one_step(self, dt):
        """Deposit the flow (if it has stopped, see ``if_moving``).

        Parameters
        ----------
        dt : float
            Duration (s), finite and > 0; not used: the deposit is instantaneous.
        """
        _check_dt(dt)
        grid = self._grid
        core = core_mask(self._grid)
        everywhere = np.ones(grid.number_of_nodes, dtype=bool)
        z = _field(grid, _Z, grid.status_at_node != grid.BC_NODE_IS_CLOSED)
        h = _field(grid, _DEPTH, everywhere, nonnegative=True)
        soil = _field(grid, _SOIL, core, nonnegative=True)
        u = _field(grid, _U, everywhere)
        v = _field(grid, _V, everywhere)
        erodible = _field(grid, _ERODIBLE, core, nonnegative=True)
        if np.any(h[~core] > 0.0):
            node = np.flatnonzero((h > 0.0) & ~core)[0]
            raise ValueError(
                f"{_DEPTH}: must be 0 at boundary nodes (found {h[node]} m at node {node}); "
                "AvalancheFlow never puts mass there"
            )
        taken = np.where(core, self._erodible_ref - erodible, 0.0)
        if np.any(taken < 0.0):
            node = np.flatnonzero(taken < 0.0)[0]
            raise ValueError(
                f"{_ERODIBLE}: grew since the reference at node {node} "
                f"({self._erodible_ref[node]} m -> {erodible[node]} m); call reset_erodible_reference() "
                "after setting the layer, before the flow runs"
            )
        if np.any(u != 0.0) or np.any(v != 0.0):
            if self._if_moving == "raise":
                node = np.flatnonzero((u != 0.0) | (v != 0.0))[0]
                raise ValueError(
                    f"{_U}, {_V}: the flow has not stopped (node {node} moves at u={u[node]}, v={v[node]} m/s); "
                    "run it longer, or pass if_moving='deposit' (or 'skip')"
                )
            if self._if_moving == "skip":
                self._deposited = False
                self._deposited_volume = 0.0
                self._eroded_volume = 0.0
                return

        cos_b = bed_cos_beta(grid)
        H = np.where(core, h / cos_b, 0.0)
        if DETRAINED_DEPTH in grid.at_node:  # the snow resistance areas detrained is deposit too
            H += np.where(core, _field(grid, DETRAINED_DEPTH, core, nonnegative=True) / cos_b, 0.0)
            grid.at_node[DETRAINED_DEPTH].fill(0.0)
        eroded = taken / cos_b  # the vertical thickness the flow's H gained
        z[core] += H[core] - eroded[core]
        soil[core] = np.maximum(soil[core] - eroded[core], 0.0) + H[core]
        for name in (_DEPTH, _U, _V, _SPEED):
            grid.at_node[name].fill(0.0)
        area = float(grid.dx) * float(grid.dy)
        self._deposited_volume = float(np.sum(H[core])) * area
        self._eroded_volume = float(np.sum(eroded[core])) * area
        self._deposited = True
        self.reset_erodible_reference()
