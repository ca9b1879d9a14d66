"""What the shapefile readers share: the .shp path, the refusal of a wrong shape type, the grid's extent.

The polygon readers (:mod:`landlab_avalanche.io.release`) and the dam-line
reader (:mod:`landlab_avalanche.io.dams`) find a file, refuse the shapes
they do not read and test a shape against the grid with these helpers, so
that their messages say the same things in the same words.
"""
import pathlib

import numpy as np

#: The shape type of a record without geometry.
NULL_TYPE = 0
#: What a shapefile of each shape type holds, for the error that refuses it.
SHAPE_KINDS = {0: "null shapes", 1: "points", 11: "points", 21: "points", 3: "polylines", 13: "polylines",
               23: "polylines", 5: "polygons", 15: "polygons", 25: "polygons", 8: "multipoints",
               18: "multipoints", 28: "multipoints", 31: "multipatches"}


def shp_path(path, path_name):
    """The ``.shp`` file of ``path`` (given with or without the extension); FileNotFoundError naming ``path_name``."""
    path = pathlib.Path(path)
    shp = path if path.suffix.lower() == ".shp" else path.with_name(path.name + ".shp")
    if not shp.is_file():
        raise FileNotFoundError(f"{path_name}: no such shapefile {str(shp)!r}")
    return shp


def check_shape_type(shape_type, allowed, shp, path_name, wanted):
    """Refuse a shapefile whose shape type is not in ``allowed``; ``wanted`` names the shapes read ("polygons")."""
    if shape_type not in allowed:
        kind = SHAPE_KINDS.get(shape_type, "other shapes")
        types = ", ".join(str(t) for t in allowed[:-1]) + f" or {allowed[-1]}"
        raise ValueError(
            f"{path_name}: {str(shp)!r} must hold {wanted}, got {kind} "
            f"(shape type {shape_type}; need {wanted}: type {types})"
        )


def extent(grid, nodes):
    """(xmin, ymin, xmax, ymax) of the nodes of the boolean node array ``nodes`` (None if there are none)."""
    if not np.any(nodes):
        return None
    x, y = np.asarray(grid.x_of_node)[nodes], np.asarray(grid.y_of_node)[nodes]
    return float(x.min()), float(y.min()), float(x.max()), float(y.max())


def boxes_meet(a, b):
    """Whether the boxes ``a`` and ``b`` (xmin, ymin, xmax, ymax) share a point (touching counts)."""
    return a[0] <= b[2] and b[0] <= a[2] and a[1] <= b[3] and b[1] <= a[3]


def show_box(box):
    """A box (xmin, ymin, xmax, ymax) as text: ``x 0..40, y 0..30``."""
    return f"x {box[0]:g}..{box[2]:g}, y {box[1]:g}..{box[3]:g}"
