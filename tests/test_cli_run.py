"""``landlab-avalanche run``: from a DEM file and a release file to a netCDF of the run and GIS rasters."""
import numpy as np
import pytest
import xarray as xr
from builders import write_polygon

from landlab_avalanche.cli import main
from landlab_avalanche.examples import inclined_plane_to_flat
from landlab_avalanche.io import load_dem, write_raster

CELL = 10.0


def _dem(tmp_path, fmt="asc"):
    grid = inclined_plane_to_flat(cell_size=CELL, slope_length=300.0, runout_length=200.0, width=200.0)
    path = tmp_path / f"dem.{fmt}"
    write_raster(grid, "topographic__elevation", path)
    return grid, path




@pytest.mark.parametrize("fmt", ["asc", "tif"])
def test_run_writes_netcdf_and_peak_rasters_in_the_dem_format(capsys, tmp_path, fmt):
    grid, dem = _dem(tmp_path, fmt)
    # a polygon whose edges fall between nodes: it covers exactly 5 x 5 nodes
    release = write_polygon(tmp_path, 45.0, 95.0, 75.0, 125.0, 2.0)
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
    release = write_polygon(tmp_path, 5000.0, 5100.0, 5000.0, 5100.0, 1.0)
    assert main(["run", str(dem), str(release), "--out", str(tmp_path / "o"), "--no-progress"]) == 1
    assert "error" in capsys.readouterr().err


def test_a_release_on_the_dem_edge_is_refused_not_clipped(capsys, tmp_path):
    _, dem = _dem(tmp_path)
    release = write_polygon(tmp_path, -20.0, 40.0, 75.0, 125.0, 1.0)  # reaches over the west edge
    assert main(["run", str(dem), str(release), "--out", str(tmp_path / "o"), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "boundary" in err or "core" in err


def test_rectangular_cells_get_geotiff_rasters(capsys, tmp_path):
    x = 10.0 * np.arange(50)
    y = 8.0 * np.arange(25)
    X, _ = np.meshgrid(x, y)
    z = 0.7 * np.maximum(300.0 - X, 0.0)
    xr.Dataset({"elevation": (("y", "x"), z)}, coords={"x": x, "y": y}).to_netcdf(tmp_path / "dem.nc")
    release = write_polygon(tmp_path, 45.0, 95.0, 70.0, 130.0, 1.0)
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "dem.nc"), str(release), "--out", str(out), "--max-time", "30",
                 "--no-progress"]) == 0
    assert (out / "max_pressure_kpa.tif").exists() and not (out / "max_pressure_kpa.asc").exists()
    capsys.readouterr()


# --------------------------------------------------------------------------- the stop rule of ``run``
def _slope_dem(tmp_path, angle):
    """A plane falling toward +x at ``angle`` deg (0: flat), 40 x 12 nodes of 5 m, as ESRI ASCII."""
    from landlab import RasterModelGrid

    grid = RasterModelGrid((12, 40), xy_spacing=5.0)
    grid.add_field("topographic__elevation", 300.0 - np.tan(np.radians(angle)) * grid.x_of_node, at="node")
    return write_raster(grid, "topographic__elevation", tmp_path / "dem.asc")


@pytest.mark.parametrize(
    "angle, args, reason, line",
    [
        # Coulomb 30 deg on flat ground: the mass spreads and every velocity becomes zero
        (0.0, ["--friction-angle", "30", "--stop-fraction", "1e-12"], "stopped", "yes (every velocity is zero)"),
        # Voellmy on a 30 deg slope, 2 s: still speeding up
        (30.0, ["--basal-friction", "voellmy", "--max-time", "2"], "max_time", "no (max time reached)"),
        # the same flow runs off the open east edge and its energy falls below 1 % of the peak
        (30.0, ["--basal-friction", "voellmy", "--stop-fraction", "0.01"], "kinetic_energy",
         "yes (kinetic energy below 0.01 of its peak)"),
    ],
)
def test_run_stops_for_the_stated_reason_and_records_it(capsys, tmp_path, angle, args, reason, line):
    dem = _slope_dem(tmp_path, angle)
    release = write_polygon(tmp_path, 42.0, 68.0, 17.0, 38.0, 1.0)
    out = tmp_path / "out"
    assert main(["run", str(dem), str(release), "--out", str(out), "--output-interval", "1", "--no-progress",
                 *args]) == 0
    text = capsys.readouterr().out
    assert f"flow stopped: {line}" in text
    with xr.open_dataset(out / "run.nc") as ds:
        assert ds.attrs["stop_reason"] == reason
        ke = ds["kinetic_energy"].values
        speed_max = float(np.abs(ds["avalanche__x_velocity"][-1]).max() + np.abs(ds["avalanche__y_velocity"][-1]).max())
        t_end = float(ds["time"][-1])
    # the record agrees with the reason
    if reason == "stopped":
        assert speed_max == 0.0 and t_end < 300.0
    elif reason == "max_time":
        assert t_end == pytest.approx(2.0) and ke[-1] == ke.max() > 0.0  # still at its peak
    else:
        assert speed_max > 0.0 and t_end < 300.0
        assert ke[-1] < 0.01 * ke.max() and np.all(ke[:-1] >= 0.01 * np.maximum.accumulate(ke)[:-1])


def test_run_stop_fraction_and_nodata_boundaries_are_checked(capsys, tmp_path):
    dem = _slope_dem(tmp_path, 30.0)
    release = write_polygon(tmp_path, 42.0, 68.0, 17.0, 38.0, 1.0)
    for option, bad in (("--stop-fraction", "1.5"), ("--stop-fraction", "-1"), ("--nodata-boundaries", "walls")):
        with pytest.raises(SystemExit):
            main(["run", str(dem), str(release), option, bad])
        err = capsys.readouterr().err
        assert option in err
    from landlab_avalanche.runs import run_files

    with pytest.raises(ValueError, match=r"^run.stop_fraction: must lie in \[0, 1\)"):
        run_files(dem, release, out=tmp_path / "o", stop_fraction=2.0)
    with pytest.raises(ValueError, match=r"^dem.nodata_boundaries: "):
        run_files(dem, release, out=tmp_path / "o", nodata_boundaries="walls")


@pytest.mark.parametrize("choice", ["open", "closed"])
def test_run_nodata_boundaries(capsys, tmp_path, choice):
    """Nodata east of a ragged line: by default the DEM ends there and the flow leaves; 'closed' walls it in."""
    from landlab import RasterModelGrid

    grid = RasterModelGrid((12, 40), xy_spacing=5.0)
    z = 300.0 - np.tan(np.radians(30.0)) * grid.x_of_node
    rows, cols = np.divmod(np.arange(grid.number_of_nodes), 40)
    z[cols > 28 + (rows % 3)] = np.nan  # a ragged end of the data, well inside the raster
    grid.add_field("topographic__elevation", z, at="node")
    dem = write_raster(grid, "topographic__elevation", tmp_path / "dem.asc")
    release = write_polygon(tmp_path, 42.0, 68.0, 17.0, 38.0, 1.0)
    out = tmp_path / "out"
    # walls at the raster's edges: the end of the data is the only way out
    args = ["run", str(dem), str(release), "--out", str(out), "--max-time", "30", "--no-progress",
            "--boundaries", "closed", "--friction-angle", "20"]
    if choice == "closed":
        args += ["--nodata-boundaries", "closed"]
    assert main(args) == 0
    capsys.readouterr()
    with xr.open_dataset(out / "run.nc") as ds:
        v0, volume, gone = float(ds["volume"][0]), float(ds["volume"][-1]), float(ds["volume_out"][-1])
        status = ds["node_status"].values.ravel()
    assert v0 == pytest.approx(20 * 1.0 * 25.0, rel=1e-12)  # 5 x 4 nodes of 1 m on 25 m2
    assert abs(volume + gone - v0) <= 1e-12 * v0
    if choice == "open":
        assert np.count_nonzero(status[np.isnan(z)] == 1) >= 12  # the margin is fixed-value (open)
        assert gone > 0.9 * v0
    else:
        assert np.all(status[np.isnan(z)] == 4) and gone == 0.0


def test_run_deposits_layers_thinner_than_the_thin_layer(capsys, tmp_path):
    """--thin-layer is the minimum flowing thickness: no snapshot shows a thinner layer moving."""
    _, dem = _dem(tmp_path)
    release = write_polygon(tmp_path, 45.0, 95.0, 75.0, 125.0, 2.0)
    moving_films = {}
    for thin in ("0.05", "1e-6"):
        out = tmp_path / f"out{thin}"
        assert main(["run", str(dem), str(release), "--out", str(out), "--max-time", "40",
                     "--output-interval", "1", "--no-progress", "--thin-layer", thin]) == 0
        with xr.open_dataset(out / "run.nc") as ds:
            h = ds["avalanche__flow_depth"].values
            moving = (ds["avalanche__x_velocity"].values != 0.0) | (ds["avalanche__y_velocity"].values != 0.0)
        moving_films[thin] = np.count_nonzero(moving & (h > 0.0) & (h < 0.05))
    capsys.readouterr()
    assert moving_films["0.05"] == 0
    assert moving_films["1e-6"] > 0  # without the rule such films flow (the test can fail)
