"""Runs described in a TOML file: the keys, their checks and defaults, the commented example, and the record of a run.

A run file has seven tables (every key is optional unless marked)::

    [dem]      path (required, but with [case]), boundaries, nodata_boundaries
    [release]  one of polygons / raster / mask / slope; thickness, measured, clip_to_core
    [physics]  any keyword of AvalancheFlow (density, basal_friction, voellmy_mu, ...)
    [bed]      erodible_depth (m, or a raster), erodible_polygons (.shp), for entrainment;
               resistance_polygons (.shp); dams (.shp lines), dam_crest_height (m)
    [run]      max_time, stop_fraction, output_interval, checkpoint_every, resume
    [output]   directory, format, plot
    [case]     directory (a case folder in AvaFrame's layout: the DEM, release,
               entrainment and resistance polygons, secondary release, dams), release,
               ignore_unsupported

Paths are relative to the file's own directory. :func:`load_config` checks
every key (an unknown key, a wrong type, a missing file or a value out of
range is a ValueError naming ``table.key``) and fills in the defaults;
:func:`dump_config` writes the complete configuration a run used, so that it
can be repeated exactly; :data:`EXAMPLE` is the commented file
``landlab-avalanche init`` writes.
"""
import math
import os
import tomllib

from . import parameters

_REQUIRED = object()
#: The choices of the fixed tables' string keys (those of ``[physics]`` are in :mod:`landlab_avalanche.parameters`).
_CHOICES = {
    ("dem", "boundaries"): ("open", "closed"),
    ("dem", "nodata_boundaries"): ("open", "closed"),
    ("release", "measured"): ("vertical", "bed_normal"),
    ("output", "format"): ("asc", "tif"),
}
#: Each key of the fixed tables: (kind, default, units or meaning). Kinds: "path" (an existing
#: file), "paths" (an existing file or a list of them; checked, a list), "dir" (an existing directory), "out" (a path to write), "file" (a name kept as given), "str",
#: "number" (> 0), "real" (any number), "fraction" ([0, 1)), "count" (an integer >= 0), "bool",
#: "number_or_path", "slope" (a table).
_TABLES = {
    "dem": {
        "path": ("path", _REQUIRED, "DEM file (.asc, .nc, .tif); with case.directory the case folder's"),
        "boundaries": ("str", "open", "DEM edges: open (mass leaves, counted) or closed walls"),
        "nodata_boundaries": ("str", "open", "where nodata surrounds the data: open or closed walls"),
    },
    "release": {
        "polygons": ("path", None, "shapefile of release polygons (.shp)"),
        "raster": ("path", None, "raster of release thickness (m) on the DEM's grid"),
        "mask": ("path", None, "raster on the DEM's grid, released where nonzero (with thickness)"),
        "slope": ("slope", None, "cells between two slope angles (deg), above an elevation (m)"),
        "thickness": ("number", None, "release thickness (m); polygons default to their 'thickness' attribute"),
        "measured": ("str", "vertical", "how the thickness is measured: vertical or bed_normal"),
        "clip_to_core": ("bool", False, "set the release to 0 on boundary nodes instead of refusing it"),
        "secondary": ("path", None, "shapefile of a secondary release (.shp, its 'thickness' attribute, measured as "
                                    "the release): one area, released when the flow first reaches it"),
    },
    "bed": {
        "erodible_depth": ("number_or_path", None, "erodible bed thickness (m, bed-normal, or a raster of it), for "
                           "entrainment; with erodible_polygons the depth of every polygon, instead of their attribute"),
        "erodible_polygons": ("path", None, "shapefile of entrainment areas (.shp): each polygon's erodible depth "
                              "(m, bed-normal) from its 'thickness' attribute, 0 outside them"),
        "resistance_polygons": ("path", None, "shapefile of resistance areas (forest, .shp): physics."
                                "resistance_coefficient inside its polygons, 0 outside them"),
        "dams": ("paths", None, "shapefile(s) of dams and walls (.shp, lines): each line is a barrier on the "
                 "faces it crosses, holding the flow below its crest and letting it over the top above it; the "
                 "crest height (m above the ground) from the attribute crest_heig or h, else dam_crest_height"),
        "dam_crest_height": ("number", None, "crest height (m above the ground) of the dam lines that have no "
                             "crest height attribute"),
    },
    "run": {
        "max_time": ("number", 300.0, "longest time simulated (s)"),
        "stop_fraction": ("fraction", 0.01, "the flow has stopped below this fraction of its peak kinetic energy (-)"),
        "output_interval": ("number", 5.0, "time between snapshots (s)"),
        "checkpoint_every": ("count", 1, "write checkpoint.nc, to resume from, every N snapshots (0: never)"),
        "resume": ("bool", False, "continue from the output directory's checkpoint.nc if there is one"),
    },
    "output": {
        "directory": ("out", "avalanche_out", "directory of the results"),
        "format": ("str", None, "raster format of the peaks: asc or tif (default: the DEM's)"),
        "plot": ("file", None, "PNG of the maps of the peaks (a path relative to the directory, or absolute)"),
    },
    "case": {
        "directory": ("dir", None, "case folder in AvaFrame's layout (Inputs/ with one DEM, REL/*.shp, ENT/*.shp): "
                      "gives dem.path, release.polygons, bed.erodible_polygons (and RES, SECREL, DAM: "
                      "bed.resistance_polygons, release.secondary, bed.dams); peaks also in "
                      "Outputs/landlab_avalanche/peakFiles"),
        "release": ("str", None, "the shapefile of Inputs/REL to run, by its name without .shp (needed when REL "
                    "holds several)"),
        "ignore_unsupported": ("bool", False, "run without the inputs of the case folder that are not supported "
                               "(with a warning) instead of refusing them; every input folder is read now, so "
                               "this changes nothing (kept for the run files that set it)"),
    },
}
_SLOPE_KEYS = {"min_angle": _REQUIRED, "max_angle": 90.0, "min_elevation": -math.inf, "max_elevation": math.inf}
_RELEASE_KINDS = ("polygons", "raster", "mask", "slope")


def physics_defaults():
    """{keyword: default} of the ``[physics]`` table: AvalancheFlow's keywords with the defaults of a run.

    Examples
    --------
    >>> from landlab_avalanche.config import physics_defaults
    >>> physics_defaults()["thin_layer"], physics_defaults()["basal_friction_angle"]
    (0.01, 30.0)
    """
    return parameters.defaults(run=True)


def key_default(table, key):
    """The default of key ``key`` of a run file's fixed table ``table`` (None: no value), e.g. for an option's help.

    Examples
    --------
    >>> from landlab_avalanche.config import key_default, key_choices
    >>> key_default("run", "max_time"), key_choices("dem", "boundaries")
    (300.0, ('open', 'closed'))
    """
    return _TABLES[table][key][1]


def key_choices(table, key):
    """The allowed strings of key ``key`` of a run file's fixed table ``table`` (None: any)."""
    return _CHOICES.get((table, key))


def run_file_markdown():
    """The reference of a run file's fixed tables, in Markdown (headings from level 2): each key's default and meaning.

    The ``[physics]`` table takes the keywords of the parameter table
    (:func:`landlab_avalanche.parameters.reference_markdown`).
    """
    kinds = {"path": "an existing file", "paths": "an existing file or a list of them", "dir": "an existing directory", "out": "a directory to write", "file": "a file name", "str": "text",
             "number": "a number > 0", "real": "a number", "fraction": "a number in [0, 1)",
             "count": "an integer >= 0", "bool": "true or false", "number_or_path": "a number or a file",
             "slope": "a table: min_angle, max_angle (deg), min_elevation, max_elevation (m)"}
    lines = ["## The tables of a run file", "",
             "Paths are relative to the run file's directory; `[physics]` takes the keywords above. "
             "Exactly one of the `[release]` keys `polygons`, `raster`, `mask`, `slope` is given, "
             "or `[case] directory`, a case folder that gives the DEM and the release.", ""]
    for table, keys in _TABLES.items():
        lines += [f"### `[{table}]`", "", "| key | default | value | meaning |", "|---|---|---|---|"]
        for key, (kind, default, meaning) in keys.items():
            shown = "required" if default is _REQUIRED else "" if default is None else f"`{_toml_value(default)}`"
            choices = _CHOICES.get((table, key))
            value = "one of " + ", ".join(f"`{c}`" for c in choices) if choices else kinds[kind]
            lines.append(f"| `{key}` | {shown} | {value} | {meaning} |")
        lines.append("")
    return "\n".join(lines)


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check(table, key, kind, value, base):
    """The value of ``table.key`` checked for its kind (paths made absolute against ``base``)."""
    name = f"{table}.{key}"
    if kind == "paths":
        values = [value] if isinstance(value, str) else value
        if not isinstance(values, list) or not values:
            raise ValueError(f"{name}: must be a path or a list of paths (strings), got {value!r}")
        checked = []
        for i, one in enumerate(values):
            try:
                checked.append(_check(table, key, "path", one, base))
            except ValueError as error:
                raise ValueError(str(error).replace(f"{name}:", f"{name}[{i}]:", 1) if len(values) > 1
                                 else str(error)) from None
        return checked
    if kind in ("path", "out", "dir"):
        if not isinstance(value, str) or not value:
            raise ValueError(f"{name}: must be a path (a string), got {value!r}")
        path = value if os.path.isabs(value) else os.path.normpath(os.path.join(base, value))
        if kind == "path" and not os.path.isfile(path):
            raise ValueError(f"{name}: no such file: {path}")
        if kind == "dir" and not os.path.isdir(path):
            raise ValueError(f"{name}: no such directory: {path}")
        return path
    if kind == "file":
        if not isinstance(value, str) or not value:
            raise ValueError(f"{name}: must be a file name (a string), got {value!r}")
        return value
    if kind == "number_or_path":
        if isinstance(value, str):
            return _check(table, key, "path", value, base)
        kind = "number"
    if kind == "str":
        if not isinstance(value, str):
            raise ValueError(f"{name}: must be a string, got {value!r}")
        choices = _CHOICES.get((table, key))
        if choices and value not in choices:
            raise ValueError(f"{name}: must be one of {', '.join(choices)} (got {value!r})")
        return value
    if kind == "count":
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f"{name}: must be an integer >= 0, got {value!r}")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise ValueError(f"{name}: must be true or false, got {value!r}")
        return value
    if kind in ("number", "fraction", "real"):
        if not _is_number(value):
            shown = f"the string {value!r}" if isinstance(value, str) else repr(value)
            raise ValueError(f"{name}: must be a number, got {shown}")
        value = float(value)
        if kind == "fraction" and not 0.0 <= value < 1.0:
            raise ValueError(f"{name}: must lie in [0, 1) (got {value:g})")
        if kind == "number" and not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name}: must be finite and > 0 (got {value:g})")
        return value
    if kind == "slope":
        if not isinstance(value, dict):
            raise ValueError(f"{name}: must be a table such as {{ min_angle = 28, max_angle = 60 }}, got {value!r}")
        unknown = sorted(set(value) - set(_SLOPE_KEYS))
        if unknown:
            raise ValueError(f"{name}.{unknown[0]}: unknown key; known keys are {', '.join(_SLOPE_KEYS)}")
        out = {}
        for k, default in _SLOPE_KEYS.items():
            if k not in value:
                if default is _REQUIRED:
                    raise ValueError(f"{name}.{k}: missing (the smallest slope angle released, deg)")
                out[k] = default
                continue
            if not _is_number(value[k]):
                raise ValueError(f"{name}.{k}: must be a number, got {value[k]!r}")
            out[k] = float(value[k])
        if not 0.0 <= out["min_angle"] < out["max_angle"] <= 90.0:
            raise ValueError(
                f"{name}: need 0 <= min_angle < max_angle <= 90 deg (got {out['min_angle']:g}, {out['max_angle']:g})"
            )
        return out
    raise AssertionError(kind)


def check_config(raw, base="."):
    """The complete configuration of a run from a dict of tables (as TOML gives it), checked.

    Parameters
    ----------
    raw : dict
        {table: {key: value}}; missing keys take their defaults.
    base : str
        Directory that relative paths start from.

    Returns
    -------
    dict
        Every table with every key (None where a key has no value).

    Examples
    --------
    >>> from landlab_avalanche.config import check_config
    >>> check_config({"dem": {"path": "missing.asc"}})
    Traceback (most recent call last):
    ...
    ValueError: dem.path: no such file: missing.asc
    >>> check_config({"physics": {"densty": 300.0}})
    Traceback (most recent call last):
    ...
    ValueError: physics.densty: unknown key; did you mean density?
    """
    import difflib

    if not isinstance(raw, dict):
        raise ValueError(f"configuration: must be a table of tables, got {type(raw).__name__}")
    physics = physics_defaults()
    known = set(_TABLES) | {"physics"}
    for table in raw:
        if table not in known:
            raise ValueError(f"[{table}]: unknown table; the tables are {', '.join(sorted(known))}")
        if not isinstance(raw[table], dict):
            raise ValueError(f"[{table}]: must be a table of keys, got {raw[table]!r}")
    for table, keys in raw.items():
        allowed = physics if table == "physics" else _TABLES[table]
        for key in keys:
            if key not in allowed:
                close = difflib.get_close_matches(key, list(allowed), n=1)
                hint = f"did you mean {close[0]}?" if close else f"known keys are {', '.join(allowed)}"
                raise ValueError(f"{table}.{key}: unknown key; {hint}")
    out = {}
    has_case = raw.get("case", {}).get("directory") is not None
    for table in ("case", *(t for t in _TABLES if t != "case")):  # the case folder first: it gives dem.path
        keys, given = _TABLES[table], raw.get(table, {})
        out[table] = {}
        for key, (kind, default, _) in keys.items():
            if key in given:
                out[table][key] = _check(table, key, kind, given[key], base)
            elif default is _REQUIRED and not (has_case and (table, key) == ("dem", "path")):
                raise ValueError(f"{table}.{key}: missing ({keys[key][2]})")
            else:
                out[table][key] = None if default is _REQUIRED else default
    out = {table: out[table] for table in _TABLES}  # the tables in their order, for the record of a run
    out["physics"] = _check_physics(raw.get("physics", {}), physics)
    if out["case"]["directory"] is not None:
        _take_case(out, raw)
    elif out["case"]["release"] is not None:
        raise ValueError("case.release: names a release shapefile of a case folder; only with case.directory")
    kinds = [k for k in _RELEASE_KINDS if out["release"][k] is not None]
    if len(kinds) != 1:
        raise ValueError(
            f"release: give exactly one of {', '.join('release.' + k for k in _RELEASE_KINDS)} "
            f"(got {', '.join('release.' + k for k in kinds) or 'none'})"
        )
    if kinds[0] in ("mask", "slope") and out["release"]["thickness"] is None:
        raise ValueError(f"release.thickness: needed with release.{kinds[0]} (m)")
    if kinds[0] == "raster" and out["release"]["thickness"] is not None:
        raise ValueError("release.thickness: a thickness raster gives its own thickness; remove one of them")
    bed = out["bed"]
    if bed["resistance_polygons"] is not None and not out["physics"]["resistance_coefficient"] > 0.0:
        raise ValueError("physics.resistance_coefficient: needed > 0 with bed.resistance_polygons (the drag "
                         "coefficient inside the resistance areas, -)")
    if bed["dam_crest_height"] is not None and bed["dams"] is None:
        raise ValueError("bed.dam_crest_height: the crest height of dam lines; only with bed.dams (or a case "
                         "folder's Inputs/DAM)")
    if isinstance(bed["erodible_depth"], str) and bed["erodible_polygons"] is not None:
        raise ValueError(f"bed.erodible_depth: a raster of the erodible depth and bed.erodible_polygons "
                         f"({bed['erodible_polygons']}) both give the erodible bed; give one of them")
    if out["physics"]["entrainment_coefficient"]:
        if bed["erodible_depth"] is None and bed["erodible_polygons"] is None:
            raise ValueError("bed.erodible_depth: needed with physics.entrainment_coefficient > 0 "
                             "(m, or a raster; or bed.erodible_polygons)")
    elif bed["erodible_polygons"] is not None:
        import warnings

        warnings.warn(f"bed.erodible_polygons: {bed['erodible_polygons']} gives entrainment areas but "
                      "physics.entrainment_coefficient is 0: nothing is entrained", stacklevel=2)
    return out


def _take_case(out, raw):
    """Fill ``dem.path``, ``release.polygons``, ``release.secondary``, ``bed.erodible_polygons``, ``bed.resistance_polygons`` and ``bed.dams`` from the case folder (in place).

    A key the run file gives too must name the same file (so that the record
    of a run, which holds both, repeats it); the release thickness is then
    measured normal to the bed unless ``release.measured`` says otherwise
    (AvaFrame's thicknesses are), and the results go to
    ``<case>/Outputs/landlab_avalanche`` unless ``output.directory`` is given.
    """
    from .io.case import MODULE, read_case

    import warnings

    def named(message):
        """read_case's message in the run file's words."""
        for name in ("directory", "release"):
            if message.startswith(f"{name}: "):
                message = f"case.{message}"
        message = message.replace("pass ignore_unsupported=True", "set case.ignore_unsupported = true")
        return message.replace("with release=NAME", "with case.release")

    case = out["case"]
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            found = read_case(case["directory"], case["release"], ignore_unsupported=case["ignore_unsupported"])
    except ValueError as error:
        raise ValueError(named(str(error))) from None
    for warning in caught:
        warnings.warn(named(str(warning.message)), warning.category, stacklevel=3)

    def take(table, key, value):
        given = out[table][key]
        same = ([os.path.normpath(v) for v in given] == [os.path.normpath(v) for v in value]
                if isinstance(value, list) and given is not None
                else given is not None and os.path.normpath(given) == os.path.normpath(value))
        if given is not None and not same:
            raise ValueError(f"{table}.{key}: the case folder {case['directory']} gives {value}; "
                             f"remove {table}.{key} or case.directory")
        out[table][key] = value

    take("dem", "path", found.dem)
    for kind in _RELEASE_KINDS[1:]:
        if out["release"][kind] is not None:
            raise ValueError(f"release.{kind}: the case folder {case['directory']} gives the release "
                             f"({found.release}); remove release.{kind} or case.directory")
    take("release", "polygons", found.release)
    case["release"] = found.release_name
    if found.entrainment is not None:
        take("bed", "erodible_polygons", found.entrainment)
    if found.resistance is not None:
        take("bed", "resistance_polygons", found.resistance)
    if found.secondary is not None:
        take("release", "secondary", found.secondary)
    if found.dams:
        take("bed", "dams", list(found.dams))
    if "measured" not in raw.get("release", {}):
        out["release"]["measured"] = "bed_normal"
    if "directory" not in raw.get("output", {}):
        out["output"]["directory"] = os.path.join(case["directory"], "Outputs", MODULE)


def _check_physics(given, defaults):
    """The physics table: defaults filled in, each given value checked against the parameter table.

    A string for a number is refused here: in a run file it would be the
    name of a node field, which a run file has none of.
    """
    out = dict(defaults)
    for key, value in given.items():
        p = parameters.PARAMETERS[key]
        if p.kind == "choice" and isinstance(value, str) and value not in p.choices:
            raise ValueError(f"physics.{key}: must be one of {', '.join(p.choices)} (got {value!r})")
        value = _check("physics", key, {"bool": "bool", "choice": "str"}.get(p.kind, "real"), value, ".")
        message = parameters.out_of_range(p, value) if p.kind == "number" else None
        if message:
            raise ValueError(f"physics.{message}")
        out[key] = value
    return out


def read_toml(path):
    """The tables of the TOML file at ``path``, unchecked, and the directory its paths start from."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ValueError(f"config: no such file: {path}")
    try:
        with open(path, "rb") as f:
            raw = tomllib.load(f)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"config: {path} is not valid TOML ({error})") from None
    return raw, os.path.dirname(os.path.abspath(path))


def load_config(path):
    """Read and check the run file at ``path`` (TOML); see :func:`check_config`."""
    raw, base = read_toml(path)
    return check_config(raw, base=base)


def _toml_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        value = float(value)
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def dump_config(config, header=None):
    """The configuration as TOML text: every key that has a value (the record of a run).

    Examples
    --------
    >>> from landlab_avalanche.config import dump_config
    >>> print(dump_config({"run": {"max_time": 60.0, "stop_fraction": 0.01}}))
    [run]
    max_time = 60.0
    stop_fraction = 0.01
    <BLANKLINE>
    """
    lines = [f"# {line}" for line in (header or "").splitlines()]
    for table, keys in config.items():
        lines.append(f"[{table}]")
        lines.extend(f"{key} = {_toml_value(value)}" for key, value in keys.items() if value is not None)
        lines.append("")
    return "\n".join(lines)


#: The values of the ``init`` template: (table, key, value, active); an inactive key is written as a comment.
#: The comments are the tables' meanings (:data:`_TABLES`) and the parameter table's units and meanings.
_TEMPLATE = (
    ("dem", "path", "dem.asc", True),
    ("dem", "boundaries", "open", True),
    ("dem", "nodata_boundaries", "open", True),
    ("release", "polygons", "release.shp", True),
    ("release", "raster", "thickness.asc", False),
    ("release", "mask", "release_mask.asc", False),
    ("release", "slope", {"min_angle": 28.0, "max_angle": 60.0, "min_elevation": 1800.0}, False),
    ("release", "thickness", 1.0, True),
    ("release", "measured", "vertical", True),
    ("release", "clip_to_core", False, True),
    ("release", "secondary", "secondary.shp", False),
    ("physics", "density", 200.0, True),
    ("physics", "basal_friction", "voellmy", True),
    ("physics", "voellmy_mu", 0.155, True),
    ("physics", "voellmy_xi", 4000.0, True),
    ("physics", "basal_friction_angle", None, False),
    ("physics", "earth_pressure", None, True),
    ("physics", "yield_criterion", None, True),
    ("physics", "internal_friction_angle", None, True),
    ("physics", "thin_layer", None, True),
    ("physics", "curvature", None, True),
    ("physics", "entrainment_coefficient", None, True),
    ("bed", "erodible_depth", 0.5, False),
    ("bed", "erodible_polygons", "entrainment.shp", False),
    ("bed", "resistance_polygons", "forest.shp", False),
    ("bed", "dams", "dams.shp", False),
    ("bed", "dam_crest_height", 3.0, False),
    ("run", "max_time", None, True),
    ("run", "stop_fraction", None, True),
    ("run", "output_interval", None, True),
    ("run", "checkpoint_every", None, True),
    ("run", "resume", None, True),
    ("output", "directory", None, True),
    ("output", "format", "tif", False),
    ("output", "plot", "maps.png", False),
    ("case", "directory", "avaMyPath", False),
    ("case", "release", "relA", False),
    ("case", "ignore_unsupported", None, False),
)
_TEMPLATE_HEAD = """\
# landlab-avalanche run file: `landlab-avalanche run avalanche.toml`.
# Paths are relative to this file. Every key but dem.path and one release key
# has a default; the results directory receives config_used.toml, the complete
# configuration of the run, to repeat it exactly. Uncomment a key to set it.
"""
_TEMPLATE_NOTES = {
    "release": "# exactly one of: polygons, raster, mask, slope",
    "physics": "# any keyword of landlab_avalanche.AvalancheFlow (the documentation's parameter reference)",
    "case": "# or, instead of dem.path and the release: a case folder in AvaFrame's layout (remove those two)",
}


def _template():
    """The text of :data:`EXAMPLE`, from :data:`_TEMPLATE`, :data:`_TABLES` and the parameter table."""
    lines, table = [_TEMPLATE_HEAD.rstrip("\n")], None
    for name, key, value, active in _TEMPLATE:
        if name != table:
            table = name
            # [case] replaces [dem] path and the release: its heading is a comment too
            lines += ["", f"# [{name}]" if name == "case" else f"[{name}]"]
            lines += [_TEMPLATE_NOTES[name]] if name in _TEMPLATE_NOTES else []
        if name == "physics":
            line = parameters.template_line(key, value)
        else:
            kind, default, meaning = _TABLES[name][key]
            line = f"{key} = {_toml_value(default if value is None else value)}  # {meaning}"
        lines.append(line if active else "# " + line)
    return "\n".join(lines) + "\n"


def build_flow(config):
    """The grid with its release and the AvalancheFlow of a checked run configuration (the first part of a run).

    Loads the DEM, releases the material, adds the erodible bed (a
    depth, a raster or polygons), the resistance areas, the secondary
    release and the dams (:meth:`AvalancheFlow.add_dam <landlab_avalanche.AvalancheFlow.add_dam>`, one call for each
    line of :func:`landlab_avalanche.io.read_dams`) as every run does (:func:`landlab_avalanche.runs.run_config`, the members of
    :mod:`landlab_avalanche.ensemble`); writes nothing.

    Parameters
    ----------
    config : dict
        A checked run configuration (:func:`landlab_avalanche.config.check_config`):
        its ``dem``, ``release``, ``bed`` and ``physics`` tables (paths to
        files, thicknesses in m, the physics keywords in their units).

    Returns
    -------
    AvalancheFlow
        The component (its grid is ``flow.grid``).
    """
    import numpy as np

    from . import io
    from .component import AvalancheFlow
    from .fields import ERODIBLE_DEPTH

    dem, rel = config["dem"], config["release"]
    grid = io.load_dem(dem["path"], boundaries=dem["boundaries"], nodata_boundaries=dem["nodata_boundaries"])
    common = dict(measured=rel["measured"])

    def polygons_of(key, *args, **kwargs):
        """release_from_polygons with its messages naming the run file's key ``release.<key>``."""
        try:
            return io.release_from_polygons(*args, **kwargs)
        except ValueError as error:
            message = str(error)
            if not message.startswith(("shapefile_path: ", "thickness_field")):
                raise  # the release itself (boundary nodes, the slope): its own words
            message = message.removeprefix("shapefile_path: ").removeprefix("thickness_field: ")
            message = message.replace("thickness_field ", "attribute ", 1).replace(
                "name the field or pass thickness=", "give release.thickness, the thickness of every polygon"
                if key == "polygons" else "give the polygons a 'thickness' attribute", 1)
            raise ValueError(f"release.{key}: {message}") from None

    if rel["polygons"] is not None:
        polygons_of("polygons", grid, rel["polygons"], thickness=rel["thickness"], clip_to_core=rel["clip_to_core"],
                    **common)
        source = rel["polygons"]
    elif rel["raster"] is not None:
        io.release_from_raster(grid, rel["raster"], clip_to_core=rel["clip_to_core"], **common)
        source = rel["raster"]
    elif rel["mask"] is not None:
        values = io.raster_on_grid(grid, rel["mask"])
        io.release_from_mask(grid, ~np.isnan(values) & (values != 0.0), rel["thickness"],
                             clip_to_core=rel["clip_to_core"], **common)
        source = rel["mask"]
    else:
        slope = rel["slope"]
        io.release_from_slope(grid, rel["thickness"], slope["min_angle"], slope["max_angle"],
                              min_elevation=slope["min_elevation"], max_elevation=slope["max_elevation"], **common)
        source = f"slopes of {slope['min_angle']:g}-{slope['max_angle']:g} deg"
    erodible, polygons = config["bed"]["erodible_depth"], config["bed"]["erodible_polygons"]
    if polygons is not None:
        try:
            io.erodible_depth_from_polygons(grid, polygons, depth=erodible, out=ERODIBLE_DEPTH)
        except ValueError as error:
            message = str(error).removeprefix("path: ").replace(
                "name the field or pass depth=", "give bed.erodible_depth, the depth of every polygon")
            message = message.replace("depth_field ", "attribute ", 1).replace("depth: ", "bed.erodible_depth: ", 1)
            raise ValueError(f"bed.erodible_polygons: {message}") from None
    elif erodible is not None:
        depth = (io.raster_on_grid(grid, erodible) if isinstance(erodible, str)
                 else np.full(grid.number_of_nodes, erodible))
        grid.add_field(ERODIBLE_DEPTH, np.where(np.isnan(depth), 0.0, depth), at="node", clobber=True)
    dams = []
    for path in config["bed"]["dams"] or ():
        try:
            dams += io.read_dams(path, crest_height=config["bed"]["dam_crest_height"], grid=grid)
        except ValueError as error:
            message = str(error).removeprefix("path: ").replace(
                "no crest_height was given", "no bed.dam_crest_height was given", 1)
            raise ValueError(f"bed.dams: {message}") from None
    physics = dict(config["physics"])
    if config["bed"]["resistance_polygons"] is not None:  # the coefficient inside the areas, 0 elsewhere
        try:
            inside = io.erodible_depth_from_polygons(grid, config["bed"]["resistance_polygons"], depth=1.0, out=None)
        except ValueError as error:
            raise ValueError(f"bed.resistance_polygons: {str(error).split(': ', 1)[-1]}") from None
        physics["resistance_coefficient"] = inside * physics["resistance_coefficient"]
    flow = AvalancheFlow(grid, **physics)
    if flow.initial_volume <= 0.0:
        raise ValueError(f"release: {source} releases no mass on the DEM's core nodes")
    if rel["secondary"] is not None:
        thickness = polygons_of("secondary", grid, rel["secondary"], out=None, clip_to_core=rel["clip_to_core"],
                                **common)
        name = os.path.splitext(os.path.basename(rel["secondary"]))[0]
        flow.add_secondary_release(thickness, name=name)
    for line in dams:
        flow.add_dam(line.xy, line.crest_height, name=line.name)
    return flow


#: The commented example of ``landlab-avalanche init`` (:func:`_template`).
EXAMPLE = _template()
