"""The application layer: a run of a configuration, of a DEM and a release file, and of the built-in example.

What the command line (:mod:`landlab_avalanche.cli`), the ensemble
(:mod:`landlab_avalanche.ensemble`) and Python users call to turn inputs
into results on disk: :func:`run_config` (a checked run file,
:mod:`landlab_avalanche.config`), :func:`run_files` (a DEM and a release
file, the options of ``landlab-avalanche run``) and :func:`run_example`
(the built-in example, measured). Nothing here parses arguments or prints:
``cli.py`` does that.
"""
import math
import pathlib
import time
import warnings

import numpy as np

from .fields import FLOW_DEPTH, MAX_FLOW_DEPTH, MAX_PRESSURE, MAX_SPEED, TOPOGRAPHY

#: Default kinetic-energy fraction of the stop test of both commands: the
#: flow counts as stopped when its kinetic energy is below 1 % of its peak
#: (AvaFrame's default), i.e. its rms speed is below 10 % of the peak rms
#: speed; a true stop ends the run too. On real DEMs a film creeps on for
#: minutes after the deposit has formed: a true stop (0) may never come.
STOP_FRACTION = 0.01


#: Default thickness (m) above which a node counts as reached by the flow
#: (peak thickness) or as part of the deposit (final thickness).
RUNOUT_THRESHOLD = 0.01


def describe_stop(reason, stop_fraction):
    """The "flow stopped" line of a summary: yes or no, and why, from a ``stop_reason``.

    Examples
    --------
    >>> from landlab_avalanche.runs import describe_stop
    >>> describe_stop("kinetic_energy", 0.01)
    'yes (kinetic energy below 0.01 of its peak)'
    >>> describe_stop("max_time", 0.01)
    'no (max time reached)'
    """
    if reason == "stopped":
        return "yes (every velocity is zero)"
    if reason == "kinetic_energy":
        return f"yes (kinetic energy below {stop_fraction:g} of its peak)"
    if reason == "interrupted":
        return "no (stopped by a signal)"
    return "no (max time reached)"


def run_example(
    cell_size=10.0,
    friction_angle=30.0,
    earth_pressure="yield_criterion",
    max_time=120.0,
    stop_fraction=STOP_FRACTION,
    runout_threshold=RUNOUT_THRESHOLD,
    progress=False,
):
    """Run the built-in example and measure it.

    Builds :func:`landlab_avalanche.examples.inclined_plane_to_flat`, runs
    :meth:`AvalancheFlow.run_until_stopped` and measures the result.

    Parameters
    ----------
    cell_size : float
        Horizontal node spacing (m).
    friction_angle : float
        Basal friction angle (deg).
    earth_pressure : str
        Earth-pressure law of :class:`AvalancheFlow`.
    max_time : float
        Longest time to simulate (s).
    stop_fraction : float
        Kinetic-energy fraction (-) of the stop test.
    runout_threshold : float
        Thickness (m) above which a node counts as reached or deposited.
    progress : bool
        Show a progress bar on standard error.

    Returns
    -------
    results : dict
        The measured quantities (see :func:`format_results`).
    grid : RasterModelGrid
        The grid with the fields after the run.
    """
    from .component import AvalancheFlow
    from .examples import inclined_plane_to_flat
    from .io import Recorder
    from .runout import reach, runout

    start = time.perf_counter()
    grid = inclined_plane_to_flat(cell_size=cell_size)
    flow = AvalancheFlow(grid, basal_friction_angle=friction_angle, earth_pressure=earth_pressure)

    x, y = grid.x_of_node, grid.y_of_node
    z = grid.at_node[TOPOGRAPHY]
    h = grid.at_node[FLOW_DEPTH]
    released = h > runout_threshold
    com0 = flow.centre_of_mass

    recorder = Recorder(flow, interval=1.0)  # its mass log holds the centre of mass's path
    run = recorder.run(max_time, until_stopped=True, kinetic_energy_fraction=stop_fraction, progress=progress)
    wall = time.perf_counter() - start
    stop = describe_stop(flow.stop_reason, stop_fraction)
    com1 = flow.centre_of_mass
    with warnings.catch_warnings():  # mass that left: the table says so itself (format_results)
        warnings.simplefilter("ignore", UserWarning)
        summary = runout(recorder.to_dataset(), thickness_threshold=runout_threshold)
    released_volume = flow.initial_volume
    balance = flow.volume_balance_error

    # the deposit front: the same definition as the runout (runout.reach), on the deposit
    _, far, deposit, fall = reach(x, y, z, released, h > runout_threshold)
    deposit_angle = math.degrees(math.atan2(fall, deposit)) if deposit > 0.0 else math.nan

    results = {
        "grid": f"{grid.shape[0]} x {grid.shape[1]} nodes, {cell_size:g} m cells",
        "friction_angle": float(friction_angle),
        "internal_friction_angle": flow.internal_friction_angle,
        "earth_pressure": earth_pressure,
        "density": flow.density,
        "simulated_time": run,
        "stopped": stop,
        "stop_reason": flow.stop_reason,
        "substeps": flow.number_of_substeps,
        "wall_time": wall,
        "released_volume": released_volume,
        "volume_in_domain": flow.volume,
        "volume_out": flow.volume_out,
        "volume_balance_error": balance,
        "peak_flow_depth": float(grid.at_node[MAX_FLOW_DEPTH].max()),
        "peak_speed": float(grid.at_node[MAX_SPEED].max()),
        "peak_pressure": float(grid.at_node[MAX_PRESSURE].max()) / 1000.0,
        "runout_threshold": runout_threshold,
        "runout": summary.runout_length,
        "travel_angle": summary.travel_angle,
        "deposit_runout": deposit,
        "deposit_travel_angle": deposit_angle,
        "com_x_start": com0[0],
        "com_z_start": com0[2],
        "com_x_end": com1[0],
        "com_z_end": com1[2],
        "com_path_length": summary.com_path_length,
        "com_travel_angle": summary.com_travel_angle,
    }
    return results, grid


def save_maps(grid, path, fields=(FLOW_DEPTH, MAX_SPEED), dams=()):
    """Save maps of ``fields`` (the deposit and peak speed by default) over a hillshade to ``path`` (PNG), the dams drawn."""
    import matplotlib

    matplotlib.use("Agg")
    from .plot import plot_maps

    plot_maps(grid, fields=fields, path=path, dams=dams)


def run_config(config, progress=False, interrupt=None):
    """Run the checked configuration of a run (:func:`landlab_avalanche.config.check_config`) and write its results.

    Loads the DEM, releases the material, runs AvalancheFlow until the flow
    stops, and writes into ``output.directory``: ``run.nc`` (time slices,
    peaks, arrival time, deposit, mass log), the peak rasters and
    ``config_used.toml`` (the configuration, complete, to repeat the run),
    and the maps if ``output.plot`` is set (with the deposit, flow at rest
    and detrained snow, when resistance areas detrain). With a case folder
    (``case.directory``) the peaks are written again as AvaFrame's analysis
    tools read them: ``<case>/Outputs/landlab_avalanche/peakFiles/<release>_<id>_<type>_dfa_ppr``
    (kPa), ``_pft`` (m) and ``_pfv`` (m/s), with ``<id>`` the run's
    :func:`simulation_id` and ``<type>`` ``ent`` with entrainment, else
    ``null`` (:func:`landlab_avalanche.io.write_avaframe_peaks`).

    Every check that needs no simulation comes first (:func:`check_before_run`):
    the raster format against the DEM's cells and a writable output
    directory before the DEM is loaded, the release on the DEM's core nodes
    (:func:`~landlab_avalanche.config.build_flow`) and the disk space for
    the planned snapshots (a warning) before the first step.

    ``run.nc`` is streamed and synced at every snapshot, and with
    ``run.checkpoint_every`` = N > 0 the state is saved to
    ``checkpoint.nc`` beside it every N snapshots (removed when the run ends
    by itself). With ``run.resume`` and a ``checkpoint.nc`` in the directory,
    the run continues from that checkpoint and appends to ``run.nc``: the
    results are bit-identical to those of a run never stopped. The
    configuration must then be the one of ``config_used.toml``.

    Parameters
    ----------
    config : dict
        A checked run configuration.
    progress : bool or text stream, optional
        Show the progress on standard error (True) or the stream given.
    interrupt : callable, optional
        Asked after every sub-step whether to stop
        (:class:`~landlab_avalanche.interrupt.SignalStop`); then the run ends
        with ``stop_reason`` ``"interrupted"``, its state recorded as a last
        snapshot, and every file written for the time simulated.

    Returns
    -------
    dict
        ``flow`` (the component), ``netcdf`` (path), ``rasters`` (paths),
        ``peak_files`` (the paths of a case folder's peak files, or []),
        ``config`` (path of config_used.toml), ``plot`` (path or None),
        ``runout`` (:class:`~landlab_avalanche.runout.RunoutSummary`),
        ``stop_reason`` (``"stopped"``, ``"kinetic_energy"``, ``"max_time"``
        or ``"interrupted"``; also in the attributes of ``run.nc``),
        ``snapshots`` (the number in ``run.nc``), ``checkpoint`` (the time (s)
        of the checkpoint left to resume from, or None) and ``resumed_from``
        (the time (s) the run continued from, or None).
    """
    import os

    from . import io
    from .config import build_flow, dump_config
    from .runout import runout

    fmt = check_before_run(config)
    out, run = config["output"], config["run"]
    netcdf = os.path.join(out["directory"], "run.nc")
    checkpoint = os.path.join(out["directory"], "checkpoint.nc")
    used = os.path.join(out["directory"], "config_used.toml")
    header = "The configuration of a landlab-avalanche run, complete: `landlab-avalanche run config_used.toml` repeats it."
    resumed_from = None
    if run["resume"] and os.path.exists(checkpoint):
        _check_same_config(config, used)
        recorder = io.Recorder.from_checkpoint(checkpoint)
        flow = recorder.flow
        resumed_from = flow.elapsed_time
        _check_disk(config, flow.grid.number_of_nodes, len(recorder.times))
    else:
        if os.path.exists(checkpoint):  # of an earlier run, which this one replaces
            os.remove(checkpoint)
        flow = build_flow(config)
        _check_disk(config, flow.grid.number_of_nodes, 0)
        with open(used, "w") as f:
            f.write(dump_config(config, header=header))
        # the snapshots are streamed to run.nc as they are taken: memory does not grow with their number
        recorder = io.Recorder(flow, interval=run["output_interval"], path=netcdf, overwrite=True)
    grid = flow.grid
    if fmt is None:  # the DEM's own format; ESRI ASCII holds square cells only
        tif = os.path.splitext(config["dem"]["path"])[1].lower() in (".tif", ".tiff") or grid.dx != grid.dy
        fmt = "tif" if tif else "asc"
    if resumed_from is not None:
        recorder.resume(progress=progress, interrupt=interrupt)
    else:
        every = run["checkpoint_every"]
        recorder.run(run["max_time"], until_stopped=True, progress=progress,
                     kinetic_energy_fraction=run["stop_fraction"], interrupt=interrupt,
                     checkpoint=checkpoint if every else None, checkpoint_every=max(every, 1))
    left = None
    if recorder.stop_reason == "interrupted" and os.path.exists(checkpoint):
        left = recorder.times[io.read_run_state(checkpoint)["recorder"]["records"] - 1]
    rasters = io.write_peak_rasters(grid, out["directory"], fmt=fmt)
    peak_files = []
    case = config["case"]
    if case["directory"] is not None:  # the peaks again, where and as AvaFrame's analysis tools look for them
        from .io.case import peak_files_directory, simulation_name

        name = simulation_name(case["release"], simulation_id(config),
                               entrainment=config["physics"]["entrainment_coefficient"] > 0.0)
        peak_files = io.write_avaframe_peaks(grid, peak_files_directory(case["directory"]), name, fmt=fmt)
    outcome = (f"This run: {recorder.stop_reason} at {flow.elapsed_time:.6g} s"
               + ("" if resumed_from is None else f", resumed from {resumed_from:.6g} s")
               + ("" if left is None else f"; `--resume` continues from the checkpoint at {left:.6g} s") + ".")
    with open(used, "w") as f:
        f.write(dump_config(config, header=f"{header}\n{outcome}"))
    with recorder.to_dataset() as ds:
        summary = runout(ds, thickness_threshold=RUNOUT_THRESHOLD, pressure_threshold=1.0)
        snapshots = ds.sizes["time"]
    plot = None
    if out["plot"] is not None:
        plot = out["plot"] if os.path.isabs(out["plot"]) else os.path.join(out["directory"], out["plot"])
        # with detrainment, the deposit too: the flow at rest and the snow the forest detrained
        deposit = (FLOW_DEPTH,) if flow.detrains else ()
        save_maps(grid, plot, fields=(MAX_FLOW_DEPTH, MAX_SPEED, MAX_PRESSURE, *deposit), dams=flow.dams)
    return {"flow": flow, "netcdf": netcdf, "rasters": rasters, "peak_files": peak_files, "config": used,
            "plot": plot, "runout": summary, "stop_reason": recorder.stop_reason, "snapshots": snapshots,
            "checkpoint": left, "resumed_from": resumed_from}


def simulation_id(config):
    """A run's simulation id in the names of a case folder's peak files: 10 hex digits of a hash of what it ran.

    The hash (SHA-1) is of the checked configuration (as
    :func:`~landlab_avalanche.config.dump_config` writes it) without what
    does not change the results (the ``[output]`` and ``[case]`` tables,
    ``run.resume``, ``run.checkpoint_every``), with the paths inside the case
    folder relative to it: the same run of the same case has the same id
    wherever the folder lies, another run another id, as AvaFrame's
    ``simHash``.

    Examples
    --------
    >>> from landlab_avalanche.runs import simulation_id
    >>> config = {"dem": {"path": "/cases/avaA/Inputs/dem.asc"}, "physics": {"density": 200.0},
    ...           "run": {"max_time": 60.0, "resume": False}, "case": {"directory": "/cases/avaA"}}
    >>> moved = {**config, "dem": {"path": "/elsewhere/avaA/Inputs/dem.asc"}, "case": {"directory": "/elsewhere/avaA"}}
    >>> simulation_id(config) == simulation_id(moved), len(simulation_id(config))
    (True, 10)
    >>> simulation_id(config) == simulation_id({**config, "physics": {"density": 300.0}})
    False
    """
    import hashlib
    import os

    from .config import dump_config

    root = config.get("case", {}).get("directory")

    def relative(value):
        if isinstance(value, list):  # several files (bed.dams)
            return [relative(one) for one in value]
        if isinstance(value, str) and root is not None and os.path.isabs(value):
            inside = os.path.relpath(value, root)
            if not inside.startswith(os.pardir):
                return pathlib.PurePath(inside).as_posix()
        return value

    tables = {table: {key: relative(value) for key, value in keys.items()
                      if (table, key) not in (("run", "resume"), ("run", "checkpoint_every"))}
              for table, keys in config.items() if table not in ("output", "case")}
    return hashlib.sha1(dump_config(tables).encode("utf-8")).hexdigest()[:10]


def check_before_run(config):
    """The checks of a run that need neither the DEM's values nor a step: raise a ValueError naming the key.

    The raster format: ESRI ASCII (``output.format = "asc"``) needs square
    cells (the DEM file's header is read); the output directory (and a case
    folder's ``Outputs/landlab_avalanche/peakFiles``) is made if needed and
    must take a file.

    Parameters
    ----------
    config : dict
        A checked run configuration.

    Returns
    -------
    str or None
        The raster format asked for (None: the DEM's own, decided once the DEM is loaded).
    """
    import os
    import tempfile

    from .io import read_raster_values

    out = config["output"]
    fmt = out["format"]
    if fmt == "asc":
        dx, dy = read_raster_values(config["dem"]["path"])["xy_spacing"]
        if dx != dy:
            raise ValueError(f"output.format: ESRI ASCII needs square cells (the DEM has dx={dx:g}, "
                             f"dy={dy:g} m); use tif")
    directories = [("output.directory", out["directory"])]
    if config.get("case", {}).get("directory") is not None:
        from .io.case import peak_files_directory

        directories.append(("case.directory", os.fspath(peak_files_directory(config["case"]["directory"]))))
    for key, directory in directories:
        try:
            os.makedirs(directory, exist_ok=True)
            with tempfile.TemporaryFile(dir=directory):
                pass
        except OSError as error:
            raise ValueError(f"{key}: cannot write in {directory!r} ({error.strerror or error})") from None
    return fmt


def _check_disk(config, nodes, taken):
    """Warn if the free space in the output directory may not hold the snapshots still to come and a checkpoint."""
    import shutil

    run = config["run"]
    planned = math.floor(run["max_time"] / run["output_interval"]) + 2 - taken
    # h, u, v in float64 (compression only shrinks them), a checkpoint (about 24 arrays) and its new copy
    need = max(planned, 0) * 3 * 8 * nodes + (2 * 24 * 8 * nodes if run["checkpoint_every"] else 0)
    free = shutil.disk_usage(config["output"]["directory"]).free
    if need > free:
        warnings.warn(f"output.directory: {need / 1e6:.0f} MB may be needed for the {planned} snapshots planned "
                      f"(max_time / output_interval, uncompressed) but only {free / 1e6:.0f} MB are free in "
                      f"{config['output']['directory']}", stacklevel=2)


def _check_same_config(config, used):
    """With resume: the run must be the one its checkpoint belongs to (config_used.toml), but for resume itself."""
    import os

    from .config import check_config, read_toml

    if not os.path.exists(used):
        raise ValueError(f"run.resume: {used} is missing; the checkpoint cannot be matched to its configuration")
    raw, base = read_toml(used)
    before = check_config(raw, base=base)
    for table, keys in config.items():
        for key, value in keys.items():
            if (table, key) != ("run", "resume") and before.get(table, {}).get(key) != value:
                raise ValueError(f"run.resume: {table}.{key} is {value!r} but the stopped run had "
                                 f"{before.get(table, {}).get(key)!r}; resume with the configuration of {used}, "
                                 "or run without --resume to start again")


def run_files(
    dem, release, out="avalanche_out", release_thickness=None, thickness_measured="vertical",
    boundaries="open", max_time=300.0, output_interval=5.0, raster_format=None, progress=False,
    stop_fraction=STOP_FRACTION, nodata_boundaries="open", **parameters,
):
    """From a DEM file and a release file (polygons or a thickness raster) to the results of :func:`run_config`.

    Parameters
    ----------
    dem : str or path-like
        DEM (:func:`landlab_avalanche.io.load_dem`: .asc, .nc, .tif).
    release : str or path-like
        Polygons (.shp, :func:`~landlab_avalanche.io.release_from_polygons`) or a
        thickness raster on the DEM's grid (:func:`~landlab_avalanche.io.release_from_raster`).
    out : str or path-like
        Directory of the results (created if needed).
    release_thickness : float, optional
        Thickness (m) of every polygon; default the shapefile's ``thickness`` attribute.
    thickness_measured : {"vertical", "bed_normal"}
        How the release thickness is measured.
    boundaries : {"open", "closed"}
        DEM edges: open (mass leaves and is counted in ``volume_out``) or walls.
    max_time : float
        Longest time simulated (s); the run ends earlier when the flow has stopped.
    output_interval : float
        Time between snapshots (s).
    raster_format : {"asc", "tif"}, optional
        Format of the peak rasters; default the DEM's own (asc for netCDF).
    progress : bool
        Show the progress on standard error.
    stop_fraction : float
        The run ends when every velocity is zero or the kinetic energy is
        below this fraction (-) of its peak; 0 waits for a true stop.
    nodata_boundaries : {"open", "closed"}
        Where nodata surrounds the data: open or walls (:func:`~landlab_avalanche.io.load_dem`).
    **parameters
        Keywords of :class:`~landlab_avalanche.AvalancheFlow` (``thin_layer`` defaults to 0.01 m here).

    Returns
    -------
    dict
        As :func:`run_config`.
    """
    import os

    from .config import check_config

    kind = "polygons" if os.path.splitext(str(release))[1].lower() == ".shp" else "raster"
    if kind == "raster" and release_thickness is not None:
        raise ValueError("release_thickness: only for polygon (.shp) releases; a raster gives its own thickness")
    raw = {
        "dem": {"path": os.fspath(dem), "boundaries": boundaries, "nodata_boundaries": nodata_boundaries},
        "release": {kind: os.fspath(release), "measured": thickness_measured,
                    **({} if release_thickness is None else {"thickness": release_thickness})},
        "physics": parameters,
        "run": {"max_time": max_time, "stop_fraction": stop_fraction, "output_interval": output_interval},
        "output": {"directory": os.fspath(out), **({} if raster_format is None else {"format": raster_format})},
    }
    return run_config(check_config(_plain(raw), base=os.getcwd()), progress=progress)


def _plain(raw):
    """``raw`` with numpy numbers as Python numbers (a config holds TOML's types)."""
    def plain(value):
        if isinstance(value, dict):
            return {k: plain(v) for k, v in value.items()}
        if isinstance(value, np.generic):
            return value.item()
        return value

    return plain(raw)
