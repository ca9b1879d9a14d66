"""Grids and releases shared by the verification tests (bed coordinates on a horizontal raster)."""
import numpy as np
from landlab import RasterModelGrid


def inclined_strip(ds, slope_angle, s_min, s_max, rows=3, axis="x", width=1.0):
    """A strip of ``rows`` node rows descending along +x (or +y) at ``slope_angle`` (deg), walls all round.

    ``ds`` is the cell length along the bed (m); returns the grid and the
    along-slope bed coordinate s (m) of every node (s = 0 at the origin).
    """
    c = np.cos(np.radians(slope_angle))
    n = int(round((s_max - s_min) / ds)) + 3
    if axis == "x":
        grid = RasterModelGrid((rows, n), xy_spacing=(ds * c, width), xy_of_lower_left=((s_min - 1.5 * ds) * c, 0.0))
        along = grid.x_of_node
    else:
        grid = RasterModelGrid((n, rows), xy_spacing=(width, ds * c), xy_of_lower_left=(0.0, (s_min - 1.5 * ds) * c))
        along = grid.y_of_node
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_field("topographic__elevation", -np.tan(np.radians(slope_angle)) * along, at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    return grid, along / c


def set_release(grid, h):
    """Put the bed-normal thickness ``h`` (one value per node) on the core nodes only."""
    depth = grid.at_node["avalanche__flow_depth"]
    depth[:] = np.where(grid.status_at_node == grid.BC_NODE_IS_CORE, h, 0.0)
    return depth


def bed_speed(grid):
    """The along-bed speed field (m/s)."""
    return grid.at_node["avalanche__speed"]


def write_polygon(directory, x0, x1, y0, y1, thickness):
    """A shapefile ``directory/release.shp`` of one rectangle [x0, x1] x [y0, y1] (m) with a ``thickness`` attribute (m)."""
    import shapefile

    path = directory / "release.shp"
    with shapefile.Writer(str(path), shapeType=shapefile.POLYGON) as w:
        w.field("thickness", "N", decimal=3)
        w.poly([[(x0, y0), (x0, y1), (x1, y1), (x1, y0), (x0, y0)]])
        w.record(thickness)
    return path


def forest_slope(directory):
    """A 5 m DEM of a slope onto a valley, a release polygon on it and a forest polygon below, written to ``directory``.

    Writes ``dem.asc``, ``release.shp`` (``thickness`` 1 m, 10-40 m down the
    slope) and ``forest.shp`` (160-390 m, attribute ``kind``); returns the
    nodes' distance down the slope x (m) and the run file's text naming the
    DEM and the release, with 120 s of flow and no stop rule.
    """
    import shapefile

    from landlab_avalanche.io import write_raster

    grid = RasterModelGrid((20, 80), xy_spacing=5.0, xy_of_lower_left=(1000.0, 2000.0))
    x = grid.x_of_node - 1000.0
    z = np.maximum(0.7 * (150.0 - x), 0.0) + 0.01 * (grid.y_of_node - 2047.5) ** 2
    write_raster(grid, z, str(directory / "dem.asc"))

    def polygon(name, x0, x1, **record):
        with shapefile.Writer(str(directory / name), shapeType=shapefile.POLYGON) as w:
            for key in record:
                w.field(key, "N", decimal=3)
            w.poly([[(1000.0 + x0, 2010.0), (1000.0 + x1, 2010.0), (1000.0 + x1, 2085.0), (1000.0 + x0, 2085.0),
                     (1000.0 + x0, 2010.0)]])
            w.record(*record.values())

    polygon("release", 10.0, 40.0, thickness=1.0)
    polygon("forest", 160.0, 390.0, kind=1.0)
    return x, ('[dem]\npath = "dem.asc"\n[release]\npolygons = "release.shp"\n[run]\nmax_time = 120.0\n'
               'stop_fraction = 0.0\n')
