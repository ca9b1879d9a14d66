"""Tests for landlab_avalanche.io.release: release areas from masks, rasters and polygons."""
import math

import numpy as np
import pytest
import shapefile
from landlab import RasterModelGrid

from landlab_avalanche.io.rasters import write_raster
from landlab_avalanche.io.release import (
    nodes_in_polygon,
    release_from_mask,
    release_from_polygons,
    release_from_raster,
)

SLOPE_DEG = 35.0


def plane_grid(shape=(6, 7), spacing=10.0, origin=(0.0, 0.0), slope_deg=SLOPE_DEG):
    """A plane descending toward +x and +y, with inclination slope_deg overall."""
    grid = RasterModelGrid(shape, xy_spacing=spacing, xy_of_lower_left=origin)
    grad = np.tan(np.radians(slope_deg))
    # gradient direction at 30 deg from x: |grad b| = tan(slope)
    gx, gy = grad * np.cos(np.radians(30.0)), grad * np.sin(np.radians(30.0))
    grid.add_field("topographic__elevation", 1000.0 - gx * grid.x_of_node - gy * grid.y_of_node, at="node")
    return grid


def core_mask(grid):
    mask = np.zeros(grid.number_of_nodes, dtype=bool)
    mask[grid.core_nodes] = True
    return mask


def test_mask_vertical_to_bed_normal_on_plane():
    grid = plane_grid()
    h = release_from_mask(grid, core_mask(grid), 2.0)
    expected = 2.0 * np.cos(np.radians(SLOPE_DEG))
    np.testing.assert_allclose(h[grid.core_nodes], expected, rtol=1e-12)
    assert np.all(h[grid.boundary_nodes] == 0.0)
    field = grid.at_node["avalanche__flow_depth"]
    assert field.dtype == np.float64
    np.testing.assert_array_equal(field, h)
    assert h is not field


def test_mask_bed_normal_is_unchanged():
    grid = plane_grid()
    h = release_from_mask(grid, core_mask(grid), 2.0, measured="bed_normal")
    assert np.all(h[grid.core_nodes] == 2.0)


def test_mask_node_array_thickness_and_2d_mask():
    grid = plane_grid()
    mask2d = np.zeros(grid.shape, dtype=bool)
    mask2d[2:4, 2:5] = True
    d = np.linspace(0.5, 1.5, grid.number_of_nodes)
    h = release_from_mask(grid, mask2d, d, measured="bed_normal")
    np.testing.assert_array_equal(h, np.where(mask2d.ravel(), d, 0.0))


def test_slope_angle_from_field_or_value():
    grid = RasterModelGrid((4, 4))
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_full("topographic__slope_angle", np.radians(60.0), at="node")
    h = release_from_mask(grid, core_mask(grid), 1.0, slope_angle="topographic__slope_angle")
    np.testing.assert_allclose(h[grid.core_nodes], 0.5)
    h = release_from_mask(grid, core_mask(grid), 1.0, slope_angle=np.radians(60.0), out=None)
    np.testing.assert_allclose(h[grid.core_nodes], 0.5)


def test_default_slope_matches_component_slope():
    from landlab_avalanche import AvalancheFlow

    grid = plane_grid()
    grid.add_zeros("avalanche__flow_depth", at="node")
    AvalancheFlow(grid)
    beta = grid.at_node["topographic__slope_angle"]
    h = release_from_mask(grid, core_mask(grid), 1.0, out=None)
    np.testing.assert_allclose(h[grid.core_nodes], np.cos(beta[grid.core_nodes]), rtol=1e-12)


def test_replace_and_add():
    grid = plane_grid()
    a = core_mask(grid) & (grid.x_of_node < 30.0)
    b = core_mask(grid) & (grid.x_of_node > 30.0)
    release_from_mask(grid, a, 1.0, measured="bed_normal")
    release_from_mask(grid, b, 2.0, measured="bed_normal")  # replace: a is gone
    field = grid.at_node["avalanche__flow_depth"]
    assert np.all(field[a] == 0.0) and np.all(field[b] == 2.0)
    release_from_mask(grid, a, 1.0, measured="bed_normal", combine="add")
    assert np.all(field[a] == 1.0) and np.all(field[b] == 2.0)


def test_existing_integer_field_is_replaced_by_float():
    grid = plane_grid()
    grid.add_zeros("avalanche__flow_depth", at="node", dtype=int)
    release_from_mask(grid, core_mask(grid), 0.25, measured="bed_normal")
    assert grid.at_node["avalanche__flow_depth"].dtype == np.float64
    assert grid.at_node["avalanche__flow_depth"][grid.core_nodes[0]] == 0.25


def test_release_on_boundary_raises_or_clips():
    grid = plane_grid()
    everywhere = np.ones(grid.number_of_nodes, dtype=bool)
    with pytest.raises(ValueError, match="boundary or closed nodes.*clip_to_core"):
        release_from_mask(grid, everywhere, 1.0)
    assert "avalanche__flow_depth" not in grid.at_node  # nothing written on error
    h = release_from_mask(grid, everywhere, 1.0, clip_to_core=True, measured="bed_normal")
    assert np.all(h[grid.boundary_nodes] == 0.0)
    assert np.all(h[grid.core_nodes] == 1.0)


def test_release_on_closed_interior_node_raises():
    grid = plane_grid()
    node = grid.core_nodes[3]
    grid.status_at_node[node] = grid.BC_NODE_IS_CLOSED
    with pytest.raises(ValueError, match=f"nodes {node}"):
        release_from_mask(grid, core_mask(grid) | (np.arange(grid.number_of_nodes) == node), 1.0)


def test_mask_errors():
    grid = plane_grid()
    mask = core_mask(grid)
    with pytest.raises(ValueError, match="mask: must be a boolean"):
        release_from_mask(grid, mask.astype(int), 1.0)
    with pytest.raises(ValueError, match="mask: need one value per node"):
        release_from_mask(grid, mask[:-1], 1.0)
    with pytest.raises(ValueError, match="thickness: must be finite and >= 0"):
        release_from_mask(grid, mask, -1.0)
    with pytest.raises(ValueError, match="thickness: must be finite"):
        release_from_mask(grid, mask, np.nan)
    with pytest.raises(ValueError, match="thickness: must be a number"):
        release_from_mask(grid, mask, "deep")
    with pytest.raises(ValueError, match="measured"):
        release_from_mask(grid, mask, 1.0, measured="vertically")
    with pytest.raises(ValueError, match="combine"):
        release_from_mask(grid, mask, 1.0, combine="max")
    bare = RasterModelGrid((4, 4))
    with pytest.raises(ValueError, match="topographic__elevation"):
        release_from_mask(bare, core_mask(bare), 1.0)
    # a bed-normal release needs no terrain
    assert release_from_mask(bare, core_mask(bare), 1.0, measured="bed_normal").max() == 1.0


def test_raster_file_round_trip_and_nodata(tmp_path):
    grid = plane_grid(origin=(1000.0, 2000.0))
    d = np.full(grid.number_of_nodes, np.nan)  # nodata: no release
    d[grid.core_nodes[:5]] = 3.0
    path = write_raster(grid, d, tmp_path / "release.asc")
    h = release_from_raster(grid, path)
    expected = np.zeros(grid.number_of_nodes)
    expected[grid.core_nodes[:5]] = 3.0 * np.cos(np.radians(SLOPE_DEG))
    np.testing.assert_allclose(h, expected, rtol=1e-12)
    np.testing.assert_array_equal(grid.at_node["avalanche__flow_depth"], h)


def test_raster_netcdf_file(tmp_path):
    import xarray as xr

    grid = plane_grid(shape=(4, 5), spacing=5.0)
    values = np.zeros((4, 5))
    values[2, 3] = 1.5  # row 2 (y = 10), col 3 (x = 15)
    ds = xr.Dataset({"d": (("y", "x"), values[::-1])}, coords={"x": 5.0 * np.arange(5), "y": 5.0 * np.arange(4)[::-1]})
    ds.to_netcdf(tmp_path / "release.nc")
    h = release_from_raster(grid, tmp_path / "release.nc", measured="bed_normal")
    node = int(np.flatnonzero((grid.x_of_node == 15.0) & (grid.y_of_node == 10.0))[0])
    assert h[node] == 1.5 and h.sum() == 1.5


def test_raster_array_and_negative():
    grid = plane_grid()
    d = np.zeros(grid.shape)
    d[2, 3] = 1.0
    h = release_from_raster(grid, d, measured="bed_normal")
    assert h.reshape(grid.shape)[2, 3] == 1.0
    d[3, 3] = -0.5
    with pytest.raises(ValueError, match="thickness: must be finite and >= 0"):
        release_from_raster(grid, d)


@pytest.mark.parametrize(
    ("shape", "spacing", "origin", "match"),
    [
        ((3, 3), 10.0, (5.0, 0.0), "window"),  # cell centres between the grid's nodes
        ((6, 7), 5.0, (0.0, 0.0), "cell size"),
        ((6, 7), 10.0, (10.0, 0.0), "lower-left"),  # reaches beyond the grid
        ((7, 7), 10.0, (0.0, 0.0), "window"),
    ],
)
def test_raster_file_must_match_grid(tmp_path, shape, spacing, origin, match):
    other = RasterModelGrid(shape, xy_spacing=spacing, xy_of_lower_left=origin)
    path = write_raster(other, np.zeros(other.number_of_nodes), tmp_path / "r.asc")
    with pytest.raises(ValueError, match=f"path_or_array.*{match}"):
        release_from_raster(plane_grid(), path)


def test_raster_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        release_from_raster(plane_grid(), tmp_path / "missing.tif")


def test_nodes_in_polygon_hole_and_edge_rule():
    grid = RasterModelGrid((6, 6))
    outer = [(0.5, 0.5), (4.5, 0.5), (4.5, 4.5), (0.5, 4.5), (0.5, 0.5)]
    hole = [(1.5, 1.5), (3.5, 1.5), (3.5, 3.5), (1.5, 3.5)]  # same orientation as outer: even-odd
    inside = nodes_in_polygon(grid, [outer, hole]).reshape(grid.shape)
    expected = np.zeros((6, 6), dtype=bool)
    expected[1:5, 1:5] = True
    expected[2:4, 2:4] = False
    np.testing.assert_array_equal(inside, expected)
    # nodes on edges: west/south in, east/north out
    square = [(1.0, 1.0), (3.0, 1.0), (3.0, 3.0), (1.0, 3.0)]
    on_edges = nodes_in_polygon(grid, [square]).reshape(grid.shape)
    expected = np.zeros((6, 6), dtype=bool)
    expected[1:3, 1:3] = True
    np.testing.assert_array_equal(on_edges, expected)


def test_nodes_in_polygon_matches_brute_force():
    rng = np.random.default_rng(42)
    grid = RasterModelGrid((23, 31), xy_spacing=(1.0, 1.5), xy_of_lower_left=(-3.0, 2.0))
    angles = np.sort(rng.uniform(0, 2 * np.pi, 17))
    radius = rng.uniform(4.0, 12.0, 17)
    ring = np.column_stack([12.0 + radius * np.cos(angles), 18.0 + radius * np.sin(angles)])
    got = nodes_in_polygon(grid, [ring])
    x, y = grid.x_of_node, grid.y_of_node
    want = np.zeros(grid.number_of_nodes, dtype=bool)
    for (x1, y1), (x2, y2) in zip(ring, np.roll(ring, -1, axis=0)):
        crosses = (y1 <= y) != (y2 <= y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        want ^= crosses & (xc > x)
    np.testing.assert_array_equal(got, want)
    assert 50 < got.sum() < grid.number_of_nodes


def test_nodes_in_polygon_bad_ring():
    with pytest.raises(ValueError, match="rings: ring 0"):
        nodes_in_polygon(RasterModelGrid((3, 3)), [[(0, 0), (1, 1)]])


def write_shp(path, polygons, shape_type=shapefile.POLYGON, field="thickness"):
    with shapefile.Writer(str(path), shapeType=shape_type) as w:
        w.field(field, "N", decimal=3)
        w.field("name", "C")
        for rings, value in polygons:
            if shape_type == shapefile.POINT:
                w.point(*rings)
            else:
                w.poly(rings)
            w.record(value, "area")
    return path


def test_polygons_with_hole_and_attribute(tmp_path):
    grid = plane_grid(shape=(8, 8), spacing=10.0, origin=(1000.0, 2000.0))
    # outer 10..60 m (in grid coordinates) around the nodes at 1010..1050, hole around 1030
    outer = [(1005.0, 2005.0), (1005.0, 2055.0), (1055.0, 2055.0), (1055.0, 2005.0), (1005.0, 2005.0)]
    hole = [(1025.0, 2025.0), (1035.0, 2025.0), (1035.0, 2035.0), (1025.0, 2035.0), (1025.0, 2025.0)]
    path = write_shp(tmp_path / "rel.shp", [([outer, hole], 1.2)])
    h = release_from_polygons(grid, path)
    x, y = grid.x_of_node, grid.y_of_node
    in_outer = (x > 1005) & (x < 1055) & (y > 2005) & (y < 2055)
    in_hole = (x == 1030.0) & (y == 2030.0)
    expected = np.where(in_outer & ~in_hole, 1.2 * np.cos(np.radians(SLOPE_DEG)), 0.0)
    np.testing.assert_allclose(h, expected, rtol=1e-12)
    assert h[in_hole][0] == 0.0


def test_polygons_fixed_thickness_multiple_records_and_no_extension(tmp_path):
    grid = plane_grid(shape=(8, 8))
    a = [[(5.0, 5.0), (5.0, 25.0), (25.0, 25.0), (25.0, 5.0)]]
    b = [[(35.0, 35.0), (35.0, 55.0), (55.0, 55.0), (55.0, 35.0)]]
    write_shp(tmp_path / "two.shp", [(a, 1.0), (b, 2.0)])
    h = release_from_polygons(grid, tmp_path / "two", measured="bed_normal")
    assert sorted(np.unique(h)) == [0.0, 1.0, 2.0]
    assert (h == 1.0).sum() == 4 and (h == 2.0).sum() == 4
    h = release_from_polygons(grid, tmp_path / "two.shp", thickness=0.5, measured="bed_normal")
    assert sorted(np.unique(h)) == [0.0, 0.5]
    assert (h == 0.5).sum() == 8


def test_polygons_overlap_with_different_thickness_raises(tmp_path):
    grid = plane_grid(shape=(8, 8))
    a = [[(5.0, 5.0), (5.0, 35.0), (35.0, 35.0), (35.0, 5.0)]]
    b = [[(25.0, 25.0), (25.0, 55.0), (55.0, 55.0), (55.0, 25.0)]]
    write_shp(tmp_path / "o.shp", [(a, 1.0), (b, 2.0)])
    with pytest.raises(ValueError, match="polygons 0 and 1.*overlap"):
        release_from_polygons(grid, tmp_path / "o.shp")
    h = release_from_polygons(grid, tmp_path / "o.shp", thickness=1.0, measured="bed_normal")
    assert (h == 1.0).sum() == 9 + 9 - 1


def test_polygons_errors(tmp_path):
    grid = plane_grid(shape=(8, 8))
    square = [[(5.0, 5.0), (5.0, 25.0), (25.0, 25.0), (25.0, 5.0)]]
    with pytest.raises(FileNotFoundError, match="shapefile_path"):
        release_from_polygons(grid, tmp_path / "none.shp")
    write_shp(tmp_path / "f.shp", [(square, 1.0)], field="depth")
    with pytest.raises(ValueError, match=r"thickness_field: 'thickness' is not an attribute.*depth"):
        release_from_polygons(grid, tmp_path / "f.shp")
    assert release_from_polygons(grid, tmp_path / "f.shp", thickness_field="depth").max() > 0.0
    write_shp(tmp_path / "neg.shp", [(square, -1.0)])
    with pytest.raises(ValueError, match="polygon 0: must be a finite number >= 0"):
        release_from_polygons(grid, tmp_path / "neg.shp")
    write_shp(tmp_path / "pt.shp", [((10.0, 10.0), 1.0)], shape_type=shapefile.POINT)
    with pytest.raises(ValueError, match="need polygons"):
        release_from_polygons(grid, tmp_path / "pt.shp")
    far = [[(1e6, 1e6), (1e6, 1e6 + 50), (1e6 + 50, 1e6 + 50), (1e6 + 50, 1e6)]]
    write_shp(tmp_path / "far.shp", [(far, 1.0)])
    with pytest.raises(ValueError, match=r"^shapefile_path: polygon 0 of '.*far\.shp' lies wholly outside the DEM "
                                         r"\(polygon extent x 1e\+06\.\.1\.00005e\+06, .*coordinate system$"):
        release_from_polygons(grid, tmp_path / "far.shp")
    # one polygon off the DEM beside one on it is refused too, by its index
    write_shp(tmp_path / "half.shp", [(square, 1.0), (far, 1.0)])
    with pytest.raises(ValueError, match=r"^shapefile_path: polygon 1 of '.*half\.shp' lies wholly outside the DEM"):
        release_from_polygons(grid, tmp_path / "half.shp")
    # inside the DEM's extent but between its nodes: no node is released, the error says so
    tiny = [[(11.0, 11.0), (11.0, 12.0), (12.0, 12.0), (12.0, 11.0)]]
    write_shp(tmp_path / "tiny.shp", [(tiny, 1.0)])
    with pytest.raises(ValueError, match="no node of the grid lies inside.*coordinate system"):
        release_from_polygons(grid, tmp_path / "tiny.shp")


def test_polygon_reaching_boundary(tmp_path):
    grid = plane_grid(shape=(8, 8))
    edge = [[(-5.0, 15.0), (-5.0, 35.0), (25.0, 35.0), (25.0, 15.0)]]
    write_shp(tmp_path / "e.shp", [(edge, 1.0)])
    with pytest.raises(ValueError, match="boundary or closed nodes"):
        release_from_polygons(grid, tmp_path / "e.shp")
    h = release_from_polygons(grid, tmp_path / "e.shp", clip_to_core=True, measured="bed_normal")
    assert (h == 1.0).sum() == 4 and np.all(h[grid.boundary_nodes] == 0.0)


def test_raster_window_of_the_grid_releases_only_inside_it(tmp_path):
    grid = plane_grid(shape=(8, 9))
    window = RasterModelGrid((3, 4), xy_spacing=10.0, xy_of_lower_left=(20.0, 30.0))
    path = write_raster(window, np.full(window.number_of_nodes, 2.0), tmp_path / "w.asc")
    h = release_from_raster(grid, path, measured="bed_normal")
    inside = (grid.x_of_node >= 20.0) & (grid.x_of_node <= 50.0) & (grid.y_of_node >= 30.0) & (grid.y_of_node <= 50.0)
    assert np.all(h[inside] == 2.0) and np.all(h[~inside] == 0.0)


# --------------------------------------------------------------------------- erodible depth from polygons
def test_erodible_depth_from_polygons_per_polygon_with_holes_and_zero_outside(tmp_path):
    from landlab_avalanche.io import erodible_depth_from_polygons

    grid = plane_grid(shape=(8, 8), spacing=10.0, origin=(1000.0, 2000.0))
    outer = [(1005.0, 2005.0), (1005.0, 2045.0), (1045.0, 2045.0), (1045.0, 2005.0)]
    hole = [(1015.0, 2015.0), (1025.0, 2015.0), (1025.0, 2025.0), (1015.0, 2025.0)]
    second = [(1045.0, 2055.0), (1045.0, 2065.0), (1065.0, 2065.0), (1065.0, 2055.0)]
    path = write_shp(tmp_path / "ent.shp", [([outer, hole], 0.3), ([second], 1.25)])
    depth = erodible_depth_from_polygons(grid, path)
    x, y = grid.x_of_node, grid.y_of_node
    first = (x > 1005) & (x < 1045) & (y > 2005) & (y < 2045) & ~((x == 1020.0) & (y == 2020.0))
    other = (x > 1045) & (x < 1065) & (y > 2055) & (y < 2065)
    # bed-normal depths as given: no slope conversion, unlike a vertical release
    np.testing.assert_array_equal(depth, np.where(first, 0.3, np.where(other, 1.25, 0.0)))
    field = grid.at_node["avalanche__erodible_depth"]
    assert field.dtype == np.float64 and field is not depth
    np.testing.assert_array_equal(field, depth)
    # one depth for all, another attribute, no field written
    np.testing.assert_array_equal(erodible_depth_from_polygons(grid, path, depth=0.2, out=None),
                                  np.where(first | other, 0.2, 0.0))
    np.testing.assert_array_equal(grid.at_node["avalanche__erodible_depth"], depth)
    named = write_shp(tmp_path / "named.shp", [([outer], 0.7)], field="depth")
    assert erodible_depth_from_polygons(grid, named, depth_field="depth").max() == 0.7


def test_erodible_depth_from_polygons_refuses_bad_input(tmp_path):
    from landlab_avalanche.io import erodible_depth_from_polygons

    grid = plane_grid(shape=(8, 8))
    square = [(5.0, 5.0), (5.0, 25.0), (25.0, 25.0), (25.0, 5.0)]
    write_shp(tmp_path / "pt.shp", [((10.0, 10.0), 1.0)], shape_type=shapefile.POINT)
    with pytest.raises(ValueError, match=r"^path: '.*pt\.shp' must hold polygons, got points"):
        erodible_depth_from_polygons(grid, tmp_path / "pt.shp")
    with shapefile.Writer(str(tmp_path / "line.shp"), shapeType=shapefile.POLYLINE) as w:
        w.field("thickness", "N", decimal=3)
        w.line([square])
        w.record(1.0)
    with pytest.raises(ValueError, match="must hold polygons, got polylines"):
        erodible_depth_from_polygons(grid, tmp_path / "line.shp")
    write_shp(tmp_path / "neg.shp", [([square], -0.1)])
    with pytest.raises(ValueError, match=r"^depth_field 'thickness' of '.*neg\.shp', polygon 0: must be a finite"):
        erodible_depth_from_polygons(grid, tmp_path / "neg.shp")
    with pytest.raises(ValueError, match=r"^depth: must be a finite number >= 0 m"):
        erodible_depth_from_polygons(grid, tmp_path / "neg.shp", depth=math.inf)
    far = [(1e6, 1e6), (1e6, 1e6 + 50), (1e6 + 50, 1e6 + 50), (1e6 + 50, 1e6)]
    write_shp(tmp_path / "far.shp", [([square], 0.5), ([far], 0.5)])
    with pytest.raises(ValueError, match=r"^path: polygon 1 of .* lies wholly outside the DEM"):
        erodible_depth_from_polygons(grid, tmp_path / "far.shp")
    shifted = [(x + 10.0, y) for x, y in square]
    write_shp(tmp_path / "clash.shp", [([square], 0.5), ([shifted], 0.6)])
    with pytest.raises(ValueError, match=r"polygons 0 and 1 of .* overlap .* different depths"):
        erodible_depth_from_polygons(grid, tmp_path / "clash.shp")
    # a polygon on the DEM's nodata only lies outside its data
    closed = plane_grid(shape=(8, 8))
    closed.status_at_node[closed.x_of_node < 30.0] = closed.BC_NODE_IS_CLOSED
    with pytest.raises(ValueError, match="polygon 0 of .* lies wholly outside the DEM"):
        erodible_depth_from_polygons(closed, write_shp(tmp_path / "sq.shp", [([square], 0.5)]))
