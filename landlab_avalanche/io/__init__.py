"""Reading terrain and releases, recording runs and writing results for GIS and xarray users."""
from .case import read_case
from .checkpoint import read_checkpoint, read_run_state, write_checkpoint
from .dams import DamLine, read_dams
from .dem import get_crs_wkt, load_dem, read_raster_values, set_crs_wkt
from .rasters import write_avaframe_peaks, write_peak_rasters, write_raster
from .recorder import Recorder
from .release import (
    erodible_depth_from_polygons, nodes_in_polygon, raster_on_grid, release_from_mask, release_from_polygons,
    release_from_raster, release_from_slope,
)

__all__ = [
    "DamLine",
    "Recorder",
    "erodible_depth_from_polygons",
    "get_crs_wkt",
    "load_dem",
    "nodes_in_polygon",
    "read_case",
    "read_checkpoint",
    "read_dams",
    "read_raster_values",
    "read_run_state",
    "raster_on_grid",
    "release_from_mask",
    "release_from_polygons",
    "release_from_raster",
    "release_from_slope",
    "set_crs_wkt",
    "write_avaframe_peaks",
    "write_checkpoint",
    "write_peak_rasters",
    "write_raster",
]
