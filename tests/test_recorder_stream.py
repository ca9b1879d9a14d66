"""The recorder streamed to netCDF4: the dataset of the in-memory recorder, memory that does not grow, a valid file."""
import os
import subprocess
import sys
import textwrap
import tracemalloc

import netCDF4
import numpy as np
import pytest
import xarray as xr
from builders import inclined_strip, set_release
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.io import Recorder

SNAPSHOT = ("avalanche__flow_depth", "avalanche__x_velocity", "avalanche__y_velocity")


def _flow(crs=None, entrain=False):
    grid, s = inclined_strip(1.0, 35.0, -20.0, 20.0, rows=5)
    set_release(grid, np.where(s < -10.0, 1.0, 0.0))
    if crs is not None:
        grid.at_grid["crs__wkt"] = crs
    kw = {}
    if entrain:
        grid.add_zeros("avalanche__erodible_depth", at="node")[grid.core_nodes] = 0.2
        kw["entrainment_coefficient"] = 0.01
    return AvalancheFlow(grid, basal_friction_angle=25.0, **kw)


def _stopping_flow():
    """A column collapsing on flat ground between walls: it comes to a true stop within seconds."""
    grid, s = inclined_strip(1.0, 0.0, -10.0, 10.0, rows=5)
    set_release(grid, np.where(np.abs(s) < 2.0, 1.0, 0.0))
    return AvalancheFlow(grid, basal_friction_angle=30.0, earth_pressure="hydrostatic")


def _record_both(make_flow, runs, tmp_path, **kw):
    """The same recording twice, in memory and streamed: (in-memory recorder, streamed recorder)."""
    memory = Recorder(make_flow(), **kw)
    streamed = Recorder(make_flow(), path=tmp_path / "run.nc", **kw)
    for args in runs:
        assert memory.run(**args) == streamed.run(**args)
    assert memory.stop_reason == streamed.stop_reason
    return memory, streamed


CASES = {
    "interval, until stopped, crs, entrainment": (
        lambda: _flow(crs="EPSG:32632", entrain=True), [{"duration": 3.0, "until_stopped": True}],
        {"interval": 0.5}),
    "times, no stop rule": (_flow, [{"duration": 2.0}], {"times": [0.3, 1.1, 1.7]}),
    "a true stop, then a second run without the rule": (
        _stopping_flow, [{"duration": 60.0, "until_stopped": True, "kinetic_energy_fraction": 1e-3},
                         {"duration": 1.5}], {"interval": 1.0}),
    "many short runs": (_flow, [{"duration": 0.1}] * 12, {"interval": 0.1}),
}


@pytest.mark.parametrize("case", CASES)
def test_a_streamed_recording_is_the_in_memory_dataset(case, tmp_path):
    make_flow, runs, kw = CASES[case]
    memory, streamed = _record_both(make_flow, runs, tmp_path, **kw)
    with streamed.to_dataset() as back:
        xr.testing.assert_identical(back.load(), memory.to_dataset())  # values, dims, coordinates, attributes
        assert back.encoding["unlimited_dims"] == {"time", "log_time"}
    # the file written from memory by to_netcdf reads back as the streamed file does
    with xr.open_dataset(memory.to_netcdf(tmp_path / "memory.nc")) as a, xr.open_dataset(streamed.path) as b:
        xr.testing.assert_identical(a.load(), b.load())
        for name in b.data_vars:
            assert a[name].encoding.get("zlib", False) == b[name].encoding.get("zlib", False), name
            assert a[name].encoding.get("complevel") == b[name].encoding.get("complevel"), name


def test_streamed_run_attributes_follow_the_last_run(tmp_path):
    make_flow, runs, kw = CASES["a true stop, then a second run without the rule"]
    _, streamed = _record_both(make_flow, runs, tmp_path, **kw)
    with netCDF4.Dataset(streamed.path) as nc:
        assert nc.getncattr("stop_reason") == "max_time"
        assert "stop_kinetic_energy_fraction" not in nc.ncattrs()  # the second run had no stop rule


def _slope_200():
    grid = RasterModelGrid((200, 200), xy_spacing=5.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_field("topographic__elevation", -np.tan(np.radians(30.0)) * grid.x_of_node, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    x, y = grid.x_of_node, grid.y_of_node
    h[(np.abs(x - 200.0) < 100.0) & (np.abs(y - 500.0) < 100.0)] = 2.0
    flow = AvalancheFlow(grid, basal_friction_angle=20.0)
    flow.run_one_step(0.05)  # the component's own first-call allocations, outside the measurement
    return flow


@pytest.mark.parametrize("streamed", [True, False])
def test_streaming_memory_does_not_grow_with_the_number_of_snapshots(streamed, tmp_path):
    """60 snapshots of a 200 x 200 grid: streamed, less than 3 snapshots' worth stays; in memory, all 60 do."""
    flow = _slope_200()
    snapshot = 3 * flow.grid.number_of_nodes * 8  # bytes: h, u, v in float64
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        recorder = Recorder(flow, interval=0.05, path=tmp_path / "run.nc" if streamed else None)
        recorder.run(3.0)
        retained = tracemalloc.get_traced_memory()[0] - base
    finally:
        tracemalloc.stop()
    assert recorder.times.size == 61
    if streamed:
        assert retained < 3 * snapshot, f"{retained / snapshot:.2f} snapshots retained"
        with netCDF4.Dataset(recorder.path) as nc:
            assert nc.dimensions["time"].size == 61
            np.testing.assert_array_equal(nc["avalanche__flow_depth"][-1],
                                          flow.grid.at_node["avalanche__flow_depth"].reshape(flow.grid.shape))
    else:  # the control: the measurement does see the snapshots
        assert retained > 60 * snapshot


READER = textwrap.dedent('''
    import sys
    import netCDF4
    import numpy as np
    # "a": HDF5 refuses to open a file for writing that another process still has open for writing
    with netCDF4.Dataset(sys.argv[1], "a") as nc:
        t = nc["time"]
        h = nc["avalanche__flow_depth"]
        print(nc.dimensions["time"].isunlimited(), nc.dimensions["log_time"].isunlimited(), len(t))
        print(t.units, h.units, h.grid_mapping, nc["crs"].crs_wkt, nc.stop_reason)
        print(h.dimensions, h.filters()["zlib"], h.filters()["complevel"], h.chunking())
        print(float(np.sum(h[-1])), float(np.sum(nc["avalanche__deposit_depth"][:])), float(nc["volume"][-1]))
''')


def test_the_file_is_complete_and_closed_for_a_plain_netcdf4_reader_in_another_process(tmp_path):
    flow = _flow(crs="EPSG:32632")
    recorder = Recorder(flow, interval=0.5, path=tmp_path / "run.nc")
    recorder.run(2.0, until_stopped=True)
    out = subprocess.run([sys.executable, "-c", READER, str(recorder.path)], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    rows, cols = flow.grid.shape
    assert out[0] == "True True 5"
    assert out[1] == "s m crs EPSG:32632 max_time"
    assert out[2] == f"('time', 'y', 'x') True 4 [1, {rows}, {cols}]"  # one record a chunk
    h_sum, deposit_sum, volume = map(float, out[3].split())
    assert h_sum == deposit_sum == pytest.approx(float(np.sum(flow.grid.at_node["avalanche__flow_depth"])))
    assert volume == pytest.approx(flow.volume, rel=1e-15)


def test_an_existing_file_is_refused_unless_overwrite(tmp_path):
    path = tmp_path / "run.nc"
    path.write_text("not a recording")
    with pytest.raises(ValueError, match="path: .* exists already; a recording writes a new file"):
        Recorder(_flow(), interval=1.0, path=path)
    assert path.read_text() == "not a recording"  # left alone
    recorder = Recorder(_flow(), interval=1.0, path=path, overwrite=True)
    recorder.run(1.0)
    with xr.open_dataset(path) as ds:
        assert ds.sizes["time"] == 2


@pytest.mark.parametrize("where, match", [("folder", "is a folder"), ("missing/run.nc", "does not exist"),
                                          (3.5, "must be a file path")])
def test_bad_paths_are_named(where, match, tmp_path):
    path = where if not isinstance(where, str) else tmp_path / where if where != "folder" else tmp_path
    with pytest.raises(ValueError, match=f"path: .*{match}"):
        Recorder(_flow(), interval=1.0, path=path)


@pytest.mark.parametrize("streamed", [True, False])
def test_erodible_depth_is_recorded_only_when_the_component_entrains(streamed, tmp_path):
    for entrain in (False, True):
        flow = _flow(entrain=entrain)
        path = tmp_path / f"run{entrain}.nc" if streamed else None
        recorder = Recorder(flow, interval=0.5, path=path)
        recorder.run(1.0)
        with recorder.to_dataset() as ds:
            assert ("avalanche__erodible_depth" in ds) is entrain
            if entrain:
                left = flow.grid.at_node["avalanche__erodible_depth"].reshape(flow.grid.shape)
                np.testing.assert_array_equal(ds["avalanche__erodible_depth"].values, left)
                assert left[2, 5] < 0.2  # some was taken up
        if streamed:
            with netCDF4.Dataset(path) as nc:
                assert ("avalanche__erodible_depth" in nc.variables) is entrain


def test_recording_goes_on_after_to_dataset_and_by_hand_then_close(tmp_path):
    flow = _flow()
    recorder = Recorder(flow, interval=0.5, path=tmp_path / "run.nc")
    recorder.run(1.0)
    first = recorder.to_dataset()  # held open by the caller while the recording goes on
    assert first.sizes["time"] == 3
    recorder.run(1.0)
    with recorder.to_dataset() as second:
        assert second.sizes["time"] == 5
    first.close()
    with recorder:  # records by hand, then the file is finished on leaving the block
        for _ in range(2):
            flow.run_one_step(0.25)
            recorder.record()
    with xr.open_dataset(recorder.path) as ds:
        np.testing.assert_allclose(ds["time"].values, [0.0, 0.5, 1.0, 1.5, 2.0, 2.25, 2.5], atol=1e-12)
        assert ds.sizes["log_time"] == 7
        np.testing.assert_array_equal(ds["avalanche__deposit_depth"].values.ravel(),
                                      flow.grid.at_node["avalanche__flow_depth"])
        np.testing.assert_array_equal(ds["avalanche__max_speed"].values.ravel(),
                                      flow.grid.at_node["avalanche__max_speed"])


def test_to_netcdf_of_a_streamed_recording_copies_its_file(tmp_path):
    recorder = Recorder(_flow(), interval=0.5, path=tmp_path / "run.nc")
    recorder.run(1.0)
    assert recorder.to_netcdf(recorder.path) == recorder.path  # its own file: nothing to do
    copy = recorder.to_netcdf(tmp_path / "copy.nc")
    with xr.open_dataset(copy) as a, recorder.to_dataset() as b:
        xr.testing.assert_identical(a.load(), b.load())


class _Breaks:
    """A progress stream that fails on its first line, as an interrupted run would."""

    def write(self, text):
        raise KeyboardInterrupt

    def flush(self):
        pass


def test_an_interrupted_run_leaves_a_readable_file_with_the_records_taken(tmp_path):
    flow = _flow()
    recorder = Recorder(flow, interval=0.1, path=tmp_path / "run.nc")
    with pytest.raises(KeyboardInterrupt):
        recorder.run(2.0, progress=_Breaks())  # the first line is due at 0.2 s, after the record at 0.1 s
    with xr.open_dataset(recorder.path) as ds:
        np.testing.assert_allclose(ds["time"].values, recorder.times)
        assert ds.sizes["time"] >= 2 and "stop_reason" not in ds.attrs
        np.testing.assert_array_equal(ds["avalanche__deposit_depth"].values, ds["avalanche__flow_depth"].values[-1])


def test_a_long_grid_is_chunked_in_tiles_of_at_most_512_nodes_a_side(tmp_path):
    grid, s = inclined_strip(1.0, 35.0, -550.0, 547.0, rows=5)
    set_release(grid, np.where(s < -540.0, 1.0, 0.0))
    assert grid.shape == (5, 1100)
    recorder = Recorder(AvalancheFlow(grid, basal_friction_angle=25.0), interval=0.5, path=tmp_path / "run.nc")
    recorder.run(1.0)
    with netCDF4.Dataset(recorder.path) as nc:
        assert nc["avalanche__flow_depth"].chunking() == [1, 5, 367]  # 1100 columns in 3 near-equal tiles
        u = grid.at_node["avalanche__x_velocity"].reshape(5, 1100)
        np.testing.assert_array_equal(nc["avalanche__x_velocity"][-1], u)


KILLED = textwrap.dedent('''
    import sys
    sys.path.insert(0, sys.argv[2])
    from test_recorder_stream import _flow
    from landlab_avalanche.io import Recorder
    flow = _flow()
    recorder = Recorder(flow, interval=0.05, path=sys.argv[1])
    print(len(recorder.times), flush=True)
    while True:  # until killed
        flow.run_one_step(0.05)
        recorder.record()
        print(len(recorder.times), flush=True)  # after record() returned: that record is on disk
''')


def test_a_sigkill_loses_at_most_the_snapshot_being_written(tmp_path):
    """A child recording without end is killed by SIGKILL once it said 20 records were taken; its file opens."""
    import signal

    path = tmp_path / "run.nc"
    child = subprocess.Popen([sys.executable, "-c", KILLED, str(path), os.path.dirname(__file__)],
                             stdout=subprocess.PIPE, text=True)
    try:
        for line in child.stdout:
            if int(line) >= 20:
                break
        child.send_signal(signal.SIGKILL)
        said = int(line)
        for line in child.stdout:  # what it said until the kill landed
            said = int(line)
    finally:
        child.kill()
        child.wait()
    assert child.returncode == -signal.SIGKILL
    # the reference: the same steps in this process, in memory
    flow = _flow()
    memory = Recorder(flow, interval=0.05)
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    n = ds.sizes["time"]
    assert n >= said >= 20  # every record the child had finished is in the file
    for _ in range(n - 1):
        flow.run_one_step(0.05)
        memory.record()
    reference = memory.to_dataset()
    complete = np.isfinite(ds["time"].values)  # a record being written when the kill landed has no time yet
    assert np.count_nonzero(~complete) <= 1 and complete[:said].all()
    for name in (*SNAPSHOT, "time"):
        np.testing.assert_array_equal(ds[name].values[complete], reference[name].values[complete], err_msg=name)
    rows = np.isfinite(ds["log_time"].values)
    assert rows[:said].all()
    np.testing.assert_array_equal(ds["volume"].values[rows], reference["volume"].values[:rows.sum()])
