"""Make docs/ensemble_probability.png: the ensemble of docs/user-guide/ensembles.md on the synthetic path, at 20 m cells.

Usage: python docs/ensemble_probability.py [--scheduler local|serial]   (about two minutes on two cores)
"""
import argparse
import os
import tempfile

import shapefile
from landlab import RasterModelGrid

HERE = os.path.dirname(os.path.abspath(__file__))

RUN_FILE = """\
[dem]
path = "path.asc"
[release]
polygons = "release.shp"
thickness = 1.0
[physics]
basal_friction = "voellmy"
[vary]
voellmy_mu = [0.15, 0.2, 0.25]
voellmy_xi = { range = [1000, 4000], count = 2 }
release_thickness = { distribution = "truncated_normal", mean = 1.0, std = 0.3, low = 0.5, high = 2.0 }
members = 4
seed = 1
"""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scheduler", default="local")
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    from landlab_avalanche.ensemble import load_ensemble, plot_probability, run_ensemble, write_netcdf
    from landlab_avalanche.examples import mountain_path
    from landlab_avalanche.io import write_raster

    with tempfile.TemporaryDirectory() as directory:
        z = mountain_path(shape=(110, 130), cell_size=20.0)
        grid = RasterModelGrid(z.shape, xy_spacing=20.0)
        grid.add_field("topographic__elevation", z.ravel(), at="node")
        write_raster(grid, "topographic__elevation", os.path.join(directory, "path.asc"))
        with shapefile.Writer(os.path.join(directory, "release.shp"), shapeType=shapefile.POLYGON) as w:
            w.field("name", "C")  # a 180 m x 160 m slab across the gully, 34-42 deg
            w.poly([[(380.0, 260.0), (380.0, 420.0), (560.0, 420.0), (560.0, 260.0), (380.0, 260.0)]])
            w.record("slab")
        with open(os.path.join(directory, "hazard.toml"), "w") as f:
            f.write(RUN_FILE)
        config, members, _ = load_ensemble(os.path.join(directory, "hazard.toml"))
        ds = run_ensemble(config, members, scheduler=args.scheduler, progress=True)
        write_netcdf(ds, os.path.join(directory, "ensemble.nc"))
        plot_probability(ds, os.path.join(HERE, "ensemble_probability.png"))
    ok = ds["error"].values == ""
    print(f"{ds.attrs['members']} members, {ds.attrs['members_failed']} failed, {ds.attrs['ensemble_wall_time']:.0f} s; "
          f"runout {ds['runout_length'].values[ok].min():.0f}-{ds['runout_length'].values[ok].max():.0f} m")
    return ds


if __name__ == "__main__":
    main()
