"""Loading terrain (ESRI ASCII, netCDF, GeoTIFF) into a RasterModelGrid with georeferencing kept."""
import pathlib
import re

import numpy as np
from landlab import RasterModelGrid

from .._validation import SMALL_CELL, as_number, show, warn, warn_if_small_cells
from ..fields import TOPOGRAPHY

__all__ = ["get_crs_wkt", "load_dem", "nodata_margin", "read_raster_values", "set_crs_wkt"]

#: Name of the grid-scalar field that holds the coordinate reference system as WKT.
CRS_FIELD = "crs__wkt"

_FORMATS = {
    ".asc": "asc",
    ".nc": "nc",
    ".tif": "tif",
    ".tiff": "tif",
}
_FMT_ALIASES = {
    "asc": "asc",
    "esri_ascii": "asc",
    "nc": "nc",
    "netcdf": "nc",
    "tif": "tif",
    "tiff": "tif",
    "geotiff": "tif",
}
_BOUNDARIES = (None, "open", "closed")
_NODATA_BOUNDARIES = ("open", "closed")

#: (row, column) steps to the four neighbours that share a cell face with a node
_FACE_STEPS = ((0, 1), (0, -1), (1, 0), (-1, 0))


def get_crs_wkt(grid):
    """Return the coordinate reference system stored on a grid, as WKT.

    Parameters
    ----------
    grid : RasterModelGrid
        A Landlab grid, typically one returned by :func:`load_dem`.

    Returns
    -------
    str or None
        The WKT string kept in ``grid.at_grid["crs__wkt"]``, or ``None``
        if the grid carries no CRS (or an empty string).

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io.dem import get_crs_wkt, set_crs_wkt
    >>> grid = RasterModelGrid((3, 3))
    >>> get_crs_wkt(grid) is None
    True
    >>> set_crs_wkt(grid, 'LOCAL_CS["site grid"]')
    >>> get_crs_wkt(grid)
    'LOCAL_CS["site grid"]'
    """
    if CRS_FIELD not in grid.at_grid:
        return None
    value = np.asarray(grid.at_grid[CRS_FIELD])
    if value.size != 1:
        raise ValueError(
            f"grid.at_grid[{CRS_FIELD!r}]: must hold a single WKT string (got an array of shape {value.shape})"
        )
    wkt = value.reshape(()).item()
    if isinstance(wkt, bytes):
        wkt = wkt.decode("utf-8")
    wkt = str(wkt).strip()
    return wkt or None


def set_crs_wkt(grid, wkt):
    """Store a coordinate reference system on a grid as WKT.

    Parameters
    ----------
    grid : RasterModelGrid
        A Landlab grid.
    wkt : str or None
        Well-known text of the CRS. ``None`` removes a stored CRS.

    Raises
    ------
    ValueError
        If `wkt` is not a string (or ``None``).

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io.dem import get_crs_wkt, set_crs_wkt
    >>> grid = RasterModelGrid((3, 3))
    >>> set_crs_wkt(grid, 'LOCAL_CS["site grid"]')
    >>> str(grid.at_grid["crs__wkt"])
    'LOCAL_CS["site grid"]'
    >>> set_crs_wkt(grid, None)
    >>> get_crs_wkt(grid) is None
    True
    """
    if wkt is None:
        if CRS_FIELD in grid.at_grid:
            grid.delete_field("grid", CRS_FIELD)
        return
    if isinstance(wkt, bytes):
        wkt = wkt.decode("utf-8")
    if not isinstance(wkt, str):
        raise ValueError(  # noqa: TRY004 - the package reports all bad input as ValueError
            f"wkt: must be a WKT string or None (got {type(wkt).__name__} {show(wkt)})"
        )
    grid.at_grid[CRS_FIELD] = np.array(wkt.strip())


def _resolve_format(path, fmt):
    if fmt is None:
        suffix = path.suffix.lower()
        try:
            return _FORMATS[suffix]
        except KeyError:
            raise ValueError(
                f"path: unknown raster file extension {suffix!r} ({str(path)!r}); "
                f"allowed: {', '.join(sorted(_FORMATS))}, or pass fmt= one of 'asc', 'nc', 'tif'"
            ) from None
    key = str(fmt).lower().lstrip(".")
    try:
        return _FMT_ALIASES[key]
    except KeyError:
        raise ValueError(
            f"fmt: unknown raster format {show(fmt)}; allowed: 'asc' (ESRI ASCII), 'nc' (netCDF), 'tif' (GeoTIFF)"
        ) from None


def _existing_file(path, what="path"):
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what}: no such file {str(path)!r}")
    return path


def _uniform_axis(values, axis_name, path):
    """Return (first, spacing, ascending) of a 1-D coordinate, or raise if not uniform."""
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size < 2:
        raise ValueError(
            f"{axis_name}: need a 1-D coordinate with at least 2 values in {str(path)!r} "
            f"(got shape {values.shape})"
        )
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{axis_name}: coordinate values must be finite in {str(path)!r}")
    diffs = np.diff(values)
    step = diffs.mean()
    if step == 0.0 or not np.allclose(diffs, step, rtol=1e-6, atol=0.0):
        raise ValueError(
            f"{axis_name}: coordinates in {str(path)!r} must be uniformly spaced "
            f"(steps range from {diffs.min()} to {diffs.max()}); a RasterModelGrid needs a regular raster"
        )
    return values, abs(step), step > 0.0


def _read_asc(path, band, variable):
    from landlab.io import esri_ascii

    text = path.read_text()
    try:
        info = esri_ascii.parse(text, with_data=False)
        args, data = esri_ascii.lazy_loads(text, at="node", name="values")
    except (esri_ascii.EsriAsciiError, ValueError) as exc:
        raise ValueError(f"path: {str(path)!r} is not a readable ESRI ASCII grid ({exc})") from None
    except TypeError as exc:  # e.g. DX/DY headers instead of CELLSIZE
        raise ValueError(
            f"path: {str(path)!r}: ESRI ASCII needs a CELLSIZE header (square cells) ({exc}); "
            "give rectangular cells as GeoTIFF or netCDF"
        ) from None
    nodata = info.get("nodata_value")
    prj = path.with_suffix(".prj")
    wkt = prj.read_text().strip() if prj.is_file() else None
    return {
        "shape": tuple(args.shape),
        "xy_spacing": tuple(float(v) for v in args.xy_spacing),
        "xy_of_lower_left": tuple(float(v) for v in args.xy_of_lower_left),
        "values": np.asarray(data, dtype=np.float64),
        "nodata": [nodata] if nodata is not None else [],
        "crs": wkt or None,
        "status": None,
    }


def _pick_variable(candidates, variable, path, default=TOPOGRAPHY):
    if variable is not None:
        if variable not in candidates:
            raise ValueError(
                f"variable: {show(variable)} is not a 2-D raster variable of {str(path)!r}; "
                f"available: {sorted(candidates) or 'none'}"
            )
        return variable
    if default in candidates:
        return default
    if len(candidates) == 1:
        return next(iter(candidates))
    raise ValueError(
        f"variable: {str(path)!r} holds {len(candidates)} raster variables {sorted(candidates)}; "
        "choose one with variable="
    )


def _read_landlab_nc(path, variable):
    import xarray as xr
    from landlab.io.netcdf import from_netcdf

    with xr.open_dataset(path) as ds:
        names = [n[len("at_node:"):] for n in ds.variables if str(n).startswith("at_node:")]
    var = _pick_variable(names, variable, path)
    grid = from_netcdf(path, include=[f"at_node:{var}", f"at_grid:{CRS_FIELD}"])
    return {
        "shape": grid.shape,
        "xy_spacing": (grid.dx, grid.dy),
        "xy_of_lower_left": tuple(float(v) for v in grid.xy_of_lower_left),
        "values": np.asarray(grid.at_node[var], dtype=np.float64).copy(),
        "nodata": [],
        "crs": get_crs_wkt(grid),
        "status": np.asarray(grid.status_at_node).copy(),
    }


_X_NAMES = ("x", "easting", "east")
_Y_NAMES = ("y", "northing", "north")
_GEOGRAPHIC_NAMES = ("lon", "long", "longitude", "lat", "latitude")
_GEOGRAPHIC_STD = ("longitude", "latitude", "grid_longitude", "grid_latitude")


def _axis_kind(ds, dim):
    """'x', 'y', 'geographic' (lon/lat) or None for a dimension of a CF dataset."""
    attrs = ds[dim].attrs if dim in ds.variables else {}
    axis = str(attrs.get("axis", "")).upper()
    std = str(attrs.get("standard_name", "")).lower()
    units = str(attrs.get("units", "")).lower()
    if std in _GEOGRAPHIC_STD or str(dim).lower() in _GEOGRAPHIC_NAMES or units.startswith("degree"):
        return "geographic"
    if axis == "X" or std == "projection_x_coordinate":
        return "x"
    if axis == "Y" or std == "projection_y_coordinate":
        return "y"
    if str(dim).lower() in _X_NAMES:
        return "x"
    if str(dim).lower() in _Y_NAMES:
        return "y"
    return None


def _read_cf_nc(path, variable, ds):
    candidates = [n for n, v in ds.data_vars.items() if v.ndim == 2]
    var = _pick_variable(candidates, variable, path)
    da = ds[var]
    dims = da.dims
    kinds = [_axis_kind(ds, d) for d in dims]
    if "geographic" in kinds:
        raise ValueError(
            f"path: {str(path)!r} is on longitude/latitude coordinates (dims {dims}); "
            "AvalancheFlow needs a projected grid in metres - reproject the DEM first"
        )
    if kinds == ["x", "y"]:
        da = da.transpose(dims[1], dims[0])
        dims = da.dims
    elif kinds not in (["y", "x"], [None, None], ["y", None], [None, "x"]):
        raise ValueError(
            f"variable: cannot tell the x and y dimensions of {var!r} in {str(path)!r} (dims {dims})"
        )
    ydim, xdim = dims
    for dim in dims:
        if dim not in ds.coords:
            raise ValueError(
                f"variable: {var!r} in {str(path)!r} has no 1-D coordinate variable for dimension {dim!r}"
            )
    x, dx, x_up = _uniform_axis(ds[xdim].values, f"x coordinate {xdim!r}", path)
    y, dy, y_up = _uniform_axis(ds[ydim].values, f"y coordinate {ydim!r}", path)
    values = np.asarray(da.values, dtype=np.float64)
    if not y_up:
        values = values[::-1, :]
    if not x_up:
        values = values[:, ::-1]
    wkt = None
    mapping = da.attrs.get("grid_mapping") or da.encoding.get("grid_mapping")
    if mapping and mapping in ds.variables:
        attrs = ds[mapping].attrs
        wkt = attrs.get("crs_wkt") or attrs.get("spatial_ref")
    nodata = []
    for key in ("_FillValue", "missing_value"):
        # normally decoded to NaN by xarray; kept here if decoding was switched off
        if key in da.attrs:
            nodata.append(float(np.asarray(da.attrs[key]).ravel()[0]))
    return {
        "shape": values.shape,
        "xy_spacing": (dx, dy),
        "xy_of_lower_left": (float(x.min()), float(y.min())),
        "values": values.ravel(),
        "nodata": nodata,
        "crs": str(wkt) if wkt else None,
        "status": None,
    }


def _read_nc(path, band, variable):
    import xarray as xr

    try:
        ds = xr.open_dataset(path)
    except (OSError, ValueError) as exc:
        raise ValueError(f"path: {str(path)!r} is not a readable netCDF file ({exc})") from None
    with ds:
        grid_type = ds.attrs.get("grid_type")
        if grid_type is None:
            return _read_cf_nc(path, variable, ds)
    if grid_type not in ("uniform_rectilinear", "RasterModelGrid"):
        raise ValueError(
            f"path: {str(path)!r} holds a Landlab {grid_type!r} grid; only raster grids are supported"
        )
    return _read_landlab_nc(path, variable)


def _check_crs_units(wkt, path):
    """Raise if a WKT describes a geographic (degree) CRS, or a projected one not in metres.

    Node spacing and elevations must be in metres.  The linear unit of a
    projected CRS is its last ``UNIT`` (WKT1) or ``LENGTHUNIT`` (WKT2) entry.
    """
    head = wkt.lstrip().upper()
    if head.startswith(("GEOGCS", "GEOGCRS", "GEODCRS", "GEOGRAPHICCRS")):
        raise ValueError(
            f"path: {str(path)!r} has a geographic coordinate system ({wkt[:40]}...); "
            "AvalancheFlow needs a projected grid in metres - reproject the DEM first"
        )
    if head.startswith(("PROJCS", "PROJCRS", "PROJECTEDCRS")):
        units = re.findall(r'(?:LENGTHUNIT|UNIT)\[\s*"([^"]*)"\s*,\s*([0-9.eE+-]+)', wkt, flags=re.IGNORECASE)
        if units:
            name, factor = units[-1]
            if abs(float(factor) - 1.0) > 1e-9:
                raise ValueError(
                    f"path: {str(path)!r} has a projected coordinate system in {name!r} ({factor} m); "
                    "AvalancheFlow needs metres - reproject the DEM to a metric CRS first"
                )


def import_rasterio():
    """The ``rasterio`` module (GeoTIFF), or an ImportError that says how to install it (``landlab_avalanche[geotiff]``)."""
    try:
        import rasterio
    except ImportError:
        raise ImportError(
            "reading and writing GeoTIFF needs rasterio: pip install landlab_avalanche[geotiff]"
        ) from None
    return rasterio


def _read_tif(path, band, variable):
    rasterio = import_rasterio()
    with rasterio.open(path) as src:
        if not 1 <= band <= src.count:
            raise ValueError(f"band: must lie between 1 and {src.count} for {str(path)!r} (got {band})")
        t = src.transform
        if t.b != 0.0 or t.d != 0.0:
            raise ValueError(
                f"path: {str(path)!r} has a rotated or sheared geotransform "
                f"(a={t.a}, b={t.b}, d={t.d}, e={t.e}); only north-up rasters can become a "
                "RasterModelGrid - warp it first (e.g. gdalwarp)"
            )
        if t.a <= 0.0 or t.e == 0.0:
            raise ValueError(
                f"path: {str(path)!r} has an unsupported geotransform (pixel width {t.a}, height {t.e}); "
                "pixel width must be > 0"
            )
        if t.is_identity and src.crs is None:
            raise ValueError(
                f"path: {str(path)!r} is not georeferenced (no geotransform, no CRS); "
                "georeference it, or write it as ESRI ASCII with its origin and cell size"
            )
        data = src.read(band)
        nodata = src.nodatavals[band - 1]
        wkt = src.crs.to_wkt() if src.crs is not None else None
        n_rows = data.shape[0]
    dx, dy = float(t.a), abs(float(t.e))
    raw = data
    if t.e < 0.0:  # north-up: first row is the northern edge
        raw = raw[::-1, :]
        y0 = float(t.f) - n_rows * dy + 0.5 * dy
    else:  # south-up: first row is the southern edge
        y0 = float(t.f) + 0.5 * dy
    x0 = float(t.c) + 0.5 * dx
    values = raw.astype(np.float64)
    mask = np.zeros(values.shape, dtype=bool)
    if nodata is not None and not np.isnan(nodata):
        mask = raw == np.asarray(nodata).astype(raw.dtype)
    values[mask] = np.nan
    return {
        "shape": values.shape,
        "xy_spacing": (dx, dy),
        "xy_of_lower_left": (x0, y0),
        "values": values.ravel(),
        "nodata": [],
        "crs": wkt,
        "status": None,
    }


def _outer_nodata(missing):
    """Nodata nodes joined to the raster's perimeter through nodata nodes (4-connected): outside the data."""
    from scipy import ndimage

    labels, _ = ndimage.label(missing)
    rim = np.concatenate((labels[0], labels[-1], labels[:, 0], labels[:, -1]))
    outside = np.unique(rim[rim > 0])
    return np.isin(labels, outside) & missing


def nodata_margin(values, missing=None):
    """The nodata nodes where the DEM ends, and elevations for them that continue the terrain.

    The margin is the set of nodata nodes that share a cell face with a
    node holding data (one of its four neighbours is valid) and lie outside
    the data: joined to the raster's perimeter through nodata nodes.  Holes
    enclosed by data are not part of it.  Each margin node takes the mean,
    over its valid neighbours n, of the linear continuation of the terrain
    across the face, ``2 z(n) - z(n')`` with n' the next node beyond n on the
    same line; where no neighbour has such an n' holding data, the mean of
    the neighbours' own elevations ``z(n)``.  The slope into the margin is
    then the slope just inside it (on a plane, the margin continues the
    plane exactly), so the margin is neither a wall nor a pit, and the
    one-sided slope AvalancheFlow uses at n is unchanged.

    Parameters
    ----------
    values : ndarray of shape (n_rows, n_cols)
        Elevations (m), NaN where data are missing.
    missing : ndarray of bool, optional
        Where data are missing; default ``~np.isfinite(values)``.

    Returns
    -------
    margin : ndarray of bool, shape (n_rows, n_cols)
        The margin nodes.
    elevation : ndarray of shape (n_rows, n_cols)
        `values` with the margin filled in (NaN stays elsewhere).

    Examples
    --------
    A plane falling 2 m per node toward the east, whose data end on an
    irregular line; the margin continues the plane, and the hole enclosed by
    data (row 1, column 1) stays a hole:

    >>> import numpy as np
    >>> from landlab_avalanche.io.dem import nodata_margin
    >>> z = 10.0 - 2.0 * np.arange(6.0) * np.ones((4, 1))
    >>> z[0, 4:] = z[1, 5] = z[2, 3:] = z[3, 4:] = np.nan  # the data end
    >>> z[1, 2] = np.nan  # a hole
    >>> margin, filled = nodata_margin(z)
    >>> margin.astype(int)
    array([[0, 0, 0, 0, 1, 0],
           [0, 0, 0, 0, 0, 1],
           [0, 0, 0, 1, 1, 0],
           [0, 0, 0, 0, 1, 0]])
    >>> filled[margin]  # the plane's own values there
    array([2., 0., 4., 2., 2.])
    >>> bool(np.isnan(filled[1, 2]))
    True
    """
    z = np.asarray(values, dtype=np.float64)
    missing = ~np.isfinite(z) if missing is None else np.asarray(missing, dtype=bool)
    padded = np.pad(np.where(missing, np.nan, z), 2, constant_values=np.nan)
    n_rows, n_cols = z.shape
    # sums and counts of the linear continuations (0) and of the neighbours' own values (1)
    total = np.zeros((2,) + z.shape)
    count = np.zeros((2,) + z.shape, dtype=np.int64)
    for dr, dc in _FACE_STEPS:
        near = padded[2 + dr:2 + dr + n_rows, 2 + dc:2 + dc + n_cols]
        far = padded[2 + 2 * dr:2 + 2 * dr + n_rows, 2 + 2 * dc:2 + 2 * dc + n_cols]
        line = np.isfinite(near) & np.isfinite(far)
        flat = np.isfinite(near) & ~line
        total[0] += np.where(line, 2.0 * near - far, 0.0)
        count[0] += line
        total[1] += np.where(flat, near, 0.0)
        count[1] += flat
    margin = missing & (count.sum(axis=0) > 0) & _outer_nodata(missing)
    use = np.where(count[0] > 0, 0, 1)  # a continued line where there is one
    filled = z.copy()
    filled[missing] = np.nan
    pick = lambda a: np.take_along_axis(a, use[np.newaxis], axis=0)[0]  # noqa: E731
    filled[margin] = (pick(total) / np.maximum(pick(count), 1))[margin]
    return margin, filled


_READERS = {"asc": _read_asc, "nc": _read_nc, "tif": _read_tif}


def _warn_if_degrees(grid, crs, path):
    """Warn if a loaded DEM looks like one in degrees: cells below 1 cm (and, without a CRS, lon/lat coordinates).

    A geographic CRS is refused before (:func:`_check_crs_units`); without a
    CRS, node coordinates all within [-180, 180] x [-90, 90] and a cell size
    below :data:`~landlab_avalanche._validation.SMALL_CELL` are taken for
    longitude and latitude.  With a projected CRS only the cell size is told.
    """
    dx, dy = float(grid.dx), float(grid.dy)
    if min(dx, dy) >= SMALL_CELL:
        return
    x, y = grid.x_of_node, grid.y_of_node
    x_range, y_range = (float(x.min()), float(x.max())), (float(y.min()), float(y.max()))
    if crs is None and -180.0 <= x_range[0] and x_range[1] <= 180.0 and -90.0 <= y_range[0] and y_range[1] <= 90.0:
        warn(
            f"path: {str(path)!r} has no CRS, cells of {dx} x {dy} and coordinates that look geographic "
            f"(x from {x_range[0]} to {x_range[1]}, within [-180, 180]; y from {y_range[0]} to {y_range[1]}, "
            "within [-90, 90]): degrees? Reproject it to a projected CRS in metres (AvalancheFlow takes "
            "coordinates and elevations in m)"
        )
    else:
        warn_if_small_cells(dx, dy, where=f"path: {str(path)!r}")


def read_raster_values(path, *, fmt=None, nodata=None, variable=None, band=1):
    """Read a raster file into node-ordered values and its georeferencing.

    This is the reader behind :func:`load_dem`; it does not build a grid.

    Parameters
    ----------
    path : str or path-like
        Raster file (``.asc``, ``.nc``, ``.tif``/``.tiff``).
    fmt : {None, 'asc', 'nc', 'tif'}, optional
        File format; by default taken from the file extension.
    nodata : float, optional
        Extra value to treat as missing, in addition to the file's own
        nodata value and NaN.
    variable : str, optional
        netCDF only: name of the variable (or Landlab field) to read.
    band : int, optional
        GeoTIFF only: 1-based band number.

    Returns
    -------
    dict
        ``shape`` (n_rows, n_cols), ``xy_spacing`` (dx, dy) in m,
        ``xy_of_lower_left`` (x, y) of the lower-left node (cell centre) in
        m, ``values`` (float64 node array, rows from south to north, NaN
        where data are missing), ``crs`` (WKT or None) and ``status``
        (node status stored in a Landlab netCDF file, else None).

    Raises
    ------
    FileNotFoundError
        If `path` does not exist.
    ValueError
        If the format is unknown, or the file cannot be read as a regular,
        unrotated raster in a projected (metre) coordinate system.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from landlab_avalanche.io.dem import read_raster_values
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "two.asc"
    ...     _ = path.write_text(
    ...         "NCOLS 2\\nNROWS 2\\nXLLCORNER 0\\nYLLCORNER 0\\nCELLSIZE 10\\n"
    ...         "NODATA_VALUE -9999\\n3 4\\n1 -9999\\n"
    ...     )
    ...     info = read_raster_values(path)
    >>> info["values"]
    array([ 1., nan,  3.,  4.])
    >>> info["xy_of_lower_left"]
    (5.0, 5.0)
    """
    path = _existing_file(path)
    kind = _resolve_format(path, fmt)
    if isinstance(band, bool) or not isinstance(band, (int, np.integer)) or band < 1:
        raise ValueError(f"band: must be a band number >= 1 (got {show(band)})")
    band = int(band)
    if nodata is not None:
        nodata = as_number("nodata", nodata, "m")
    info = _READERS[kind](path, band, variable)
    if info["crs"]:
        _check_crs_units(info["crs"], path)
    values = info["values"]
    missing = ~np.isfinite(values)
    for value in list(info.pop("nodata")) + ([] if nodata is None else [nodata]):
        value = float(value)
        if not np.isnan(value):
            missing |= values == value
    values[missing] = np.nan
    info["values"] = values
    return info


def load_dem(
    path,
    *,
    name=TOPOGRAPHY,
    nodata=None,
    fmt=None,
    variable=None,
    band=1,
    boundaries=None,
    nodata_boundaries="open",
):
    """Load a digital elevation model into a new RasterModelGrid.

    Nodes sit at the raster's cell centres: the lower-left node is at the
    centre of the south-west cell and the node spacing is the cell size,
    so a value at map position (x, y) in the file ends up at the node at
    (x, y). Rows of the grid run from south to north whatever the row order
    in the file.

    Parameters
    ----------
    path : str or path-like
        DEM file: ESRI ASCII grid (``.asc``, read through
        :mod:`landlab.io.esri_ascii`; a ``.prj`` file next to it is read as
        the CRS), netCDF (``.nc``: a file written by
        :func:`landlab.io.netcdf.to_netcdf`, or a CF raster with 1-D ``x``/``y``
        coordinates at cell centres in either order) or GeoTIFF
        (``.tif``/``.tiff``, needs rasterio). Coordinates and elevations in m.
    name : str, optional
        Name of the node field that receives the elevations (m).
    nodata : float, optional
        Extra elevation value to treat as missing, in addition to the file's
        nodata value and NaN (e.g. ``0.0`` for a DEM that marks sea as 0).
    fmt : {None, 'asc', 'nc', 'tif'}, optional
        File format; by default taken from the extension.
    variable : str, optional
        netCDF only: the variable (CF file) or node field (Landlab file) to
        read. Default: ``"topographic__elevation"`` if present, else the only
        2-D variable.
    band : int, optional
        GeoTIFF only: 1-based band number.
    boundaries : {None, 'open', 'closed'}, optional
        Status of the grid perimeter. ``'open'`` keeps (or sets) Landlab's
        default fixed-value perimeter, through which an avalanche leaves the
        domain; ``'closed'`` makes the perimeter a wall. ``None`` (default)
        keeps the node status stored in a Landlab netCDF file and is
        ``'open'`` for every other file. Either way the interior status
        stored in a Landlab netCDF file is kept. Nodes without data follow
        `nodata_boundaries` instead.
    nodata_boundaries : {'open', 'closed'}, optional
        What the edge of the data is when nodata surrounds it. ``'open'``
        (default): the DEM ends there as it does at its outer edge, and an
        avalanche that reaches it leaves the domain (counted in
        ``AvalancheFlow.volume_out``). The nodata nodes of the margin
        (those that share a cell face with a node holding data and are
        joined to the raster's perimeter through nodata) become fixed-value
        boundary nodes, with elevations that continue the slope of the
        terrain just inside (:func:`nodata_margin`: neither a wall nor a
        pit). ``'closed'``: the margin is a wall (the behaviour before this
        option existed), and the mass stays in the domain. Every other
        nodata node (outside the margin, and holes enclosed by data) is
        closed.

    Returns
    -------
    RasterModelGrid
        Grid with spacing ``xy_spacing=(dx, dy)`` (m; cells need not be
        square for netCDF and GeoTIFF input), ``xy_of_lower_left`` at the
        south-west cell centre, the float64 field `name` and, if the file
        has one, the CRS as WKT in ``grid.at_grid["crs__wkt"]``. Nodes with
        missing data (nodata value, NaN or infinity) are closed
        (``BC_NODE_IS_CLOSED``) and hold NaN, which AvalancheFlow accepts at
        closed nodes, except the margin with ``nodata_boundaries='open'``:
        fixed-value nodes with the continued elevations. To read a raster's
        values as they are, NaN where they are missing, use
        :func:`read_raster_values` or ``nodata_boundaries='closed'``.

    Raises
    ------
    FileNotFoundError
        If `path` does not exist.
    ValueError
        If the extension or `fmt` is unknown, the raster is rotated or not
        georeferenced, its CRS is geographic (degrees: reproject to metres
        first), its netCDF coordinates are not uniformly spaced, the chosen
        variable is missing, `boundaries` or `nodata_boundaries` is not
        allowed, or every node is nodata.
    ImportError
        If a GeoTIFF is read without rasterio installed.

    Warns
    -----
    UserWarning
        If the DEM is legal but probably in degrees: a cell size below
        0.01 (1 cm); without a CRS, that and coordinates all within
        [-180, 180] (x) and [-90, 90] (y) are named as probably longitude and
        latitude. The grid is returned all the same.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from landlab_avalanche.io.dem import load_dem
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "dem.asc"
    ...     _ = path.write_text(
    ...         "NCOLS 3\\nNROWS 2\\nXLLCORNER 1000\\nYLLCORNER 2000\\nCELLSIZE 10\\n"
    ...         "NODATA_VALUE -9999\\n"
    ...         "40 50 60\\n"
    ...         "10 20 -9999\\n"
    ...     )
    ...     grid = load_dem(path)
    >>> [float(c) for c in grid.xy_of_lower_left], float(grid.dx), float(grid.dy)
    ([1005.0, 2005.0], 10.0, 10.0)
    >>> grid.at_node["topographic__elevation"].reshape(grid.shape)
    array([[10., 20., 30.],
           [40., 50., 60.]])
    >>> int(grid.status_at_node[2]) == grid.BC_NODE_IS_FIXED_VALUE
    True

    The nodata node is where the DEM ends: it is open, with the terrain
    continued from the west (10, 20, then 30). With
    ``nodata_boundaries="closed"`` it is a wall:

    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "dem.asc"
    ...     _ = path.write_text(
    ...         "NCOLS 3\\nNROWS 2\\nXLLCORNER 1000\\nYLLCORNER 2000\\nCELLSIZE 10\\n"
    ...         "NODATA_VALUE -9999\\n40 50 60\\n10 20 -9999\\n"
    ...     )
    ...     walled = load_dem(path, nodata_boundaries="closed")
    >>> walled.at_node["topographic__elevation"][2], int(walled.status_at_node[2]) == walled.BC_NODE_IS_CLOSED
    (np.float64(nan), True)
    """
    if boundaries not in _BOUNDARIES:
        raise ValueError(f"boundaries: must be None, 'open' or 'closed' (got {show(boundaries)})")
    if not isinstance(nodata_boundaries, str) or nodata_boundaries not in _NODATA_BOUNDARIES:
        raise ValueError(f"nodata_boundaries: must be 'open' or 'closed' (got {show(nodata_boundaries)})")
    if not isinstance(name, str) or not name:
        raise ValueError(f"name: must be a non-empty field name (got {show(name)})")
    info = read_raster_values(path, fmt=fmt, nodata=nodata, variable=variable, band=band)
    values = info["values"]
    missing = np.isnan(values)
    if missing.all():
        raise ValueError(
            f"path: every value of {str(path)!r} is nodata; the DEM has no usable elevation"
        )
    grid = RasterModelGrid(
        tuple(int(n) for n in info["shape"]),
        xy_spacing=tuple(float(s) for s in info["xy_spacing"]),
        xy_of_lower_left=tuple(float(c) for c in info["xy_of_lower_left"]),
    )
    if info["status"] is not None:
        grid.status_at_node = info["status"]
    if boundaries == "closed":
        grid.status_at_node[grid.perimeter_nodes] = grid.BC_NODE_IS_CLOSED
    elif boundaries == "open":
        perimeter = grid.perimeter_nodes
        grid.status_at_node[perimeter] = grid.BC_NODE_IS_FIXED_VALUE
    if missing.any():
        grid.status_at_node[np.flatnonzero(missing)] = grid.BC_NODE_IS_CLOSED
        if nodata_boundaries == "open":
            margin, filled = nodata_margin(values.reshape(grid.shape), missing.reshape(grid.shape))
            margin = margin.ravel()
            values = filled.ravel()
            grid.status_at_node[np.flatnonzero(margin)] = grid.BC_NODE_IS_FIXED_VALUE
    grid.add_field(name, values, at="node", clobber=True)
    if info["crs"]:
        set_crs_wkt(grid, info["crs"])
    _warn_if_degrees(grid, info["crs"], path)
    return grid
