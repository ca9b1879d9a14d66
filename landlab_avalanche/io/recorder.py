"""Recording a run at chosen times into an xarray Dataset with CF attributes, written as netCDF4."""
import math

import numpy as np
import xarray as xr

from .._validation import finite_positive
from ..progress import progress_bar
from .dem import get_crs_wkt
from ..fields import (
    ARRIVAL_TIME, DEPOSIT_DEPTH, ERODIBLE_DEPTH, FLOW_DEPTH, MAX_FLOW_DEPTH, MAX_PRESSURE,
    MAX_SPEED, SPEED, TOPOGRAPHY, X_VELOCITY, Y_VELOCITY,
)

_CF_VERSION = "CF-1.8"

#: (units, long name) of the variables a recording holds; CF standard names where one exists.
_VARIABLES = {
    FLOW_DEPTH: ("m", "bed-normal thickness of the flowing mass", None),
    X_VELOCITY: ("m s-1", "depth-averaged bed-parallel velocity, grid x component", None),
    Y_VELOCITY: ("m s-1", "depth-averaged bed-parallel velocity, grid y component", None),
    SPEED: ("m s-1", "magnitude of the depth-averaged bed-parallel velocity", None),
    TOPOGRAPHY: ("m", "land surface topographic elevation", "surface_altitude"),
    MAX_FLOW_DEPTH: ("m", "peak bed-normal flow thickness", None),
    MAX_SPEED: ("m s-1", "peak flow speed where the flow is at least peak_threshold thick", None),
    MAX_PRESSURE: ("Pa", "peak dynamic pressure rho |u|^2 where the flow is at least peak_threshold thick", None),
    ARRIVAL_TIME: ("s", "time of first arrival of flow at least peak_threshold thick", None),
    DEPOSIT_DEPTH: ("m", "bed-normal thickness of the mass at the last record (the deposit once stopped)", None),
    ERODIBLE_DEPTH: ("m", "bed-normal thickness of erodible bed material left", None),
}

_LOG = {
    "volume": ("m3", "volume of flowing and deposited mass in the domain"),
    "flowing_volume": ("m3", "volume of the mass that is moving"),
    "volume_out": ("m3", "volume that has left through open boundaries"),
    "volume_entrained": ("m3", "volume taken up from the erodible bed"),
    "kinetic_energy": ("J", "kinetic energy of the flow"),
    "centre_of_mass_x": ("m", "x of the centre of mass"),
    "centre_of_mass_y": ("m", "y of the centre of mass"),
    "centre_of_mass_z": ("m", "bed elevation at the centre of mass (mass-weighted mean elevation)"),
}


class Recorder:
    """Snapshots of an :class:`~landlab_avalanche.AvalancheFlow` run at chosen times, as an xarray Dataset.

    Each record stores the flow thickness and the two velocity components
    on (time, y, x); every record also appends a row to the mass log
    (volume, flowing volume, volume out, volume entrained, kinetic energy
    and centre of mass). The Dataset also holds the terrain, the peak
    fields, the first-arrival time and the deposit (the thickness at the
    last record), with CF attributes and a ``crs`` grid mapping when the
    grid carries a CRS in ``grid.at_grid["crs__wkt"]``.

    Parameters
    ----------
    flow : AvalancheFlow
        The component to record.
    times : array_like of float, optional
        Times (s, on the component's clock ``elapsed_time``) at which
        :meth:`run` records. The time of creation is always recorded.
    interval : float, optional
        Record every ``interval`` seconds instead of at ``times``.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche import AvalancheFlow
    >>> from landlab_avalanche.io import Recorder
    >>> grid = RasterModelGrid((5, 8), xy_spacing=2.0)
    >>> z = grid.add_field("topographic__elevation", -0.7 * grid.x_of_node, at="node")
    >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
    >>> h[grid.core_nodes[:3]] = 1.0
    >>> flow = AvalancheFlow(grid, basal_friction_angle=30.0)
    >>> recorder = Recorder(flow, interval=0.5)
    >>> recorder.run(2.0)
    2.0
    >>> ds = recorder.to_dataset()
    >>> ds["avalanche__flow_depth"].dims, ds.sizes["time"]
    (('time', 'y', 'x'), 5)
    >>> [float(t) for t in ds["time"]]
    [0.0, 0.5, 1.0, 1.5, 2.0]
    """

    def __init__(self, flow, times=None, interval=None):
        from ..component import AvalancheFlow

        if not isinstance(flow, AvalancheFlow):
            raise ValueError(f"flow: must be an AvalancheFlow component (got {type(flow).__name__})")
        self._flow = flow
        grid = flow.grid
        self._shape = grid.shape
        if times is not None and interval is not None:
            raise ValueError("times, interval: give one or the other, not both")
        if interval is not None:
            interval = finite_positive("interval", interval, "s")
        self._interval = interval
        if times is not None:
            try:
                times = np.asarray(times, dtype=float).ravel()
            except (TypeError, ValueError):
                raise ValueError(f"times: must be numbers of seconds (got {times!r})") from None
            if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0.0):
                raise ValueError(f"times: must be finite and strictly increasing (s) (got {times})")
            if times.size and times[0] < flow.elapsed_time:
                raise ValueError(
                    f"times: {times[0]} s lies before the component's current time {flow.elapsed_time} s"
                )
        self._times = times
        self._time, self._h, self._u, self._v = [], [], [], []
        self._log = {name: [] for name in _LOG}
        self._log_time = []
        self.record()

    @property
    def flow(self):
        """The component recorded."""
        return self._flow

    @property
    def times(self):
        """Times of the snapshots taken so far (s)."""
        return np.array(self._time)

    def _tolerance(self):
        """Times closer than this (s) are the same time: the component's clock carries round-off."""
        scale = self._interval if self._interval is not None else 1.0
        return 1e-9 * max(1.0, scale, abs(self._flow.elapsed_time))

    def record(self, time=None):
        """Take a snapshot of the flow now (and a row of the mass log).

        Parameters
        ----------
        time : float, optional
            The time (s) to label it with; default the component's
            ``elapsed_time``. A record within round-off of the previous one
            is not taken again.
        """
        grid = self._flow.grid
        t = self._flow.elapsed_time if time is None else float(time)
        if self._time and abs(t - self._time[-1]) <= self._tolerance():
            return
        self._time.append(t)
        for name, store in ((FLOW_DEPTH, self._h), (X_VELOCITY, self._u),
                            (Y_VELOCITY, self._v)):
            store.append(grid.at_node[name].reshape(self._shape).copy())
        self.log(t)

    def log(self, time=None):
        """Append a row to the mass log only (no snapshot); ``time`` as in :meth:`record`."""
        flow = self._flow
        t = flow.elapsed_time if time is None else float(time)
        if self._log_time and abs(t - self._log_time[-1]) <= self._tolerance():
            return
        self._log_time.append(t)
        com = flow.centre_of_mass
        values = {
            "volume": flow.volume,
            "flowing_volume": flow.flowing_volume,
            "volume_out": flow.volume_out,
            "volume_entrained": flow.volume_entrained,
            "kinetic_energy": flow.kinetic_energy,
            "centre_of_mass_x": com[0],
            "centre_of_mass_y": com[1],
            "centre_of_mass_z": com[2],
        }
        for name, value in values.items():
            self._log[name].append(value)

    def _next_time(self, now):
        """The first output time later than ``now`` by more than round-off (inf if none)."""
        tol = self._tolerance()
        if self._interval is not None:
            k = math.floor(now / self._interval) + 1
            while k * self._interval <= now + tol:
                k += 1
            return round(k * self._interval, 12)  # 3 x 0.1 is labelled 0.3, as a user types it
        if self._times is None:
            return math.inf
        later = self._times[self._times > now + tol]
        return float(later[0]) if later.size else math.inf

    def run(self, duration, until_stopped=False, progress=False, kinetic_energy_fraction=0.0):
        """Run the flow for ``duration`` seconds, recording at the chosen times and at the end.

        Parameters
        ----------
        duration : float
            Time to run (s), finite and > 0.
        until_stopped : bool, optional
            End early, with a record at the stopping time, once the flow has
            stopped by the rule of :meth:`AvalancheFlow.run_until_stopped
            <landlab_avalanche.AvalancheFlow.run_until_stopped>`
            (:class:`~landlab_avalanche.stop_rule.StopRule`): every velocity
            is zero, or the kinetic energy is below
            ``kinetic_energy_fraction`` times its peak during this call.
        progress : bool or text stream, optional
            Show the progress over ``duration``
            (:class:`~landlab_avalanche.progress.Progress`: model time, wall
            time, volume and kinetic energy) on standard error (True) or on
            the text stream given: a rich progress bar in a terminal, a
            plain line every 10 % of ``duration`` or 30 s of wall time
            elsewhere. False (default) prints nothing.
        kinetic_energy_fraction : float, optional
            Fraction (-) in [0, 1) of the peak kinetic energy below which the
            flow counts as stopped (``until_stopped`` only); 0 (default) waits
            for every velocity to be zero.

        Returns
        -------
        float
            The time run (s). Why the run ended is kept in
            :attr:`stop_reason` and in the dataset's attributes.

        Examples
        --------
        A column collapsing on flat ground, in a walled box, comes to a
        true stop:

        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> from landlab_avalanche.io import Recorder
        >>> grid = RasterModelGrid((7, 7), xy_spacing=1.0)
        >>> grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
        >>> _ = grid.add_zeros("topographic__elevation", at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[24] = 0.5
        >>> recorder = Recorder(AvalancheFlow(grid, basal_friction_angle=30.0), interval=1.0)
        >>> t = recorder.run(60.0, until_stopped=True, kinetic_energy_fraction=1e-3)
        >>> t < 60.0, recorder.stop_reason, recorder.to_dataset().attrs["stop_reason"]
        (True, 'stopped', 'stopped')
        """
        from ..stop_rule import StopRule, check_fraction

        flow = self._flow
        duration = finite_positive("duration", duration, "s")
        fraction = check_fraction(kinetic_energy_fraction)
        if fraction > 0.0 and not until_stopped:
            raise ValueError(
                f"kinetic_energy_fraction: a stop criterion ({fraction}) needs until_stopped=True"
            )
        rule = StopRule(fraction)  # one rule, one peak, for the whole run
        start = flow.elapsed_time
        end = start + duration
        tol = self._tolerance()
        reason = "max_time"
        bar = progress_bar(progress, duration, lambda: (flow.volume, flow.kinetic_energy), start)
        finished = False
        try:
            while flow.elapsed_time < end - tol:
                now = flow.elapsed_time
                target = self._next_time(now)
                label = target
                if target >= end - tol:  # the end of the run (an output time if within round-off of one)
                    target, label = end, (target if abs(target - end) <= tol else None)
                stopped = False
                if until_stopped:
                    flow._run_until(target - now, rule, bar)  # the bar follows every sub-step
                    stopped = flow.stop_reason != "max_time"
                else:
                    flow.run_one_step(target - now)
                if bar is not None:
                    bar.update(flow.elapsed_time)
                if stopped:
                    reason = flow.stop_reason
                    break
                if label is not None:
                    self.record(label)
            self.record()
            finished = True
        finally:
            if bar is not None and bar is not progress:
                bar.close(f"ended: {reason}" if finished else None)
        self._stop_reason = reason
        self._stop_fraction = fraction if until_stopped else None
        return flow.elapsed_time - start

    _stop_reason = None
    _stop_fraction = None

    @property
    def stop_reason(self):
        """Why the last :meth:`run` ended (None before the first).

        ``"stopped"`` (every velocity zero) or ``"kinetic_energy"`` (below the
        fraction of its peak) with ``until_stopped``; ``"max_time"`` when the
        run lasted its whole duration.
        """
        return self._stop_reason

    def to_dataset(self):
        """The recording as an :class:`xarray.Dataset` with dimensions (time, y, x) and CF attributes."""
        grid = self._flow.grid
        n_cols = self._shape[1]
        x = grid.x_of_node[:n_cols].copy()
        y = grid.y_of_node[::n_cols].copy()
        crs = get_crs_wkt(grid)
        coords = {
            "time": ("time", np.array(self._time), {"units": "s", "long_name": "time since the component was created",
                                                   "axis": "T"}),
            "y": ("y", y, {"units": "m", "axis": "Y", "long_name": "y coordinate of node (cell centre)",
                           "standard_name": "projection_y_coordinate"}),
            "x": ("x", x, {"units": "m", "axis": "X", "long_name": "x coordinate of node (cell centre)",
                           "standard_name": "projection_x_coordinate"}),
            "log_time": ("log_time", np.array(self._log_time), {"units": "s", "long_name": "time of the mass-log row"}),
        }
        data = {}

        def add(name, dims, values):
            units, long_name, standard = _VARIABLES[name]
            attrs = {"units": units, "long_name": long_name}
            if standard:
                attrs["standard_name"] = standard
            if crs is not None and dims[-2:] == ("y", "x"):
                attrs["grid_mapping"] = "crs"
            data[name] = (dims, values, attrs)

        add(FLOW_DEPTH, ("time", "y", "x"), np.stack(self._h))
        add(X_VELOCITY, ("time", "y", "x"), np.stack(self._u))
        add(Y_VELOCITY, ("time", "y", "x"), np.stack(self._v))
        for name in (TOPOGRAPHY, MAX_FLOW_DEPTH, MAX_SPEED,
                     MAX_PRESSURE, ARRIVAL_TIME, ERODIBLE_DEPTH):
            if name in grid.at_node:
                add(name, ("y", "x"), grid.at_node[name].reshape(self._shape).copy())
        add(DEPOSIT_DEPTH, ("y", "x"), self._h[-1].copy())
        for name, (units, long_name) in _LOG.items():
            data[name] = ("log_time", np.array(self._log[name]), {"units": units, "long_name": long_name})
        status = np.asarray(grid.status_at_node).reshape(self._shape).astype(np.int8)
        data["node_status"] = (("y", "x"), status, {
            "long_name": "Landlab node status", "flag_values": np.array([0, 1, 2, 3, 4], dtype=np.int8),
            "flag_meanings": "core fixed_value fixed_gradient looped closed"})
        if crs is not None:
            data["crs"] = ((), np.int32(0), {"crs_wkt": crs, "spatial_ref": crs})
        attrs = {
            "Conventions": _CF_VERSION,
            "title": "landlab_avalanche run",
            "source": "landlab_avalanche AvalancheFlow",
            "dx": float(grid.dx),
            "dy": float(grid.dy),
            "density": float(self._flow.density),  # kg/m3: turns kinetic energy into the energy head
            "g": float(self._flow._g),
        }
        if self._stop_reason is not None:
            attrs["stop_reason"] = self._stop_reason  # why the last run() ended (stop_rule.STOP_REASONS)
            if self._stop_fraction is not None:
                attrs["stop_kinetic_energy_fraction"] = self._stop_fraction
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def to_netcdf(self, path):
        """Write :meth:`to_dataset` to a netCDF4 file at ``path`` (compressed); returns the path."""
        ds = self.to_dataset()
        encoding = {name: {"zlib": True, "complevel": 4} for name, var in ds.data_vars.items() if var.ndim >= 2}
        for name in (ARRIVAL_TIME,):
            if name in ds:
                encoding.setdefault(name, {})["_FillValue"] = np.nan
        ds.to_netcdf(path, engine="netcdf4", format="NETCDF4", encoding=encoding)
        return path

