"""Discretisation of the avalanche equations on a Landlab raster: terrain metric, reconstruction, fluxes, time stepping."""
