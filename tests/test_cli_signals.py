"""``landlab-avalanche run`` stopped by real signals: SIGTERM and SIGINT end it cleanly, SIGKILL loses at most a
snapshot, ``--resume`` continues to results bit-identical to a run never stopped; the checks made before any step."""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr
from builders import write_polygon

from landlab_avalanche.cli import main
from landlab_avalanche.examples import inclined_plane_to_flat
from landlab_avalanche.fields import FLOW_DEPTH, MAX_FLOW_DEPTH, MAX_PRESSURE, MAX_SPEED, X_VELOCITY, Y_VELOCITY
from landlab_avalanche.io import load_dem, write_raster

INTERVAL = 1.0
RASTERS = {"max_flow_depth_m": MAX_FLOW_DEPTH, "max_speed_m_per_s": MAX_SPEED}


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """A 10 m plane-to-flat DEM with a 2 m release: 40 s of flow, 40 snapshots and checkpoints take about 1.5 s of wall time."""
    folder = tmp_path_factory.mktemp("inputs")
    grid = inclined_plane_to_flat(cell_size=10.0, slope_length=300.0, runout_length=200.0, width=200.0)
    dem = write_raster(grid, "topographic__elevation", folder / "dem.asc")
    release = write_polygon(folder, 45.0, 95.0, 75.0, 125.0, 2.0)
    return dem, release


def _args(inputs, out, *extra):
    return ["run", str(inputs[0]), str(inputs[1]), "--out", str(out), "--max-time", "40", "--stop-fraction", "0",
            "--output-interval", str(INTERVAL), "--no-progress", *extra]


@pytest.fixture(scope="module")
def reference(inputs, tmp_path_factory):
    """The run never stopped: its run.nc loaded, and its output directory."""
    out = tmp_path_factory.mktemp("reference")
    assert main(_args(inputs, out)) == 0
    assert not (out / "checkpoint.nc").exists()  # a run that ended by itself leaves none
    with xr.open_dataset(out / "run.nc") as ds:
        return ds.load(), out


def _start(inputs, out):
    """The run in a child process, once it has written its first checkpoint (it then runs for seconds more)."""
    child = subprocess.Popen([sys.executable, "-m", "landlab_avalanche", *_args(inputs, out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60.0
    while not (out / "checkpoint.nc").exists():
        assert child.poll() is None, child.communicate()
        assert time.monotonic() < deadline, "no checkpoint within 60 s"
        time.sleep(0.02)
    return child


def _assert_rasters_hold_the_peaks(out, ds):
    for name, field in RASTERS.items():
        raster = load_dem(out / f"{name}.asc", name="v")
        np.testing.assert_array_equal(raster.at_node["v"].reshape(raster.shape), ds[field].values, err_msg=name)
    pressure = load_dem(out / "max_pressure_kpa.asc", name="p")
    np.testing.assert_allclose(pressure.at_node["p"].reshape(pressure.shape), ds[MAX_PRESSURE].values / 1e3,
                               rtol=1e-12)


def _assert_resumes_to_the_reference(inputs, out, reference):
    assert main(_args(inputs, out, "--resume")) == 0
    ref, ref_out = reference
    with xr.open_dataset(out / "run.nc") as ds:
        xr.testing.assert_identical(ds.load(), ref)  # every snapshot, the mass log, the peaks, the deposit
    for name in (*RASTERS, "max_pressure_kpa", "arrival_time_s"):
        assert (out / f"{name}.asc").read_bytes() == (ref_out / f"{name}.asc").read_bytes(), name
    assert not (out / "checkpoint.nc").exists()


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_ends_the_run_with_one_line_its_files_written_and_resume_finishes_it(
        inputs, reference, tmp_path, capsys, sig, status):
    out = tmp_path / "out"
    child = _start(inputs, out)
    child.send_signal(sig)
    stdout, stderr = child.communicate(timeout=60)
    assert child.returncode == status
    assert stdout == ""
    lines = stderr.splitlines()
    assert len(lines) == 1 and f"stopped by {signal.Signals(sig).name} at " in lines[0], stderr
    assert "--resume" in lines[0]
    ref = reference[0]
    with xr.open_dataset(out / "run.nc") as ds:
        ds = ds.load()
    assert ds.attrs["stop_reason"] == "interrupted"
    n = ds.sizes["time"]
    t_stop = float(ds["time"][-1])
    assert f"at {t_stop:.2f} s of model time" in lines[0] and f"wrote {n} snapshots" in lines[0]
    # every snapshot taken: those on the output times up to the stop, then the state at the stop
    regular = ds["time"].values[:-1]
    np.testing.assert_array_equal(regular, ref["time"].values[:n - 1])
    assert regular[-1] < t_stop <= regular[-1] + INTERVAL and t_stop < 40.0
    for name in (FLOW_DEPTH, X_VELOCITY, Y_VELOCITY):  # the same as the run never stopped, to the bit
        np.testing.assert_array_equal(ds[name].values[:n - 1], ref[name].values[:n - 1], err_msg=name)
    np.testing.assert_array_equal(ds["avalanche__deposit_depth"].values, ds[FLOW_DEPTH].values[-1])
    released = float(ds["volume"][0])
    assert float(ds["log_time"][-1]) == t_stop
    assert abs(float(ds["volume"][-1] + ds["volume_out"][-1]) - released) <= 1e-12 * released
    _assert_rasters_hold_the_peaks(out, ds)
    assert "This run: interrupted at" in (out / "config_used.toml").read_text()
    capsys.readouterr()
    _assert_resumes_to_the_reference(inputs, out, reference)


def test_after_sigkill_the_file_holds_all_but_the_last_snapshot_and_resume_is_bit_identical(
        inputs, reference, tmp_path):
    from landlab_avalanche.io import read_run_state

    out = tmp_path / "out"
    child = _start(inputs, out)
    records = read_run_state(out / "checkpoint.nc")["recorder"]["records"]
    while read_run_state(out / "checkpoint.nc")["recorder"]["records"] < records + 4:  # a few snapshots on
        assert child.poll() is None
        time.sleep(0.02)
    child.send_signal(signal.SIGKILL)
    child.communicate(timeout=60)
    assert child.returncode == -signal.SIGKILL
    # the checkpoint is written after its snapshot was synced: it counts the snapshots taken, but the last
    checked = read_run_state(out / "checkpoint.nc")["recorder"]["records"]
    ref = reference[0]
    with xr.open_dataset(out / "run.nc") as ds:
        ds = ds.load()
    complete = np.isfinite(ds["time"].values)
    assert np.count_nonzero(~complete) <= 1 and complete[:checked].all() and ds.sizes["time"] <= checked + 2
    n = int(complete.sum())
    assert n >= checked >= records + 4
    np.testing.assert_array_equal(ds["time"].values[:n], ref["time"].values[:n])
    np.testing.assert_array_equal(ds[FLOW_DEPTH].values[:n], ref[FLOW_DEPTH].values[:n])
    _assert_resumes_to_the_reference(inputs, out, reference)


def test_resume_without_a_checkpoint_starts_again_and_refuses_another_configuration(inputs, reference, tmp_path,
                                                                                    capsys):
    out = tmp_path / "out"
    _assert_resumes_to_the_reference(inputs, out, reference)  # nothing to resume: the whole run
    child = _start(inputs, out)
    child.send_signal(signal.SIGTERM)
    child.communicate(timeout=60)
    assert main(_args(inputs, out, "--resume", "--density", "300")) == 1
    err = capsys.readouterr().err
    assert "run.resume: physics.density is 300.0 but the stopped run had 2000.0" in err, err
    assert (out / "checkpoint.nc").exists()  # left for the resume with the right configuration


# ----------------------------------------------------------------------------- the checks before any step
@pytest.fixture
def no_step(monkeypatch):
    """Any sub-step fails the test: the checks must come before the simulation."""
    from landlab_avalanche import AvalancheFlow

    def step(self, *args, **kwargs):
        raise AssertionError("a sub-step was taken before the checks")

    monkeypatch.setattr(AvalancheFlow, "_substep", step)


def test_a_bad_format_and_an_unwritable_directory_are_found_before_the_dem_is_loaded(
        inputs, tmp_path, capsys, no_step, monkeypatch):
    from landlab import RasterModelGrid

    import landlab_avalanche.config as config

    def never(*args, **kwargs):
        raise AssertionError("the flow was built before the checks")

    monkeypatch.setattr(config, "build_flow", never)
    grid = RasterModelGrid((20, 30), xy_spacing=(10.0, 8.0))
    grid.add_field("topographic__elevation", 300.0 - 0.7 * grid.x_of_node, at="node")
    rectangles = write_raster(grid, "topographic__elevation", tmp_path / "dem.tif")
    assert main(["run", str(rectangles), str(inputs[1]), "--format", "asc", "--out", str(tmp_path / "o")]) == 1
    assert "output.format: ESRI ASCII needs square cells (the DEM has dx=10, dy=8 m); use tif" in capsys.readouterr().err
    (tmp_path / "a_file").write_text("")
    assert main(_args(inputs, tmp_path / "a_file" / "out")) == 1
    err = capsys.readouterr().err
    assert err.startswith("landlab-avalanche: error: output.directory: cannot write in ") and err.count("\n") == 1


def test_a_release_off_the_dem_is_refused_before_any_step(inputs, tmp_path, capsys, no_step):
    release = write_polygon(tmp_path, 5000.0, 5100.0, 5000.0, 5100.0, 1.0)
    assert main(["run", str(inputs[0]), str(release), "--out", str(tmp_path / "o"), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "release.polygons: polygon 0 of" in err and "lies wholly outside the DEM" in err and err.count("\n") == 1
    assert not (tmp_path / "o" / "run.nc").exists()


def test_too_little_disk_for_the_planned_snapshots_is_a_warning_before_any_step(inputs, tmp_path, capsys,
                                                                               monkeypatch):
    import shutil
    from collections import namedtuple

    from landlab_avalanche import AvalancheFlow

    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(10**6, 0, 10**5))  # 0.1 MB free
    steps = []
    real = AvalancheFlow._substep

    def step(self, *args, **kwargs):
        steps.append(capsys.readouterr().err)  # what was said before the first step
        return real(self, *args, **kwargs)

    monkeypatch.setattr(AvalancheFlow, "_substep", step)
    args = _args(inputs, tmp_path / "out")
    args[args.index("--max-time") + 1] = "1"
    assert main(args) == 0
    nodes = 21 * 57
    need = (int(1 / INTERVAL) + 2) * 3 * 8 * nodes + 2 * 24 * 8 * nodes  # 3 snapshots of h, u, v and a checkpoint
    assert steps[0].splitlines() == [
        f"landlab-avalanche: warning: output.directory: {need / 1e6:.0f} MB may be needed for the 3 snapshots planned "
        f"(max_time / output_interval, uncompressed) but only 0 MB are free in {tmp_path / 'out'}"]


@pytest.mark.parametrize("bad", [-1, 1.5, True, "2"])
def test_a_bad_checkpoint_interval_is_named(inputs, bad):
    from landlab_avalanche.config import check_config

    raw = {"dem": {"path": str(inputs[0])}, "release": {"polygons": str(inputs[1])}, "run": {"checkpoint_every": bad}}
    with pytest.raises(ValueError, match=r"^run.checkpoint_every: must be an integer >= 0, got "):
        check_config(raw)
    assert check_config({**raw, "run": {"checkpoint_every": 0}})["run"] == {
        "max_time": 300.0, "stop_fraction": 0.01, "output_interval": 5.0, "checkpoint_every": 0, "resume": False}
