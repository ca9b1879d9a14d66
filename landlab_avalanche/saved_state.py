"""The saved state of an :class:`~landlab_avalanche.AvalancheFlow`: what continues a run later, or elsewhere.

:meth:`~SavedState.save_state` and :meth:`~SavedState.load_state` are
methods of the component (a mixin); :mod:`landlab_avalanche.io.checkpoint`
writes the state to a netCDF file and reads it back, so that a stopped run
resumes bit for bit.
"""
import json

import numpy as np

from .fields import FLOW_DEPTH, X_VELOCITY, Y_VELOCITY
from .numerics.state import fields_in_sync
from .secondary import SecondaryReleases

#: The names of the state's arrays (:meth:`AvalancheFlow.save_state`): the solver's, then the parameters at nodes.
STATE_ARRAYS = ("H", "QX", "QY", "P", "mu", "entrainment", "stress_x", "stress_y")
#: The names of the state's numbers: the clocks, the sub-step count, the volume bookkeeping, the CFL number.
#: With secondary release areas (:meth:`AvalancheFlow.add_secondary_release`), the state also holds their
#: area number and thickness at nodes, their release times and volumes (NaN while pending), and their names.
SECONDARY_ARRAYS = ("secondary_area", "secondary_thickness", "secondary_time", "secondary_volume")
SECONDARY_NAMES = "secondary_names"
STATE_SCALARS = ("elapsed", "clock", "n_substeps", "volume_out", "volume_entrained", "volume_detrained",
                 "initial_volume", "cfl")


class SavedState:
    """Save and load of the component's state (a mixin of :class:`~landlab_avalanche.AvalancheFlow`)."""

    def _state_arrays(self):
        """The arrays of :data:`STATE_ARRAYS`, by name, as views (the solver's and the parameters at nodes)."""
        arrays = dict(self._solver.state_arrays(), P=self._P, mu=self._mu, entrainment=self._entrainment)
        return {name: arrays[name] for name in STATE_ARRAYS}

    def save_state(self):
        """Everything needed to continue this run later, as a copy that later steps leave alone.

        :meth:`load_state` puts it back, on this component (to rewind the
        run) or on one built with the same keywords on a grid of the same
        shape and boundaries (to continue it elsewhere: what
        :func:`~landlab_avalanche.io.write_checkpoint` saves to a file).

        Returns
        -------
        dict
            ``"parameters"``: the constructor's keywords (but the grid);
            ``"arrays"``: copies of the arrays of :data:`STATE_ARRAYS` (the
            solver's conserved state and face stresses, the coefficients at
            nodes), by name; ``"scalars"``: the numbers of
            :data:`STATE_SCALARS` (the clocks, the sub-step count, the volume
            bookkeeping, the CFL number); ``"fields"``: copies of the
            component's node fields on the grid, by name;
            ``"fields_in_sync"``: whether those fields are the state (False
            if they were changed since the last call: the next call reads them).

        Examples
        --------
        Rewind a run by one second and run that second again:

        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((5, 8), xy_spacing=2.0)
        >>> _ = grid.add_field("topographic__elevation", -0.7 * grid.x_of_node, at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[grid.core_nodes[:3]] = 1.0
        >>> flow = AvalancheFlow(grid, basal_friction_angle=30.0)
        >>> flow.run_one_step(1.0)
        >>> state = flow.save_state()
        >>> flow.run_one_step(1.0)
        >>> after = h.copy()
        >>> flow.load_state(state)
        >>> flow.elapsed_time, bool(np.array_equal(h, state["fields"]["avalanche__flow_depth"]))
        (1.0, True)
        >>> flow.run_one_step(1.0)
        >>> bool(np.array_equal(h, after))
        True
        """
        fields = self._grid.at_node
        in_sync = not self._stale and fields_in_sync(
            *(fields[name].reshape(self._shape) for name in (FLOW_DEPTH, X_VELOCITY, Y_VELOCITY)), self._solver.U, self._solver.T
        )
        state = {
            "parameters": dict(self._parameters),
            "arrays": {name: array.copy() for name, array in self._state_arrays().items()},
            "scalars": {name: getattr(self, "_" + name) for name in STATE_SCALARS},
            "fields": {name: np.array(fields[name]) for name in self._info if name in fields},
            "fields_in_sync": bool(in_sync),
        }
        if self._secondary.areas:  # the secondary release areas, pending or released (SECONDARY_ARRAYS)
            names, *arrays = self._secondary.arrays(self._shape)
            state["arrays"].update(zip(SECONDARY_ARRAYS, arrays))
            state["scalars"][SECONDARY_NAMES] = json.dumps(names)
        return state

    def load_state(self, state):
        """Put back a state that :meth:`save_state` returned (a rewind, or a run continued on another component).

        The component must have been built with the state's
        ``"parameters"`` on a grid of the same shape and boundaries; its
        node fields, arrays and numbers become the state's, and the run goes
        on from there (its sub-steps start afresh: the motion of the last
        sub-step before the state is not kept).

        Parameters
        ----------
        state : dict
            What :meth:`save_state` returned; ``"arrays"`` and ``"scalars"``
            may hold a part of :data:`STATE_ARRAYS` and :data:`STATE_SCALARS`,
            ``"fields"`` any node fields of the grid (a checkpoint's all of
            them); ``"parameters"`` is not read.

        Examples
        --------
        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((4, 6), xy_spacing=2.0)
        >>> _ = grid.add_zeros("topographic__elevation", at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[grid.core_nodes[0]] = 1.0
        >>> flow = AvalancheFlow(grid)
        >>> state = flow.save_state()
        >>> flow.run_one_step(2.0)
        >>> flow.load_state(state)
        >>> flow.elapsed_time, flow.number_of_substeps, float(h.max())
        (0.0, 0, 1.0)
        """
        at_node = self._grid.at_node
        for name, values in state["fields"].items():
            if name not in at_node:
                raise ValueError(f"state: the grid has no node field {name!r}")
            at_node[name][:] = values
        arrays, scalars = dict(state["arrays"]), dict(state["scalars"])
        if SECONDARY_NAMES in scalars:
            self._secondary = SecondaryReleases.from_arrays(
                json.loads(scalars.pop(SECONDARY_NAMES)), *(arrays.pop(name) for name in SECONDARY_ARRAYS)
            )
        targets = self._state_arrays()
        for name, values in arrays.items():
            if name not in targets:
                raise ValueError(f"state: unknown array {name!r}; the state's arrays are {', '.join(STATE_ARRAYS)}")
            if targets[name].shape != values.shape:
                raise ValueError(f"checkpoint: {name} has shape {values.shape}, expected {targets[name].shape}")
            targets[name][...] = values
        for name, value in scalars.items():
            if name not in STATE_SCALARS:
                raise ValueError(f"state: unknown number {name!r}; the state's numbers are {', '.join(STATE_SCALARS)}")
            setattr(self, "_" + name, type(getattr(self, "_" + name))(value))
        self._entrains = bool(np.any(self._entrainment > 0.0))
        self._configure_solver()
        self._solver.load(self._solver.H.copy(), self._solver.QX.copy(), self._solver.QY.copy())
        self._stale = not state.get("fields_in_sync", False)
