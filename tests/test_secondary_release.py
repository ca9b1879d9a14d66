"""Secondary release areas: released exactly when the flow first reaches them, the mass exact, through stops and files."""
import os

import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.io import read_checkpoint, write_checkpoint

SLOPE = 0.6  # tan of the channel's slope (about 31 deg)
CELL = 2.0


def _channel(slab_x=(60.0, 70.0), slab=0.5, block=1.0, **kw):
    """A closed channel down a plane, a block released near its top, a slab lower down (thickness m, bed-normal)."""
    grid = RasterModelGrid((5, 50), xy_spacing=CELL)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_field("topographic__elevation", -SLOPE * grid.x_of_node, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    x, core = grid.x_of_node, grid.status_at_node == grid.BC_NODE_IS_CORE
    h[(x > 20.0) & (x < 30.0) & core] = block
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, **kw)
    thickness = np.where((x > slab_x[0]) & (x < slab_x[1]) & core, slab, 0.0)
    return grid, flow, thickness


def _bed_volume(grid, thickness):
    """Volume of a bed-normal thickness: h / cos(beta) over the cells' map area (the plane's beta is uniform)."""
    cos_beta = 1.0 / np.sqrt(1.0 + SLOPE**2)
    return float(np.sum(thickness) / cos_beta * CELL * CELL)


def _balance(flow):
    return abs(flow.volume + flow.volume_out - flow.initial_volume - flow.volume_entrained) / flow.initial_volume


def test_the_slab_is_released_at_the_end_of_the_sub_step_in_which_the_flow_first_reaches_it():
    grid, flow, thickness = _channel()
    area = thickness > 0.0
    before_volume = flow.initial_volume
    flow.add_secondary_release(thickness, name="slab")
    arrival = grid.at_node["avalanche__arrival_time"]
    released_at = None
    for _ in range(4000):  # one sub-step per call
        dt = flow.calc_time_step()
        reached_before = not np.isnan(arrival[area]).all()
        h_before = grid.at_node["avalanche__flow_depth"][area].copy()
        flow.run_one_step(dt)
        record = flow.secondary_releases[0]
        if record.time is None:
            # pending: the flow has not reached the slab, and the slab holds no mass but the flow's
            assert np.isnan(arrival[area]).all()
            assert flow.initial_volume == before_volume
        else:
            released_at = record.time
            assert not reached_before  # released in the very sub-step that first reached it
            assert record.time == flow.elapsed_time
            # the first arrival in the area happened in this step (the flow's own, before the slab joined)
            assert np.nanmin(arrival[area]) == pytest.approx(flow.elapsed_time)
            # the whole slab joined, at rest: the thickness rose by the slab's where it was
            h = grid.at_node["avalanche__flow_depth"][area]
            assert np.all(h >= thickness[area] - 1e-12)
            assert np.max(h - h_before) >= 0.5 * thickness[area].max()
            break
        assert _balance(flow) < 1e-12
    assert released_at is not None and 0.5 < released_at < 15.0
    record = flow.secondary_releases[0]
    assert record.volume == pytest.approx(_bed_volume(grid, thickness), rel=1e-12)
    assert flow.initial_volume == pytest.approx(before_volume + record.volume, rel=1e-14)
    flow.run_one_step(5.0)
    assert _balance(flow) < 1e-12
    assert flow.secondary_releases[0].time == released_at  # once only


def test_a_slab_off_the_path_is_never_released():
    grid, flow, thickness = _channel()
    x = grid.x_of_node
    # a second area 12 m up the slope behind the release, which the flow never reaches
    behind = np.where((grid.status_at_node == grid.BC_NODE_IS_CORE) & (x < 8.0), 0.3, 0.0)
    flow.add_secondary_release(thickness, name="slab")
    flow.add_secondary_release(behind, name="behind")
    before = flow.initial_volume
    flow.run_one_step(20.0)
    slab, far = flow.secondary_releases
    assert slab.time is not None and far.time is None and far.volume is None
    assert flow.initial_volume == pytest.approx(before + slab.volume, rel=1e-14)
    assert np.all(grid.at_node["avalanche__flow_depth"][behind > 0.0] == 0.0)
    assert _balance(flow) < 1e-12


def test_a_run_saved_before_the_release_continues_bit_for_bit_in_memory_and_from_a_checkpoint(tmp_path):
    grid, flow, thickness = _channel()
    flow.add_secondary_release(thickness, name="slab")
    flow.run_one_step(1.0)
    assert flow.secondary_releases[0].time is None
    state = flow.save_state()
    path = write_checkpoint(flow, os.fspath(tmp_path / "checkpoint.nc"))
    flow.run_one_step(10.0)
    expected = {n: grid.at_node[n].copy() for n in ("avalanche__flow_depth", "avalanche__x_velocity")}
    released = flow.secondary_releases[0]
    assert released.time is not None
    flow.load_state(state)
    assert flow.secondary_releases[0].time is None
    flow.run_one_step(10.0)
    assert flow.secondary_releases[0].time == released.time
    for name, values in expected.items():
        assert np.array_equal(grid.at_node[name], values), name
    again = read_checkpoint(path)
    assert [a.name for a in again.secondary_releases] == ["slab"] and again.secondary_releases[0].time is None
    again.run_one_step(10.0)
    assert again.secondary_releases[0].time == released.time
    assert again.secondary_releases[0].volume == released.volume
    for name, values in expected.items():
        assert np.array_equal(again.grid.at_node[name], values), name


@pytest.mark.parametrize("thickness, message", [
    (lambda g: np.full(g.number_of_nodes, -1.0), "thickness: must be finite and >= 0 m"),
    (lambda g: np.zeros(g.number_of_nodes), "thickness: no node holds a thickness > 0"),
    (lambda g: np.ones(g.number_of_nodes), "boundary nodes hold a thickness"),
    (lambda g: np.ones(3), r"thickness: expected one value per node \(250\)"),
    (lambda g: "no_such_field", "thickness: no node field named 'no_such_field'"),
])
def test_bad_secondary_releases_are_refused_in_one_line(thickness, message):
    grid, flow, _ = _channel()
    with pytest.raises(ValueError, match=message) as error:
        flow.add_secondary_release(thickness(grid))
    assert "\n" not in str(error.value)


def test_a_run_file_takes_a_secondary_release_shapefile(tmp_path, capsys):
    shapefile = pytest.importorskip("shapefile")
    from landlab_avalanche.cli import main
    from landlab_avalanche.io import write_raster

    grid = RasterModelGrid((20, 60), xy_spacing=5.0, xy_of_lower_left=(1000.0, 2000.0))
    z = np.maximum(0.6 * (250.0 - (grid.x_of_node - 1000.0)), 0.0) + 0.01 * (grid.y_of_node - 2047.5) ** 2
    write_raster(grid, z, str(tmp_path / "dem.asc"))

    def polygon(name, x0, x1, thickness):
        with shapefile.Writer(str(tmp_path / name), shapeType=shapefile.POLYGON) as w:
            w.field("thickness", "N", decimal=3)
            w.poly([[(x0, 2030.0), (x1, 2030.0), (x1, 2065.0), (x0, 2065.0), (x0, 2030.0)]])
            w.record(thickness)

    polygon("release", 1010.0, 1040.0, 1.0)
    polygon("cornice", 1100.0, 1130.0, 0.5)
    (tmp_path / "run.toml").write_text(
        '[dem]\npath = "dem.asc"\n[release]\npolygons = "release.shp"\nsecondary = "cornice.shp"\n'
        '[run]\nmax_time = 40.0\n[output]\ndirectory = "out"\n')
    assert main(["run", str(tmp_path / "run.toml"), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "secondary release cornice: released at" in printed
    assert "secondary = " in (tmp_path / "out" / "config_used.toml").read_text()
    import xarray as xr

    with xr.open_dataset(tmp_path / "out" / "run.nc") as ds:
        assert ds.attrs["secondary_releases"].startswith("cornice: released at ")
