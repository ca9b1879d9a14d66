"""Case folders in AvaFrame's layout: the inputs of a run found by their place, the peak rasters written by its names.

An AvaFrame avalanche directory ("case folder") holds its inputs in fixed
places::

    DIR/Inputs/<one DEM>.asc (or .tif)   the terrain
    DIR/Inputs/REL/<name>.shp            release polygons, attribute thickness (m)
    DIR/Inputs/ENT/<name>.shp            entrainment polygons, attribute thickness (m); optional
    DIR/Inputs/RES/*.shp                 resistance areas (forest): bed.resistance_polygons
    DIR/Inputs/SECREL/*.shp              a secondary release (its 'thickness' attribute): release.secondary
    DIR/Inputs/DAM/*.shp                 dams and walls (lines, every shapefile): bed.dams

and its results in ``DIR/Outputs/<module>/peakFiles/`` as
``<release>_<simulation id>_<result type>.asc`` with the result types
``ppr`` (peak pressure, kPa), ``pft`` (peak flow thickness, m) and ``pfv``
(peak flow velocity, m/s). :func:`read_case` finds the inputs,
:func:`peak_files_directory` and :func:`simulation_name` give where and
under which name :func:`~landlab_avalanche.io.rasters.write_avaframe_peaks`
writes the results.
"""
import pathlib
import warnings
from typing import NamedTuple

__all__ = ["MODULE", "UNSUPPORTED", "Case", "peak_files_directory", "read_case", "simulation_name"]

#: The folder of this package's results under ``DIR/Outputs`` (AvaFrame's computational module's place).
MODULE = "landlab_avalanche"
#: The folders of ``DIR/Inputs`` that a run of a case folder does not read yet: {folder: what it holds}.
#: None now (``Inputs/DAM`` is read since issue 24); ``ignore_unsupported`` stays for the callers that pass it.
UNSUPPORTED = {}
_DEM_SUFFIXES = (".asc", ".tif", ".tiff")


class Case(NamedTuple):
    """The inputs of a case folder (:func:`read_case`); paths are absolute strings."""

    #: The case folder.
    directory: str
    #: The DEM, ``Inputs/<name>.asc`` or ``.tif``.
    dem: str
    #: The release shapefile, ``Inputs/REL/<release_name>.shp``.
    release: str
    #: Its name (the file name without ``.shp``), the first part of the peak files' names.
    release_name: str
    #: The entrainment shapefile ``Inputs/ENT/*.shp``, or None.
    entrainment: str | None
    #: The resistance areas (forest) ``Inputs/RES/*.shp``, or None.
    resistance: str | None
    #: The secondary release ``Inputs/SECREL/*.shp`` (one area, its 'thickness' attribute), or None.
    secondary: str | None
    #: The dam lines, every shapefile of ``Inputs/DAM`` (sorted by name; empty if none).
    dams: tuple
    #: The folders of :data:`UNSUPPORTED` that hold shapefiles and were left out (with ``ignore_unsupported``).
    ignored: tuple


def _shapefiles(folder):
    return sorted(p for p in folder.glob("*") if p.is_file() and p.suffix.lower() == ".shp")


def _names(paths):
    return ", ".join(p.name for p in paths)


def read_case(directory, release=None, *, ignore_unsupported=False):
    """The DEM, release and entrainment shapefiles of a case folder in AvaFrame's layout.

    Parameters
    ----------
    directory : str or path-like
        The case folder: ``Inputs/`` with exactly one DEM (``.asc`` or
        ``.tif``), ``Inputs/REL/*.shp`` and, optionally, one
        ``Inputs/ENT/*.shp``.
    release : str, optional
        The release shapefile to run, by its name without ``.shp``; needed
        when ``Inputs/REL`` holds several.
    ignore_unsupported : bool, optional
        Shapefiles in a folder of :data:`UNSUPPORTED` are refused, as a run
        would leave them out; with True they are left out with a warning.
        No folder is unsupported now, so this changes nothing; it is kept
        for the scripts and run files that pass it. ``Inputs/RES``
        (resistance areas) and ``Inputs/SECREL`` (a secondary release) are
        read, one shapefile each, and ``Inputs/DAM`` (dams and walls) all
        its shapefiles.

    Returns
    -------
    Case
        The paths found.

    Raises
    ------
    ValueError
        If the folder has no ``Inputs`` folder, ``Inputs`` holds no DEM or
        several, ``Inputs/REL`` holds no shapefile (or several and `release`
        names none of them), ``Inputs/ENT``, ``Inputs/RES`` or
        ``Inputs/SECREL`` holds several, or a folder of
        :data:`UNSUPPORTED` holds shapefiles without `ignore_unsupported`.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from landlab_avalanche.io.case import read_case
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     inputs = pathlib.Path(tmp, "Inputs")
    ...     (inputs / "REL").mkdir(parents=True)
    ...     for name in ("dem.asc", "REL/relA.shp", "REL/relB.shp"):
    ...         _ = (inputs / name).write_text("")
    ...     case = read_case(tmp, release="relB")
    ...     try:
    ...         read_case(tmp)
    ...     except ValueError as error:
    ...         message = str(error)
    >>> pathlib.Path(case.dem).name, pathlib.Path(case.release).name, case.release_name, case.entrainment
    ('dem.asc', 'relB.shp', 'relB', None)
    >>> message.split("REL' ")[1]
    'holds 2 release shapefiles (relA.shp, relB.shp); name the one to run with release=NAME'
    """
    folder = pathlib.Path(directory).absolute()
    if not folder.is_dir():
        raise ValueError(f"directory: no such directory: {str(folder)!r}")
    inputs = folder / "Inputs"
    if not inputs.is_dir():
        raise ValueError(
            f"directory: {str(folder)!r} has no Inputs folder; a case folder holds Inputs/ with one DEM "
            "(.asc or .tif), Inputs/REL/*.shp (release polygons) and optionally Inputs/ENT/*.shp (entrainment)"
        )
    dems = sorted(p for p in inputs.glob("*") if p.is_file() and p.suffix.lower() in _DEM_SUFFIXES)
    if not dems:
        raise ValueError(f"directory: no DEM in {str(inputs)!r}; it must hold exactly one .asc or .tif raster")
    if len(dems) > 1:
        raise ValueError(f"directory: {str(inputs)!r} holds {len(dems)} DEMs ({_names(dems)}); it must hold "
                         "exactly one .asc or .tif raster")
    unsupported = [(name, what, _shapefiles(inputs / name)) for name, what in UNSUPPORTED.items()]
    unsupported = [(name, what, files) for name, what, files in unsupported if files]
    if unsupported:
        held = " and ".join(f"{str(inputs / name)!r} holds {what} ({_names(files)})"
                            for name, what, files in unsupported)
        if not ignore_unsupported:
            kinds = " / ".join(what for _, what, _ in unsupported)
            raise ValueError(f"directory: {held}; {kinds} are not supported yet by case folders: remove them, or "
                             "pass ignore_unsupported=True to run without them")
        warnings.warn(f"directory: {held}; running without them (not supported yet by case folders)",
                      stacklevel=2)
    rel = inputs / "REL"
    releases = _shapefiles(rel) if rel.is_dir() else []
    if not releases:
        raise ValueError(f"directory: no release shapefile in {str(rel)!r} (Inputs/REL/*.shp, polygons with a "
                         "thickness attribute)")
    if release is not None:
        if not isinstance(release, str) or not release:
            raise ValueError(f"release: must be the name of a shapefile of {str(rel)!r} (got {release!r})")
        chosen = [p for p in releases if p.stem == release.removesuffix(".shp")]
        if not chosen:
            raise ValueError(f"release: no {release.removesuffix('.shp')}.shp in {str(rel)!r} "
                             f"(it holds {_names(releases)})")
        releases = chosen
    elif len(releases) > 1:
        raise ValueError(f"release: {str(rel)!r} holds {len(releases)} release shapefiles ({_names(releases)}); "
                         "name the one to run with release=NAME")
    found = {}
    for sub, what in (("ENT", "entrainment areas"), ("RES", "resistance areas"), ("SECREL", "secondary release")):
        files = _shapefiles(inputs / sub) if (inputs / sub).is_dir() else []
        if len(files) > 1:
            raise ValueError(f"directory: {str(inputs / sub)!r} holds {len(files)} shapefiles ({_names(files)}); "
                             f"the {what} are one shapefile")
        found[sub] = str(files[0]) if files else None
    name = releases[0].stem
    if "_" in name:
        warnings.warn(f"release: the name {name!r} has an underscore; AvaFrame's analysis tools read the release "
                      f"name up to the first one ({name.split('_')[0]!r}) in the peak files' names", stacklevel=2)
    dams = tuple(str(p) for p in _shapefiles(inputs / "DAM")) if (inputs / "DAM").is_dir() else ()
    return Case(str(folder), str(dems[0]), str(releases[0]), name, found["ENT"], found["RES"], found["SECREL"],
                dams, tuple(name for name, _, _ in unsupported))


def peak_files_directory(directory):
    """Where a case folder's peak rasters go: ``DIR/Outputs/landlab_avalanche/peakFiles``.

    Examples
    --------
    >>> from landlab_avalanche.io.case import peak_files_directory
    >>> peak_files_directory("/data/avaTest").as_posix()
    '/data/avaTest/Outputs/landlab_avalanche/peakFiles'
    """
    return pathlib.Path(directory) / "Outputs" / MODULE / "peakFiles"


def simulation_name(release_name, simulation_id, entrainment=False):
    """The name of a simulation's peak files before the result type: ``<release>_<id>_<type>_dfa``.

    AvaFrame's analysis tools split it at the underscores: the release name,
    the simulation's hash (`simulation_id`), the simulation type (``ent``
    with entrainment, ``null`` without) and the model type (``dfa``, a dense
    flow).

    Examples
    --------
    >>> from landlab_avalanche.io.case import simulation_name
    >>> simulation_name("relA", "3f2a9c01b7", entrainment=True)
    'relA_3f2a9c01b7_ent_dfa'
    """
    if not isinstance(release_name, str) or not release_name or any(c in release_name for c in "/\\"):
        raise ValueError(f"release_name: must be a file name without directories (got {release_name!r})")
    if not isinstance(simulation_id, str) or not simulation_id or any(c in simulation_id for c in "/\\_"):
        raise ValueError(f"simulation_id: must be a name without underscores or slashes (got {simulation_id!r})")
    return f"{release_name}_{simulation_id}_{'ent' if entrainment else 'null'}_dfa"
