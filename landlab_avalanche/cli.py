"""Command-line interface: ``landlab-avalanche example``, ``run`` (a DEM and a release, or a run file) and ``init``."""
import argparse
import math
import sys
import time
import warnings


import numpy as np

from ._validation import angle, finite_positive
from .physics import EARTH_PRESSURE_MODELS
from .fields import FLOW_DEPTH, MAX_FLOW_DEPTH, MAX_PRESSURE, MAX_SPEED, TOPOGRAPHY

#: Default kinetic-energy fraction of the stop test of both commands: the
#: flow counts as stopped when its kinetic energy is below 1 % of its peak
#: (AvaFrame's default), i.e. its rms speed is below 10 % of the peak rms
#: speed; a true stop ends the run too. On real DEMs a film creeps on for
#: minutes after the deposit has formed: a true stop (0) may never come.
STOP_FRACTION = 0.01

#: Default minimum flowing thickness (m) of ``run`` (AvalancheFlow's ``thin_layer``): a layer
#: thinner than this is deposited (no velocity, gives no mass, keeps its mass).  On a real 5 m
#: DEM (avaKot, Voellmy mu 0.155, xi 4000, 1 m release on 9 712 nodes) thin_layer = 1e-6 left
#: 43 700 films thinner than 1 cm moving (up to 9.9 m/s) when the kinetic energy fell to 1 % of
#: its peak (at 90 s); with 0.01 m none (11 900 nodes still moving, at 82.6 s), and the area
#: reached by 0.1 m of flow is the same to 0.2 %.
RUN_THIN_LAYER = 0.01

#: Default thickness (m) above which a node counts as reached by the flow
#: (peak thickness) or as part of the deposit (final thickness).
RUNOUT_THRESHOLD = 0.01


def describe_stop(reason, stop_fraction):
    """The "flow stopped" line of a summary: yes or no, and why, from a ``stop_reason``.

    Examples
    --------
    >>> from landlab_avalanche.cli import describe_stop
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


def _fraction(text):
    """An argparse type: a kinetic-energy fraction in [0, 1)."""
    from .stop_rule import check_fraction

    try:
        return check_fraction(text, name="value")
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error).removeprefix("value: ")) from None


def _argument(check):
    """An argparse type from a check of ``_validation`` (its ValueError becomes argparse's error)."""

    def convert(text):
        try:
            return check("value", text)
        except ValueError as error:
            raise argparse.ArgumentTypeError(str(error).removeprefix("value: ")) from None

    return convert


def _number(kind, allow_zero=False):
    """An argparse type: a finite number > 0 (or >= 0), with an error naming the units."""
    return _argument(lambda name, text: finite_positive(name, text, kind, allow_zero=allow_zero))


_angle = _argument(angle)


def _count(text):
    """An argparse type: an integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {value}")
    return value


def _progress_options(parser):
    """--progress / --no-progress and --quiet, as ``example`` and ``run`` take them (see :func:`_progress_of`)."""
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="show the progress on standard error: a bar in a terminal, a line every 10 %% of the "
                             "model time (or 30 s of wall time) elsewhere (default on; --no-progress is --quiet)")
    parser.add_argument("--quiet", action="store_true", help="no progress output")


def _progress_of(args):
    """Whether to show the progress: on unless --quiet or --no-progress."""
    return not args.quiet and args.progress is not False


def build_parser():
    """The argument parser of ``landlab-avalanche``."""
    parser = _Parser(
        prog="landlab-avalanche",
        description="Rapid granular mass flows (avalanches, dry debris) with Landlab.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    ex = sub.add_parser(
        "example",
        help="run the built-in example: a release on a 35 deg plane running out onto flat ground",
        description=(
            "Release 100 m x 100 m x 2 m of granular material near the top of a 35 deg plane "
            "(600 m long, horizontally) that bends (radius 100 m) onto 500 m of flat ground; "
            "run AvalancheFlow until the flow stops and print the run-out, volumes and peaks."
        ),
    )
    ex.add_argument("--cell-size", type=_number("m"), default=10.0, metavar="M",
                    help="horizontal node spacing (m, default 10)")
    ex.add_argument("--friction-angle", type=_angle, default=30.0, metavar="DEG",
                    help="basal friction angle delta (deg, default 30)")
    ex.add_argument("--earth-pressure", choices=EARTH_PRESSURE_MODELS, default="yield_criterion",
                    help="earth-pressure law (default yield_criterion)")
    ex.add_argument("--max-time", type=_number("s"), default=120.0, metavar="S",
                    help="longest time to simulate (s, default 120)")
    ex.add_argument("--stop-fraction", type=_fraction, default=STOP_FRACTION,
                    metavar="F",
                    help=f"the flow has stopped when its kinetic energy is below F times its peak "
                         f"(-, default {STOP_FRACTION:g}; 0 waits for every velocity to be zero)")
    ex.add_argument("--runout-threshold", type=_number("m"), default=RUNOUT_THRESHOLD, metavar="M",
                    help=f"thickness above which a node counts as reached / deposited "
                         f"(m, default {RUNOUT_THRESHOLD:g})")
    _progress_options(ex)
    ex.add_argument("--plot", metavar="PATH", default=None,
                    help="save a PNG map of the deposit and the peak speed to PATH")
    ex.set_defaults(handler=_example)

    run = sub.add_parser(
        "run",
        help="run a DEM with a release (or a run file, CONFIG.toml); write a netCDF of the run and GIS rasters",
        description=(
            "Either `run CONFIG.toml` (a run file; `landlab-avalanche init` writes a commented one) or "
            "`run DEM [RELEASE]`: load a DEM (ESRI ASCII .asc, netCDF .nc or GeoTIFF .tif), release the "
            "material given by polygons (.shp, thickness from an attribute or --release-thickness), a "
            "thickness raster, a mask raster (--release-mask) or a slope rule (--release-slope), run "
            "AvalancheFlow until the flow stops, and write OUT/run.nc (time slices, peaks, arrival time, "
            "deposit, mass log), the peak fields as rasters in the DEM's format and OUT/config_used.toml "
            "(the complete configuration, to repeat the run). Options given with a run file override it."
        ),
    )
    run.add_argument("inputs", nargs="+", metavar="INPUT",
                     help="CONFIG.toml (a run file), or DEM [RELEASE]: a DEM file (.asc, .nc, .tif) and a release: polygons (.shp) or a "
                          "raster (.asc, .nc, .tif) of thickness (or of a mask, with --release-mask)")
    g = run.add_argument_group("terrain and release")
    g.add_argument("--boundaries", choices=("open", "closed"), default=None,
                   help="DEM edges: open (mass leaves, counted) or closed walls (default open)")
    g.add_argument("--nodata-boundaries", choices=("open", "closed"), default=None,
                   help="where nodata surrounds the DEM's data: open (the DEM ends there, mass leaves, "
                        "counted) or closed walls (default open)")
    g.add_argument("--release-thickness", type=_number("m"), default=None, metavar="M",
                   help="release thickness (m): of every polygon (default: the shapefile attribute "
                        "'thickness'), of a mask or of the slope rule")
    g.add_argument("--thickness-measured", choices=("vertical", "bed_normal"), default=None,
                   help="how the release thickness is measured (default vertical; converted with cos beta)")
    g.add_argument("--release-mask", action="store_true", default=None,
                   help="RELEASE is a mask raster: released where nonzero, --release-thickness thick")
    g.add_argument("--release-slope", type=_number("deg", allow_zero=True), nargs=2, default=None,
                   metavar=("MIN", "MAX"),
                   help="release the cells whose slope lies between MIN and MAX deg (no RELEASE file)")
    g.add_argument("--release-min-elevation", type=float, default=None, metavar="Z",
                   help="with --release-slope: only cells at or above Z m")
    g.add_argument("--release-max-elevation", type=float, default=None, metavar="Z",
                   help="with --release-slope: only cells at or below Z m")
    g.add_argument("--clip-to-core", action="store_true", default=None,
                   help="release nothing on the DEM's edge and nodata-edge nodes instead of refusing such a release")
    g.add_argument("--erodible-depth", default=None, metavar="M_OR_RASTER",
                   help="erodible bed thickness (m, or a raster of it) for --entrainment-coefficient")
    p = run.add_argument_group("physics (the keywords of AvalancheFlow, with its defaults except the "
                               "basal friction angle, 30 deg, and the thin layer, 0.01 m)")
    p.add_argument("--friction-angle", dest="basal_friction_angle", type=float, default=None, metavar="DEG",
                   help="basal friction angle delta of the Coulomb law (deg, default 30)")
    choices = _physics_choices()
    for key, default in _physics_defaults().items():
        if key == "basal_friction_angle":
            continue
        flag = "--" + key.replace("_", "-")
        units = _PHYSICS_UNITS.get(key, "")
        if isinstance(default, bool):
            p.add_argument(flag, dest=key, action=argparse.BooleanOptionalAction, default=None,
                           help=f"{units} (default {'on' if default else 'off'})")
        elif isinstance(default, str):
            p.add_argument(flag, dest=key, choices=choices.get(key), default=None,
                           help=f"{units} (default {default})")
        else:
            p.add_argument(flag, dest=key, type=float, default=None, metavar="X", help=f"{units} (default {default:g})")
    o = run.add_argument_group("run and output")
    o.add_argument("--max-time", type=_number("s"), default=None, metavar="S",
                   help="longest time to simulate (s, default 300)")
    o.add_argument("--stop-fraction", type=_fraction, default=None, metavar="F",
                   help=f"the flow has stopped when its kinetic energy is below F times its peak "
                        f"(-, default {STOP_FRACTION:g}; 0 waits for every velocity to be zero)")
    o.add_argument("--output-interval", type=_number("s"), default=None, metavar="S",
                   help="time between snapshots in run.nc (s, default 5)")
    o.add_argument("--checkpoint-every", type=_count, default=None, metavar="N",
                   help="write OUT/checkpoint.nc every N snapshots, to resume a stopped run from (default 1; 0: never)")
    o.add_argument("--resume", action="store_true", default=None,
                   help="continue the run from OUT/checkpoint.nc (left by a run stopped by a signal or killed), "
                        "appending to OUT/run.nc; without a checkpoint the run starts from the beginning")
    o.add_argument("--out", default=None, metavar="DIR", help="directory for the results (default avalanche_out)")
    o.add_argument("--format", choices=("asc", "tif"), default=None,
                   help="format of the peak rasters (default: the DEM's, asc for netCDF DEMs)")
    o.add_argument("--plot", default=None, metavar="PNG",
                   help="save maps of the peak depth, speed and pressure to PNG (in the results directory)")
    _progress_options(o)
    run.set_defaults(handler=_run)

    init = sub.add_parser(
        "init", help="write a commented example run file (avalanche.toml) to edit and run",
        description="Write a commented example run file for `landlab-avalanche run CONFIG.toml`.",
    )
    init.add_argument("path", nargs="?", default="avalanche.toml", help="file to write (default avalanche.toml)")
    init.add_argument("--force", action="store_true", help="overwrite the file if it exists")
    init.set_defaults(handler=_init)

    ens = sub.add_parser(
        "ensemble",
        help="run a run file under many parameter sets (its [vary] table) and map how often each cell is reached",
        description=(
            "Run CONFIG.toml (a run file of `run`) once per parameter set of its [vary] table, on "
            "dask.distributed (a local cluster by default, or --scheduler ADDRESS; --scheduler serial needs "
            "no dask), and write a netCDF of the per-cell probability of being reached and of peak pressure "
            "above thresholds, percentiles of peak depth and speed, and the table of members (parameters, "
            "runout, volume balance, run time). See landlab_avalanche.ensemble.members_of for [vary]. "
            "The local cluster listens on 127.0.0.1 only. Each option of where the members run may also be "
            "a key of the run file's [ensemble] table (scheduler, workers, dashboard, tls_ca_file, tls_cert, "
            "tls_key; its paths relative to the file); the option wins."
        ),
    )
    ens.add_argument("config", metavar="CONFIG.toml", help="run file with a [vary] table")
    ens.add_argument("--scheduler", default=None, metavar="WHERE",
                     help="local (a LocalCluster of one-thread processes on 127.0.0.1, default), serial (this "
                          "process, no dask) or the address of a running dask scheduler (tcp://host:8786, or "
                          "tls://host:8786 with --tls-ca-file, --tls-cert and --tls-key)")
    ens.add_argument("--workers", type=int, default=None, metavar="N",
                     help="workers of the local cluster (default: the number of CPUs)")
    ens.add_argument("--dashboard", action=argparse.BooleanOptionalAction, default=None,
                     help="start the local cluster's dask dashboard on 127.0.0.1 and print its link (needs bokeh; "
                          "default: no dashboard)")
    ens.add_argument("--tls-ca-file", default=None, metavar="PEM",
                     help="for a tls:// scheduler: the certificate of the CA that signed its certificates")
    ens.add_argument("--tls-cert", default=None, metavar="PEM",
                     help="for a tls:// scheduler: this client's certificate (signed by a CA it trusts)")
    ens.add_argument("--tls-key", default=None, metavar="PEM",
                     help="for a tls:// scheduler: the private key of --tls-cert (unencrypted)")
    ens.add_argument("--out", default=None, metavar="NC",
                     help="netCDF to write (default ensemble.nc in the run file's output.directory)")
    ens.add_argument("--reach-threshold", type=_number("m"), default=RUNOUT_THRESHOLD, metavar="M",
                     help=f"peak thickness from which a cell counts as reached (m, default {RUNOUT_THRESHOLD:g})")
    ens.add_argument("--pressure-thresholds", type=_number("kPa"), nargs="+", default=None, metavar="KPA",
                     help="peak pressures whose exceedance probability is mapped (kPa, default 3 30)")
    ens.add_argument("--percentiles", type=float, nargs="+", default=None, metavar="P",
                     help="percentiles of peak depth and speed (%%, default 5 50 95)")
    ens.add_argument("--plot", default=None, metavar="PNG",
                     help="save the map of the reach probability to PNG (beside the netCDF if relative)")
    ens.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                     help="show a progress bar over members on standard error (default: on if it is a terminal)")
    ens.set_defaults(handler=_ensemble)
    return parser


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
    balance = (flow.volume + flow.volume_out - released_volume) / released_volume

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


def _fmt(value, spec):
    if isinstance(value, float) and math.isnan(value):
        return "n/a"
    return format(value, spec)


def format_results(results):
    """The results of :func:`run_example` as an aligned table with units.

    Examples
    --------
    >>> from landlab_avalanche.cli import format_results
    >>> print(format_results({"simulated_time": 46.8, "substeps": 278}))
    simulated time  46.80  s
    sub-steps         278  -
    """
    thr = results.get("runout_threshold", RUNOUT_THRESHOLD)
    rows = [
        ("simulated_time", "simulated time", ".2f", "s"),
        ("substeps", "sub-steps", "d", "-"),
        ("wall_time", "wall time", ".2f", "s"),
        ("released_volume", "released volume", ".1f", "m3"),
        ("volume_in_domain", "volume in domain", ".1f", "m3"),
        ("volume_out", "volume out (east edge)", ".1f", "m3"),
        ("volume_balance_error", "volume balance error (relative)", ".1e", "-"),
        ("peak_flow_depth", "peak flow depth", ".2f", "m"),
        ("peak_speed", "peak speed", ".2f", "m/s"),
        ("peak_pressure", "peak pressure", ".1f", "kPa"),
        ("runout", f"runout (peak depth > {thr:g} m)", ".1f", "m"),
        ("travel_angle", "travel angle", ".2f", "deg"),
        ("deposit_runout", f"deposit front (depth > {thr:g} m)", ".1f", "m"),
        ("deposit_travel_angle", "deposit travel angle", ".2f", "deg"),
        ("com_x_start", "centre of mass x, start", ".1f", "m"),
        ("com_z_start", "centre of mass z, start", ".1f", "m"),
        ("com_x_end", "centre of mass x, end", ".1f", "m"),
        ("com_z_end", "centre of mass z, end", ".2f", "m"),
        ("com_path_length", "centre-of-mass path length", ".1f", "m"),
        ("com_travel_angle", "centre-of-mass travel angle", ".2f", "deg"),
    ]
    cells = [(label, _fmt(results[key], spec), unit) for key, label, spec, unit in rows if key in results]
    if not cells:
        return ""
    w_label = max(len(c[0]) for c in cells)
    w_value = max(len(c[1]) for c in cells)
    return "\n".join(f"{label:<{w_label}}  {value:>{w_value}}  {unit}".rstrip() for label, value, unit in cells)


def _plot(grid, path, fields=(FLOW_DEPTH, MAX_SPEED)):
    """Save maps of ``fields`` (the deposit and peak speed by default) over a hillshade to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    from .plot import plot_maps

    plot_maps(grid, fields=fields, path=path)


def _example(args):
    progress = _progress_of(args)
    results, grid = run_example(
        cell_size=args.cell_size,
        friction_angle=args.friction_angle,
        earth_pressure=args.earth_pressure,
        max_time=args.max_time,
        stop_fraction=args.stop_fraction,
        runout_threshold=args.runout_threshold,
        progress=progress,
    )
    print(
        "landlab-avalanche example: 100 m x 100 m x 2 m release on a 35 deg plane, "
        "100 m bend, flat run-out"
    )
    print(
        f"grid {results['grid']}; basal friction {results['friction_angle']:g} deg, "
        f"internal friction {results['internal_friction_angle']:g} deg, "
        f"earth pressure {results['earth_pressure']}, density {results['density']:g} kg/m3"
    )
    print("distances are horizontal, from the top of the release; z is the bed elevation")
    print()
    print(format_results(results))
    print(f"flow stopped: {results['stopped']}")
    if results["volume_out"] > 0.0:
        print(
            f"note: {results['volume_out']:.1f} m3 left through the open east edge; "
            "the centre of mass is that of the mass left in the domain"
        )
    if args.plot:
        _plot(grid, args.plot)
        print(f"map of the deposit and peak speed saved to {args.plot}")
    return 0


def run_config(config, progress=False, interrupt=None):
    """Run the checked configuration of a run (:func:`landlab_avalanche.config.check_config`) and write its results.

    Loads the DEM, releases the material, runs AvalancheFlow until the flow
    stops, and writes into ``output.directory``: ``run.nc`` (time slices,
    peaks, arrival time, deposit, mass log), the peak rasters and
    ``config_used.toml`` (the configuration, complete, to repeat the run),
    and the maps if ``output.plot`` is set.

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
        _plot(grid, plot, fields=(MAX_FLOW_DEPTH, MAX_SPEED, MAX_PRESSURE))
    return {"flow": flow, "netcdf": netcdf, "rasters": rasters, "config": used, "plot": plot, "runout": summary,
            "stop_reason": recorder.stop_reason, "snapshots": snapshots, "checkpoint": left,
            "resumed_from": resumed_from}


def check_before_run(config):
    """The checks of a run that need neither the DEM's values nor a step: raise a ValueError naming the key.

    The raster format: ESRI ASCII (``output.format = "asc"``) needs square
    cells (the DEM file's header is read); the output directory is made if
    needed and must take a file.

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
    directory = out["directory"]
    try:
        os.makedirs(directory, exist_ok=True)
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError as error:
        raise ValueError(f"output.directory: cannot write in {directory!r} ({error.strerror or error})") from None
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


def _physics_defaults():
    from .config import physics_defaults

    return physics_defaults()


#: Units or meaning of the physics flags of ``run`` (the help of AvalancheFlow's keywords).
_PHYSICS_UNITS = {
    "internal_friction_angle": "internal friction angle phi (deg)",
    "earth_pressure": "earth-pressure law",
    "yield_criterion": "yield criterion of the earth-pressure law",
    "density": "bulk density (kg/m3; snow 200-400, debris about 2000)",
    "g": "gravity (m/s2)",
    "cfl": "Courant number (-)",
    "thin_layer": "minimum flowing thickness: thinner layers are deposited, their mass kept (m)",
    "strain_rate_regularization": "regularisation of the state of rest (1/s)",
    "k_min": "smallest earth-pressure coefficient (-)",
    "k_max": "largest earth-pressure coefficient (-)",
    "peak_threshold": "thickness from which speed and pressure count in the peak maps (m)",
    "basal_friction": "basal friction law",
    "voellmy_mu": "Voellmy dry-friction coefficient (-)",
    "voellmy_xi": "Voellmy turbulent coefficient (m/s2)",
    "yield_stress": "Voellmy-Salm yield stress (Pa)",
    "pouliquen_delta1": "Pouliquen-Forterre delta1 (deg)",
    "pouliquen_delta2": "Pouliquen-Forterre delta2 (deg)",
    "pouliquen_beta": "Pouliquen-Forterre beta (-)",
    "pouliquen_length": "Pouliquen-Forterre length L (m)",
    "curvature": "centrifugal load of the bed's curvature in the friction",
    "entrainment_coefficient": "entrainment coefficient (1/m; needs --erodible-depth)",
    "cohesion": "cohesion of the yield criterion (Pa)",
    "upsilon_max": "cap of the cohesive generalized friction coefficient (-)",
    "stress_solve": "how the yield criterion is solved: its yield set implicitly, or the pointwise law capped",
}


def _physics_choices():
    from .config import _CHOICES

    return {key: values for (table, key), values in _CHOICES.items() if table == "physics"}


def _overrides(args):
    """The configuration tables given by the options of ``run`` (paths absolute: they start from here)."""
    import os

    def path(value):
        return None if value is None else os.path.abspath(value)

    raw = {"dem": {}, "release": {}, "physics": {}, "bed": {}, "run": {}, "output": {}}
    for key in ("boundaries", "nodata_boundaries"):
        if getattr(args, key) is not None:
            raw["dem"][key] = getattr(args, key)
    if args.release_thickness is not None:
        raw["release"]["thickness"] = args.release_thickness
    if args.thickness_measured is not None:
        raw["release"]["measured"] = args.thickness_measured
    if args.clip_to_core:
        raw["release"]["clip_to_core"] = True
    if args.release_slope is not None:
        slope = {"min_angle": args.release_slope[0], "max_angle": args.release_slope[1]}
        if args.release_min_elevation is not None:
            slope["min_elevation"] = args.release_min_elevation
        if args.release_max_elevation is not None:
            slope["max_elevation"] = args.release_max_elevation
        raw["release"]["slope"] = slope
    elif args.release_min_elevation is not None or args.release_max_elevation is not None:
        raise ValueError("--release-min-elevation, --release-max-elevation: only with --release-slope MIN MAX")
    if args.erodible_depth is not None:
        try:
            raw["bed"]["erodible_depth"] = float(args.erodible_depth)
        except ValueError:
            raw["bed"]["erodible_depth"] = path(args.erodible_depth)
    for key in _physics_defaults():
        if getattr(args, key, None) is not None:
            raw["physics"][key] = getattr(args, key)
    for key in ("max_time", "stop_fraction", "output_interval", "checkpoint_every", "resume"):
        if getattr(args, key) is not None:
            raw["run"][key] = getattr(args, key)
    if args.out is not None:
        raw["output"]["directory"] = path(args.out)
    if args.format is not None:
        raw["output"]["format"] = args.format
    if args.plot is not None:
        raw["output"]["plot"] = args.plot
    return raw


def _configuration(args):
    """The checked configuration of ``run``: the run file's (if one is given) with the options over it."""
    import os

    from .config import check_config, read_toml

    overrides = _overrides(args)
    inputs = args.inputs
    if len(inputs) == 1 and inputs[0].lower().endswith(".toml"):
        if args.release_mask:
            raise ValueError("--release-mask: the run file says what its release is (release.mask)")
        raw, base = read_toml(inputs[0])
    elif len(inputs) <= 2:
        raw = {"dem": {"path": os.path.abspath(inputs[0])}, "release": {}}
        if len(inputs) == 2:
            release = os.path.abspath(inputs[1])
            if args.release_slope is not None:
                raise ValueError(f"--release-slope: releases by the slope rule, not from {inputs[1]}; give one of them")
            if release.lower().endswith(".shp"):
                if args.release_mask:
                    raise ValueError("--release-mask: RELEASE must then be a raster, not a shapefile")
                raw["release"]["polygons"] = release
            else:
                raw["release"]["mask" if args.release_mask else "raster"] = release
        elif args.release_slope is None:
            raise ValueError("RELEASE: give a release file (polygons or a raster) or --release-slope MIN MAX")
        base = os.getcwd()
    else:
        raise ValueError(f"inputs: give CONFIG.toml or DEM [RELEASE], got {len(inputs)} files")
    for table, keys in overrides.items():
        if keys:
            merged = raw.setdefault(table, {})
            if not isinstance(merged, dict):
                raise ValueError(f"[{table}]: must be a table of keys, got {merged!r}")
            if table == "release" and "slope" in keys:  # the slope rule given here replaces the file's release
                for kind in ("polygons", "raster", "mask"):
                    merged.pop(kind, None)
            merged.update(keys)
    return check_config(raw, base=base)



def _run(args):
    from .interrupt import SignalStop

    config = _configuration(args)
    progress = _progress_of(args)
    start = time.perf_counter()
    with SignalStop() as stop:  # SIGINT, SIGTERM: the run ends after the sub-step, its files written
        result = run_config(config, progress=progress, interrupt=stop)
    flow, summary = result["flow"], result["runout"]
    if result["stop_reason"] == "interrupted":
        left = result["checkpoint"]
        then = ("continue it with --resume (from the checkpoint at " f"{left:.2f} s)" if left is not None
                else "no checkpoint was written: --resume starts again")
        print(f"landlab-avalanche run: stopped by {stop()} at {flow.elapsed_time:.2f} s of model time "
              f"({time.perf_counter() - start:.1f} s wall); wrote {result['snapshots']} snapshots to "
              f"{result['netcdf']}, the peak rasters and config_used.toml; {then}", file=sys.stderr)
        return stop.exit_status
    stopped = describe_stop(result["stop_reason"], config["run"]["stop_fraction"])
    print(f"landlab-avalanche run: {config['dem']['path']}")
    print(f"simulated {flow.elapsed_time:.2f} s in {flow.number_of_substeps} sub-steps "
          f"({time.perf_counter() - start:.2f} s wall); flow stopped: {stopped}")
    print(f"released {flow.initial_volume:.1f} m3, in domain {flow.volume:.1f} m3, out {flow.volume_out:.1f} m3")
    print(f"runout {summary.runout_length:.1f} m, travel angle {summary.travel_angle:.2f} deg; centre of mass "
          f"{summary.com_path_length:.1f} m, {summary.com_travel_angle:.2f} deg")
    print(f"reached area {summary.reached_area:.0f} m2 (peak depth > {RUNOUT_THRESHOLD:g} m), "
          f"{summary.pressure_area:.0f} m2 above 1 kPa")
    for path in (result["netcdf"], *result["rasters"], result["config"], result["plot"]):
        if path is not None:
            print(f"wrote {path}")
    return 0


def _init(args):
    import os

    from .config import EXAMPLE

    if os.path.exists(args.path) and not args.force:
        raise ValueError(f"init: {args.path} exists; pass --force to overwrite it")
    with open(args.path, "w") as f:
        f.write(EXAMPLE)
    print(f"wrote {args.path}: edit dem.path and the release, then `landlab-avalanche run {args.path}`")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse's parser with one-line errors and exit status 1, as every other error of the command."""

    def error(self, message):
        self.exit(1, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings as one line on standard error, without the source line."""
    print(f"landlab-avalanche: warning: {message}", file=sys.stderr if file is None else file)


def main(argv=None):
    """Entry point of ``landlab-avalanche``; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments without the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 1 if the input was rejected (one line on standard
        error names the option, key or file and what is allowed), 130 after
        SIGINT and 143 after SIGTERM (128 + the signal's number; one line
        says when the run stopped and what was written).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    shown = warnings.showwarning
    warnings.showwarning = _one_line_warning
    from .interrupt import Interrupted

    try:
        return args.handler(args)
    except Interrupted as stop:  # a second signal, or a signal where there is no clean point to stop at
        print(f"{parser.prog}: stopped by {stop.name}; the files may lack what was not yet written",
              file=sys.stderr)
        return 128 + stop.signum
    except (ValueError, OSError) as error:
        message = str(error) if not isinstance(error, OSError) or not error.filename else (
            f"{error.strerror or error}: {error.filename}")
        # the library's advice in the command line's words
        message = message.replace("pass clip_to_core=True", "pass --clip-to-core (clip_to_core = true in [release])")
        print(f"{parser.prog}: error: {message}", file=sys.stderr)
        return 1
    except Exception as error:  # noqa: BLE001 - a reader's own exception (pyshp, netCDF4) as one line too
        if type(error).__module__.startswith(("shapefile", "netCDF4", "rasterio")):
            print(f"{parser.prog}: error: {type(error).__name__}: {error}", file=sys.stderr)
            return 1
        raise
    finally:
        warnings.showwarning = shown


def _ensemble_where(args, settings):
    """run_ensemble's scheduler, n_workers, security and dashboard from the options, else the [ensemble] table.

    Each setting is named as where it came from (``--tls-cert`` or
    ``ensemble.tls_cert``) in the one-line errors: TLS files without a
    tls:// scheduler, a certificate without its key, a missing or unreadable
    file, a dashboard where there is no local cluster.
    """
    import os

    from . import ensemble

    def pick(key):
        option = f"--{key.replace('_', '-')}"
        value = getattr(args, key)
        if value is not None:
            return option, os.path.abspath(value) if key in ensemble.TLS_KEYS else value
        if settings[key] is not None:
            return f"ensemble.{key}", settings[key]
        return option, None

    scheduler_name, scheduler = pick("scheduler")
    if scheduler is None:
        scheduler = "local"
    tls = {key: pick(key) for key in ensemble.TLS_KEYS}
    if any(name.startswith("ensemble.") for name, _ in [(scheduler_name, scheduler), *tls.values()]):
        # what is missing is asked for where the rest of it is: in the table
        tls = {key: (f"ensemble.{key}", None) if path is None else (name, path) for key, (name, path) in tls.items()}
    security = ensemble._security_for(scheduler, tls, scheduler_name)
    dashboard_name, dashboard = pick("dashboard")
    if dashboard:
        ensemble._check_dashboard(dashboard, scheduler, dashboard_name, scheduler_name)

        def dashboard(link):
            print(f"landlab-avalanche ensemble: dashboard {link} (listening on 127.0.0.1 only; from another "
                  "machine through an SSH tunnel, see the README)", file=sys.stderr, flush=True)

    return {"scheduler": scheduler, "n_workers": pick("workers")[1], "security": security,
            "dashboard": dashboard or False}


def _ensemble(args):
    """``landlab-avalanche ensemble CONFIG.toml``: the members of [vary], run, aggregated and written."""
    import os

    from . import ensemble

    config, members, _ = ensemble.load_ensemble(args.config)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers: must be an integer >= 1, got {args.workers}")
    where = _ensemble_where(args, ensemble.load_settings(args.config))
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    out = args.out or os.path.join(config["output"]["directory"], "ensemble.nc")
    options = {}
    if args.pressure_thresholds is not None:
        options["pressure_thresholds"] = args.pressure_thresholds
    if args.percentiles is not None:
        options["percentiles"] = args.percentiles
    from .interrupt import SignalStop

    with SignalStop(raise_now=True) as stop:  # a member has no clean point to stop at: the finished ones are kept
        ds = ensemble.run_ensemble(config, members, progress=progress, reach_threshold=args.reach_threshold,
                                   **where, **options)
        path = ensemble.write_netcdf(ds, out)
    if "stopped_by" in ds.attrs:
        print(f"landlab-avalanche ensemble: stopped by {ds.attrs['stopped_by']} after "
              f"{ds.attrs['ensemble_wall_time']:.1f} s; wrote {path}: maps of the {ds.attrs['members_in_maps']} "
              f"members that finished ({ds.attrs['members_failed']} failed, {ds.attrs['members_not_run']} not run) "
              f"of {ds.attrs['members']}", file=sys.stderr)
        return stop.exit_status
    ok = ds["error"].values == ""
    wall = ds.attrs["ensemble_wall_time"]
    print(f"landlab-avalanche ensemble: {args.config}")
    print(f"{ds.attrs['members']} members ({ds.attrs['members_failed']} failed) in {wall:.1f} s "
          f"({60.0 * ds.attrs['members'] / wall:.1f} members/min) on {where['scheduler']}")
    runout = ds["runout_length"].values[ok]
    print(f"runout {runout.min():.1f} to {runout.max():.1f} m (median {np.median(runout):.1f} m); largest volume "
          f"balance error {np.abs(ds['volume_balance_error'].values[ok]).max():.1e}")
    reached = ds["reach_probability"].values
    cell = ds.attrs["dx"] * ds.attrs["dy"]
    print(f"reached by any member {np.count_nonzero(reached > 0) * cell:.0f} m2, by half of them "
          f"{np.count_nonzero(reached >= 0.5) * cell:.0f} m2, by all {np.count_nonzero(reached >= 1.0) * cell:.0f} m2")
    print(f"wrote {path}")
    if args.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        plot = args.plot if os.path.isabs(args.plot) else os.path.join(os.path.dirname(os.path.abspath(path)),
                                                                       args.plot)
        ensemble.plot_probability(ds, plot)
        print(f"wrote {plot}")
    return 0
