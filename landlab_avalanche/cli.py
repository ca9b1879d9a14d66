"""Command-line interface: ``landlab-avalanche example`` runs the built-in example, ``run`` a DEM and a release file."""
import argparse
import math
import sys
import time
import warnings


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


def build_parser():
    """The argument parser of ``landlab-avalanche``."""
    parser = argparse.ArgumentParser(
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
    ex.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                    help="show a progress bar on standard error (default: on if it is a terminal)")
    ex.add_argument("--plot", metavar="PATH", default=None,
                    help="save a PNG map of the deposit and the peak speed to PATH")
    ex.set_defaults(handler=_example)

    run = sub.add_parser(
        "run",
        help="run a DEM file with a release file; write a netCDF of the run and GIS rasters of the peaks",
        description=(
            "Load a DEM (ESRI ASCII .asc, netCDF .nc or GeoTIFF .tif), release the material given by a "
            "shapefile of polygons (.shp, thickness from an attribute or --release-thickness) or by a "
            "thickness raster, run AvalancheFlow until the flow stops, and write OUT/run.nc (time slices, "
            "peaks, arrival time, deposit, mass log) and the peak fields as rasters in the DEM's format."
        ),
    )
    run.add_argument("dem", help="DEM file (.asc, .nc, .tif)")
    run.add_argument("release", help="release: polygons (.shp) or a thickness raster (.asc, .nc, .tif)")
    run.add_argument("--out", default="avalanche_out", metavar="DIR",
                     help="directory for the results (default avalanche_out)")
    run.add_argument("--release-thickness", type=_number("m"), default=None, metavar="M",
                     help="thickness of every polygon (m); default: the shapefile attribute 'thickness'")
    run.add_argument("--thickness-measured", choices=("vertical", "bed_normal"), default="vertical",
                     help="how the release thickness is measured (default vertical; converted with cos beta)")
    run.add_argument("--friction-angle", type=_angle, default=30.0, metavar="DEG",
                     help="basal friction angle delta (deg, default 30; Coulomb law)")
    run.add_argument("--basal-friction", choices=("coulomb", "voellmy"), default="coulomb",
                     help="basal friction law (default coulomb)")
    run.add_argument("--voellmy-mu", type=_number("(-)"), default=0.155, metavar="MU",
                     help="Voellmy dry-friction coefficient (-, default 0.155)")
    run.add_argument("--voellmy-xi", type=_number("m/s2"), default=1000.0, metavar="XI",
                     help="Voellmy turbulent coefficient (m/s2, default 1000)")
    run.add_argument("--earth-pressure", choices=EARTH_PRESSURE_MODELS, default="yield_criterion",
                     help="earth-pressure law (default yield_criterion)")
    run.add_argument("--boundaries", choices=("open", "closed"), default="open",
                     help="DEM edges: open (mass leaves, counted) or closed walls (default open)")
    run.add_argument("--nodata-boundaries", choices=("open", "closed"), default="open",
                     help="where nodata surrounds the DEM's data: open (the DEM ends there, mass leaves, "
                          "counted) or closed walls (default open)")
    run.add_argument("--max-time", type=_number("s"), default=300.0, metavar="S",
                     help="longest time to simulate (s, default 300)")
    run.add_argument("--stop-fraction", type=_fraction, default=STOP_FRACTION, metavar="F",
                     help=f"the flow has stopped when its kinetic energy is below F times its peak "
                          f"(-, default {STOP_FRACTION:g}; 0 waits for every velocity to be zero)")
    run.add_argument("--thin-layer", type=_number("m"), default=RUN_THIN_LAYER, metavar="M",
                     help=f"minimum flowing thickness: a layer thinner than M is deposited, its mass kept "
                          f"(m, default {RUN_THIN_LAYER:g}; AvalancheFlow's own default 1e-6 keeps films flowing)")
    run.add_argument("--output-interval", type=_number("s"), default=5.0, metavar="S",
                     help="time between snapshots in run.nc (s, default 5)")
    run.add_argument("--format", choices=("asc", "tif"), default=None,
                     help="format of the peak rasters (default: the DEM's, asc for netCDF DEMs)")
    run.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                     help="show a progress bar on standard error (default: on if it is a terminal)")
    run.set_defaults(handler=_run)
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


def _plot(grid, path):
    import matplotlib

    matplotlib.use("Agg")
    from .plot import plot_maps

    plot_maps(grid, fields=(FLOW_DEPTH, MAX_SPEED), path=path)


def _example(args):
    progress = sys.stderr.isatty() if args.progress is None else args.progress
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


def run_files(
    dem, release, out="avalanche_out", release_thickness=None, thickness_measured="vertical",
    boundaries="open", max_time=300.0, output_interval=5.0, raster_format=None, progress=False,
    stop_fraction=STOP_FRACTION, nodata_boundaries="open", **parameters,
):
    """From a DEM file and a release file to a netCDF of the run and GIS rasters of the peak fields.

    Parameters
    ----------
    dem : str or path-like
        DEM (:func:`landlab_avalanche.io.load_dem`: .asc, .nc, .tif).
    release : str or path-like
        Polygons (.shp, :func:`~landlab_avalanche.io.release_from_polygons`) or a
        thickness raster on the DEM's grid (:func:`~landlab_avalanche.io.release_from_raster`).
    out : str or path-like
        Directory for ``run.nc`` and the peak rasters (created if needed).
    release_thickness : float, optional
        Thickness (m) of every polygon; default the shapefile's ``thickness`` attribute.
    thickness_measured : {"vertical", "bed_normal"}
        How the release thickness is measured.
    boundaries : {"open", "closed"}
        DEM edges: open (mass leaves and is counted in ``volume_out``) or walls.
    max_time : float
        Longest time simulated (s); the run ends earlier when the flow has
        stopped (see `stop_fraction`).
    output_interval : float
        Time between snapshots (s).
    raster_format : {"asc", "tif"}, optional
        Format of the peak rasters; default the DEM's own (asc for netCDF).
    progress : bool
        Show a progress bar on standard error.
    stop_fraction : float
        The run ends when every velocity is zero or the kinetic energy is
        below this fraction (-) of its peak (``Recorder.run(...,
        until_stopped=True, kinetic_energy_fraction=stop_fraction)``);
        0 waits for a true stop.
    nodata_boundaries : {"open", "closed"}
        Where nodata surrounds the data: open (the DEM ends there; mass leaves
        and is counted) or walls (:func:`~landlab_avalanche.io.load_dem`).
    **parameters
        Keywords of :class:`~landlab_avalanche.AvalancheFlow`.

    Returns
    -------
    dict
        ``flow`` (the component), ``netcdf`` (path), ``rasters`` (paths),
        ``runout`` (:class:`~landlab_avalanche.runout.RunoutSummary`) and
        ``stop_reason`` (why the run ended: ``"stopped"``,
        ``"kinetic_energy"`` or ``"max_time"``; also in the attributes of
        ``run.nc``).
    """
    import os

    from . import io
    from .component import AvalancheFlow
    from .runout import runout
    from .stop_rule import check_fraction

    stop_fraction = check_fraction(stop_fraction, name="stop_fraction")
    grid = io.load_dem(dem, boundaries=boundaries, nodata_boundaries=nodata_boundaries)
    if raster_format is None:  # the DEM's own format; ESRI ASCII holds square cells only
        tif = os.path.splitext(str(dem))[1].lower() in (".tif", ".tiff") or grid.dx != grid.dy
        raster_format = "tif" if tif else "asc"
    elif raster_format == "asc" and grid.dx != grid.dy:
        raise ValueError(f"raster_format: ESRI ASCII needs square cells (the DEM has dx={grid.dx}, dy={grid.dy}); use 'tif'")
    kind = os.path.splitext(str(release))[1].lower()
    if kind == ".shp":
        io.release_from_polygons(grid, release, thickness=release_thickness, measured=thickness_measured)
    else:
        if release_thickness is not None:
            raise ValueError("release_thickness: only for polygon (.shp) releases; a raster gives its own thickness")
        io.release_from_raster(grid, release, measured=thickness_measured)
    flow = AvalancheFlow(grid, **parameters)
    if flow.initial_volume <= 0.0:
        raise ValueError(f"release: {release!r} releases no mass on the DEM's core nodes")
    recorder = io.Recorder(flow, interval=output_interval)
    recorder.run(max_time, until_stopped=True, progress=progress, kinetic_energy_fraction=stop_fraction)
    os.makedirs(out, exist_ok=True)
    netcdf = recorder.to_netcdf(os.path.join(out, "run.nc"))
    rasters = io.write_peak_rasters(grid, out, fmt=raster_format)
    summary = runout(recorder.to_dataset(), thickness_threshold=RUNOUT_THRESHOLD, pressure_threshold=1.0)
    return {"flow": flow, "netcdf": netcdf, "rasters": rasters, "runout": summary, "stop_reason": recorder.stop_reason}


def _run(args):
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    parameters = {
        "basal_friction": args.basal_friction, "earth_pressure": args.earth_pressure, "thin_layer": args.thin_layer,
    }
    if args.basal_friction == "coulomb":
        parameters["basal_friction_angle"] = args.friction_angle
    else:
        parameters.update(voellmy_mu=args.voellmy_mu, voellmy_xi=args.voellmy_xi)
    start = time.perf_counter()
    result = run_files(
        args.dem, args.release, out=args.out, release_thickness=args.release_thickness,
        thickness_measured=args.thickness_measured, boundaries=args.boundaries, max_time=args.max_time,
        output_interval=args.output_interval, raster_format=args.format, progress=progress,
        stop_fraction=args.stop_fraction, nodata_boundaries=args.nodata_boundaries, **parameters,
    )
    flow, summary = result["flow"], result["runout"]
    stopped = describe_stop(result["stop_reason"], args.stop_fraction)
    print(f"landlab-avalanche run: {args.dem} with release {args.release}")
    print(f"simulated {flow.elapsed_time:.2f} s in {flow.number_of_substeps} sub-steps "
          f"({time.perf_counter() - start:.2f} s wall); flow stopped: {stopped}")
    print(f"released {flow.initial_volume:.1f} m3, in domain {flow.volume:.1f} m3, out {flow.volume_out:.1f} m3")
    print(f"runout {summary.runout_length:.1f} m, travel angle {summary.travel_angle:.2f} deg; centre of mass "
          f"{summary.com_path_length:.1f} m, {summary.com_travel_angle:.2f} deg")
    print(f"reached area {summary.reached_area:.0f} m2 (peak depth > {RUNOUT_THRESHOLD:g} m), "
          f"{summary.pressure_area:.0f} m2 above 1 kPa")
    print(f"wrote {result['netcdf']}")
    for path in result["rasters"]:
        print(f"wrote {path}")
    return 0


def main(argv=None):
    """Entry point of ``landlab-avalanche``; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments without the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 if the input was rejected.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except ValueError as error:
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        return 2
