"""Dams and walls from shapefiles of lines: each line's vertices, its crest height above the ground and its name.

:func:`read_dams` reads the lines that
:meth:`~landlab_avalanche.AvalancheFlow.add_dam` turns into barriers on the
faces of the grid they cross: a line holds the flow while the flow's
surface is below its crest and lets it over the top above it.
"""
import dataclasses
import itertools
import math

import numpy as np

from landlab_avalanche._validation import as_number, show
from landlab_avalanche.io import _shapefiles as shapefiles

__all__ = ["CREST_HEIGHT_FIELDS", "DamLine", "read_dams"]

_LINE_TYPES = (3, 13, 23)  # POLYLINE, POLYLINEZ, POLYLINEM
#: The attributes that give a line's crest height (m above the ground), in the order they are looked for;
#: the names are matched without regard to case. A dBase field name holds at most 10 characters, so a
#: field made as "crest_height" is stored as "crest_heig" (GIS tools and pyshp cut it so).
CREST_HEIGHT_FIELDS = ("crest_heig", "h")


@dataclasses.dataclass(frozen=True, eq=False)
class DamLine:
    """One dam or wall: a polyline in the grid's coordinates and the height of its crest above the ground.

    Instances compare by identity (``xy`` is an array); ``xy`` is read-only.
    """

    #: The line's name: its record's ``name`` attribute, else ``<file stem> <record>``; a part of a
    #: multi-part record adds `` part <k>``.
    name: str
    #: The vertices, an (n, 2) float array of x, y (m) in the grid's map coordinates, n >= 2, as in the file.
    xy: np.ndarray
    #: The crest's height above the ground (m, >= 0).
    crest_height: float

    def __post_init__(self):
        xy = np.array(self.xy, dtype=np.float64)
        xy.setflags(write=False)
        object.__setattr__(self, "xy", xy)
        object.__setattr__(self, "crest_height", float(self.crest_height))


def _crest_attribute(fields):
    """The record attribute (its name as in the file) that holds the crest height, or None."""
    names = {name.lower(): name for name in fields}
    for wanted in CREST_HEIGHT_FIELDS:
        if wanted in names:
            return names[wanted]
    return None


def _segment_meets_box(a, b, box):
    """Whether the segment from ``a`` to ``b`` has a point in the box (xmin, ymin, xmax, ymax) (Liang-Barsky)."""
    t0, t1 = 0.0, 1.0
    d = (b[0] - a[0], b[1] - a[1])
    for p, q in ((-d[0], a[0] - box[0]), (d[0], box[2] - a[0]), (-d[1], a[1] - box[1]), (d[1], box[3] - a[1])):
        if p == 0.0:
            if q < 0.0:
                return False
        elif p < 0.0:
            t0 = max(t0, q / p)
        else:
            t1 = min(t1, q / p)
        if t0 > t1:
            return False
    return True


def read_dams(path, *, crest_height=None, grid=None):
    """The dam lines of a shapefile of polylines: their vertices, crest heights above the ground and names.

    Each record is a polyline (shape type POLYLINE, POLYLINEZ or POLYLINEM)
    in the grid's map coordinates (no reprojection is done). Its crest
    height (m above the ground, >= 0) is its attribute ``crest_height``
    (stored as ``crest_heig``: a shapefile's attribute names hold at most
    10 characters) or ``h`` (:data:`CREST_HEIGHT_FIELDS`, the names matched
    without regard to case), else the one value `crest_height` given here
    (also for a record whose attribute is empty); its name its attribute
    ``name``, else ``<file stem> <record index>`` (indices from 0).

    A record of several parts gives one line per part, named
    ``<name> part <k>`` (k from 0) with the record's crest height: parts
    are separate lines, not joined end to end. The z (and m) values of a
    POLYLINEZ or POLYLINEM are not read: AvaFrame's DAM lines give the
    crest's elevation (ground plus dam height) as their z, which this
    reader does not use; give such lines a crest height attribute or pass
    `crest_height`.

    Parameters
    ----------
    path : str or path-like
        The ``.shp`` file (or its name without extension) of a polyline
        shapefile, read with pyshp.
    crest_height : float, optional
        The crest height (m, >= 0) of the lines that have no crest height
        attribute (every line if the file has none).
    grid : RasterModelGrid, optional
        With a grid, a line none of whose segments meets the extent of the
        grid's core nodes (their bounding box) lies wholly outside the grid:
        an error. Lines partly outside are kept.

    Returns
    -------
    list of DamLine
        In the order of the records and their parts.

    Raises
    ------
    FileNotFoundError
        If the shapefile does not exist.
    ValueError
        A one-line message naming the file and the record, if the file
        does not hold polylines (polygons, points, ...), holds none, or a
        record is a null shape; a line has fewer than 2 distinct vertices or
        a coordinate that is not finite; a crest height is negative, not a
        number or not finite, or there is none (no attribute and no
        `crest_height`); or, with `grid`, a line lies wholly outside the
        grid.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import shapefile
    >>> from landlab_avalanche.io.dams import read_dams
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "walls.shp"
    ...     with shapefile.Writer(str(path), shapeType=shapefile.POLYLINE) as w:
    ...         w.field("name", "C")
    ...         w.field("crest_heig", "N", decimal=2)
    ...         w.line([[(10.0, 0.0), (10.0, 50.0)]])
    ...         w.record("west wall", 2.5)
    ...     (dam,) = read_dams(path)
    >>> dam.name, dam.crest_height
    ('west wall', 2.5)
    >>> dam.xy
    array([[10.,  0.],
           [10., 50.]])
    """
    import shapefile

    shp = shapefiles.shp_path(path, "path")
    where = f"path: {str(shp)!r}"
    if crest_height is not None:
        crest_height = as_number("crest_height", crest_height, "m")
        if not (math.isfinite(crest_height) and crest_height >= 0.0):
            raise ValueError(f"crest_height: must be a finite number >= 0 m (got {show(crest_height)})")
    box = None
    if grid is not None:
        box = shapefiles.extent(grid, np.asarray(grid.status_at_node) == grid.BC_NODE_IS_CORE)
        if box is None:
            raise ValueError("grid: has no core nodes, so no dam line can lie on it")
    lines = []
    with shapefile.Reader(str(shp)) as reader:
        shapefiles.check_shape_type(reader.shapeType, _LINE_TYPES, shp, "path", "polylines")
        fields = [f[0] for f in reader.fields[1:]]
        attribute = _crest_attribute(fields)
        name_field = {f.lower(): f for f in fields}.get("name")
        if attribute is None and crest_height is None:
            raise ValueError(
                f"{where} has no crest height attribute (looked for {', '.join(CREST_HEIGHT_FIELDS)}, in any case; "
                f"attributes: {fields}) and no crest_height was given (m above the ground)"
            )
        for index, item in enumerate(reader.iterShapeRecords()):
            shape, record = item.shape, item.record
            what = f"{where}, record {index}"
            if shape.shapeType == shapefiles.NULL_TYPE or not shape.points:
                raise ValueError(f"{what} is a null shape (no vertices); every record must be a line of >= 2 "
                                 "distinct vertices")
            height = crest_height
            if attribute is not None:
                raw = record[attribute]
                if raw is None and crest_height is not None:
                    height = crest_height  # an empty attribute: the value given
                else:
                    try:
                        height = float(raw)
                    except (TypeError, ValueError):
                        height = math.nan
                    if not (math.isfinite(height) and height >= 0.0):
                        raise ValueError(f"{what}: attribute {attribute!r} must be a finite crest height >= 0 m "
                                         f"(got {show(raw)})")
            name = None
            if name_field is not None and record[name_field] not in (None, ""):
                name = str(record[name_field]).strip() or None
            name = name if name is not None else f"{shp.stem} {index}"
            points = np.asarray(shape.points, dtype=np.float64)[:, :2]
            bounds = list(shape.parts) + [len(points)]
            parts = [points[a:b] for a, b in itertools.pairwise(bounds)]
            for k, xy in enumerate(parts):
                label = what if len(parts) == 1 else f"{what} part {k}"
                bad = ~np.isfinite(xy).all(axis=1)
                if bad.any():
                    vertex = int(np.flatnonzero(bad)[0])
                    raise ValueError(f"{label}: vertex coordinates must be finite numbers (got "
                                     f"{show(tuple(xy[vertex]))} at vertex {vertex})")
                if len(np.unique(xy, axis=0)) < 2:
                    raise ValueError(f"{label}: a line needs >= 2 distinct vertices (got {len(xy)} vertices, "
                                     f"{len(np.unique(xy, axis=0))} distinct)")
                if box is not None and not any(_segment_meets_box(a, b, box) for a, b in itertools.pairwise(xy)):
                    extent = (xy[:, 0].min(), xy[:, 1].min(), xy[:, 0].max(), xy[:, 1].max())
                    raise ValueError(
                        f"{label} lies wholly outside the grid (line extent {shapefiles.show_box(extent)}, the grid's "
                        f"core nodes span {shapefiles.show_box(box)}); check that both use the same coordinate system"
                    )
                lines.append(DamLine(name if len(parts) == 1 else f"{name} part {k}", xy, height))
    if not lines:
        raise ValueError(f"{where} holds no lines")
    return lines
