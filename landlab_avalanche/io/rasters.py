"""Writing node fields of a RasterModelGrid as georeferenced GIS rasters (ESRI ASCII, GeoTIFF)."""
import pathlib

import numpy as np
from landlab import RasterModelGrid

from landlab_avalanche._validation import as_number, show
from landlab_avalanche.io.dem import get_crs_wkt, import_rasterio
from ..fields import ARRIVAL_TIME, MAX_FLOW_DEPTH, MAX_PRESSURE, MAX_SPEED

__all__ = ["AVAFRAME_PEAKS", "PEAK_RASTERS", "write_avaframe_peaks", "write_peak_rasters", "write_raster"]

_WRITE_FORMATS = {".asc": "asc", ".tif": "tif", ".tiff": "tif"}
_FMT_ALIASES = {"asc": "asc", "esri_ascii": "asc", "tif": "tif", "tiff": "tif", "geotiff": "tif"}

#: Peak fields written by :func:`write_peak_rasters`: (field, file stem, scale to file units).
PEAK_RASTERS = (
    (MAX_FLOW_DEPTH, "max_flow_depth_m", 1.0),
    (MAX_SPEED, "max_speed_m_per_s", 1.0),
    (MAX_PRESSURE, "max_pressure_kpa", 1.0e-3),
    (ARRIVAL_TIME, "arrival_time_s", 1.0),
)
_OPTIONAL_PEAKS = (ARRIVAL_TIME,)
#: Peak fields written by :func:`write_avaframe_peaks` under the result types of AvaFrame's names:
#: (field, result type, scale to file units): peak pressure (kPa), flow thickness (m), flow velocity (m/s).
AVAFRAME_PEAKS = (
    (MAX_PRESSURE, "ppr", 1.0e-3),
    (MAX_FLOW_DEPTH, "pft", 1.0),
    (MAX_SPEED, "pfv", 1.0),
)


def _write_format(path, fmt):
    if fmt is None:
        try:
            return _WRITE_FORMATS[path.suffix.lower()]
        except KeyError:
            raise ValueError(
                f"path: cannot write a raster with extension {path.suffix!r} ({str(path)!r}); "
                "allowed: .asc, .tif, .tiff, or pass fmt='asc' or 'tif'"
            ) from None
    try:
        return _FMT_ALIASES[str(fmt).lower().lstrip(".")]
    except KeyError:
        raise ValueError(f"fmt: must be 'asc' (ESRI ASCII) or 'tif' (GeoTIFF) (got {show(fmt)})") from None


def _node_values(grid, values_or_field_name):
    if isinstance(values_or_field_name, str):
        if values_or_field_name not in grid.at_node:
            raise ValueError(
                f"values_or_field_name: {values_or_field_name!r} is not a node field of the grid; "
                f"node fields: {sorted(grid.at_node) or 'none'}"
            )
        values = grid.at_node[values_or_field_name]
    else:
        values = values_or_field_name
    values = np.asarray(values)
    if values.dtype.kind not in "biuf":
        raise ValueError(f"values_or_field_name: must hold numbers (got dtype {values.dtype})")
    if values.size != grid.number_of_nodes:
        raise ValueError(
            f"values_or_field_name: need one value per node ({grid.number_of_nodes} = {grid.shape}), "
            f"got {values.size} values"
        )
    return values.astype(np.float64).reshape(grid.shape)


def write_raster(grid, values_or_field_name, path, *, fmt=None, nodata=-9999.0, scale=1.0):
    """Write a node field of a raster grid as a georeferenced GIS raster.

    Each node becomes the centre of one raster cell of size dx by dy, so the
    file reads back through :func:`~landlab_avalanche.io.dem.load_dem` onto
    the same nodes. Rows are written north-up.

    Parameters
    ----------
    grid : RasterModelGrid
        The grid the values live on; its spacing and ``xy_of_lower_left``
        (m) give the georeferencing, and ``grid.at_grid["crs__wkt"]`` (if
        present) the CRS.
    values_or_field_name : str or array_like
        Name of a node field, or one value per node.
    path : str or path-like
        Output file. The parent directory must exist; an existing file is
        overwritten.
    fmt : {None, 'asc', 'tif'}, optional
        ESRI ASCII or GeoTIFF (float64, needs rasterio); by default taken
        from the extension of `path`. ESRI ASCII needs square cells
        (dx == dy); its CRS goes to a ``.prj`` file next to it.
    nodata : float, optional
        Value written for NaN (missing) values. No finite value of the
        written data may equal it.
    scale : float, optional
        Factor applied to the values before writing (e.g. ``1e-3`` for Pa to
        kPa).

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    ValueError
        If the format is unknown, the values do not match the grid, a value
        equals `nodata`, `nodata` or `scale` are not finite, or ESRI ASCII
        is asked for with dx != dy.
    ImportError
        If GeoTIFF is asked for without rasterio installed.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io.rasters import write_raster
    >>> grid = RasterModelGrid((2, 3), xy_spacing=10.0, xy_of_lower_left=(1005.0, 2005.0))
    >>> z = grid.add_field("topographic__elevation", [10.0, 20.0, np.nan, 40.0, 50.0, 60.0], at="node")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_raster(grid, "topographic__elevation", pathlib.Path(tmp) / "dem.asc")
    ...     text = path.read_text()
    >>> print(text)
    NCOLS 3
    NROWS 2
    XLLCENTER 1005.0
    YLLCENTER 2005.0
    CELLSIZE 10.0
    NODATA_VALUE -9999.0
    40 50 60
    10 20 -9999
    <BLANKLINE>
    """
    if not isinstance(grid, RasterModelGrid):
        raise ValueError(  # noqa: TRY004 - the package reports all bad input as ValueError
            f"grid: must be a RasterModelGrid (got {type(grid).__name__})"
        )
    path = pathlib.Path(path)
    kind = _write_format(path, fmt)
    nodata = as_number("nodata", nodata, "the field's units")
    scale = as_number("scale", scale, "(-)")
    if not np.isfinite(nodata):
        raise ValueError(f"nodata: must be a finite number (got {nodata})")
    if not np.isfinite(scale):
        raise ValueError(f"scale: must be a finite number (got {scale})")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"path: directory {str(path.parent)!r} does not exist")
    data = _node_values(grid, values_or_field_name) * scale
    finite = np.isfinite(data)
    if np.isinf(data).any():
        raise ValueError("values_or_field_name: values must be finite or NaN (found infinity)")
    if np.any(data[finite] == nodata):
        raise ValueError(
            f"nodata: {nodata} occurs as a real value in the data; choose another nodata value"
        )
    data = np.where(finite, data, nodata)
    if kind == "asc":
        _write_asc(grid, data, path, nodata)
    else:
        _write_tif(grid, data, path, nodata)
    return path


def _write_asc(grid, data, path, nodata):
    if grid.dx != grid.dy:
        raise ValueError(
            f"fmt: ESRI ASCII needs square cells (grid has dx={grid.dx}, dy={grid.dy}); write a GeoTIFF instead"
        )
    n_rows, n_cols = grid.shape
    x0, y0 = (float(c) for c in grid.xy_of_lower_left)
    # nodes are cell centres; 17 significant digits read back to the same float64
    header = (
        f"NCOLS {n_cols}\nNROWS {n_rows}\nXLLCENTER {x0!r}\nYLLCENTER {y0!r}\n"
        f"CELLSIZE {float(grid.dx)!r}\nNODATA_VALUE {nodata!r}\n"
    )
    with open(path, "w") as stream:
        stream.write(header)
        np.savetxt(stream, data[::-1, :], fmt="%.17g")
    wkt = get_crs_wkt(grid)
    if wkt:
        path.with_suffix(".prj").write_text(wkt + "\n")


def _write_tif(grid, data, path, nodata):
    rasterio = import_rasterio()
    from rasterio.crs import CRS
    from rasterio.errors import CRSError
    from rasterio.transform import Affine

    n_rows, n_cols = grid.shape
    dx, dy = float(grid.dx), float(grid.dy)
    x0, y0 = (float(c) for c in grid.xy_of_lower_left)
    west = x0 - 0.5 * dx
    north = y0 + (n_rows - 0.5) * dy
    transform = Affine(dx, 0.0, west, 0.0, -dy, north)
    wkt = get_crs_wkt(grid)
    crs = None
    if wkt:
        try:
            crs = CRS.from_wkt(wkt)
        except CRSError as exc:
            raise ValueError(f"grid.at_grid['crs__wkt']: not a WKT that GDAL understands ({exc})") from None
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        height=n_rows,
        width=n_cols,
        count=1,
        dtype="float64",
        crs=crs,
        transform=transform,
        nodata=nodata,
    ) as dst:
        dst.write(np.ascontiguousarray(data[::-1, :]), 1)


def write_peak_rasters(grid, directory, *, fmt="asc", prefix=""):
    """Write the peak fields of an AvalancheFlow run as GIS rasters.

    Files (in `directory`, created if needed; existing files are
    overwritten), with ``<ext>`` ``asc`` or ``tif``:

    * ``<prefix>max_flow_depth_m.<ext>``: ``avalanche__max_flow_depth``, m;
    * ``<prefix>max_speed_m_per_s.<ext>``: ``avalanche__max_speed``, m/s;
    * ``<prefix>max_pressure_kpa.<ext>``: ``avalanche__max_pressure``
      written in kPa (the field is in Pa);
    * ``<prefix>arrival_time_s.<ext>``: ``avalanche__arrival_time``, s,
      only if the grid has that field (NaN, never reached, is nodata).

    Closed nodes (walls, the DEM's nodata) are written as nodata.

    Parameters
    ----------
    grid : RasterModelGrid
        Grid on which AvalancheFlow has run.
    directory : str or path-like
        Output directory.
    fmt : {'asc', 'tif'}, optional
        ESRI ASCII or GeoTIFF (needs rasterio).
    prefix : str, optional
        Text put before each file name, e.g. ``"run01_"``.

    Returns
    -------
    list of pathlib.Path
        The files written, in the order above.

    Raises
    ------
    ValueError
        If `fmt` is not allowed, or the grid lacks one of the three peak
        fields (run the component first).

    Examples
    --------
    >>> import tempfile
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io.rasters import write_peak_rasters
    >>> grid = RasterModelGrid((3, 3), xy_spacing=5.0)
    >>> _ = grid.add_ones("avalanche__max_flow_depth", at="node")
    >>> _ = grid.add_full("avalanche__max_speed", 2.0, at="node")
    >>> _ = grid.add_full("avalanche__max_pressure", 8000.0, at="node")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     paths = write_peak_rasters(grid, tmp, prefix="run1_")
    ...     names = [p.name for p in paths]
    >>> names
    ['run1_max_flow_depth_m.asc', 'run1_max_speed_m_per_s.asc', 'run1_max_pressure_kpa.asc']
    """
    key = str(fmt).lower().lstrip(".")
    if key not in _FMT_ALIASES:
        raise ValueError(f"fmt: must be 'asc' (ESRI ASCII) or 'tif' (GeoTIFF) (got {show(fmt)})")
    kind = _FMT_ALIASES[key]
    if not isinstance(prefix, str):
        raise ValueError(f"prefix: must be a string (got {show(prefix)})")  # noqa: TRY004
    missing = [f for f, _, _ in PEAK_RASTERS if f not in _OPTIONAL_PEAKS and f not in grid.at_node]
    if missing:
        raise ValueError(
            f"grid: missing peak field(s) {missing}; run AvalancheFlow on this grid before writing peak rasters"
        )
    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for field, stem, scale in PEAK_RASTERS:
        if field not in grid.at_node:
            continue
        path = directory / f"{prefix}{stem}.{kind}"
        paths.append(write_raster(grid, _peak_values(grid, field), path, fmt=kind, scale=scale))
    return paths


def _peak_values(grid, field):
    """A peak field as written: closed nodes (walls, the DEM's nodata) NaN, so nodata in the file."""
    return np.where(grid.status_at_node == grid.BC_NODE_IS_CLOSED, np.nan, grid.at_node[field])


def write_avaframe_peaks(grid, directory, simulation_name, *, fmt="asc"):
    """Write the peak fields of a run under the names AvaFrame's analysis tools read.

    Files (in `directory`, created if needed; existing files are
    overwritten), with ``<ext>`` ``asc`` or ``tif``:

    * ``<simulation_name>_ppr.<ext>``: peak pressure, kPa (``avalanche__max_pressure`` / 1000);
    * ``<simulation_name>_pft.<ext>``: peak flow thickness, m (``avalanche__max_flow_depth``);
    * ``<simulation_name>_pfv.<ext>``: peak flow velocity, m/s (``avalanche__max_speed``).

    The values are those :func:`write_peak_rasters` writes
    (``max_pressure_kpa``, ``max_flow_depth_m``, ``max_speed_m_per_s``),
    closed nodes as nodata. AvaFrame's tools split the name at its
    underscores: ``<release>_<hash>_<simulation type>_<model type>``, as
    :func:`landlab_avalanche.io.case.simulation_name` makes it.

    Parameters
    ----------
    grid : RasterModelGrid
        Grid on which AvalancheFlow has run.
    directory : str or path-like
        Output directory, ``<case>/Outputs/<module>/peakFiles`` in AvaFrame's layout.
    simulation_name : str
        The name before the result type.
    fmt : {'asc', 'tif'}, optional
        ESRI ASCII or GeoTIFF (needs rasterio).

    Returns
    -------
    list of pathlib.Path
        The files written, in the order above.

    Examples
    --------
    >>> import tempfile
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io.rasters import write_avaframe_peaks
    >>> grid = RasterModelGrid((3, 3), xy_spacing=5.0)
    >>> _ = grid.add_ones("avalanche__max_flow_depth", at="node")
    >>> _ = grid.add_full("avalanche__max_speed", 2.0, at="node")
    >>> _ = grid.add_full("avalanche__max_pressure", 8000.0, at="node")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     paths = write_avaframe_peaks(grid, tmp, "relA_0123456789_null_dfa")
    ...     names = [p.name for p in paths]
    ...     ppr = paths[0].read_text().splitlines()[-1]
    >>> names
    ['relA_0123456789_null_dfa_ppr.asc', 'relA_0123456789_null_dfa_pft.asc', 'relA_0123456789_null_dfa_pfv.asc']
    >>> ppr
    '8 8 8'
    """
    key = str(fmt).lower().lstrip(".")
    if key not in _FMT_ALIASES:
        raise ValueError(f"fmt: must be 'asc' (ESRI ASCII) or 'tif' (GeoTIFF) (got {show(fmt)})")
    kind = _FMT_ALIASES[key]
    if not isinstance(simulation_name, str) or not simulation_name or any(c in simulation_name for c in "/\\"):
        raise ValueError(f"simulation_name: must be a file name without directories (got {show(simulation_name)})")
    missing = [f for f, _, _ in AVAFRAME_PEAKS if f not in grid.at_node]
    if missing:
        raise ValueError(
            f"grid: missing peak field(s) {missing}; run AvalancheFlow on this grid before writing peak rasters"
        )
    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    return [write_raster(grid, _peak_values(grid, field), directory / f"{simulation_name}_{result}.{kind}",
                         fmt=kind, scale=scale) for field, result, scale in AVAFRAME_PEAKS]
