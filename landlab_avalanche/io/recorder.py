"""Recording a run at chosen times into an xarray Dataset with CF attributes, in memory or streamed to netCDF4."""
import math
import os
import shutil

import numpy as np
import xarray as xr

from .._validation import finite_positive
from ..progress import progress_bar
from .dem import get_crs_wkt
from ..fields import (
    ARRIVAL_TIME, DEPOSIT_DEPTH, DETRAINED_DEPTH, ERODIBLE_DEPTH, FLOW_DEPTH, MAX_FLOW_DEPTH, MAX_PRESSURE,
    MAX_SPEED, SPEED, TOPOGRAPHY, X_VELOCITY, Y_VELOCITY,
)

#: The CF conventions the recorded netCDF files follow (their ``Conventions`` attribute).
CF_VERSION = "CF-1.8"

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
    DEPOSIT_DEPTH: ("m", "bed-normal thickness of the mass at the last record (the deposit once stopped), with the "
                    "snow detrained by resistance areas", None),
    DETRAINED_DEPTH: ("m", "bed-normal thickness of the snow detrained by resistance areas (forest)", None),
    ERODIBLE_DEPTH: ("m", "bed-normal thickness of erodible bed material left", None),
}

_LOG = {
    "volume": ("m3", "volume of flowing and deposited mass in the domain"),
    "flowing_volume": ("m3", "volume of the mass that is moving"),
    "volume_out": ("m3", "volume that has left through open boundaries"),
    "volume_entrained": ("m3", "volume taken up from the erodible bed"),
    "volume_detrained": ("m3", "volume detrained by resistance areas (forest), deposited"),
    "kinetic_energy": ("J", "kinetic energy of the flow"),
    "centre_of_mass_x": ("m", "x of the centre of mass"),
    "centre_of_mass_y": ("m", "y of the centre of mass"),
    "centre_of_mass_z": ("m", "bed elevation at the centre of mass (mass-weighted mean elevation)"),
}


#: The fields of every snapshot, on (time, y, x).
_SNAPSHOT_FIELDS = (FLOW_DEPTH, X_VELOCITY, Y_VELOCITY)
#: The fields written once, as they are when the recording is finished, on (y, x) (erodible depth: with
#: entrainment; detrained depth: with detrainment).
_FINAL_FIELDS = (TOPOGRAPHY, MAX_FLOW_DEPTH, MAX_SPEED, MAX_PRESSURE, ARRIVAL_TIME, ERODIBLE_DEPTH, DETRAINED_DEPTH)
#: Compression of the variables of two or more dimensions, in memory (to_netcdf) and streamed alike.
_COMPRESSION = {"zlib": True, "complevel": 4}
#: Length of a chunk of the time and mass-log variables of a streamed file (records).
_LOG_CHUNK = 1024
#: Largest number of rows (columns) of a snapshot's chunk in a streamed file: one record, tiles of at most
#: 512 x 512 nodes (2 MB), so that a reader of a small window does not unpack a whole large grid.
_TILE = 512


class Recorder:
    """Snapshots of an :class:`~landlab_avalanche.AvalancheFlow` run at chosen times, as an xarray Dataset.

    Each record stores the flow thickness and the two velocity components
    on (time, y, x); every record also appends a row to the mass log
    (volume, flowing volume, volume out, volume entrained, volume
    detrained, kinetic energy and centre of mass). The Dataset also holds
    the terrain, the peak fields, the first-arrival time, the deposit (the
    thickness at the last record, with the snow detrained by resistance
    areas), when the component entrains (an entrainment coefficient > 0
    somewhere) the erodible depth left and when it detrains
    (:attr:`~landlab_avalanche.AvalancheFlow.detrains`) the detrained depth, with CF
    attributes and a ``crs`` grid mapping when the grid carries a CRS in
    ``grid.at_grid["crs__wkt"]``.

    Without ``path`` the snapshots are kept in memory (three float64 arrays
    of the grid's size per record). With ``path`` each snapshot and each
    row of the mass log is appended to that netCDF4 file as it is taken
    (``time`` and ``log_time`` are unlimited dimensions), so memory does not
    grow with the number of records; the terrain, the peak fields, the
    arrival time, the deposit and the run's attributes (``stop_reason``)
    are written when the recording is finished: at the end of every
    :meth:`run`, by :meth:`close` (or leaving a ``with`` block) and by
    :meth:`to_dataset` and :meth:`to_netcdf`. The file is then complete
    and closed, readable by any netCDF4 reader; records taken after it
    (another :meth:`run`, or :meth:`record` by hand) reopen it and append.
    Either way the dataset is the same, variable for variable.

    A streamed record is durable once :meth:`record` returns: the snapshot
    and its row of the mass log are flushed by the netCDF library and
    synced to disk (``fsync``) before the time is counted. A process killed
    without warning (SIGKILL, a node that fails) leaves a file that opens
    with every record but at most the one being written; the final fields
    (peaks, arrival, deposit) are then still NaN, as they are written
    when the recording is finished. :meth:`run` with ``checkpoint`` also
    writes a checkpoint at its snapshots, from which :meth:`from_checkpoint`
    and :meth:`resume` continue the run into the same file, bit-identical to
    a run that was never stopped.

    Parameters
    ----------
    flow : AvalancheFlow
        The component to record.
    times : array_like of float, optional
        Times (s, on the component's clock ``elapsed_time``) at which
        :meth:`run` records. The time of creation is always recorded.
    interval : float, optional
        Record every ``interval`` seconds instead of at ``times``.
    path : str or os.PathLike, optional
        netCDF4 file to stream the recording to. A new file: an existing
        one is refused (a ValueError) unless ``overwrite`` is true; a
        recording never appends to a file it did not create.
    overwrite : bool, optional
        With ``path``: replace a file that exists there. Default False.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche import AvalancheFlow
    >>> from landlab_avalanche.io import Recorder
    >>> def released():
    ...     grid = RasterModelGrid((5, 8), xy_spacing=2.0)
    ...     _ = grid.add_field("topographic__elevation", -0.7 * grid.x_of_node, at="node")
    ...     h = grid.add_zeros("avalanche__flow_depth", at="node")
    ...     h[grid.core_nodes[:3]] = 1.0
    ...     return AvalancheFlow(grid, basal_friction_angle=30.0)
    >>> recorder = Recorder(released(), interval=0.5)
    >>> recorder.run(2.0)
    2.0
    >>> ds = recorder.to_dataset()
    >>> ds["avalanche__flow_depth"].dims, ds.sizes["time"]
    (('time', 'y', 'x'), 5)
    >>> [float(t) for t in ds["time"]]
    [0.0, 0.5, 1.0, 1.5, 2.0]

    Streamed to a file, the same recording; the file is complete when
    :meth:`run` returns, and ``to_dataset`` reads it back lazily:

    >>> import os, tempfile
    >>> folder = tempfile.TemporaryDirectory()
    >>> path = os.path.join(folder.name, "run.nc")
    >>> with Recorder(released(), interval=0.5, path=path) as streamed:
    ...     streamed.run(2.0)
    2.0
    >>> with streamed.to_dataset() as back:
    ...     back.load().identical(ds)
    True
    >>> Recorder(released(), interval=0.5, path=path)
    Traceback (most recent call last):
    ...
    ValueError: path: ... exists already; a recording writes a new file (remove it, ... or pass overwrite=True)
    >>> folder.cleanup()
    """

    def __init__(self, flow, times=None, interval=None, path=None, overwrite=False):
        self._setup(flow, times, interval)
        self._path = None if path is None else _new_file(path, overwrite)
        if self._path is not None:
            self._create_file()
        self.record()

    def _setup(self, flow, times, interval):
        """Check and keep the component and the output times; an empty recording, no file yet."""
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
        self._path = None
        self._nc = None  # the streamed file while it is open for writing
        self._readers = []  # the stores of the datasets to_dataset opened on the streamed file
        self._last_h = None  # streaming: the thickness of the last record (the deposit)
        self._plan = None  # the run in progress, as a checkpoint keeps it (see _run)

    @property
    def flow(self):
        """The component recorded."""
        return self._flow

    @property
    def path(self):
        """The netCDF4 file the recording is streamed to (None: kept in memory)."""
        return self._path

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
        if self._path is None:
            self._time.append(t)
            for name, store in ((FLOW_DEPTH, self._h), (X_VELOCITY, self._u),
                                (Y_VELOCITY, self._v)):
                store.append(grid.at_node[name].reshape(self._shape).copy())
        else:
            nc = self._writer()
            k = len(self._time)
            for name in _SNAPSHOT_FIELDS:
                nc[name][k, :, :] = grid.at_node[name].reshape(self._shape)
            nc["time"][k] = t  # last: a record is in the file once its time is
            self._time.append(t)
            self._last_h = grid.at_node[FLOW_DEPTH].reshape(self._shape).copy()
        self._log_row(t)
        self._sync()

    def log(self, time=None):
        """Append a row to the mass log only (no snapshot); ``time`` as in :meth:`record`. Streamed, synced."""
        self._log_row(time)
        self._sync()

    def _sync(self):
        """Make what was written to the streamed file durable: the library's buffers flushed, the file synced."""
        if self._nc is not None:
            self._nc.sync()
            with open(self._path, "rb") as f:
                os.fsync(f.fileno())

    def _log_row(self, time):
        flow = self._flow
        t = flow.elapsed_time if time is None else float(time)
        if self._log_time and abs(t - self._log_time[-1]) <= self._tolerance():
            return
        com = flow.centre_of_mass
        values = {
            "volume": flow.volume,
            "flowing_volume": flow.flowing_volume,
            "volume_out": flow.volume_out,
            "volume_entrained": flow.volume_entrained,
            "volume_detrained": flow.volume_detrained,
            "kinetic_energy": flow.kinetic_energy,
            "centre_of_mass_x": com[0],
            "centre_of_mass_y": com[1],
            "centre_of_mass_z": com[2],
        }
        if self._path is None:
            self._log_time.append(t)
            for name, value in values.items():
                self._log[name].append(value)
        else:
            nc = self._writer()
            k = len(self._log_time)
            for name, value in values.items():
                nc[name][k] = value
            nc["log_time"][k] = t
            self._log_time.append(t)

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

    def run(self, duration, until_stopped=False, progress=False, kinetic_energy_fraction=0.0, checkpoint=None,
            checkpoint_every=1, interrupt=None):
        """Run the flow for ``duration`` seconds, recording at the chosen times and at the end.

        A streamed recording (``path``) is finished when this returns: the
        file holds every record and the final fields, and is closed.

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
        checkpoint : str or os.PathLike, optional
            A streamed recording only: write a checkpoint
            (:func:`~landlab_avalanche.io.write_checkpoint`, with this
            recording's state and the run's) to this file after every
            ``checkpoint_every``-th snapshot, from which :meth:`from_checkpoint`
            and :meth:`resume` continue the run. It is replaced each time
            (atomically) and removed when the run ends, unless it ends
            ``"interrupted"`` or by an error.
        checkpoint_every : int, optional
            Snapshots between two checkpoints (counted from the first
            record of the recording), an integer >= 1. Default 1: at every
            snapshot.
        interrupt : callable, optional
            Asked after every sub-step (with ``until_stopped``; else after
            every output interval) whether to stop: a true value (such as the
            name of a signal from :class:`~landlab_avalanche.interrupt.SignalStop`)
            ends the run with :attr:`stop_reason` ``"interrupted"`` and a
            record of the state at that moment; the file is finished as at
            any other end.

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
        if interrupt is not None and not callable(interrupt):
            raise ValueError(f"interrupt: must be a callable (e.g. a SignalStop) or None, got {interrupt!r}")
        if checkpoint is not None:
            if self._path is None:
                raise ValueError("checkpoint: only a streamed recording (path=...) can be continued from a checkpoint")
            checkpoint = _new_file(checkpoint, overwrite=True)
            if os.path.abspath(checkpoint) == os.path.abspath(self._path):
                raise ValueError(f"checkpoint: {checkpoint!r} is the recording's own file; give another file")
        if isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, (int, np.integer)) \
                or checkpoint_every < 1:
            raise ValueError(f"checkpoint_every: must be an integer >= 1 (snapshots), got {checkpoint_every!r}")
        start = flow.elapsed_time
        plan = {"start": start, "end": start + duration, "until_stopped": bool(until_stopped), "fraction": fraction,
                "checkpoint": checkpoint, "checkpoint_every": int(checkpoint_every)}
        rule = StopRule(fraction, interrupt=interrupt)  # one rule, one peak, for the whole run
        return self._run(plan, rule, progress, interrupt)

    def _run(self, plan, rule, progress, interrupt):
        """The loop of :meth:`run` (and of :meth:`resume`): ``plan`` as run() makes it, ``rule`` a StopRule."""
        flow = self._flow
        start, end, until_stopped = plan["start"], plan["end"], plan["until_stopped"]
        self._plan = plan
        tol = self._tolerance()
        reason = "max_time"
        bar = progress_bar(progress, end - start, lambda: (flow.volume, flow.kinetic_energy), start)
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
                    flow.run_until(target, rule, bar)  # the bar follows every sub-step
                    stopped = flow.stop_reason != "max_time"
                else:
                    flow.run_one_step(target - now)
                if bar is not None:
                    bar.update(flow.elapsed_time)
                if stopped:
                    reason = flow.stop_reason
                    break
                if label is not None:
                    taken = len(self._time)
                    self.record(label)
                    if (plan["checkpoint"] is not None and len(self._time) > taken
                            and len(self._time) % plan["checkpoint_every"] == 0):
                        self._write_checkpoint(rule)
                if interrupt is not None and interrupt():
                    reason = "interrupted"
                    break
            self.record()
            finished = True
        finally:
            try:
                if bar is not None and bar is not progress:
                    bar.close(f"ended: {reason}" if finished else None)
            finally:
                if not finished and self._path is not None:
                    self._finish_after_error()
        self._stop_reason = reason
        self._stop_fraction = plan["fraction"] if until_stopped else None
        self._plan = None
        if self._path is not None:
            self._finish()
        if plan["checkpoint"] is not None and reason != "interrupted" and os.path.exists(plan["checkpoint"]):
            os.remove(plan["checkpoint"])  # the run is complete: nothing to continue
        return flow.elapsed_time - start

    def _write_checkpoint(self, rule):
        """The component, this recording and the run in progress, to the run's checkpoint file."""
        from .checkpoint import write_checkpoint

        plan = self._plan
        folder = os.path.dirname(os.path.abspath(plan["checkpoint"]))
        path = os.path.abspath(self._path)
        state = {
            "recorder": {
                # beside the checkpoint: by name, so that the folder can move
                "path": os.path.basename(path) if os.path.dirname(path) == folder else path,
                "records": len(self._time), "log_rows": len(self._log_time), "interval": self._interval,
                "times": None if self._times is None else [float(t) for t in self._times],
            },
            "run": {**plan, "checkpoint": os.path.basename(plan["checkpoint"]),
                    "peak_kinetic_energy": rule.peak_kinetic_energy},
        }
        write_checkpoint(self._flow, plan["checkpoint"], run_state=state)

    @classmethod
    def from_checkpoint(cls, checkpoint):
        """The recording and the component of a run stopped after a checkpoint of :meth:`run`, to :meth:`resume` it.

        The component is rebuilt from the checkpoint
        (:func:`~landlab_avalanche.io.read_checkpoint`) and the streamed file
        (named in the checkpoint, beside it) is reopened to append: the
        records it holds past the checkpoint's (taken before the run was
        stopped) are written again by the resumed run.

        Parameters
        ----------
        checkpoint : str or os.PathLike
            The ``checkpoint`` file of an unfinished :meth:`run`.

        Returns
        -------
        Recorder
            Its :attr:`flow` is the component at the checkpoint's time.

        Examples
        --------
        A run stopped (here: interrupted at once) continues where its last
        checkpoint was; the file ends as if the run had never stopped:

        >>> import os, tempfile
        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> from landlab_avalanche.io import Recorder
        >>> def released():
        ...     grid = RasterModelGrid((5, 8), xy_spacing=2.0)
        ...     _ = grid.add_field("topographic__elevation", -0.7 * grid.x_of_node, at="node")
        ...     h = grid.add_zeros("avalanche__flow_depth", at="node")
        ...     h[grid.core_nodes[:3]] = 1.0
        ...     return AvalancheFlow(grid, basal_friction_angle=30.0)
        >>> folder = tempfile.TemporaryDirectory()
        >>> path, check = (os.path.join(folder.name, name) for name in ("run.nc", "check.nc"))
        >>> calls = iter(range(1000))
        >>> stopped = Recorder(released(), interval=0.5, path=path)
        >>> _ = stopped.run(2.0, until_stopped=True, checkpoint=check, interrupt=lambda: next(calls) > 17)
        >>> stopped.stop_reason, [float(t) for t in stopped.times][:3]
        ('interrupted', [0.0, 0.5, 1.0])
        >>> again = Recorder.from_checkpoint(check)
        >>> again.resume()
        2.0
        >>> with again.to_dataset() as ds:
        ...     [float(t) for t in ds["time"]], ds.attrs["stop_reason"], os.path.exists(check)
        ([0.0, 0.5, 1.0, 1.5, 2.0], 'max_time', False)
        >>> folder.cleanup()
        """
        import netCDF4

        from .checkpoint import read_checkpoint, read_run_state

        state = read_run_state(checkpoint)
        if state is None or "recorder" not in state:
            raise ValueError(f"checkpoint: {os.fspath(checkpoint)!r} was not written by Recorder.run (no run state)")
        saved, plan = state["recorder"], dict(state["run"])
        folder = os.path.dirname(os.path.abspath(checkpoint))
        path = os.path.join(folder, saved["path"])
        if not os.path.isfile(path):
            raise ValueError(f"checkpoint: the recording {path!r} it continues is missing")
        flow = read_checkpoint(checkpoint)
        self = cls.__new__(cls)
        self._setup(flow, None, saved["interval"])
        if saved["times"] is not None:
            self._times = np.array(saved["times"], dtype=float)
        try:
            nc = netCDF4.Dataset(path, "a")
        except OSError as error:
            raise ValueError(f"checkpoint: cannot reopen the recording {path!r} to append to it ({error})") from None
        try:
            shape = (nc.dimensions["y"].size, nc.dimensions["x"].size) if "y" in nc.dimensions else None
            if shape != tuple(self._shape) or nc.dimensions["time"].size < saved["records"] \
                    or nc.dimensions["log_time"].size < saved["log_rows"]:
                raise ValueError(f"checkpoint: the recording {path!r} does not hold the {saved['records']} records "
                                 f"of a {self._shape[0]} x {self._shape[1]} grid that the checkpoint continues")
            self._time = [float(t) for t in nc["time"][:saved["records"]]]
            self._log_time = [float(t) for t in nc["log_time"][:saved["log_rows"]]]
        except BaseException:
            nc.close()
            raise
        self._path = path
        self._nc = nc
        self._limit_cache(nc)
        self._last_h = flow.grid.at_node[FLOW_DEPTH].reshape(self._shape).copy()  # the checkpoint's record
        plan["checkpoint"] = os.path.join(folder, plan["checkpoint"])
        self._resume_state = plan
        return self

    def resume(self, progress=False, interrupt=None):
        """Continue the run that :meth:`from_checkpoint` read, to its end; as :meth:`run` (same end, same stop rule).

        Parameters
        ----------
        progress : bool or text stream, optional
            As in :meth:`run` (over the whole run).
        interrupt : callable, optional
            As in :meth:`run`.

        Returns
        -------
        float
            The time run since the start of the original run (s).
        """
        from ..stop_rule import StopRule

        plan = getattr(self, "_resume_state", None)
        if plan is None:
            raise ValueError("resume: this recording was not read from a checkpoint (Recorder.from_checkpoint)")
        self._resume_state = None
        plan = {key: plan[key] for key in ("start", "end", "until_stopped", "fraction", "checkpoint",
                                           "checkpoint_every")} | {"peak": plan["peak_kinetic_energy"]}
        rule = StopRule(plan["fraction"], interrupt=interrupt)
        rule.begin(plan.pop("peak") or 0.0)  # the peak seen before the checkpoint
        return self._run(plan, rule, progress, interrupt)

    _stop_reason = None
    _stop_fraction = None

    @property
    def stop_reason(self):
        """Why the last :meth:`run` ended (None before the first).

        ``"stopped"`` (every velocity zero) or ``"kinetic_energy"`` (below the
        fraction of its peak) with ``until_stopped``; ``"max_time"`` when the
        run lasted its whole duration; ``"interrupted"`` when ``interrupt``
        asked it to stop.
        """
        return self._stop_reason

    def close(self):
        """Finish the recording: a streamed file gets the final fields and is closed (nothing to do in memory).

        :meth:`run` does this at its end already; call it (or use the
        recorder in a ``with`` block) after records taken by hand with
        :meth:`record`. Records taken later reopen the file and append.
        """
        if self._path is not None:
            self._finish()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def to_dataset(self):
        """The recording as an :class:`xarray.Dataset` with dimensions (time, y, x) and CF attributes.

        Streamed (``path``), the recording is finished first and the dataset
        reads the file lazily: a view of the recording as it is now, to be
        closed (or used in a ``with`` block) when done with it; the next
        record closes it, and a new call sees the later records.
        """
        if self._path is not None:
            self._finish()
            store = xr.backends.NetCDF4DataStore.open(self._path, mode="r")
            self._readers.append(store)
            return xr.open_dataset(store)
        grid = self._flow.grid
        data = {}
        for name, values in ((FLOW_DEPTH, self._h), (X_VELOCITY, self._u), (Y_VELOCITY, self._v)):
            data[name] = (("time", "y", "x"), np.stack(values), self._attrs(name))
        for name in self._final_names():
            data[name] = (("y", "x"), grid.at_node[name].reshape(self._shape).copy(), self._attrs(name))
        data[DEPOSIT_DEPTH] = (("y", "x"), self._deposit(self._h[-1]), self._attrs(DEPOSIT_DEPTH))
        for name, (units, long_name) in _LOG.items():
            data[name] = ("log_time", np.array(self._log[name]), {"units": units, "long_name": long_name})
        status, status_attrs = self._node_status()
        data["node_status"] = (("y", "x"), status, status_attrs)
        crs = get_crs_wkt(grid)
        if crs is not None:
            data["crs"] = ((), np.int32(0), {"crs_wkt": crs, "spatial_ref": crs})
        x, y = self._xy()
        coords = {
            "time": ("time", np.array(self._time), _COORDINATES["time"]),
            "y": ("y", y, _COORDINATES["y"]),
            "x": ("x", x, _COORDINATES["x"]),
            "log_time": ("log_time", np.array(self._log_time), _COORDINATES["log_time"]),
        }
        return xr.Dataset(data, coords=coords, attrs={**self._file_attrs(), **self._run_attrs()})

    def to_netcdf(self, path):
        """Write :meth:`to_dataset` to a netCDF4 file at ``path`` (compressed); returns the path.

        A streamed recording is finished and its file copied to ``path``
        (nothing is copied when ``path`` is that file).
        """
        if self._path is not None:
            self._finish()
            if not (os.path.exists(path) and os.path.samefile(path, self._path)):
                shutil.copyfile(self._path, path)
            return path
        ds = self.to_dataset()
        encoding = {name: dict(_COMPRESSION) for name, var in ds.data_vars.items() if var.ndim >= 2}
        for name in (ARRIVAL_TIME,):
            if name in ds:
                encoding.setdefault(name, {})["_FillValue"] = np.nan
        ds.to_netcdf(path, engine="netcdf4", format="NETCDF4", encoding=encoding)
        return path

    # ------------------------------------------------------- what both modes write
    def _final_names(self):
        """The fields written once: those the grid has, the erodible (detrained) depth only if the component entrains (detrains)."""
        at_node = self._flow.grid.at_node
        return [name for name in _FINAL_FIELDS
                if name in at_node and (name != ERODIBLE_DEPTH or self._flow.entrains)
                and (name != DETRAINED_DEPTH or self._flow.detrains)]

    def _deposit(self, h):
        """The deposit: the thickness ``h`` of the last record, plus the detrained snow if the component detrains.

        The detrained depth is the grid's when the recording is finished (that of the last record after a
        :meth:`run`, which records at its end).
        """
        if not self._flow.detrains:
            return h.copy()
        return h + self._flow.grid.at_node[DETRAINED_DEPTH].reshape(self._shape)

    def _attrs(self, name):
        """CF attributes of the variable ``name`` on (y, x) or (time, y, x)."""
        units, long_name, standard = _VARIABLES[name]
        attrs = {"units": units, "long_name": long_name}
        if standard:
            attrs["standard_name"] = standard
        if get_crs_wkt(self._flow.grid) is not None:
            attrs["grid_mapping"] = "crs"
        return attrs

    def _xy(self):
        grid = self._flow.grid
        n_cols = self._shape[1]
        return grid.x_of_node[:n_cols].copy(), grid.y_of_node[::n_cols].copy()

    def _node_status(self):
        status = np.asarray(self._flow.grid.status_at_node).reshape(self._shape).astype(np.int8)
        return status, {
            "long_name": "Landlab node status", "flag_values": np.array([0, 1, 2, 3, 4], dtype=np.int8),
            "flag_meanings": "core fixed_value fixed_gradient looped closed"}

    def _file_attrs(self):
        grid = self._flow.grid
        return {
            "Conventions": CF_VERSION,
            "title": "landlab_avalanche run",
            "source": "landlab_avalanche AvalancheFlow",
            "dx": float(grid.dx),
            "dy": float(grid.dy),
            "density": float(self._flow.density),  # kg/m3: turns kinetic energy into the energy head
            "g": float(self._flow.g),
        }

    def _run_attrs(self):
        """Why the last run() ended (stop_rule.STOP_REASONS) and its energy fraction; empty before a run."""
        attrs = {}
        if self._stop_reason is not None:
            attrs["stop_reason"] = self._stop_reason
            if self._stop_fraction is not None:
                attrs["stop_kinetic_energy_fraction"] = self._stop_fraction
        areas = self._flow.secondary_releases
        if areas:  # when each secondary release area went (AvalancheFlow.add_secondary_release)
            attrs["secondary_releases"] = "; ".join(
                f"{a.name}: " + ("not reached" if a.time is None else f"released at {a.time:.6g} s, {a.volume:.6g} m3")
                for a in areas)
        return attrs

    # ------------------------------------------------------------------ streaming
    def _create_file(self):
        """Make the streamed file: dimensions, coordinates, node status, CRS and empty variables."""
        import netCDF4

        ny, nx = self._shape
        x, y = self._xy()
        nc = netCDF4.Dataset(self._path, "w", format="NETCDF4")
        try:
            nc.createDimension("time", None)
            nc.createDimension("y", ny)
            nc.createDimension("x", nx)
            nc.createDimension("log_time", None)
            for name in _SNAPSHOT_FIELDS:
                self._variable(nc, name, ("time", "y", "x"), self._attrs(name), chunksizes=self._chunks(),
                               **_COMPRESSION)
            self._limit_cache(nc)
            for name in self._final_names() + [DEPOSIT_DEPTH]:
                self._variable(nc, name, ("y", "x"), self._attrs(name), **_COMPRESSION)
            for name, (units, long_name) in _LOG.items():
                self._variable(nc, name, ("log_time",), {"units": units, "long_name": long_name},
                               chunksizes=(_LOG_CHUNK,))
            status, status_attrs = self._node_status()
            var = nc.createVariable("node_status", "i1", ("y", "x"), **_COMPRESSION)
            var.setncatts(status_attrs)
            var[:] = status
            crs = get_crs_wkt(self._flow.grid)
            if crs is not None:
                var = nc.createVariable("crs", "i4", ())
                var.setncatts({"crs_wkt": crs, "spatial_ref": crs})
                var.assignValue(0)
            self._variable(nc, "time", ("time",), _COORDINATES["time"], chunksizes=(_LOG_CHUNK,))
            self._variable(nc, "y", ("y",), _COORDINATES["y"])[:] = y
            self._variable(nc, "x", ("x",), _COORDINATES["x"])[:] = x
            self._variable(nc, "log_time", ("log_time",), _COORDINATES["log_time"], chunksizes=(_LOG_CHUNK,))
            nc.setncatts(self._file_attrs())
        except BaseException:
            nc.close()
            raise
        self._nc = nc

    def _chunks(self):
        """The chunk of a snapshot variable: one record, the grid in near-equal tiles of at most _TILE nodes a side."""
        return (1, *(math.ceil(n / math.ceil(n / _TILE)) for n in self._shape))

    def _limit_cache(self, nc):
        """A chunk cache of two chunks per snapshot variable (the library's default, 64 MB each, would fill
        with written chunks): every record writes whole chunks, which need no cache."""
        size = 2 * 8 * math.prod(self._chunks())
        for name in _SNAPSHOT_FIELDS:
            nc[name].set_var_chunk_cache(size=size)

    @staticmethod
    def _variable(nc, name, dims, attrs, **kw):
        """A float64 variable with a NaN fill value (as xarray writes them) and ``attrs``."""
        var = nc.createVariable(name, "f8", dims, fill_value=np.nan, **kw)
        var.setncatts(attrs)
        return var

    def _writer(self):
        """The streamed file, open for writing (reopened to append, the datasets read from it closed first)."""
        if self._nc is None:
            import netCDF4

            for store in self._readers:  # HDF5 will not open for writing a file this process reads
                store.close()
            try:
                nc = netCDF4.Dataset(self._path, "a")
            except OSError as error:
                raise ValueError(
                    f"path: cannot reopen {self._path!r} to append to it ({error}); is it open elsewhere?"
                ) from error
            self._limit_cache(nc)
            self._nc = nc
        return self._nc

    def _finish(self):
        """Write the final fields, the deposit and the run's attributes to the streamed file, and close it."""
        grid = self._flow.grid
        nc = self._writer()
        try:
            for name in self._final_names():
                if name not in nc.variables:
                    self._variable(nc, name, ("y", "x"), self._attrs(name), **_COMPRESSION)
                nc[name][:, :] = grid.at_node[name].reshape(self._shape)
            nc[DEPOSIT_DEPTH][:, :] = self._deposit(self._last_h)
            run_attrs = self._run_attrs()
            for key in ("stop_reason", "stop_kinetic_energy_fraction", "secondary_releases"):
                if key in run_attrs:
                    nc.setncattr(key, run_attrs[key])
                elif key in nc.ncattrs():
                    nc.delncattr(key)
        finally:
            nc.close()
            self._nc = None

    def _finish_after_error(self):
        """After a run that raised: leave the file closed and readable with the records taken, if it can be."""
        try:
            self._finish()
        except Exception:  # the run's own error is the one to see
            self._nc = None


#: Attributes of the coordinates.
_COORDINATES = {
    "time": {"units": "s", "long_name": "time since the component was created", "axis": "T"},
    "y": {"units": "m", "axis": "Y", "long_name": "y coordinate of node (cell centre)",
          "standard_name": "projection_y_coordinate"},
    "x": {"units": "m", "axis": "X", "long_name": "x coordinate of node (cell centre)",
          "standard_name": "projection_x_coordinate"},
    "log_time": {"units": "s", "long_name": "time of the mass-log row"},
}


def _new_file(path, overwrite):
    """``path`` as a str, checked to be a new file (or one to replace with ``overwrite``) in a folder that exists."""
    try:
        path = os.fsdecode(os.fspath(path))
    except TypeError:
        raise ValueError(f"path: must be a file path, a str or os.PathLike (got {path!r})") from None
    if os.path.isdir(path):
        raise ValueError(f"path: {path!r} is a folder; give the netCDF file's name, e.g. run.nc")
    if os.path.exists(path) and not overwrite:
        raise ValueError(
            f"path: {path!r} exists already; a recording writes a new file "
            "(remove it, choose another path, or pass overwrite=True)"
        )
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise ValueError(f"path: the folder {folder!r} of {path!r} does not exist")
    return path
