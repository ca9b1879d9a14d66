"""Secondary release areas: mass that breaks loose the first time the flow reaches it.

A hazard practitioner's secondary release is a slab (a cornice, a loaded
slope below the first release) that the avalanche triggers when it runs into
it.  :meth:`AvalancheFlow.add_secondary_release <landlab_avalanche.AvalancheFlow.add_secondary_release>`
gives one as a bed-normal thickness at nodes; the component keeps it here,
pending, and after every sub-step asks whether the flow has reached any of
its nodes: reached means the node's arrival time is set, i.e. the flow there
has been at least ``peak_threshold`` thick, the same test as the arrival map.
At the end of that sub-step the whole area's thickness joins the flow, at
rest (its momentum is the flow's: none is created), and the time is kept.
The released volume is added to :attr:`~landlab_avalanche.AvalancheFlow.initial_volume`,
so that ``volume + volume_out + volume_detrained == initial_volume + volume_entrained`` holds
through the release, to round-off.
"""
from typing import NamedTuple

import numpy as np

from ._inputs import core_mask, node_array


class SecondaryRelease(NamedTuple):
    """One secondary release area: its name, nodes, bed-normal thickness there (m) and, once released, when (s)."""

    name: str
    nodes: np.ndarray
    thickness: np.ndarray
    time: float = None
    volume: float = None


class SecondaryReleases:
    """The secondary release areas of a component, pending or released (see the module's docstring).

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_avalanche.secondary import SecondaryReleases
    >>> areas = SecondaryReleases()
    >>> areas.add("slab", np.array([5, 6]), np.array([0.5, 0.5]))
    0
    >>> arrival = np.full(12, np.nan)
    >>> areas.reached(arrival)  # no flow yet
    []
    >>> arrival[6] = 3.2
    >>> areas.reached(arrival)
    [0]
    """

    def __init__(self):
        self.areas = []
        self._pending = []  # indices of the areas not released yet
        self._buffers = []  # one scratch per area: its nodes' arrival times (no allocation per sub-step)

    def add(self, name, nodes, thickness):
        """Add an area (``nodes``: node ids; ``thickness``: m, bed-normal, one per node); returns its index."""
        self.areas.append(SecondaryRelease(name, np.asarray(nodes, dtype=np.int64), np.asarray(thickness, float)))
        self._buffers.append(np.empty(len(nodes)))
        self._pending.append(len(self.areas) - 1)
        return len(self.areas) - 1

    @property
    def pending(self):
        """Whether an area is still to be released."""
        return bool(self._pending)

    def reached(self, arrival):
        """The pending areas the flow has reached: a node of theirs has an arrival time (``arrival``: flat, s or NaN)."""
        out = []
        for k in self._pending:
            buffer = self._buffers[k]
            np.take(arrival, self.areas[k].nodes, out=buffer)
            if not np.isnan(buffer).all():
                out.append(k)
        return out

    def released(self, k, time, volume):
        """Mark area ``k`` released at ``time`` (s), having added ``volume`` (m3)."""
        a = self.areas[k]
        self.areas[k] = SecondaryRelease(a.name, a.nodes, a.thickness, float(time), float(volume))
        self._pending.remove(k)

    def arrays(self, shape):
        """The areas as arrays, for a saved state: (names, area number per node (0: none), thickness (m), times, volumes).

        Times and volumes are NaN for the areas still pending.
        """
        label, thickness = np.zeros(shape), np.zeros(shape)
        for k, a in enumerate(self.areas):
            label.flat[a.nodes] = k + 1
            thickness.flat[a.nodes] = a.thickness
        times = np.array([np.nan if a.time is None else a.time for a in self.areas])
        volumes = np.array([np.nan if a.volume is None else a.volume for a in self.areas])
        return [a.name for a in self.areas], label, thickness, times, volumes

    @classmethod
    def from_arrays(cls, names, label, thickness, times, volumes):
        """The areas of :meth:`arrays`, pending or released as they were.

        Examples
        --------
        >>> import numpy as np
        >>> from landlab_avalanche.secondary import SecondaryReleases
        >>> areas = SecondaryReleases()
        >>> _ = areas.add("a", np.array([1, 2]), np.array([0.5, 0.25]))
        >>> _ = areas.add("b", np.array([7]), np.array([1.0]))
        >>> areas.released(1, 4.5, 2.0)
        >>> again = SecondaryReleases.from_arrays(*areas.arrays((3, 4)))
        >>> [(a.name, a.nodes.tolist(), a.thickness.tolist(), a.time) for a in again.areas]
        [('a', [1, 2], [0.5, 0.25], None), ('b', [7], [1.0], 4.5)]
        >>> again.pending, again.reached(np.full(12, 1.0))
        (True, [0])
        """
        out = cls()
        label, thickness = np.asarray(label).ravel(), np.asarray(thickness).ravel()
        for k, name in enumerate(names):
            nodes = np.flatnonzero(label == k + 1)
            out.add(name, nodes, thickness[nodes])
            if not np.isnan(times[k]):
                out.released(k, times[k], volumes[k])
        return out


class SecondaryReleaseMethods:
    """The secondary releases of :class:`~landlab_avalanche.AvalancheFlow` (a mixin of the component).

    They use the component's solver, arrival-time view and volume
    bookkeeping; the component calls ``_release_reached`` after every
    sub-step while an area is pending.
    """

    def _release_reached(self):
        """Release the secondary areas the flow has reached in this sub-step (:mod:`landlab_avalanche.secondary`)."""
        arrival = self._peak_views[3].reshape(-1)
        for k in self._secondary.reached(arrival):
            area = self._secondary.areas[k]
            H = area.thickness / self._solver.cos_beta.reshape(-1)[area.nodes]
            volume = self._solver.add_mass(area.nodes, H)
            self._initial_volume += volume
            self._secondary.released(k, self._clock, volume)

    def add_secondary_release(self, thickness, name=None):
        """Add a secondary release area: ``thickness`` (m, bed-normal) that breaks loose when the flow first reaches it.

        The area is the core nodes where ``thickness`` > 0.  After every
        sub-step the component asks whether the flow has reached one of them
        (their ``avalanche__arrival_time`` is set: the flow there has been at
        least ``peak_threshold`` thick); at the end of that sub-step the whole
        area's thickness joins the flow at rest and the time is kept
        (:attr:`secondary_releases`).  The released volume counts in
        :attr:`initial_volume`, so the volume balance holds through it.

        Parameters
        ----------
        thickness : array_like or str
            One bed-normal thickness per node (m), >= 0 and finite, 0 on
            boundary nodes, or the name of a node field holding it.
        name : str, optional
            The area's name (default ``"secondary N"``).

        Returns
        -------
        int
            The area's index in :attr:`secondary_releases`.

        Examples
        --------
        A block slides down a closed channel into a slab lying 30 m below it:

        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((5, 30), xy_spacing=2.0)
        >>> grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
        >>> _ = grid.add_field("topographic__elevation", -0.6 * grid.x_of_node, at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> x = grid.x_of_node
        >>> h[(x < 10) & (grid.status_at_node == 0)] = 1.0
        >>> flow = AvalancheFlow(grid, basal_friction_angle=20.0)
        >>> slab = np.where((x > 40) & (x < 50) & (grid.status_at_node == 0), 0.5, 0.0)
        >>> flow.add_secondary_release(slab, name="slab")
        0
        >>> flow.run_one_step(8.0)
        >>> area = flow.secondary_releases[0]
        >>> area.name, area.time is not None and 0.0 < area.time < 8.0
        ('slab', True)
        >>> bool(abs(flow.volume + flow.volume_out - flow.initial_volume) < 1e-12 * flow.initial_volume)
        True
        """
        values = node_array(self._grid, "thickness", thickness, "m")
        core = core_mask(self._grid)
        if not np.all(np.isfinite(values)) or np.any(values < 0.0):
            raise ValueError(f"thickness: must be finite and >= 0 m (got values from {np.nanmin(values)} to "
                             f"{np.nanmax(values)})")
        if np.any(values[~core] > 0.0):
            raise ValueError(f"thickness: {np.count_nonzero(values[~core] > 0.0)} boundary nodes hold a thickness; "
                             "a secondary release lies on core nodes only")
        nodes = np.flatnonzero(values > 0.0)
        if nodes.size == 0:
            raise ValueError("thickness: no node holds a thickness > 0; the area would be empty")
        name = f"secondary {len(self._secondary.areas) + 1}" if name is None else str(name)
        return self._secondary.add(name, nodes, values[nodes])

    @property
    def secondary_releases(self):
        """The secondary release areas (:meth:`add_secondary_release`): name, nodes, thickness (m), time (s, None while pending), volume (m3)."""
        return tuple(self._secondary.areas)
