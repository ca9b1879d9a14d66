# %% [markdown]
# # From a DEM file and a release file to netCDF and GIS rasters
#
# This tutorial runs as a script (`python tutorials/dem_to_gis.py`) or cell by
# cell in Jupyter or VS Code (the `# %%` marks). It writes its inputs itself,
# so it needs nothing but the package: a DEM as an ESRI ASCII grid and a
# release area as a shapefile polygon, as you would get them from a GIS.

# %%
import matplotlib

matplotlib.use("Agg")  # remove this line in a notebook to see the figures inline
import numpy as np
import shapefile  # pyshp, installed with Landlab
import xarray as xr

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.examples import plane_to_flat_profile
from landlab_avalanche.io import Recorder, load_dem, release_from_polygons, write_peak_rasters, write_raster
from landlab_avalanche.plot import plot_mass_log, plot_maps
from landlab_avalanche.runout import runout

# %% [markdown]
# ## 1. Inputs
# A 35° slope that bends onto flat ground, with a shallow gully along its
# centre line, 10 m cells; and an 80 m x 90 m release (node centres 50-120 m by
# 160-240 m, symmetric about the gully), 1.5 m thick
# (measured vertically, as field surveys do).

# %%
from landlab import RasterModelGrid

terrain = RasterModelGrid((41, 101), xy_spacing=10.0)
x, y = terrain.x_of_node, terrain.y_of_node
gully = 8.0 * np.exp(-(((y - 200.0) / 60.0) ** 2))  # 8 m deep at the centre line
terrain.add_field("topographic__elevation", plane_to_flat_profile(x, 35.0, 500.0, 150.0) - gully, at="node")
write_raster(terrain, "topographic__elevation", "dem.asc")

import pathlib

for ext in ("shp", "shx", "dbf"):  # pyshp 3 appends to a shapefile that exists: start afresh
    pathlib.Path(f"release.{ext}").unlink(missing_ok=True)
with shapefile.Writer("release", shapeType=shapefile.POLYGON) as shp:
    shp.field("thickness", "N", decimal=2)
    shp.poly([[(45.0, 155.0), (45.0, 245.0), (125.0, 245.0), (125.0, 155.0), (45.0, 155.0)]])
    shp.record(1.5)

# %% [markdown]
# ## 2. Load them and run until the flow stops
# `load_dem` keeps the georeferencing; `measured="vertical"` converts the
# thickness to the bed-normal one the model uses (h = d cos β).

# %%
grid = load_dem("dem.asc")
h = release_from_polygons(grid, "release.shp", thickness_field="thickness", measured="vertical")
flow = AvalancheFlow(grid, basal_friction_angle=28.0, internal_friction_angle=35.0)
print(f"released {flow.initial_volume:.0f} m3 on {np.count_nonzero(h)} cells")

recorder = Recorder(flow, interval=2.0)  # a snapshot every 2 s of model time
recorder.run(300.0, until_stopped=True)
print(f"stopped after {flow.elapsed_time:.1f} s and {flow.number_of_substeps} sub-steps")

# %% [markdown]
# ## 3. Results for xarray and GIS users

# %%
recorder.to_netcdf("run.nc")  # h, u, v on (time, y, x), peaks, arrival time, deposit, mass log
paths = write_peak_rasters(grid, "results")  # ESRI ASCII; peak pressure in kPa
print("\n".join(str(p) for p in paths))

with xr.open_dataset("run.nc") as ds:
    summary = runout(ds, thickness_threshold=0.1, pressure_threshold=3.0)
print(f"runout {summary.runout_length:.0f} m at a travel angle of {summary.travel_angle:.1f} deg")
print(f"centre of mass: {summary.com_path_length:.0f} m at {summary.com_travel_angle:.1f} deg")
print(f"area reached {summary.reached_area / 1e4:.2f} ha, above 3 kPa {summary.pressure_area / 1e4:.2f} ha")

# %% [markdown]
# ## 4. Pictures

# %%
plot_maps(grid, path="maps.png")
with xr.open_dataset("run.nc") as ds:
    plot_mass_log(ds, path="mass_log.png")
