"""The edge of the data is where the DEM ends: by default the flow leaves there, and is counted."""
import numpy as np
import pytest

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.io.dem import load_dem

CELL = 4.0
SLOPE = np.tan(np.radians(30.0))
SHAPE = (24, 50)  # rows, cols


def _data_mask():
    """Where the DEM holds data: an irregular outline well inside the raster, and one enclosed hole."""
    rows, cols = np.indices(SHAPE)
    east = 36 + np.round(4.0 * np.sin(0.7 * rows)).astype(int)  # a ragged east edge
    north = 20 - (cols % 7 == 3)  # notches in the north edge
    south = 2 + (cols % 5 == 1)
    data = (cols >= 2) & (cols <= east) & (rows >= south) & (rows <= north)
    data[12, 6] = False  # a hole enclosed by data
    return data


def _plane(x):
    return 300.0 - SLOPE * x


def _write_dem(path, data):
    """A 30 deg plane falling to the east, nodata outside ``data``, as ESRI ASCII (north row first)."""
    x = CELL * np.arange(SHAPE[1]) + 0.5 * CELL
    z = np.where(data, _plane(x)[np.newaxis, :], -9999.0)
    lines = [f"NCOLS {SHAPE[1]}", f"NROWS {SHAPE[0]}", "XLLCORNER 0", "YLLCORNER 0", f"CELLSIZE {CELL}",
             "NODATA_VALUE -9999"]
    lines += [" ".join(repr(float(v)) for v in row) for row in z[::-1]]
    path.write_text("\n".join(lines) + "\n")
    return path


def _margin_by_hand(data):
    """Nodata nodes with a data node across a cell face, the enclosed hole excepted (loops, no numpy tricks).

    Also: which of them have a line of two data nodes going inward (else
    the edge can only be continued flat).
    """
    n_rows, n_cols = SHAPE
    margin = np.zeros(SHAPE, dtype=bool)
    line = np.zeros(SHAPE, dtype=bool)

    def has_data(r, c):
        return 0 <= r < n_rows and 0 <= c < n_cols and data[r, c]

    for r in range(n_rows):
        for c in range(n_cols):
            if data[r, c] or (r, c) == (12, 6):
                continue
            for dr, dc in ((0, 1), (0, -1), (1, 0), (-1, 0)):
                if has_data(r + dr, c + dc):
                    margin[r, c] = True
                    line[r, c] |= has_data(r + 2 * dr, c + 2 * dc)
    return margin, line


def test_the_margin_is_open_and_continues_the_terrain(tmp_path):
    data = _data_mask()
    grid = load_dem(_write_dem(tmp_path / "dem.asc", data))
    status = grid.status_at_node.reshape(SHAPE)
    z = grid.at_node["topographic__elevation"].reshape(SHAPE)
    margin, line = _margin_by_hand(data)
    assert margin.sum() > 60 and line.sum() > 0.9 * margin.sum()
    np.testing.assert_array_equal(status == grid.BC_NODE_IS_FIXED_VALUE, margin)
    np.testing.assert_array_equal(status == grid.BC_NODE_IS_CORE, data)
    assert status[12, 6] == grid.BC_NODE_IS_CLOSED and np.isnan(z[12, 6])  # the hole stays a wall
    assert np.all(status[~data & ~margin] == grid.BC_NODE_IS_CLOSED)
    # on a plane the continued slope is the plane itself: no wall, no pit at the edge
    x = grid.x_of_node.reshape(SHAPE)
    np.testing.assert_allclose(z[line], _plane(x[line]), rtol=1e-14)
    # a corner with no line of data behind it: the mean of its data neighbours
    flat = margin & ~line
    assert flat.any()
    for r, c in zip(*np.nonzero(flat)):
        near = [_plane(x[r + dr, c + dc]) for dr, dc in ((0, 1), (0, -1), (1, 0), (-1, 0)) if data[r + dr, c + dc]]
        assert z[r, c] == pytest.approx(np.mean(near), rel=1e-14)
    # every node the flow can use has a finite elevation, as AvalancheFlow requires
    assert np.all(np.isfinite(z[status != grid.BC_NODE_IS_CLOSED]))

    walled = load_dem(tmp_path / "dem.asc", nodata_boundaries="closed")
    np.testing.assert_array_equal(walled.status_at_node.reshape(SHAPE) == grid.BC_NODE_IS_CORE, data)
    assert np.all(walled.status_at_node.reshape(SHAPE)[~data] == grid.BC_NODE_IS_CLOSED)


def _run(tmp_path, nodata_boundaries):
    data = _data_mask()
    grid = load_dem(_write_dem(tmp_path / "dem.asc", data), nodata_boundaries=nodata_boundaries)
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    r = np.hypot(grid.x_of_node - 60.0, grid.y_of_node - 48.0)
    h[:] = np.where(grid.status_at_node == grid.BC_NODE_IS_CORE, np.clip(2.0 * (1.0 - (r / 14.0) ** 2), 0.0, None), 0.0)
    flow = AvalancheFlow(grid, basal_friction_angle=20.0)
    flow.run_one_step(30.0)
    # the mass within 3 cells of the end of the data
    rows, cols = np.indices(SHAPE)
    near = np.zeros(SHAPE, dtype=bool)
    for r0, c0 in zip(*np.nonzero(~data)):
        near |= (np.abs(rows - r0) <= 3) & (np.abs(cols - c0) <= 3)
    near &= data
    area = grid.dx * grid.dy / np.cos(grid.at_node["topographic__slope_angle"])
    near_volume = float(np.sum((h * area)[near.ravel()]))
    return flow, near_volume


def test_by_default_the_flow_leaves_through_the_margin_and_is_counted(tmp_path):
    flow, near_volume = _run(tmp_path, "open")
    v0 = flow.initial_volume
    assert v0 > 500.0
    assert flow.volume_out > 0.9 * v0  # a 30 deg plane, delta 20: nearly all of it has run off
    assert abs(flow.volume + flow.volume_out - v0) <= 1e-12 * v0
    assert near_volume < 0.01 * v0  # nothing piles against the end of the data


def test_a_closed_margin_keeps_the_mass_against_it(tmp_path):
    flow, near_volume = _run(tmp_path, "closed")
    v0 = flow.initial_volume
    assert flow.volume_out == 0.0
    assert abs(flow.volume - v0) <= 1e-12 * v0
    assert near_volume > 0.5 * v0  # the wall holds it
