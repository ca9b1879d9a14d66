"""A real-size case from a run file: a 439 x 517 DEM of 5 m with nodata margins, a slope-rule release, snow.

The memory of this case is bounded by ``benchmarks/cli_memory.py`` (peak
resident memory, streamed snapshots), not here: tests do not time or weigh
processes.
"""
import tomllib

import numpy as np
import pytest
import xarray as xr
from landlab import RasterModelGrid

from landlab_avalanche.cli import main
from landlab_avalanche.examples import mountain_path
from landlab_avalanche.io import load_dem, write_raster

RUN = """\
[dem]
path = "dem.asc"

[release]
slope = { min_angle = 28.0, max_angle = 45.0, min_elevation = 950.0 }
thickness = 1.0

[physics]
density = 200.0
basal_friction = "voellmy"
voellmy_mu = 0.155
voellmy_xi = 4000.0

[run]
max_time = 40.0
output_interval = 2.0

[output]
directory = "out"
format = "asc"
"""


@pytest.mark.slow
def test_a_real_size_dem_runs_from_a_run_file(capsys, tmp_path):
    z = mountain_path()  # 439 x 517 nodes of 5 m, nodata (NaN) around the path
    grid = RasterModelGrid(z.shape, xy_spacing=5.0, xy_of_lower_left=(652000.0, 5201000.0))  # UTM-like
    write_raster(grid, z.ravel(), tmp_path / "dem.asc")
    (tmp_path / "run.toml").write_text(RUN)
    assert main(["run", str(tmp_path / "run.toml"), "--quiet"]) == 0
    out = tmp_path / "out"
    text = capsys.readouterr().out
    assert "flow stopped" in text and str(out / "run.nc") in text
    with xr.open_dataset(out / "run.nc") as ds:
        assert ds.sizes["time"] == 21  # 0, 2, ..., 40 s
        assert ds["avalanche__flow_depth"].shape == (21, 439, 517)
        released = float(ds["volume"][0])
        # the slope rule: vertical 1 m on every core node between 28 and 45 deg above 950 m
        assert released > 1e4
        np.testing.assert_allclose(ds["volume"] + ds["volume_out"], released, rtol=1e-11)
        assert "avalanche__erodible_depth" not in ds  # no entrainment in this run
        peak = ds["avalanche__max_flow_depth"].values
        assert float(ds["kinetic_energy"].max()) > 0.0
    # the peak raster keeps the DEM's nodata (its open margin, where mass leaves, reads 0), and the
    # flow stays on the data
    values = load_dem(out / "max_flow_depth_m.asc", name="h", nodata_boundaries="closed").at_node["h"]
    values = values.reshape(z.shape)
    assert np.all(np.isnan(values) <= np.isnan(z))  # nodata only where the DEM has none
    assert np.all(np.isnan(values[np.isnan(z)]) | (values[np.isnan(z)] == 0.0))
    assert np.isnan(values).sum() > 0.4 * z.size
    assert np.all(peak[np.isnan(z)] == 0.0)
    assert peak.max() > 1.0
    used = tomllib.loads((out / "config_used.toml").read_text())
    assert used["release"]["slope"]["min_elevation"] == 950.0 and used["physics"]["density"] == 200.0
