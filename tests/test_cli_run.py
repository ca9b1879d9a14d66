"""``landlab-avalanche run``: from a DEM file and a release file to a netCDF of the run and GIS rasters."""
import numpy as np
import pytest
import shapefile
import xarray as xr

from landlab_avalanche.cli import main
from landlab_avalanche.examples import inclined_plane_to_flat
from landlab_avalanche.io import load_dem, write_raster

CELL = 10.0


def _dem(tmp_path, fmt="asc"):
    grid = inclined_plane_to_flat(cell_size=CELL, slope_length=300.0, runout_length=200.0, width=200.0)
    path = tmp_path / f"dem.{fmt}"
    write_raster(grid, "topographic__elevation", path)
    return grid, path


def _polygon(tmp_path, x0, x1, y0, y1, thickness):
    path = tmp_path / "release.shp"
    with shapefile.Writer(str(path), shapeType=shapefile.POLYGON) as w:
        w.field("thickness", "N", decimal=3)
        w.poly([[(x0, y0), (x0, y1), (x1, y1), (x1, y0), (x0, y0)]])
        w.record(thickness)
    return path


@pytest.mark.parametrize("fmt", ["asc", "tif"])
def test_run_writes_netcdf_and_peak_rasters_in_the_dem_format(capsys, tmp_path, fmt):
    grid, dem = _dem(tmp_path, fmt)
    # a polygon whose edges fall between nodes: it covers exactly 5 x 5 nodes
    release = _polygon(tmp_path, 45.0, 95.0, 75.0, 125.0, 2.0)
    out = tmp_path / "out"
    assert main(["run", str(dem), str(release), "--out", str(out), "--max-time", "120",
                 "--output-interval", "2", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "run.nc" in text and "runout" in text
    with xr.open_dataset(out / "run.nc") as ds:
        assert ds["avalanche__flow_depth"].dims == ("time", "y", "x")
        assert ds.sizes["time"] >= 3
        # 25 nodes x 2 m vertical thickness x cell area: the released volume
        assert float(ds["volume"][0]) == pytest.approx(25 * 2.0 * CELL * CELL, rel=1e-12)
        balance = ds["volume"] + ds["volume_out"]
        np.testing.assert_allclose(balance, float(ds["volume"][0]), rtol=1e-12)
        deposit = ds["avalanche__deposit_depth"].values
        max_pressure = ds["avalanche__max_pressure"].values
    peaks = load_dem(out / f"max_pressure_kpa.{fmt}", name="p")
    np.testing.assert_allclose(peaks.at_node["p"].reshape(peaks.shape), max_pressure / 1000.0, rtol=1e-12)
    depth = load_dem(out / f"max_flow_depth_m.{fmt}", name="h")
    assert np.all(depth.at_node["h"].reshape(depth.shape) >= deposit - 1e-12)
    assert (out / f"arrival_time_s.{fmt}").exists() and (out / f"max_speed_m_per_s.{fmt}").exists()


def test_run_rejects_a_release_that_misses_the_dem(capsys, tmp_path):
    _, dem = _dem(tmp_path)
    release = _polygon(tmp_path, 5000.0, 5100.0, 5000.0, 5100.0, 1.0)
    assert main(["run", str(dem), str(release), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert "error" in capsys.readouterr().err


def test_a_release_on_the_dem_edge_is_refused_not_clipped(capsys, tmp_path):
    _, dem = _dem(tmp_path)
    release = _polygon(tmp_path, -20.0, 40.0, 75.0, 125.0, 1.0)  # reaches over the west edge
    assert main(["run", str(dem), str(release), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "boundary" in err or "core" in err


def test_rectangular_cells_get_geotiff_rasters(capsys, tmp_path):
    x = 10.0 * np.arange(50)
    y = 8.0 * np.arange(25)
    X, _ = np.meshgrid(x, y)
    z = 0.7 * np.maximum(300.0 - X, 0.0)
    xr.Dataset({"elevation": (("y", "x"), z)}, coords={"x": x, "y": y}).to_netcdf(tmp_path / "dem.nc")
    release = _polygon(tmp_path, 45.0, 95.0, 70.0, 130.0, 1.0)
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "dem.nc"), str(release), "--out", str(out), "--max-time", "30",
                 "--no-progress"]) == 0
    assert (out / "max_pressure_kpa.tif").exists() and not (out / "max_pressure_kpa.asc").exists()
    capsys.readouterr()
