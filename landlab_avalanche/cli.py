"""Command-line interface: ``landlab-avalanche example``, ``run`` (a DEM and a release, or a run file) and ``init``."""
import argparse
import math
import sys
import time
import warnings

import numpy as np

from . import parameters
from ._validation import angle, finite_positive
from .config import key_choices, key_default
from .physics import EARTH_PRESSURE_MODELS
from .fields import DETRAINED_DEPTH
from .runs import RUNOUT_THRESHOLD, STOP_FRACTION, describe_stop, run_config, run_example, save_maps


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
            "(the complete configuration, to repeat the run). Or `run --case DIR [CONFIG.toml]`: the DEM, "
            "release and entrainment polygons of a case folder in AvaFrame's layout, the rest from the run "
            "file and the options. Options given with a run file override it."
        ),
    )
    run.add_argument("inputs", nargs="*", metavar="INPUT",
                     help="CONFIG.toml (a run file), or DEM [RELEASE]: a DEM file (.asc, .nc, .tif) and a release: polygons (.shp) or a "
                          "raster (.asc, .nc, .tif) of thickness (or of a mask, with --release-mask); with --case, "
                          "nothing or CONFIG.toml")
    c = run.add_argument_group("case folder (AvaFrame's layout)")
    c.add_argument("--case", default=None, metavar="DIR",
                   help="run the case folder DIR: the DEM in DIR/Inputs (one .asc or .tif), the release polygons of "
                        "DIR/Inputs/REL/*.shp (attribute 'thickness', m, normal to the bed unless --thickness-measured "
                        "says otherwise), the entrainment polygons of DIR/Inputs/ENT/*.shp (attribute 'thickness', m), "
                        "the resistance areas of DIR/Inputs/RES, the secondary release of DIR/Inputs/SECREL and the "
                        "dam lines of DIR/Inputs/DAM/*.shp, if any; results in DIR/Outputs/landlab_avalanche (unless --out), and the peaks again as "
                        "DIR/Outputs/landlab_avalanche/peakFiles/<release>_<id>_<type>_dfa_ppr/_pft/_pfv")
    c.add_argument("--release", default=None, metavar="NAME",
                   help="with --case: the shapefile DIR/Inputs/REL/NAME.shp to run (needed when REL holds several)")
    c.add_argument("--ignore-unsupported", action="store_true", default=None,
                   help="with --case: run without the inputs of DIR/Inputs that are not supported, with a warning, "
                        "instead of refusing them; every input folder is read now (DAM too), so this changes "
                        "nothing: kept for the scripts that pass it")
    g = run.add_argument_group("terrain and release")
    g.add_argument("--boundaries", choices=key_choices("dem", "boundaries"), default=None,
                   help=f"DEM edges: open (mass leaves, counted) or closed walls (default {key_default('dem', 'boundaries')})")
    g.add_argument("--nodata-boundaries", choices=key_choices("dem", "nodata_boundaries"), default=None,
                   help="where nodata surrounds the DEM's data: open (the DEM ends there, mass leaves, "
                        f"counted) or closed walls (default {key_default('dem', 'nodata_boundaries')})")
    g.add_argument("--release-thickness", type=_number("m"), default=None, metavar="M",
                   help="release thickness (m): of every polygon (default: the shapefile attribute "
                        "'thickness'), of a mask or of the slope rule")
    g.add_argument("--thickness-measured", choices=key_choices("release", "measured"), default=None,
                   help=f"how the release thickness is measured (default {key_default('release', 'measured')}; "
                        "converted with cos beta)")
    g.add_argument("--release-mask", action="store_true", default=None,
                   help="RELEASE is a mask raster: released where nonzero, --release-thickness thick")
    g.add_argument("--release-slope", type=_number("deg", allow_zero=True), nargs=2, default=None,
                   metavar=("MIN", "MAX"),
                   help="release the cells whose slope lies between MIN and MAX deg (no RELEASE file)")
    g.add_argument("--release-min-elevation", type=float, default=None, metavar="Z",
                   help="with --release-slope: only cells at or above Z m")
    g.add_argument("--release-max-elevation", type=float, default=None, metavar="Z",
                   help="with --release-slope: only cells at or below Z m")
    g.add_argument("--secondary-release", default=None, metavar="SHP",
                   help="shapefile of a secondary release (its 'thickness' attribute): released when the flow "
                        "first reaches it")
    g.add_argument("--clip-to-core", action="store_true", default=None,
                   help="release nothing on the DEM's edge and nodata-edge nodes instead of refusing such a release")
    g.add_argument("--erodible-depth", default=None, metavar="M_OR_RASTER",
                   help="erodible bed thickness (m, bed-normal, or a raster of it) for --entrainment-coefficient; "
                        "with --erodible-polygons the depth of every polygon")
    g.add_argument("--erodible-polygons", default=None, metavar="SHP",
                   help="entrainment areas: shapefile polygons, each with its erodible depth (m, bed-normal) in the "
                        "attribute 'thickness' (or --erodible-depth M for all), 0 outside them")
    g.add_argument("--resistance-polygons", default=None, metavar="SHP",
                   help="resistance areas (forest): shapefile polygons inside which --resistance-coefficient acts")
    g.add_argument("--dams", action="append", default=None, metavar="SHP",
                   help="dams and walls: a shapefile of lines, each a barrier on the grid faces it crosses that "
                        "holds the flow below its crest and lets it over the top above it; the crest height (m above "
                        "the ground) from the attribute crest_heig or h, else --dam-crest-height (repeat for several "
                        "files)")
    g.add_argument("--dam-crest-height", type=_number("m"), default=None, metavar="M",
                   help="crest height (m above the ground) of the --dams lines that have no crest height attribute")
    p = run.add_argument_group("physics (the keywords of AvalancheFlow, with the defaults of a run: "
                               "landlab_avalanche.parameters)")
    for key, par in parameters.PARAMETERS.items():
        # the Coulomb angle has the flag of ``example`` too
        flag = "--friction-angle" if key == "basal_friction_angle" else "--" + key.replace("_", "-")
        if par.kind == "bool":
            p.add_argument(flag, dest=key, action=argparse.BooleanOptionalAction, default=None,
                           help=parameters.help_text(key))
        elif par.kind == "choice":
            p.add_argument(flag, dest=key, choices=par.choices, default=None, help=parameters.help_text(key))
        else:
            p.add_argument(flag, dest=key, type=float, default=None, metavar="X", help=parameters.help_text(key))
    o = run.add_argument_group("run and output")
    o.add_argument("--max-time", type=_number("s"), default=None, metavar="S",
                   help=f"longest time to simulate (s, default {key_default('run', 'max_time'):g})")
    o.add_argument("--stop-fraction", type=_fraction, default=None, metavar="F",
                   help=f"the flow has stopped when its kinetic energy is below F times its peak "
                        f"(-, default {key_default('run', 'stop_fraction'):g}; 0 waits for every velocity to be zero)")
    o.add_argument("--output-interval", type=_number("s"), default=None, metavar="S",
                   help=f"time between snapshots in run.nc (s, default {key_default('run', 'output_interval'):g})")
    o.add_argument("--checkpoint-every", type=_count, default=None, metavar="N",
                   help="write OUT/checkpoint.nc every N snapshots, to resume a stopped run from "
                        f"(default {key_default('run', 'checkpoint_every')}; 0: never)")
    o.add_argument("--resume", action="store_true", default=None,
                   help="continue the run from OUT/checkpoint.nc (left by a run stopped by a signal or killed), "
                        "appending to OUT/run.nc; without a checkpoint the run starts from the beginning")
    o.add_argument("--out", default=None, metavar="DIR", help=f"directory for the results (default {key_default('output', 'directory')})")
    o.add_argument("--format", choices=key_choices("output", "format"), default=None,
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
        save_maps(grid, args.plot)
        print(f"map of the deposit and peak speed saved to {args.plot}")
    return 0


def _overrides(args):
    """The configuration tables given by the options of ``run`` (paths absolute: they start from here)."""
    import os

    def path(value):
        return None if value is None else os.path.abspath(value)

    raw = {"dem": {}, "release": {}, "physics": {}, "bed": {}, "run": {}, "output": {}, "case": {}}
    for key in ("boundaries", "nodata_boundaries"):
        if getattr(args, key) is not None:
            raw["dem"][key] = getattr(args, key)
    if args.release_thickness is not None:
        raw["release"]["thickness"] = args.release_thickness
    if args.thickness_measured is not None:
        raw["release"]["measured"] = args.thickness_measured
    if args.clip_to_core:
        raw["release"]["clip_to_core"] = True
    if args.secondary_release is not None:
        raw["release"]["secondary"] = path(args.secondary_release)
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
    if args.erodible_polygons is not None:
        raw["bed"]["erodible_polygons"] = path(args.erodible_polygons)
    if args.resistance_polygons is not None:
        raw["bed"]["resistance_polygons"] = path(args.resistance_polygons)
    if args.dams is not None:
        raw["bed"]["dams"] = [path(one) for one in args.dams]
    if args.dam_crest_height is not None:
        raw["bed"]["dam_crest_height"] = args.dam_crest_height
    if args.case is not None:
        raw["case"]["directory"] = path(args.case)
    if args.release is not None:
        raw["case"]["release"] = args.release
    if args.ignore_unsupported:
        raw["case"]["ignore_unsupported"] = True
    for key in parameters.PARAMETERS:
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


#: The release keys that name where the material is: the ones a case folder given with --case replaces.
_RELEASE_FILES = ("polygons", "raster", "mask", "slope")


def _configuration(args):
    """The checked configuration of ``run``: the run file's (if one is given) with the options over it."""
    import os

    from .config import check_config, read_toml

    overrides = _overrides(args)
    inputs = args.inputs
    if args.case is not None:
        for option, given in (("--release-mask", args.release_mask), ("--release-slope", args.release_slope)):
            if given is not None:
                raise ValueError(f"{option}: the case folder gives the release (DIR/Inputs/REL); give one of them")
    if len(inputs) == 1 and inputs[0].lower().endswith(".toml"):
        if args.release_mask:
            raise ValueError("--release-mask: the run file says what its release is (release.mask)")
        raw, base = read_toml(inputs[0])
        if args.case is not None:  # the case folder given here replaces the file's DEM, release and entrainment areas
            for table, keys in (("dem", ("path",)), ("release", _RELEASE_FILES), ("bed", ("erodible_polygons",)),
                                ("case", ("release",))):
                if isinstance(raw.get(table), dict):
                    for key in keys:
                        raw[table].pop(key, None)
    elif args.case is not None:
        if inputs:
            raise ValueError(f"--case: the case folder gives the DEM and the release; give no DEM or RELEASE "
                             f"(a run file, CONFIG.toml, may give the rest), got {' '.join(inputs)}")
        raw, base = {}, os.getcwd()
    elif not inputs:
        raise ValueError("inputs: give CONFIG.toml, DEM [RELEASE] or --case DIR")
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
        raise ValueError(f"inputs: give CONFIG.toml, DEM [RELEASE] or --case DIR, got {len(inputs)} files")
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
    case = config["case"]
    print(f"landlab-avalanche run: {config['dem']['path']}" + (
        "" if case["directory"] is None else f" (case {case['directory']}, release {case['release']})"))
    print(f"simulated {flow.elapsed_time:.2f} s in {flow.number_of_substeps} sub-steps "
          f"({time.perf_counter() - start:.2f} s wall); flow stopped: {stopped}")
    print(f"released {flow.initial_volume:.1f} m3, in domain {flow.volume:.1f} m3, out {flow.volume_out:.1f} m3")
    if flow.volume_detrained > 0.0:
        print(f"detrained in resistance areas {flow.volume_detrained:.1f} m3 (deposit, in "
              f"{DETRAINED_DEPTH} of run.nc and in its deposit)")
    print(f"runout {summary.runout_length:.1f} m, travel angle {summary.travel_angle:.2f} deg; centre of mass "
          f"{summary.com_path_length:.1f} m, {summary.com_travel_angle:.2f} deg")
    print(f"reached area {summary.reached_area:.0f} m2 (peak depth > {RUNOUT_THRESHOLD:g} m), "
          f"{summary.pressure_area:.0f} m2 above 1 kPa")
    for dam in flow.dams:
        print(f"dam {dam.name}: crest {dam.crest_height:g} m above the ground, on {dam.faces} faces")
    for area in flow.secondary_releases:
        print(f"secondary release {area.name}: " + ("not reached" if area.time is None else
              f"released at {area.time:.2f} s, {area.volume:.1f} m3"))
    for path in (result["netcdf"], *result["rasters"], result["config"], result["plot"], *result["peak_files"]):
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
        message = message.replace("set case.ignore_unsupported = true",
                                  "pass --ignore-unsupported (case.ignore_unsupported = true)")
        message = message.replace("name the one to run with case.release",
                                  "name the one to run with --release NAME (case.release)")
        message = message.replace("only with case.directory", "only with --case DIR (case.directory)")
        message = message.replace("not supported yet by case folders", "not supported yet by --case")
        message = message.replace("name the field or pass thickness=",
                                  "name the field or give --release-thickness M (release.thickness)")
        message = message.replace("give release.thickness, the thickness",
                                  "give --release-thickness M (release.thickness), the thickness")
        message = message.replace("no bed.dam_crest_height was given",
                                  "no --dam-crest-height M (bed.dam_crest_height) was given")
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
    security = ensemble.security_for(scheduler, tls, scheduler_name)
    dashboard_name, dashboard = pick("dashboard")
    if dashboard:
        ensemble.check_dashboard(dashboard, scheduler, dashboard_name, scheduler_name)

        def dashboard(link):
            print(f"landlab-avalanche ensemble: dashboard {link} (listening on 127.0.0.1 only; from another "
                  "machine through an SSH tunnel, see the documentation's Ensembles page)", file=sys.stderr, flush=True)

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
