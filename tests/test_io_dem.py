"""Tests for landlab_avalanche.io.dem: loading DEMs from ESRI ASCII, netCDF and GeoTIFF."""
import numpy as np
import pytest
import xarray as xr
from landlab import RasterModelGrid
from landlab.io.netcdf import to_netcdf

from landlab_avalanche.io.dem import get_crs_wkt, load_dem, set_crs_wkt

# 3 rows x 4 cols, printed north row first as in a raster file; every value differs
ROWS_NORTH_FIRST = np.array(
    [
        [31.0, 32.0, 33.0, 34.0],
        [21.0, 22.0, 23.0, 24.0],
        [11.0, 12.0, 13.0, 14.0],
    ]
)
WKT_UTM32 = (
    'PROJCS["WGS 84 / UTM zone 32N",GEOGCS["WGS 84",DATUM["WGS_1984",'
    'SPHEROID["WGS 84",6378137,298.257223563]],PRIMEM["Greenwich",0],'
    'UNIT["degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],'
    'PARAMETER["latitude_of_origin",0],PARAMETER["central_meridian",9],'
    'PARAMETER["scale_factor",0.9996],PARAMETER["false_easting",500000],'
    'PARAMETER["false_northing",0],UNIT["metre",1],AUTHORITY["EPSG","32632"]]'
)


def write_asc(path, values_north_first, *, x0=500.0, y0=1000.0, cell=10.0, nodata=-9999, corner=True):
    n_rows, n_cols = values_north_first.shape
    key = "CORNER" if corner else "CENTER"
    lines = [
        f"NCOLS {n_cols}",
        f"NROWS {n_rows}",
        f"XLL{key} {x0}",
        f"YLL{key} {y0}",
        f"CELLSIZE {cell}",
        f"NODATA_VALUE {nodata}",
    ]
    lines += [" ".join(repr(float(v)) for v in row) for row in values_north_first]
    path.write_text("\n".join(lines) + "\n")
    return path


def value_at(grid, x, y, name="topographic__elevation"):
    node = np.flatnonzero(np.isclose(grid.x_of_node, x) & np.isclose(grid.y_of_node, y))
    assert node.size == 1, f"no single node at ({x}, {y})"
    return grid.at_node[name][node[0]]


def test_asc_orientation_and_georeferencing(tmp_path):
    path = write_asc(tmp_path / "dem.asc", ROWS_NORTH_FIRST)
    grid = load_dem(path)
    assert isinstance(grid, RasterModelGrid)
    assert grid.shape == (3, 4)
    assert grid.dx == grid.dy == 10.0
    # lower-left corner (500, 1000) -> lower-left cell centre (505, 1005)
    assert tuple(grid.xy_of_lower_left) == (505.0, 1005.0)
    z = grid.at_node["topographic__elevation"]
    assert z.dtype == np.float64
    # south-west cell of the file (last printed row, first column) sits at (505, 1005)
    assert value_at(grid, 505.0, 1005.0) == 11.0
    assert value_at(grid, 535.0, 1005.0) == 14.0
    assert value_at(grid, 505.0, 1025.0) == 31.0
    np.testing.assert_array_equal(z.reshape(grid.shape), ROWS_NORTH_FIRST[::-1])
    assert get_crs_wkt(grid) is None


def test_asc_center_header_and_prj(tmp_path):
    path = write_asc(tmp_path / "dem.asc", ROWS_NORTH_FIRST, x0=505.0, y0=1005.0, corner=False)
    (tmp_path / "dem.prj").write_text(WKT_UTM32)
    grid = load_dem(path)
    assert tuple(grid.xy_of_lower_left) == (505.0, 1005.0)
    assert value_at(grid, 535.0, 1025.0) == 34.0
    assert get_crs_wkt(grid) == WKT_UTM32


def test_asc_nodata_closed_and_nan(tmp_path):
    values = ROWS_NORTH_FIRST.copy()
    values[0, 3] = -9999.0  # north-east cell
    grid = load_dem(write_asc(tmp_path / "dem.asc", values), nodata_boundaries="closed")
    node = grid.number_of_nodes - 1  # north-east node
    assert np.isnan(grid.at_node["topographic__elevation"][node])
    assert grid.status_at_node[node] == grid.BC_NODE_IS_CLOSED
    # the rest of the perimeter stays open (Landlab's default fixed-value)
    others = [n for n in grid.perimeter_nodes if n != node]
    assert np.all(grid.status_at_node[others] == grid.BC_NODE_IS_FIXED_VALUE)
    assert np.all(np.isfinite(grid.at_node["topographic__elevation"][grid.core_nodes]))


def test_asc_nodata_margin_open_by_default(tmp_path):
    """The data end at the north-east cell: it becomes an outlet with the plane's own value (34)."""
    values = ROWS_NORTH_FIRST.copy()
    values[0, 3] = -9999.0  # north-east cell; the values are a plane, 34 there
    grid = load_dem(write_asc(tmp_path / "dem.asc", values))
    node = grid.number_of_nodes - 1
    assert grid.status_at_node[node] == grid.BC_NODE_IS_FIXED_VALUE
    assert grid.at_node["topographic__elevation"][node] == pytest.approx(34.0, rel=1e-15)
    np.testing.assert_array_equal(grid.at_node["topographic__elevation"].reshape(grid.shape), ROWS_NORTH_FIRST[::-1])


def test_extra_nodata_value(tmp_path):
    grid = load_dem(write_asc(tmp_path / "dem.asc", ROWS_NORTH_FIRST), nodata=22.0)
    assert np.isnan(value_at(grid, 515.0, 1015.0))
    assert grid.status_at_node[5] == grid.BC_NODE_IS_CLOSED  # row 1, col 1


def test_boundaries_closed(tmp_path):
    grid = load_dem(write_asc(tmp_path / "dem.asc", ROWS_NORTH_FIRST), boundaries="closed")
    assert np.all(grid.status_at_node[grid.perimeter_nodes] == grid.BC_NODE_IS_CLOSED)
    assert np.all(grid.status_at_node[grid.core_nodes] == grid.BC_NODE_IS_CORE)


def test_custom_field_name(tmp_path):
    grid = load_dem(write_asc(tmp_path / "dem.asc", ROWS_NORTH_FIRST), name="bedrock__elevation")
    assert "bedrock__elevation" in grid.at_node
    assert "topographic__elevation" not in grid.at_node


def test_landlab_netcdf_keeps_fields_status_and_crs(tmp_path):
    src = RasterModelGrid((3, 4), xy_spacing=(2.0, 3.0), xy_of_lower_left=(100.0, 200.0))
    z = src.add_field("topographic__elevation", np.arange(12.0) ** 1.5, at="node")
    src.status_at_node[5] = src.BC_NODE_IS_CLOSED
    src.status_at_node[src.nodes_at_left_edge] = src.BC_NODE_IS_CLOSED
    set_crs_wkt(src, WKT_UTM32)
    to_netcdf(src, tmp_path / "grid.nc")
    grid = load_dem(tmp_path / "grid.nc")
    assert grid.shape == (3, 4)
    assert (grid.dx, grid.dy) == (2.0, 3.0)
    assert tuple(grid.xy_of_lower_left) == (100.0, 200.0)
    np.testing.assert_array_equal(grid.at_node["topographic__elevation"], z)
    np.testing.assert_array_equal(grid.status_at_node, src.status_at_node)
    assert get_crs_wkt(grid) == WKT_UTM32
    # boundaries="open" re-opens the perimeter but keeps the interior closed node
    opened = load_dem(tmp_path / "grid.nc", boundaries="open")
    assert opened.status_at_node[5] == opened.BC_NODE_IS_CLOSED
    assert np.all(opened.status_at_node[opened.nodes_at_left_edge] == opened.BC_NODE_IS_FIXED_VALUE)


def test_landlab_netcdf_choose_variable(tmp_path):
    src = RasterModelGrid((3, 3))
    src.add_field("snow__depth", np.full(9, 2.0), at="node")
    src.add_field("bedrock__elevation", np.arange(9.0), at="node")
    to_netcdf(src, tmp_path / "grid.nc")
    with pytest.raises(ValueError, match="variable"):
        load_dem(tmp_path / "grid.nc")
    grid = load_dem(tmp_path / "grid.nc", variable="bedrock__elevation")
    np.testing.assert_array_equal(grid.at_node["topographic__elevation"], np.arange(9.0))
    assert "snow__depth" not in grid.at_node


@pytest.mark.parametrize("y_descending", [True, False])
def test_cf_netcdf_either_y_order(tmp_path, y_descending):
    x = 505.0 + 10.0 * np.arange(4)
    y = 1005.0 + 20.0 * np.arange(3)  # non-square cells: dx = 10, dy = 20
    values = ROWS_NORTH_FIRST[::-1].copy()  # rows south to north
    values[1, 2] = np.nan
    if y_descending:
        y, values = y[::-1], values[::-1]
    ds = xr.Dataset(
        {"elev": (("y", "x"), values, {"grid_mapping": "crs", "units": "m"}), "crs": ((), 0, {"crs_wkt": WKT_UTM32})},
        coords={"x": ("x", x), "y": ("y", y)},
    )
    ds.to_netcdf(tmp_path / "cf.nc")
    grid = load_dem(tmp_path / "cf.nc")
    assert (grid.dx, grid.dy) == (10.0, 20.0)
    assert tuple(grid.xy_of_lower_left) == (505.0, 1005.0)
    assert value_at(grid, 505.0, 1005.0) == 11.0
    assert value_at(grid, 535.0, 1045.0) == 34.0
    assert np.isnan(value_at(grid, 525.0, 1025.0))
    node = int(np.flatnonzero(np.isclose(grid.x_of_node, 525.0) & np.isclose(grid.y_of_node, 1025.0))[0])
    assert grid.status_at_node[node] == grid.BC_NODE_IS_CLOSED
    assert get_crs_wkt(grid) == WKT_UTM32


def test_cf_netcdf_fill_value_and_transposed_dims(tmp_path):
    x = np.arange(3) * 5.0
    y = np.arange(4) * 5.0
    values = np.arange(12.0).reshape(3, 4)  # dims (x, y)
    values[2, 3] = -1.0
    ds = xr.Dataset({"z": (("x", "y"), values)}, coords={"x": x, "y": y})
    ds["z"].encoding["_FillValue"] = -1.0
    ds.to_netcdf(tmp_path / "t.nc")
    grid = load_dem(tmp_path / "t.nc", nodata_boundaries="closed")
    assert grid.shape == (4, 3)
    assert value_at(grid, 5.0, 10.0) == values[1, 2]
    assert np.isnan(value_at(grid, 10.0, 15.0))


def test_cf_netcdf_non_uniform_coordinates(tmp_path):
    ds = xr.Dataset(
        {"z": (("y", "x"), np.zeros((3, 4)))},
        coords={"x": [0.0, 1.0, 2.0, 4.0], "y": [0.0, 1.0, 2.0]},
    )
    ds.to_netcdf(tmp_path / "bad.nc")
    with pytest.raises(ValueError, match="uniformly spaced"):
        load_dem(tmp_path / "bad.nc")


def test_cf_netcdf_several_variables(tmp_path):
    ds = xr.Dataset(
        {"a": (("y", "x"), np.zeros((3, 3))), "b": (("y", "x"), np.ones((3, 3)))},
        coords={"x": [0.0, 1.0, 2.0], "y": [0.0, 1.0, 2.0]},
    )
    ds.to_netcdf(tmp_path / "two.nc")
    with pytest.raises(ValueError, match=r"variable.*\['a', 'b'\]"):
        load_dem(tmp_path / "two.nc")
    assert load_dem(tmp_path / "two.nc", variable="b").at_node["topographic__elevation"].sum() == 9.0
    with pytest.raises(ValueError, match="'c' is not"):
        load_dem(tmp_path / "two.nc", variable="c")


def _write_tif(path, data_north_first, transform, *, nodata=None, crs=None, dtype="float64"):
    rasterio = pytest.importorskip("rasterio")
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        height=data_north_first.shape[0],
        width=data_north_first.shape[1],
        count=1,
        dtype=dtype,
        transform=transform,
        nodata=nodata,
        crs=crs,
    ) as dst:
        dst.write(data_north_first.astype(dtype), 1)
    return path


def test_geotiff_orientation_nodata_crs_non_square(tmp_path):
    pytest.importorskip("rasterio")
    from rasterio.transform import Affine

    data = ROWS_NORTH_FIRST.astype("int16")
    data[2, 1] = -32768
    # west edge 500, north edge 1060, 10 m wide and 20 m tall pixels
    path = _write_tif(tmp_path / "dem.tif", data, Affine(10.0, 0, 500.0, 0, -20.0, 1060.0), nodata=-32768, crs="EPSG:32632", dtype="int16")
    grid = load_dem(path, nodata_boundaries="closed")
    assert (grid.dx, grid.dy) == (10.0, 20.0)
    assert tuple(grid.xy_of_lower_left) == (505.0, 1010.0)
    z = grid.at_node["topographic__elevation"]
    assert z.dtype == np.float64
    assert value_at(grid, 505.0, 1010.0) == 11.0
    assert value_at(grid, 535.0, 1050.0) == 34.0
    assert np.isnan(value_at(grid, 515.0, 1010.0))
    assert grid.status_at_node[1] == grid.BC_NODE_IS_CLOSED
    assert "32632" in get_crs_wkt(grid)


def test_geotiff_south_up(tmp_path):
    pytest.importorskip("rasterio")
    from rasterio.transform import Affine

    data_south_first = ROWS_NORTH_FIRST[::-1]
    path = _write_tif(tmp_path / "s.tif", data_south_first, Affine(10.0, 0, 500.0, 0, 10.0, 1000.0))
    grid = load_dem(path)
    assert tuple(grid.xy_of_lower_left) == (505.0, 1005.0)
    assert value_at(grid, 505.0, 1005.0) == 11.0
    assert value_at(grid, 535.0, 1025.0) == 34.0


def test_geotiff_rotated_raises(tmp_path):
    pytest.importorskip("rasterio")
    from rasterio.transform import Affine

    path = _write_tif(tmp_path / "rot.tif", ROWS_NORTH_FIRST, Affine(10.0, 1.0, 500.0, 0.5, -10.0, 1030.0))
    with pytest.raises(ValueError, match="rotated or sheared"):
        load_dem(path)


def test_all_nodata_raises(tmp_path):
    path = write_asc(tmp_path / "empty.asc", np.full((3, 3), -9999.0))
    with pytest.raises(ValueError, match="every value.*nodata"):
        load_dem(path)


def test_missing_file_and_unknown_extension(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such file"):
        load_dem(tmp_path / "nope.asc")
    other = tmp_path / "dem.xyz"
    other.write_text("1 2 3\n")
    with pytest.raises(ValueError, match=r"extension '\.xyz'"):
        load_dem(other)
    with pytest.raises(ValueError, match="fmt"):
        load_dem(other, fmt="png")


def test_fmt_overrides_extension(tmp_path):
    path = write_asc(tmp_path / "dem.txt", ROWS_NORTH_FIRST)
    assert load_dem(path, fmt="asc").shape == (3, 4)


def test_bad_keywords_and_bad_asc(tmp_path):
    path = write_asc(tmp_path / "dem.asc", ROWS_NORTH_FIRST)
    with pytest.raises(ValueError, match="boundaries"):
        load_dem(path, boundaries="walls")
    for bad in ("walls", None, 0.0):
        with pytest.raises(ValueError, match=f"^nodata_boundaries: must be 'open' or 'closed' \\(got {bad!r}\\)"):
            load_dem(path, nodata_boundaries=bad)
    bad = tmp_path / "bad.asc"
    bad.write_text("NCOLS 2\nNROWS 2\nCELLSIZE 1\n1 2\n3 4\n")
    with pytest.raises(ValueError, match="ESRI ASCII"):
        load_dem(bad)


def test_geotiff_without_rasterio(tmp_path, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_rasterio(name, *args, **kwargs):
        if name == "rasterio" or name.startswith("rasterio."):
            raise ImportError("no rasterio")
        return real_import(name, *args, **kwargs)

    path = tmp_path / "dem.tif"
    path.write_bytes(b"")
    monkeypatch.setattr(builtins, "__import__", no_rasterio)
    with pytest.raises(ImportError, match=r"pip install landlab_avalanche\[geotiff\]"):
        load_dem(path)


def test_loaded_dem_runs_with_component_contract(tmp_path):
    """NaN at closed nodes is what AvalancheFlow accepts: finite everywhere else."""
    values = ROWS_NORTH_FIRST.copy()
    values[1, 1] = -9999.0
    grid = load_dem(write_asc(tmp_path / "dem.asc", values))
    z = grid.at_node["topographic__elevation"]
    active = grid.status_at_node != grid.BC_NODE_IS_CLOSED
    assert np.all(np.isfinite(z[active]))
    assert np.all(np.isnan(z[~active]))


def test_set_crs_wkt_rejects_non_string():
    grid = RasterModelGrid((3, 3))
    with pytest.raises(ValueError, match="wkt"):
        set_crs_wkt(grid, 32632)


def test_geographic_crs_rejected(tmp_path):
    pytest.importorskip("rasterio")
    from rasterio.transform import Affine

    path = _write_tif(tmp_path / "ll.tif", ROWS_NORTH_FIRST, Affine(0.001, 0, 9.0, 0, -0.001, 47.0), crs="EPSG:4326")
    with pytest.raises(ValueError, match="geographic coordinate system.*metres"):
        load_dem(path)
    ds = xr.Dataset(
        {"z": (("lat", "lon"), np.zeros((3, 4)))},
        coords={"lon": 9.0 + 0.001 * np.arange(4), "lat": 47.0 + 0.001 * np.arange(3)},
    )
    ds.to_netcdf(tmp_path / "ll.nc")
    with pytest.raises(ValueError, match="longitude/latitude"):
        load_dem(tmp_path / "ll.nc")
    asc = write_asc(tmp_path / "ll.asc", ROWS_NORTH_FIRST)
    (tmp_path / "ll.prj").write_text('GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]]]')
    with pytest.raises(ValueError, match="geographic"):
        load_dem(asc)


def test_geotiff_not_georeferenced_rejected(tmp_path):
    pytest.importorskip("rasterio")
    import warnings

    from rasterio.transform import Affine

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        path = _write_tif(tmp_path / "plain.tif", ROWS_NORTH_FIRST, Affine.identity())
        with pytest.raises(ValueError, match="not georeferenced"):
            load_dem(path)


def test_esri_ascii_with_dx_dy_headers_is_refused_clearly(tmp_path):
    from landlab_avalanche.io.dem import load_dem as _load

    path = tmp_path / "rect.asc"
    path.write_text("NCOLS 3\nNROWS 2\nXLLCORNER 0\nYLLCORNER 0\nDX 10\nDY 5\n1 2 3\n4 5 6\n")
    with pytest.raises(ValueError, match="CELLSIZE"):
        _load(path)


def test_a_projected_crs_in_feet_is_refused(tmp_path):
    rasterio = pytest.importorskip("rasterio")
    from rasterio.transform import from_origin

    from landlab_avalanche.io.dem import load_dem as _load

    for epsg, ok in ((2263, False), (32632, True)):
        path = tmp_path / f"dem_{epsg}.tif"
        with rasterio.open(path, "w", driver="GTiff", height=4, width=5, count=1, dtype="float64",
                           crs=f"EPSG:{epsg}", transform=from_origin(1000.0, 2000.0, 10.0, 10.0)) as dst:
            dst.write(np.arange(20.0).reshape(1, 4, 5))
        if ok:
            assert _load(path).shape == (4, 5)
        else:
            with pytest.raises(ValueError, match="foot"):
                _load(path)
