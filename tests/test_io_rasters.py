"""Tests for landlab_avalanche.io.rasters: writing node fields as ESRI ASCII and GeoTIFF."""
import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_avalanche.io.dem import get_crs_wkt, load_dem, set_crs_wkt
from landlab_avalanche.io.rasters import write_peak_rasters, write_raster


def field_grid(shape=(5, 7), spacing=12.5, origin=(600123.25, 5100456.75)):
    grid = RasterModelGrid(shape, xy_spacing=spacing, xy_of_lower_left=origin)
    rng = np.random.default_rng(7)
    z = 1500.0 + 0.37 * grid.x_of_node - 0.21 * grid.y_of_node + rng.normal(0.0, 3.0, grid.number_of_nodes)
    z = z - z.min() + 1234.5678901234567  # awkward digits
    z[3] = np.nan
    grid.add_field("topographic__elevation", z, at="node")
    return grid


@pytest.mark.parametrize("ext", ["asc", "tif"])
def test_round_trip_through_load_dem(tmp_path, ext):
    if ext == "tif":
        pytest.importorskip("rasterio")
    grid = field_grid()
    path = write_raster(grid, "topographic__elevation", tmp_path / f"dem.{ext}")
    back = load_dem(path, nodata_boundaries="closed")  # the values as written, NaN kept
    assert back.shape == grid.shape
    assert (back.dx, back.dy) == (grid.dx, grid.dy)
    assert tuple(back.xy_of_lower_left) == tuple(grid.xy_of_lower_left)
    np.testing.assert_array_equal(back.x_of_node, grid.x_of_node)
    np.testing.assert_array_equal(back.y_of_node, grid.y_of_node)
    # exact: the ESRI ASCII writer prints 17 significant digits, GeoTIFF is float64
    np.testing.assert_array_equal(back.at_node["topographic__elevation"], grid.at_node["topographic__elevation"])
    assert back.status_at_node[3] == back.BC_NODE_IS_CLOSED


def test_tif_non_square_cells_and_crs(tmp_path):
    rasterio = pytest.importorskip("rasterio")
    grid = RasterModelGrid((4, 3), xy_spacing=(10.0, 20.0), xy_of_lower_left=(505.0, 1010.0))
    values = np.arange(12.0)
    set_crs_wkt(grid, rasterio.crs.CRS.from_epsg(32632).to_wkt())
    path = write_raster(grid, values, tmp_path / "v.tiff")
    with rasterio.open(path) as src:
        assert src.crs.to_epsg() == 32632
        assert tuple(src.transform)[:6] == (10.0, 0.0, 500.0, 0.0, -20.0, 1080.0)
        assert src.dtypes[0] == "float64"
        first_row = src.read(1)[0]
    np.testing.assert_array_equal(first_row, [9.0, 10.0, 11.0])  # north row first
    back = load_dem(path)
    np.testing.assert_array_equal(back.at_node["topographic__elevation"], values)
    assert "32632" in get_crs_wkt(back)


def test_asc_prj_written_and_read(tmp_path):
    grid = field_grid()
    wkt = 'LOCAL_CS["site grid",UNIT["metre",1]]'
    set_crs_wkt(grid, wkt)
    path = write_raster(grid, "topographic__elevation", tmp_path / "dem.asc")
    assert (tmp_path / "dem.prj").read_text().strip() == wkt
    assert get_crs_wkt(load_dem(path)) == wkt


def test_nan_written_as_nodata_and_scale(tmp_path):
    grid = RasterModelGrid((3, 3), xy_spacing=2.0)
    values = np.array([1000.0, 2000.0, np.nan, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    path = write_raster(grid, values, tmp_path / "p.asc", nodata=-1.0, scale=1e-3)
    text = path.read_text()
    assert "NODATA_VALUE -1.0" in text
    south_row = text.strip().splitlines()[-1].split()
    assert [float(v) for v in south_row] == [1.0, 2.0, -1.0]
    back = load_dem(path, nodata_boundaries="closed").at_node["topographic__elevation"]
    np.testing.assert_allclose(back, values * 1e-3, rtol=1e-15)


def test_write_errors(tmp_path):
    grid = field_grid()
    with pytest.raises(ValueError, match="not a node field"):
        write_raster(grid, "avalanche__flow_depth", tmp_path / "x.asc")
    with pytest.raises(ValueError, match="one value per node"):
        write_raster(grid, np.zeros(4), tmp_path / "x.asc")
    with pytest.raises(ValueError, match="extension '.png'"):
        write_raster(grid, "topographic__elevation", tmp_path / "x.png")
    with pytest.raises(ValueError, match="fmt"):
        write_raster(grid, "topographic__elevation", tmp_path / "x.asc", fmt="jpg")
    values = np.zeros(grid.number_of_nodes)
    values[0] = -9999.0
    with pytest.raises(ValueError, match="nodata: -9999.0 occurs"):
        write_raster(grid, values, tmp_path / "x.asc")
    values[0] = np.inf
    with pytest.raises(ValueError, match="infinity"):
        write_raster(grid, values, tmp_path / "x.asc")
    with pytest.raises(ValueError, match="nodata: must be a finite"):
        write_raster(grid, "topographic__elevation", tmp_path / "x.asc", nodata=np.nan)
    with pytest.raises(FileNotFoundError, match="directory"):
        write_raster(grid, "topographic__elevation", tmp_path / "no" / "x.asc")
    non_square = RasterModelGrid((3, 3), xy_spacing=(1.0, 2.0))
    with pytest.raises(ValueError, match="square cells"):
        write_raster(non_square, np.zeros(9), tmp_path / "x.asc")
    assert not (tmp_path / "x.asc").exists()
    assert "values" not in grid.at_node  # the user's grid gets no scratch field


def add_peaks(grid, with_arrival=False):
    grid.add_field("avalanche__max_flow_depth", np.linspace(0.0, 3.0, grid.number_of_nodes), at="node")
    grid.add_field("avalanche__max_speed", np.linspace(0.0, 40.0, grid.number_of_nodes), at="node")
    grid.add_field("avalanche__max_pressure", np.linspace(0.0, 3.2e6, grid.number_of_nodes), at="node")
    if with_arrival:
        t = np.linspace(1.0, 60.0, grid.number_of_nodes)
        t[0] = np.nan  # never reached
        grid.add_field("avalanche__arrival_time", t, at="node")


@pytest.mark.parametrize("fmt", ["asc", "tif"])
def test_peak_rasters_kpa_and_names(tmp_path, fmt):
    if fmt == "tif":
        pytest.importorskip("rasterio")
    grid = field_grid()
    add_peaks(grid)
    paths = write_peak_rasters(grid, tmp_path / "out" / "run", fmt=fmt, prefix="r1_")
    assert [p.name for p in paths] == [
        f"r1_max_flow_depth_m.{fmt}",
        f"r1_max_speed_m_per_s.{fmt}",
        f"r1_max_pressure_kpa.{fmt}",
    ]
    pressure = load_dem(paths[2]).at_node["topographic__elevation"]
    np.testing.assert_allclose(pressure, grid.at_node["avalanche__max_pressure"] / 1000.0, rtol=1e-15)
    assert pressure.max() == pytest.approx(3200.0)
    depth = load_dem(paths[0]).at_node["topographic__elevation"]
    np.testing.assert_array_equal(depth, grid.at_node["avalanche__max_flow_depth"])


def test_peak_rasters_arrival_time_when_present(tmp_path):
    grid = field_grid()
    add_peaks(grid, with_arrival=True)
    paths = write_peak_rasters(grid, tmp_path)
    assert paths[-1].name == "arrival_time_s.asc"
    t = load_dem(paths[-1], nodata_boundaries="closed")
    assert np.isnan(t.at_node["topographic__elevation"][0])
    np.testing.assert_array_equal(t.at_node["topographic__elevation"][1:], grid.at_node["avalanche__arrival_time"][1:])


def test_peak_rasters_errors(tmp_path):
    grid = field_grid()
    with pytest.raises(ValueError, match="missing peak field.*run AvalancheFlow"):
        write_peak_rasters(grid, tmp_path)
    add_peaks(grid)
    with pytest.raises(ValueError, match="fmt"):
        write_peak_rasters(grid, tmp_path, fmt="png")



def test_peak_rasters_write_closed_nodes_as_nodata(tmp_path):
    from landlab import RasterModelGrid

    from landlab_avalanche.io.dem import load_dem as _load
    from landlab_avalanche.io.rasters import write_peak_rasters as _peaks

    grid = RasterModelGrid((4, 5), xy_spacing=10.0)
    grid.status_at_node[7] = grid.BC_NODE_IS_CLOSED
    for name in ("avalanche__max_flow_depth", "avalanche__max_speed", "avalanche__max_pressure"):
        grid.add_ones(name, at="node")
    paths = _peaks(grid, tmp_path)
    back = _load(paths[0], name="h")
    h = back.at_node["h"]
    assert np.isnan(h[7]) and back.status_at_node[7] == back.BC_NODE_IS_CLOSED
    assert np.all(h[np.arange(20) != 7] == 1.0)


def test_writer_and_reader_name_bad_numbers(tmp_path):
    from landlab import RasterModelGrid

    from landlab_avalanche.io.dem import load_dem as _load
    from landlab_avalanche.io.rasters import write_raster as _write

    grid = RasterModelGrid((3, 4), xy_spacing=5.0)
    with pytest.raises(ValueError, match="^nodata: "):
        _write(grid, np.zeros(12), tmp_path / "a.asc", nodata="x")
    with pytest.raises(ValueError, match="^scale: "):
        _write(grid, np.zeros(12), tmp_path / "a.asc", scale=None)
    path = _write(grid, np.arange(12.0), tmp_path / "b.asc")
    for bad in ("a", 0, 1.5):
        with pytest.raises(ValueError, match="^band: "):
            _load(path, band=bad)
