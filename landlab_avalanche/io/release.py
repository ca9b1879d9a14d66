"""Release areas for AvalancheFlow from masks, thickness rasters and shapefile polygons."""
import itertools
import math
import os

import numpy as np

from landlab_avalanche._validation import as_number, show
from landlab_avalanche.io import _shapefiles as shapefiles
from landlab_avalanche.io.dem import read_raster_values
from ..fields import ERODIBLE_DEPTH, FLOW_DEPTH, TOPOGRAPHY

__all__ = [
    "erodible_depth_from_polygons",
    "nodes_in_polygon",
    "raster_on_grid",
    "release_from_mask",
    "release_from_polygons",
    "release_from_raster",
    "release_from_slope",
]

_MEASURED = ("vertical", "bed_normal")
_COMBINE = ("replace", "add")



def _check_choice(name, value, allowed):
    if value not in allowed:
        raise ValueError(f"{name}: must be one of {', '.join(repr(a) for a in allowed)} (got {show(value)})")


def _cos_beta(grid, slope_angle):
    """cos of the bed inclination at every node (float64 node array)."""
    if slope_angle is None:
        if TOPOGRAPHY not in grid.at_node:
            raise ValueError(
                "measured: 'vertical' thickness needs the bed slope, but the grid has no "
                "'topographic__elevation' field; add the DEM first or pass slope_angle="
            )
        from landlab_avalanche.numerics.terrain import bed_geometry

        z = np.asarray(grid.at_node[TOPOGRAPHY], dtype=float).reshape(grid.shape)
        status = np.asarray(grid.status_at_node).reshape(grid.shape)
        return bed_geometry(z, status, float(grid.dx), float(grid.dy))["cos_beta"].ravel()
    if isinstance(slope_angle, str):
        if slope_angle not in grid.at_node:
            raise ValueError(f"slope_angle: {slope_angle!r} is not a node field of the grid")
        beta = grid.at_node[slope_angle]
    else:
        beta = slope_angle
    if np.ndim(beta) == 0:
        beta = np.full(grid.number_of_nodes, as_number("slope_angle", beta, "rad (or a node array or a field name)"))
    else:
        beta = _as_node_array(grid, beta, "slope_angle")
    return np.cos(beta)


def _as_node_array(grid, values, name):
    arr = np.asarray(values)
    if arr.dtype.kind not in "biuf":
        raise ValueError(f"{name}: must hold numbers (got dtype {arr.dtype})")
    if arr.shape not in ((grid.number_of_nodes,), tuple(grid.shape)):
        raise ValueError(
            f"{name}: need one value per node, shape ({grid.number_of_nodes},) or {tuple(grid.shape)} "
            f"with rows from south to north (got shape {arr.shape})"
        )
    return arr.astype(np.float64).ravel()


def _finish(grid, depth, released, *, measured, out, combine, clip_to_core, slope_angle):
    """Convert, check against boundaries and write the release; ``depth`` is a fresh node array."""
    _check_choice("measured", measured, _MEASURED)
    _check_choice("combine", combine, _COMBINE)
    if released.any():
        bad = released & ~(np.isfinite(depth) & (depth >= 0.0))
        if bad.any():
            node = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"thickness: must be finite and >= 0 m in the release area "
                f"(got {depth[node]} at node {node}, {int(bad.sum())} such node(s))"
            )
    depth = np.where(released, depth, 0.0)
    if measured == "vertical" and released.any():
        cos_b = _cos_beta(grid, slope_angle)
        on = released & (depth > 0.0)
        bad = on & ~(np.isfinite(cos_b) & (cos_b > 0.0) & (cos_b <= 1.0))
        if bad.any():
            node = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"slope_angle: bed inclination must be finite and within [0, 90) deg where the release is "
                f"(cos(beta)={cos_b[node]} at node {node})"
            )
        depth = np.where(on, depth * np.where(on, cos_b, 1.0), 0.0)
    outside = (depth > 0.0) & (np.asarray(grid.status_at_node) != grid.BC_NODE_IS_CORE)
    if outside.any():
        if not clip_to_core:
            nodes = np.flatnonzero(outside)
            shown = ", ".join(str(n) for n in nodes[:5]) + (", ..." if nodes.size > 5 else "")
            raise ValueError(
                f"release: {nodes.size} released node(s) lie on boundary or closed nodes "
                f"(nodes {shown}); AvalancheFlow takes no mass there - shrink the release area "
                "or pass clip_to_core=True to set the thickness to 0 on those nodes"
            )
        depth[outside] = 0.0
    depth = depth.astype(np.float64)
    if out is not None:
        if not isinstance(out, str) or not out:
            raise ValueError(f"out: must be a node field name or None (got {show(out)})")
        if out in grid.at_node:
            current = grid.at_node[out]
            new = depth + np.asarray(current, dtype=np.float64) if combine == "add" else depth
            if current.dtype == np.float64:
                current[:] = new
            else:
                grid.at_node[out] = new.copy()
        else:
            grid.add_field(out, depth.copy(), at="node")
    return depth


def release_from_mask(
    grid,
    mask,
    thickness,
    *,
    measured="vertical",
    out=FLOW_DEPTH,
    combine="replace",
    clip_to_core=False,
    slope_angle=None,
):
    """Release a given thickness on the nodes of a boolean mask.

    The thickness is converted to the bed-normal thickness h the component
    expects: a thickness d measured vertically gives ``h = d cos(beta)``,
    with beta the local bed inclination. By default beta is computed from
    ``topographic__elevation`` with the same finite differences
    AvalancheFlow uses (so it equals the ``topographic__slope_angle`` the
    component will report); closed nodes are not used in the differences.

    AvalancheFlow takes no mass on boundary (non-core) nodes, so a release
    that reaches a boundary or closed node (the grid perimeter, nodata
    holes) raises a ValueError unless ``clip_to_core=True``, which sets the
    thickness to 0 there.

    Parameters
    ----------
    grid : RasterModelGrid
        Grid with ``topographic__elevation`` (m) (needed when `measured`
        is ``'vertical'`` and `slope_angle` is not given).
    mask : array_like of bool
        True at released nodes; shape ``(n_nodes,)`` or ``grid.shape`` (rows
        from south to north).
    thickness : float or array_like
        Release thickness (m), a scalar or one value per node; must be
        finite and >= 0 where `mask` is True (ignored elsewhere).
    measured : {'vertical', 'bed_normal'}, optional
        How `thickness` is measured: vertically (e.g. from differencing
        DEMs) or normal to the bed.
    out : str or None, optional
        Node field that receives the release (created if absent, as
        float64). ``None`` leaves the grid unchanged.
    combine : {'replace', 'add'}, optional
        ``'replace'`` (default) overwrites the whole `out` field, so nodes
        outside this release become 0; ``'add'`` adds this release to what
        the field holds (several release areas).
    clip_to_core : bool, optional
        Set the release to 0 on boundary and closed nodes instead of
        raising.
    slope_angle : float, array_like or str, optional
        Bed inclination beta (rad), a scalar, a node array or the name of a
        node field (e.g. ``"topographic__slope_angle"``), instead of the
        slope computed from the DEM.

    Returns
    -------
    ndarray of float
        Bed-normal thickness (m) of this release at every node (a new
        array; with ``combine='add'`` the field holds the sum).

    Raises
    ------
    ValueError
        If `mask` or `thickness` do not match the grid, a thickness is
        negative or not finite, the keywords are not allowed, or the release
        touches boundary nodes without `clip_to_core`.

    Examples
    --------
    A plane inclined at 30 deg; a 1 m vertical release is ``cos(30 deg)``
    m thick normal to the bed:

    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io.release import release_from_mask
    >>> grid = RasterModelGrid((5, 5), xy_spacing=10.0)
    >>> z = grid.add_field("topographic__elevation", -np.tan(np.radians(30.0)) * grid.x_of_node, at="node")
    >>> mask = np.zeros(grid.number_of_nodes, dtype=bool)
    >>> mask[grid.core_nodes] = True
    >>> h = release_from_mask(grid, mask, 1.0)
    >>> np.allclose(h[grid.core_nodes], np.cos(np.radians(30.0)))
    True
    >>> grid.at_node["avalanche__flow_depth"][grid.boundary_nodes].max()
    np.float64(0.0)
    """
    mask_arr = np.asarray(mask)
    if mask_arr.dtype != bool:
        raise ValueError(f"mask: must be a boolean array (got dtype {mask_arr.dtype})")
    released = _as_node_array(grid, mask_arr, "mask") != 0.0
    if np.ndim(thickness) == 0:
        depth = np.full(grid.number_of_nodes, as_number("thickness", thickness, "m (or a node array)"))
    else:
        depth = _as_node_array(grid, thickness, "thickness").copy()
    return _finish(
        grid,
        depth,
        released,
        measured=measured,
        out=out,
        combine=combine,
        clip_to_core=clip_to_core,
        slope_angle=slope_angle,
    )


def release_from_raster(
    grid,
    path_or_array,
    *,
    measured="vertical",
    out=FLOW_DEPTH,
    combine="replace",
    clip_to_core=False,
    slope_angle=None,
    fmt=None,
    variable=None,
    band=1,
    nodata=None,
):
    """Release the thickness given by a raster (file or node array).

    The thickness is converted to the bed-normal thickness h the component
    expects: a thickness d measured vertically gives ``h = d cos(beta)``,
    with beta the local bed inclination. By default beta is computed from
    ``topographic__elevation`` with the same finite differences
    AvalancheFlow uses (so it equals the ``topographic__slope_angle`` the
    component will report); closed nodes are not used in the differences.

    AvalancheFlow takes no mass on boundary (non-core) nodes, so a release
    that reaches a boundary or closed node (the grid perimeter, nodata
    holes) raises a ValueError unless ``clip_to_core=True``, which sets the
    thickness to 0 there.

    Cells with no data (the file's nodata value, NaN) and cells of
    thickness 0 are not released; negative thickness is an error.

    Parameters
    ----------
    grid : RasterModelGrid
        Grid the release goes on.
    path_or_array : str, path-like or array_like
        A thickness raster (m) in any format
        :func:`~landlab_avalanche.io.dem.load_dem` reads, with the same
        shape, spacing and lower-left node as the grid (or a window of the
        grid: same spacing, cell centres on its nodes; nodes outside it
        release nothing); or a node array of
        shape ``(n_nodes,)`` or ``grid.shape`` (rows from south to north).
    measured : {'vertical', 'bed_normal'}, optional
        How the thickness is measured.
    out : str or None, optional
        Node field that receives the release (created if absent).
    combine : {'replace', 'add'}, optional
        Overwrite the `out` field (default) or add to it.
    clip_to_core : bool, optional
        Set the release to 0 on boundary and closed nodes instead of
        raising.
    slope_angle : float, array_like or str, optional
        Bed inclination (rad) to use instead of the slope of the DEM.
    fmt, variable, band, nodata : optional
        Passed to the raster reader for a file (see
        :func:`~landlab_avalanche.io.dem.load_dem`).

    Returns
    -------
    ndarray of float
        Bed-normal release thickness (m) at every node.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If the raster does not match the grid (shape, spacing or origin),
        holds negative thickness, or the release touches boundary nodes
        without `clip_to_core`.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io.rasters import write_raster
    >>> from landlab_avalanche.io.release import release_from_raster
    >>> grid = RasterModelGrid((4, 4), xy_spacing=5.0)
    >>> z = grid.add_zeros("topographic__elevation", at="node")
    >>> d = np.zeros(grid.number_of_nodes)
    >>> d[[5, 6]] = 2.0
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_raster(grid, d, pathlib.Path(tmp) / "release.asc")
    ...     h = release_from_raster(grid, path)
    >>> h.reshape(grid.shape)[1]
    array([0., 2., 2., 0.])
    """
    if isinstance(path_or_array, (str, os.PathLike)):
        info = read_raster_values(path_or_array, fmt=fmt, nodata=nodata, variable=variable, band=band)
        depth = _onto_grid(grid, info, path_or_array)
    else:
        depth = _as_node_array(grid, path_or_array, "path_or_array").copy()
    released = ~np.isnan(depth) & (depth != 0.0)
    depth = np.where(np.isnan(depth), 0.0, depth)
    return _finish(
        grid,
        depth,
        released,
        measured=measured,
        out=out,
        combine=combine,
        clip_to_core=clip_to_core,
        slope_angle=slope_angle,
    )


def raster_on_grid(grid, path, *, fmt=None, variable=None, band=1, nodata=None):
    """The values of a raster file at the grid's nodes (a node array; NaN where it has no data).

    The raster is the grid's own (same shape, spacing and lower-left node)
    or a window of it (same spacing, cell centres on its nodes); nodes
    outside the window are NaN. ``fmt``, ``variable``, ``band``, ``nodata``
    go to the reader (:func:`~landlab_avalanche.io.dem.read_raster_values`).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io import write_raster
    >>> from landlab_avalanche.io.release import raster_on_grid
    >>> grid = RasterModelGrid((3, 4), xy_spacing=5.0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_raster(grid, np.arange(12.0), pathlib.Path(tmp) / "values.asc")
    ...     values = raster_on_grid(grid, path)
    >>> values.reshape(grid.shape)[1]
    array([4., 5., 6., 7.])
    """
    info = read_raster_values(path, fmt=fmt, nodata=nodata, variable=variable, band=band)
    return _onto_grid(grid, info, path)


def release_from_slope(
    grid,
    thickness,
    min_angle,
    max_angle=90.0,
    *,
    min_elevation=-math.inf,
    max_elevation=math.inf,
    measured="vertical",
    out=FLOW_DEPTH,
    combine="replace",
):
    """Release a thickness on the core nodes whose bed inclination lies between two angles, within an elevation band.

    The usual rule for potential release areas of snow avalanches: slopes
    between about 28 and 60 deg above a given elevation. The inclination is
    the one AvalancheFlow computes from ``topographic__elevation``
    (``topographic__slope_angle``); only core nodes are released.

    Parameters
    ----------
    grid : RasterModelGrid
        Grid with ``topographic__elevation`` (m).
    thickness : float
        Release thickness (m), finite and > 0.
    min_angle, max_angle : float
        The released inclinations, ``min_angle <= beta <= max_angle`` (deg).
    min_elevation, max_elevation : float, optional
        The released elevations (m), inclusive.
    measured, out, combine : optional
        As :func:`release_from_mask`.

    Returns
    -------
    ndarray of float
        Bed-normal release thickness (m) at every node.

    Examples
    --------
    A 30 deg plane above flat ground: only the plane's core nodes are released.

    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io.release import release_from_slope
    >>> grid = RasterModelGrid((5, 10), xy_spacing=10.0)
    >>> z = grid.add_field("topographic__elevation",
    ...                    np.tan(np.radians(30.0)) * np.maximum(50.0 - grid.x_of_node, 0.0), at="node")
    >>> h = release_from_slope(grid, 1.0, 28.0, 60.0)
    >>> (h.reshape(grid.shape)[2] > 0).astype(int)
    array([0, 1, 1, 1, 1, 0, 0, 0, 0, 0])
    """
    from landlab_avalanche.numerics.terrain import bed_geometry

    thickness = as_number("thickness", thickness, "m")
    lo, hi = as_number("min_angle", min_angle, "deg"), as_number("max_angle", max_angle, "deg")
    z_lo, z_hi = as_number("min_elevation", min_elevation, "m"), as_number("max_elevation", max_elevation, "m")
    if not (math.isfinite(thickness) and thickness > 0.0):
        raise ValueError(f"thickness: must be finite and > 0 m (got {thickness})")
    if not 0.0 <= lo < hi <= 90.0:
        raise ValueError(f"min_angle, max_angle: need 0 <= min_angle < max_angle <= 90 deg (got {lo}, {hi})")
    if not z_lo <= z_hi:
        raise ValueError(f"min_elevation, max_elevation: need min_elevation <= max_elevation m (got {z_lo}, {z_hi})")
    if TOPOGRAPHY not in grid.at_node:
        raise ValueError("grid: the slope rule needs the 'topographic__elevation' field")
    z = np.asarray(grid.at_node[TOPOGRAPHY], dtype=float)
    status = np.asarray(grid.status_at_node)
    beta = np.degrees(bed_geometry(z.reshape(grid.shape), status.reshape(grid.shape), float(grid.dx),
                                   float(grid.dy))["beta"].ravel())
    core = status == grid.BC_NODE_IS_CORE
    released = core & (beta >= lo) & (beta <= hi) & (z >= z_lo) & (z <= z_hi)
    if not released.any():
        raise ValueError(
            f"release: no core node has a slope between {lo:g} and {hi:g} deg "
            f"within elevations [{z_lo:g}, {z_hi:g}] m (slopes on the core nodes span "
            f"{beta[core].min():.1f} to {beta[core].max():.1f} deg)"
        )
    return release_from_mask(grid, released, thickness, measured=measured, out=out, combine=combine)


def _onto_grid(grid, info, path):
    """The raster's values at the grid's nodes: the raster is the grid's own, or a window of it.

    A window has the grid's cell size and its cell centres on grid nodes;
    nodes outside it release nothing (NaN).
    """
    shape = tuple(int(n) for n in info["shape"])
    spacing = tuple(float(v) for v in info["xy_spacing"])
    origin = tuple(float(c) for c in info["xy_of_lower_left"])
    grid_spacing = (float(grid.dx), float(grid.dy))
    grid_origin = tuple(float(c) for c in grid.xy_of_lower_left)
    where = f"path_or_array: raster {str(path)!r}"
    if not np.allclose(spacing, grid_spacing, rtol=1e-9, atol=0.0):
        raise ValueError(f"{where} has cell size (dx, dy) = {spacing} m, the grid {grid_spacing} m; they must match")
    offset = [(o - g) / d for o, g, d in zip(origin, grid_origin, grid_spacing)]
    col0, row0 = (int(round(v)) for v in offset)
    n_rows, n_cols = grid.shape
    if (
        max(abs(offset[0] - col0), abs(offset[1] - row0)) > 1e-6
        or col0 < 0 or row0 < 0 or col0 + shape[1] > n_cols or row0 + shape[0] > n_rows
    ):
        raise ValueError(
            f"{where} (lower-left cell centre {origin}, {shape[0]} x {shape[1]} cells) is not the grid "
            f"(lower-left node {grid_origin}, {n_rows} x {n_cols}) nor a window of it with its cell "
            "centres on the grid's nodes; resample it onto the DEM's grid"
        )
    depth = np.full((n_rows, n_cols), np.nan)
    depth[row0:row0 + shape[0], col0:col0 + shape[1]] = np.asarray(info["values"], dtype=float).reshape(shape)
    return depth.ravel()


def nodes_in_polygon(grid, rings):
    """Find the nodes of a raster grid inside a polygon, by the even-odd rule.

    A node is inside if a ray from it toward +x crosses the rings an odd
    number of times, so holes (and parts of a multi-part polygon) need no
    particular orientation. A node exactly on an edge is inside on the
    western and southern edges and outside on the eastern and northern ones,
    so polygons that share an edge never both take a node.

    Parameters
    ----------
    grid : RasterModelGrid
        The grid.
    rings : sequence of array_like
        Rings of the polygon, each a sequence of (x, y) vertices (m, the
        grid's coordinates), closed or not.

    Returns
    -------
    ndarray of bool
        True at nodes inside the polygon.

    Raises
    ------
    ValueError
        If a ring is not an (n, 2+) array of finite coordinates.

    Examples
    --------
    A 4 m square with a 2 m square hole on a 1 m grid:

    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io.release import nodes_in_polygon
    >>> grid = RasterModelGrid((6, 6))
    >>> outer = [(0.5, 0.5), (4.5, 0.5), (4.5, 4.5), (0.5, 4.5)]
    >>> hole = [(1.5, 1.5), (1.5, 3.5), (3.5, 3.5), (3.5, 1.5)]
    >>> nodes_in_polygon(grid, [outer, hole]).reshape(grid.shape).astype(int)
    array([[0, 0, 0, 0, 0, 0],
           [0, 1, 1, 1, 1, 0],
           [0, 1, 0, 0, 1, 0],
           [0, 1, 0, 0, 1, 0],
           [0, 1, 1, 1, 1, 0],
           [0, 0, 0, 0, 0, 0]])
    """
    n_rows, n_cols = grid.shape
    xs = np.asarray(grid.x_of_node[:n_cols], dtype=float)
    ys = np.asarray(grid.y_of_node[::n_cols], dtype=float)
    x1s, y1s, x2s, y2s = [], [], [], []
    for k, ring in enumerate(rings):
        pts = np.asarray(ring, dtype=float)
        if pts.ndim != 2 or pts.shape[1] < 2 or pts.shape[0] < 3 or not np.all(np.isfinite(pts[:, :2])):
            raise ValueError(
                f"rings: ring {k} must be at least 3 finite (x, y) vertices (got shape {pts.shape})"
            )
        x1, y1 = pts[:, 0], pts[:, 1]
        x1s.append(x1)
        y1s.append(y1)
        x2s.append(np.roll(x1, -1))
        y2s.append(np.roll(y1, -1))
    if not x1s:
        return np.zeros(grid.number_of_nodes, dtype=bool)
    x1, y1, x2, y2 = (np.concatenate(a) for a in (x1s, y1s, x2s, y2s))
    # rows whose y satisfies min(y1, y2) <= y < max(y1, y2) are crossed by the edge
    lo = np.searchsorted(ys, np.minimum(y1, y2), side="left")
    hi = np.searchsorted(ys, np.maximum(y1, y2), side="left")
    counts = hi - lo
    edge = np.repeat(np.arange(x1.size), counts)
    start = np.repeat(np.cumsum(counts) - counts, counts)
    row = np.repeat(lo, counts) + (np.arange(edge.size) - start)
    ey1, ey2, ex1, ex2 = y1[edge], y2[edge], x1[edge], x2[edge]
    x_cross = ex1 + (ys[row] - ey1) * (ex2 - ex1) / (ey2 - ey1)
    # a crossing at x_cross toggles every node of its row with x < x_cross
    n_left = np.searchsorted(xs, x_cross, side="left")
    toggles = np.zeros((n_rows, n_cols + 1), dtype=np.int64)
    np.add.at(toggles, (row, np.zeros_like(row)), 1)
    np.add.at(toggles, (row, n_left), -1)
    crossings = np.cumsum(toggles, axis=1)[:, :n_cols]
    return (crossings % 2 == 1).ravel()


_POLYGON_TYPES = (5, 15, 25)  # POLYGON, POLYGONZ, POLYGONM


def _read_polygons(shapefile_path, value_field, value, *, path_name="shapefile_path",
                   field_name="thickness_field", value_name="thickness", grid=None):
    """The polygons of a shapefile: its .shp path and [(index, rings, value (m), bbox)], null shapes left out.

    ``value`` (a number) is every polygon's value; without it each polygon's
    attribute ``value_field``. The errors name the caller's arguments
    (``path_name``, ``field_name``, ``value_name``). With a ``grid``, a
    polygon whose extent does not meet the extent of the grid's nodes with
    data (those not closed) lies wholly outside the DEM: an error.
    """
    import shapefile

    shp = shapefiles.shp_path(shapefile_path, path_name)
    polygons = []
    with shapefile.Reader(str(shp)) as reader:
        shapefiles.check_shape_type(reader.shapeType, _POLYGON_TYPES, shp, path_name, "polygons")
        for index, item in enumerate(reader.iterShapeRecords()):
            shape, record = item.shape, item.record
            if shape.shapeType == shapefiles.NULL_TYPE or not shape.points:
                continue
            if value is not None:
                number = as_number(value_name, value, "m")
            else:
                attrs = record.as_dict()
                if value_field not in attrs:
                    raise ValueError(
                        f"{field_name}: {value_field!r} is not an attribute of {str(shp)!r} "
                        f"(attributes: {sorted(attrs)}); name the field or pass {value_name}="
                    )
                number = attrs[value_field]
            raw = number
            try:
                number = float(number)
            except (TypeError, ValueError):
                number = math.nan
            if not (math.isfinite(number) and number >= 0.0):
                what = (value_name if value is not None
                        else f"{field_name} {value_field!r} of {str(shp)!r}, polygon {index}")
                raise ValueError(f"{what}: must be a finite number >= 0 m (got {show(raw)})")
            points = np.asarray(shape.points, dtype=float)
            parts = list(shape.parts) + [len(points)]
            rings = [points[a:b] for a, b in itertools.pairwise(parts) if b - a >= 3]
            polygons.append((index, rings, number, tuple(float(b) for b in shape.bbox)))
    if grid is not None and polygons:
        dem = shapefiles.extent(grid, np.asarray(grid.status_at_node) != grid.BC_NODE_IS_CLOSED)
        for index, _, _, bbox in polygons:
            if dem is None or not shapefiles.boxes_meet(bbox, dem):
                where = "the DEM has no data" if dem is None else f"the DEM's data span {shapefiles.show_box(dem)}"
                raise ValueError(
                    f"{path_name}: polygon {index} of {str(shp)!r} lies wholly outside the DEM (polygon extent "
                    f"{shapefiles.show_box(bbox)}, {where}); check that both use the same coordinate system"
                )
    return shp, polygons


def _paint(grid, shp, polygons, path_name, what):
    """The node array of the polygons' values (0 outside) and the mask of the nodes they cover.

    Overlapping polygons must give the same value (``what`` names it in the error).
    """
    depth = np.zeros(grid.number_of_nodes)
    owner = np.full(grid.number_of_nodes, -1)
    for index, rings, value, _ in polygons:
        inside = nodes_in_polygon(grid, rings)
        clash = inside & (owner >= 0) & (depth != value)
        if clash.any():
            node = int(np.flatnonzero(clash)[0])
            raise ValueError(
                f"{path_name}: polygons {owner[node]} and {index} of {str(shp)!r} overlap "
                f"(e.g. at node {node}) with different {what} ({depth[node]} m and {value} m)"
            )
        depth[inside] = value
        owner[inside] = np.where(owner[inside] >= 0, owner[inside], index)
    return depth, owner >= 0


def erodible_depth_from_polygons(grid, path, *, depth=None, depth_field="thickness", out=ERODIBLE_DEPTH):
    """The erodible bed of entrainment: each polygon of a shapefile with its depth, 0 outside the polygons.

    A node takes the depth of the polygon it lies in (the even-odd rule over
    the polygon's parts, so holes are honoured: :func:`nodes_in_polygon`).
    The depth is the bed-normal thickness of the layer the flow can erode
    (m), what ``avalanche__erodible_depth`` holds and what AvaFrame's
    entrainment areas (``Inputs/ENT``) give in their ``thickness`` attribute.
    The polygons must be in the grid's coordinates (no reprojection is
    done); where they overlap they must give the same depth.

    Parameters
    ----------
    grid : RasterModelGrid
        Grid the erodible bed goes on.
    path : str or path-like
        The ``.shp`` file (or its name without extension) of a polygon
        shapefile, read with pyshp.
    depth : float, optional
        One depth (m) for every polygon, instead of the attribute.
    depth_field : str, optional
        Attribute holding each polygon's erodible depth (m); default
        ``"thickness"``, AvaFrame's name.
    out : str or None, optional
        Node field that receives the depth (created or overwritten, float64);
        ``None`` leaves the grid unchanged.

    Returns
    -------
    ndarray of float
        Erodible depth (m) at every node (a new array).

    Raises
    ------
    FileNotFoundError
        If the shapefile does not exist.
    ValueError
        If it holds no polygons (points, polylines, or none at all), the
        attribute is missing or a depth is not a finite number >= 0, two
        overlapping polygons disagree, or a polygon covers no node of the
        grid that has data (it lies outside the DEM, on its nodata, or in
        another coordinate system).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import shapefile
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io.release import erodible_depth_from_polygons
    >>> grid = RasterModelGrid((4, 5), xy_spacing=10.0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "ent.shp"
    ...     with shapefile.Writer(str(path), shapeType=shapefile.POLYGON) as w:
    ...         w.field("thickness", "N", decimal=2)
    ...         w.poly([[(5, 5), (5, 25), (25, 25), (25, 5), (5, 5)]])
    ...         w.record(0.3)
    ...     erodible = erodible_depth_from_polygons(grid, path)
    >>> erodible.reshape(grid.shape)
    array([[0. , 0. , 0. , 0. , 0. ],
           [0. , 0.3, 0.3, 0. , 0. ],
           [0. , 0.3, 0.3, 0. , 0. ],
           [0. , 0. , 0. , 0. , 0. ]])
    >>> grid.at_node["avalanche__erodible_depth"].max()
    np.float64(0.3)
    """
    if depth is None and (not isinstance(depth_field, str) or not depth_field):
        raise ValueError(f"depth_field: must be an attribute name (got {show(depth_field)})")
    if depth is not None:
        depth = as_number("depth", depth, "m")
        if not (math.isfinite(depth) and depth >= 0.0):
            raise ValueError(f"depth: must be a finite number >= 0 m (got {show(depth)})")
    if out is not None and (not isinstance(out, str) or not out):
        raise ValueError(f"out: must be a node field name or None (got {show(out)})")
    shp, polygons = _read_polygons(path, depth_field, depth, path_name="path", field_name="depth_field",
                                   value_name="depth", grid=grid)
    if not polygons:
        raise ValueError(f"path: {str(shp)!r} holds no polygons")
    data = np.asarray(grid.status_at_node) != grid.BC_NODE_IS_CLOSED
    x, y = grid.x_of_node, grid.y_of_node
    for index, rings, _, bbox in polygons:
        if not (nodes_in_polygon(grid, rings) & data).any():
            raise ValueError(
                f"path: polygon {index} of {str(shp)!r} lies wholly outside the DEM: it covers no node with "
                f"data (polygon extent {tuple(float(b) for b in bbox)}, grid nodes span x {x.min()}..{x.max()}, "
                f"y {y.min()}..{y.max()}); check that both use the same coordinate system"
            )
    values, _ = _paint(grid, shp, polygons, "path", "depths")
    if out is not None:
        grid.add_field(out, values.copy(), at="node", clobber=True)
    return values


def release_from_polygons(
    grid,
    shapefile_path,
    *,
    thickness_field="thickness",
    thickness=None,
    measured="vertical",
    out=FLOW_DEPTH,
    combine="replace",
    clip_to_core=False,
    slope_angle=None,
):
    """Release the nodes that lie inside the polygons of an ESRI shapefile.

    The thickness is converted to the bed-normal thickness h the component
    expects: a thickness d measured vertically gives ``h = d cos(beta)``,
    with beta the local bed inclination. By default beta is computed from
    ``topographic__elevation`` with the same finite differences
    AvalancheFlow uses (so it equals the ``topographic__slope_angle`` the
    component will report); closed nodes are not used in the differences.

    AvalancheFlow takes no mass on boundary (non-core) nodes, so a release
    that reaches a boundary or closed node (the grid perimeter, nodata
    holes) raises a ValueError unless ``clip_to_core=True``, which sets the
    thickness to 0 there.

    A node is released if its (x, y) lies inside a polygon, by the even-odd
    rule over all the parts of that polygon (so holes are honoured; see
    :func:`nodes_in_polygon`). The polygons must be in the grid's
    coordinates (no reprojection is done). Where polygons overlap they must
    give the same thickness.

    Parameters
    ----------
    grid : RasterModelGrid
        Grid the release goes on.
    shapefile_path : str or path-like
        The ``.shp`` file (or its name without extension) of a polygon
        shapefile, read with pyshp.
    thickness_field : str, optional
        Attribute holding each polygon's release thickness (m).
    thickness : float, optional
        One thickness (m) for every polygon, instead of the attribute.
    measured : {'vertical', 'bed_normal'}, optional
        How the thickness is measured.
    out : str or None, optional
        Node field that receives the release (created if absent).
    combine : {'replace', 'add'}, optional
        Overwrite the `out` field (default) or add to it.
    clip_to_core : bool, optional
        Set the release to 0 on boundary and closed nodes instead of
        raising.
    slope_angle : float, array_like or str, optional
        Bed inclination (rad) to use instead of the slope of the DEM.

    Returns
    -------
    ndarray of float
        Bed-normal release thickness (m) at every node.

    Raises
    ------
    FileNotFoundError
        If the shapefile does not exist.
    ValueError
        If it does not hold polygons, the thickness attribute is missing or
        not a finite number >= 0, overlapping polygons disagree, a polygon
        lies wholly outside the DEM (its extent meets no node with data) or
        no node lies inside any polygon (both often a coordinate-system
        mismatch), or the release touches boundary nodes without
        `clip_to_core`.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> import shapefile
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche.io.release import release_from_polygons
    >>> grid = RasterModelGrid((5, 5), xy_spacing=10.0)
    >>> z = grid.add_zeros("topographic__elevation", at="node")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "release.shp"
    ...     with shapefile.Writer(str(path), shapeType=shapefile.POLYGON) as w:
    ...         w.field("thickness", "N", decimal=2)
    ...         w.poly([[(5, 5), (5, 25), (25, 25), (25, 5), (5, 5)]])
    ...         w.record(1.5)
    ...     h = release_from_polygons(grid, path)
    >>> h.reshape(grid.shape)
    array([[0. , 0. , 0. , 0. , 0. ],
           [0. , 1.5, 1.5, 0. , 0. ],
           [0. , 1.5, 1.5, 0. , 0. ],
           [0. , 0. , 0. , 0. , 0. ],
           [0. , 0. , 0. , 0. , 0. ]])
    """
    if thickness is None and (not isinstance(thickness_field, str) or not thickness_field):
        raise ValueError(f"thickness_field: must be an attribute name (got {show(thickness_field)})")
    shp, polygons = _read_polygons(shapefile_path, thickness_field, thickness, grid=grid)
    depth, released = _paint(grid, shp, polygons, "shapefile_path", "thickness")
    if not released.any():
        if polygons:
            bbox = np.array([p[3] for p in polygons])
            extent = (bbox[:, 0].min(), bbox[:, 1].min(), bbox[:, 2].max(), bbox[:, 3].max())
        else:
            extent = None
        x, y = grid.x_of_node, grid.y_of_node
        raise ValueError(
            f"shapefile_path: no node of the grid lies inside the polygons of {str(shp)!r} "
            f"(polygon extent {extent}, grid nodes span x {x.min()}..{x.max()}, y {y.min()}..{y.max()}); "
            "check that both use the same coordinate system"
        )
    return _finish(
        grid,
        depth,
        released,
        measured=measured,
        out=out,
        combine=combine,
        clip_to_core=clip_to_core,
        slope_angle=slope_angle,
    )

