"""The recorder: snapshots at chosen times, CF attributes, the mass log, netCDF round trip."""
import numpy as np
import pytest
import xarray as xr
from builders import inclined_strip, set_release

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.io import Recorder


def _flow(**kw):
    grid, s = inclined_strip(1.0, 35.0, -20.0, 20.0, rows=5)
    set_release(grid, np.where(s < -10.0, 1.0, 0.0))
    return grid, AvalancheFlow(grid, basal_friction_angle=25.0, **kw)


def test_snapshots_equal_a_run_stepped_by_hand_to_the_same_times():
    grid, flow = _flow()
    recorder = Recorder(flow, times=[0.5, 1.25, 2.0])
    assert recorder.run(2.0) == pytest.approx(2.0)
    ds = recorder.to_dataset()
    np.testing.assert_array_equal(ds["time"].values, [0.0, 0.5, 1.25, 2.0])
    ref_grid, ref = _flow()
    expected = [ref_grid.at_node["avalanche__flow_depth"].reshape(ref_grid.shape).copy()]
    for dt in (0.5, 0.75, 0.75):
        ref.run_one_step(dt)
        expected.append(ref_grid.at_node["avalanche__flow_depth"].reshape(ref_grid.shape).copy())
    np.testing.assert_array_equal(ds["avalanche__flow_depth"].values, np.stack(expected))
    u = ref_grid.at_node["avalanche__x_velocity"].reshape(ref_grid.shape)
    np.testing.assert_array_equal(ds["avalanche__x_velocity"].values[-1], u)
    # coordinates are the node (cell-centre) coordinates, y ascending with the rows
    np.testing.assert_array_equal(ds["x"].values, grid.x_of_node[: grid.shape[1]])
    np.testing.assert_array_equal(ds["y"].values, grid.y_of_node[:: grid.shape[1]])
    np.testing.assert_array_equal(ds["avalanche__deposit_depth"].values, expected[-1])


def test_mass_log_closes_the_volume_budget_and_tracks_the_centre_of_mass_downhill():
    grid, flow = _flow(entrainment_coefficient=0.01)
    grid.at_node["avalanche__erodible_depth"][grid.core_nodes] = 0.2
    recorder = Recorder(flow, interval=0.5)
    recorder.run(3.0)
    ds = recorder.to_dataset()
    assert ds.sizes["log_time"] == 7
    budget = ds["volume"] + ds["volume_out"] - ds["volume_entrained"]
    np.testing.assert_allclose(budget, flow.initial_volume, rtol=1e-12)
    assert np.all(ds["volume_entrained"].diff("log_time") >= 0.0) and float(ds["volume_entrained"][-1]) > 0.0
    assert np.all(ds["flowing_volume"] <= ds["volume"] * (1 + 1e-12))
    assert np.all(np.diff(ds["centre_of_mass_z"].values) < 0.0)  # the mass only descends
    assert float(ds["kinetic_energy"][0]) == 0.0 and float(ds["kinetic_energy"][-1]) > 0.0


def test_cf_attributes_grid_mapping_and_netcdf_round_trip(tmp_path):
    grid, flow = _flow()
    grid.at_grid["crs__wkt"] = "EPSG:32632"
    recorder = Recorder(flow, interval=1.0)
    recorder.run(2.0)
    path = recorder.to_netcdf(tmp_path / "run.nc")
    ds = recorder.to_dataset()
    with xr.open_dataset(path) as back:
        assert back.attrs["Conventions"].startswith("CF-")
        for name in ("avalanche__flow_depth", "avalanche__x_velocity", "avalanche__max_pressure",
                     "avalanche__arrival_time", "avalanche__deposit_depth"):
            assert back[name].attrs["units"] and back[name].attrs["long_name"]
            assert back[name].attrs["grid_mapping"] == "crs"
            np.testing.assert_array_equal(back[name].values, ds[name].values)  # NaN where never reached kept
        assert back["crs"].attrs["crs_wkt"] == "EPSG:32632"
        assert back["x"].attrs["standard_name"] == "projection_x_coordinate"
        assert back["avalanche__flow_depth"].dims == ("time", "y", "x")
        assert back["avalanche__max_pressure"].attrs["units"] == "Pa"
        assert np.isnan(back["avalanche__arrival_time"].values).any()
        assert back["time"].dtype == np.float64  # model seconds, not decoded to dates


def test_until_stopped_ends_with_a_record_of_the_deposit():
    grid, s = inclined_strip(1.0, 0.0, -10.0, 10.0, rows=5)
    set_release(grid, np.where(np.abs(s) < 2.0, 1.0, 0.0))
    flow = AvalancheFlow(grid, basal_friction_angle=30.0, earth_pressure="hydrostatic")
    recorder = Recorder(flow, interval=5.0)
    run = recorder.run(60.0, until_stopped=True)
    assert run < 60.0
    ds = recorder.to_dataset()
    assert ds["time"].values[-1] == pytest.approx(flow.elapsed_time)
    assert not np.any(grid.at_node["avalanche__speed"])
    np.testing.assert_array_equal(ds["avalanche__deposit_depth"].values.ravel(), grid.at_node["avalanche__flow_depth"])


@pytest.mark.parametrize(
    "kw, match",
    [({"interval": 0.0}, "interval"), ({"interval": "x"}, "interval"), ({"times": [1.0, 0.5]}, "times"),
     ({"times": [1.0], "interval": 1.0}, "times, interval"), ({"times": ["a"]}, "times: must be numbers")],
)
def test_bad_recording_times_are_named(kw, match):
    _, flow = _flow()
    with pytest.raises(ValueError, match=match):
        Recorder(flow, **kw)


def test_many_short_runs_record_each_output_time_once_and_exactly():
    """The component's clock carries round-off; records still land on k x interval, once each."""
    _, flow = _flow()
    recorder = Recorder(flow, interval=0.1)
    for _ in range(20):
        recorder.run(0.1)
    ds = recorder.to_dataset()
    np.testing.assert_allclose(ds["time"].values, 0.1 * np.arange(21), rtol=0, atol=1e-12)
    assert ds.sizes["time"] == 21 and ds.sizes["log_time"] == 21
    assert float(ds.sel(time=0.3)["avalanche__flow_depth"].sum()) > 0.0


def test_until_stopped_records_the_stopping_time_not_the_next_output_time():
    grid, s = inclined_strip(1.0, 0.0, -10.0, 10.0, rows=5)
    set_release(grid, np.where(np.abs(s) < 2.0, 1.0, 0.0))
    flow = AvalancheFlow(grid, basal_friction_angle=30.0, earth_pressure="hydrostatic")
    recorder = Recorder(flow, interval=50.0)
    recorder.run(200.0, until_stopped=True)
    t = recorder.times
    assert t[-1] == flow.elapsed_time < 50.0 and len(t) == 2  # start and the stop


def test_centre_of_mass_ignores_nodata_elevations_at_closed_nodes():
    grid, flow = _flow()
    node = int(np.flatnonzero(grid.status_at_node == grid.BC_NODE_IS_CLOSED)[0])
    grid.at_node["topographic__elevation"][node] = np.nan  # nodata, as load_dem leaves it
    recorder = Recorder(AvalancheFlow(grid, basal_friction_angle=25.0), interval=0.5)
    recorder.run(1.0)
    assert np.all(np.isfinite(recorder.to_dataset()["centre_of_mass_z"].values))


def test_recorder_needs_the_component():
    grid, _ = _flow()
    with pytest.raises(ValueError, match="flow: must be an AvalancheFlow"):
        Recorder(grid)
