"""Ensembles: the [vary] table, members run serially and on a two-worker dask cluster, a killed worker, the maps."""
import math
import os
import tomllib

import numpy as np
import pytest
import shapefile
import xarray as xr
from landlab import RasterModelGrid

from landlab_avalanche import ensemble
from landlab_avalanche.cli import main
from landlab_avalanche.runs import RUNOUT_THRESHOLD
from landlab_avalanche.config import check_config, dump_config
from landlab_avalanche.io import write_raster

CELL = 5.0
SLOPE = 35.0
#: 12 members: 3 Voellmy mu x 4 seeded truncated-normal release thicknesses
VARY = {
    "voellmy_mu": [0.15, 0.25, 0.35],
    "release_thickness": {"distribution": "truncated_normal", "mean": 1.0, "std": 0.3, "low": 0.3, "high": 2.0},
    "members": 4,
    "seed": 7,
}


def _files(directory):
    """A 35 deg plane onto flat ground (x >= 150 m), 40 x 60 nodes of 5 m, and a 6 x 11 node polygon release."""
    grid = RasterModelGrid((40, 60), xy_spacing=CELL)
    z = 500.0 + math.tan(math.radians(SLOPE)) * np.maximum(150.0 - grid.x_of_node, 0.0)
    grid.add_field("topographic__elevation", z, at="node")
    write_raster(grid, "topographic__elevation", directory / "dem.asc")
    with shapefile.Writer(str(directory / "release.shp"), shapeType=shapefile.POLYGON) as w:
        w.field("thickness", "N", decimal=3)
        w.poly([[(22.0, 72.0), (22.0, 123.0), (48.0, 123.0), (48.0, 72.0), (22.0, 72.0)]])
        w.record(1.0)


def _raw(directory):
    return {
        "dem": {"path": "dem.asc"},
        "release": {"polygons": "release.shp"},
        "physics": {"basal_friction": "voellmy"},
        "run": {"max_time": 60.0},
        "output": {"directory": "out"},
    }


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    """(config, members, directory) of the 12-member ensemble."""
    directory = tmp_path_factory.mktemp("ensemble")
    _files(directory)
    config = check_config(_raw(directory), base=str(directory))
    return config, ensemble.members_of(VARY, config), directory


@pytest.fixture(scope="module")
def serial(case):
    config, members, _ = case
    return ensemble.run_ensemble(config, members, scheduler="serial")


def _cluster(**kwargs):
    distributed = pytest.importorskip("distributed")
    return distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                    dashboard_address="127.0.0.1:0", scheduler_kwargs={"dashboard": False},
                                    env={"OMP_NUM_THREADS": "1"}, **kwargs)  # on the loopback only, as the command's


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    with _cluster() as cluster, distributed.Client(cluster) as c:
        yield c


def _without_times(ds):
    """The dataset without what depends on the machine's speed (wall times)."""
    ds = ds.drop_vars("wall_time")
    ds.attrs.pop("ensemble_wall_time")
    return ds


# ------------------------------------------------------------------ the [vary] table

CONFIG = {"physics": {"voellmy_mu": 0.155, "voellmy_xi": 4000.0, "yield_criterion": "matsuoka_nakai",
                      "curvature": False},
          "release": {"polygons": "r.shp", "raster": None}}


def test_lists_and_ranges_combine_as_a_product_or_a_zip():
    vary = {"voellmy_mu": [0.1, 0.2, 0.3], "voellmy_xi": {"range": [1000, 4000], "count": 4},
            "yield_criterion": ["matsuoka_nakai", "drucker_prager"]}
    members = ensemble.members_of(vary, CONFIG)
    assert len(members) == 3 * 4 * 2
    expected = {(mu, xi, c) for mu in (0.1, 0.2, 0.3) for xi in (1000.0, 2000.0, 3000.0, 4000.0)
                for c in ("matsuoka_nakai", "drucker_prager")}
    assert {(m["voellmy_mu"], m["voellmy_xi"], m["yield_criterion"]) for m in members} == expected
    zipped = ensemble.members_of({"voellmy_mu": [0.1, 0.2], "curvature": [True, False], "combine": "zip"}, CONFIG)
    assert zipped == [{"voellmy_mu": 0.1, "curvature": True}, {"voellmy_mu": 0.2, "curvature": False}]


def test_random_draws_follow_their_distributions_and_repeat_with_the_seed():
    n = 4000
    vary = {"voellmy_mu": {"distribution": "uniform", "low": 0.1, "high": 0.3},
            "voellmy_xi": {"distribution": "normal", "mean": 2000.0, "std": 300.0},
            "release_thickness": {"distribution": "truncated_normal", "mean": 1.0, "std": 0.5, "low": 0.5,
                                  "high": 2.0},
            "members": n, "seed": 3}
    members = ensemble.members_of(vary, CONFIG)
    assert members == ensemble.members_of(vary, CONFIG)
    assert members != ensemble.members_of({**vary, "seed": 4}, CONFIG)
    mu = np.array([m["voellmy_mu"] for m in members])
    xi = np.array([m["voellmy_xi"] for m in members])
    h = np.array([m["release_thickness"] for m in members])
    assert mu.min() >= 0.1 and mu.max() <= 0.3
    assert abs(mu.mean() - 0.2) < 4 * 0.2 / math.sqrt(12 * n)  # uniform: std (high - low) / sqrt(12)
    assert abs(xi.mean() - 2000.0) < 4 * 300.0 / math.sqrt(n) and abs(xi.std() - 300.0) < 0.05 * 300.0
    assert h.min() >= 0.5 and h.max() <= 2.0
    # the mean of a normal N(1, 0.5) truncated to [0.5, 2]: mu + sigma (phi(a) - phi(b)) / (Phi(b) - Phi(a))
    a, b = -1.0, 2.0
    phi = [math.exp(-t * t / 2) / math.sqrt(2 * math.pi) for t in (a, b)]
    mass = 0.5 * (math.erf(b / math.sqrt(2)) - math.erf(a / math.sqrt(2)))
    assert abs(h.mean() - (1.0 + 0.5 * (phi[0] - phi[1]) / mass)) < 4 * 0.5 / math.sqrt(n)


def test_draws_repeat_each_combination_of_the_lists():
    vary = {"voellmy_mu": [0.1, 0.2], "voellmy_xi": {"distribution": "uniform", "low": 1000, "high": 2000},
            "members": 3, "seed": 0}
    members = ensemble.members_of(vary, CONFIG)
    assert [m["voellmy_mu"] for m in members] == [0.1, 0.1, 0.1, 0.2, 0.2, 0.2]
    assert len({m["voellmy_xi"] for m in members}) == 6


@pytest.mark.parametrize("vary, message", [
    ({"voellmy_muu": [0.1]}, "vary.voellmy_muu: unknown parameter; did you mean voellmy_mu?"),
    ({"voellmy_mu": ["0.1"]}, "vary.voellmy_mu: values must be numbers, got the string '0.1'"),
    ({"voellmy_mu": []}, "vary.voellmy_mu: an empty list"),
    ({"voellmy_mu": {"range": [0.1, 0.2]}}, "vary.voellmy_mu.count: must be an integer >= 2"),
    ({"voellmy_mu": [0.1, 0.2], "voellmy_xi": [1.0], "combine": "zip"}, "needs lists and ranges of one length"),
    ({"voellmy_mu": [0.1], "combine": "outer"}, "vary.combine: must be one of product, zip"),
    ({"voellmy_mu": {"distribution": "beta", "a": 1}}, "vary.voellmy_mu.distribution: must be one of uniform"),
    ({"voellmy_mu": {"distribution": "normal", "mean": 0.2}, "members": 3, "seed": 1}, "vary.voellmy_mu.std: missing"),
    ({"voellmy_mu": {"distribution": "normal", "mean": 0.2, "std": 0.1}, "members": 3}, "vary.seed: needed"),
    ({"voellmy_mu": {"distribution": "truncated_normal", "mean": 0.0, "std": 0.1, "low": 1.0, "high": 2.0},
      "members": 3, "seed": 1}, "holds only"),
    ({"voellmy_mu": [0.1], "seed": 1}, "vary.seed: only with a distribution"),
    ({"yield_criterion": {"range": [1, 2], "count": 2}}, "a range needs a numeric parameter"),
])
def test_bad_vary_tables_are_refused_naming_the_key(vary, message):
    with pytest.raises(ValueError, match=None) as error:
        ensemble.members_of(vary, CONFIG)
    assert message in str(error.value)


def test_the_release_thickness_of_a_raster_cannot_vary():
    with pytest.raises(ValueError, match="vary.release_thickness: a thickness raster gives its own thickness"):
        ensemble.members_of({"release_thickness": [1.0]}, {**CONFIG, "release": {"raster": "h.asc"}})


# ------------------------------------------------------------------ maps against independent runs

def _run_alone(config, parameters):
    """(peak depth, peak pressure, runout) of one member, built here from the package's pieces, not the ensemble's."""
    from landlab_avalanche import AvalancheFlow
    from landlab_avalanche.io import load_dem, release_from_polygons

    grid = load_dem(config["dem"]["path"])
    physics = {**config["physics"], **{k: v for k, v in parameters.items() if k != "release_thickness"}}
    release_from_polygons(grid, config["release"]["polygons"], thickness=parameters["release_thickness"])
    h0 = grid.at_node["avalanche__flow_depth"].copy()
    flow = AvalancheFlow(grid, **physics)
    flow.run_until_stopped(config["run"]["max_time"], kinetic_energy_fraction=config["run"]["stop_fraction"])
    depth = grid.at_node["avalanche__max_flow_depth"]
    z = grid.at_node["topographic__elevation"]
    released = h0 >= RUNOUT_THRESHOLD
    top = np.flatnonzero(released)[np.argmax(z[released])]
    reached = depth >= RUNOUT_THRESHOLD
    far = np.hypot(grid.x_of_node[reached] - grid.x_of_node[top], grid.y_of_node[reached] - grid.y_of_node[top])
    return depth.reshape(grid.shape), grid.at_node["avalanche__max_pressure"].reshape(grid.shape), far.max()


def test_serial_maps_are_the_fractions_of_members_run_alone(case, serial):
    """Each member run alone: the fraction of them reaching each cell (and exceeding each pressure), the
    median peak depth and each one's runout are the ensemble's."""
    config, members, _ = case
    runs = [_run_alone(config, parameters) for parameters in members]
    depths = np.array([r[0] for r in runs])
    pressures = np.array([r[1] for r in runs])
    reached = depths >= RUNOUT_THRESHOLD
    np.testing.assert_array_equal(serial["reach_probability"].values, reached.mean(axis=0))
    assert 0 < np.count_nonzero((serial["reach_probability"] > 0) & (serial["reach_probability"] < 1))
    for k, p in enumerate(serial["pressure_threshold"].values):
        np.testing.assert_array_equal(serial["pressure_exceedance_probability"].values[k],
                                      ((pressures >= 1e3 * p) & reached).mean(axis=0))
    np.testing.assert_allclose(serial["max_flow_depth_percentile"].sel(percentile=50.0).values,
                               np.median(depths, axis=0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(serial["runout_length"].values, [r[2] for r in runs], rtol=0, atol=1e-9)
    for key in ("voellmy_mu", "release_thickness"):
        assert serial[f"parameter_{key}"].values.tolist() == [m[key] for m in members]
    assert np.all(np.abs(serial["volume_balance_error"].values) < 1e-10)
    assert len(set(serial["parameter_release_thickness"].values)) == 12


def test_the_dataset_has_cf_attributes_and_the_dem_coordinates(case, serial, tmp_path):
    config, _, directory = case
    path = ensemble.write_netcdf(serial, tmp_path / "e.nc")
    with xr.open_dataset(path) as ds:
        assert ds.attrs["Conventions"].startswith("CF-")
        np.testing.assert_array_equal(ds["x"].values, np.arange(60) * CELL)
        np.testing.assert_array_equal(ds["y"].values, np.arange(40) * CELL)
        assert ds["x"].attrs["standard_name"] == "projection_x_coordinate"
        assert ds["reach_probability"].attrs["units"] == "1"
        assert ds["max_speed_percentile"].attrs["units"] == "m s-1"
        assert ds["pressure_threshold"].attrs["units"] == "kPa"
        assert ds["parameter_release_thickness"].attrs["units"] == "m"
        assert list(ds["error"].values) == [""] * 12
        xr.testing.assert_allclose(ds["reach_probability"], serial["reach_probability"])


# ------------------------------------------------------------------ dask

def test_a_two_worker_cluster_gives_the_serial_result(case, serial, client):
    config, members, _ = case
    assert client.run(lambda: os.environ.get("OMP_NUM_THREADS")) == {w: "1" for w in client.scheduler_info()["workers"]}
    ds = ensemble.run_ensemble(config, members, scheduler=client)
    xr.testing.assert_identical(_without_times(ds), _without_times(serial))


def test_the_command_on_a_running_scheduler_by_its_address(case, serial, client, tmp_path, capsys):
    config, members, directory = case
    toml = tmp_path / "e.toml"
    raw = _raw(directory)
    raw["dem"]["path"] = str(directory / "dem.asc")
    raw["release"]["polygons"] = str(directory / "release.shp")
    raw["output"]["directory"] = str(directory / "out")
    lines = [f"{k} = {v!r}" for k, v in VARY.items() if not isinstance(v, dict)]
    lines.append('release_thickness = { distribution = "truncated_normal", mean = 1.0, std = 0.3, low = 0.3, '
                 'high = 2.0 }')
    toml.write_text(dump_config(raw) + "\n[vary]\n" + "\n".join(lines) + "\n")
    address = client.scheduler.address
    assert main(["ensemble", str(toml), "--scheduler", address, "--out", str(tmp_path / "e.nc")]) == 0
    assert "12 members (0 failed)" in capsys.readouterr().out
    with xr.open_dataset(tmp_path / "e.nc") as ds:
        np.testing.assert_array_equal(ds["reach_probability"].values, serial["reach_probability"].values)
        np.testing.assert_array_equal(ds["parameter_release_thickness"].values,
                                      serial["parameter_release_thickness"].values)
        assert check_config(tomllib.loads(ds.attrs["run_configuration"])) == config


def test_a_failing_member_is_reported_and_the_others_still_count(case, client):
    config, _, _ = case
    members = [{"voellmy_mu": 0.2}, {"voellmy_mu": -0.1}, {"voellmy_mu": 0.3}]
    with pytest.warns(UserWarning, match=r"member 1 \(voellmy_mu = -0.1\) failed: ValueError: voellmy_mu"):
        ds = ensemble.run_ensemble(config, members, scheduler=client)
    assert ds.attrs["members_failed"] == 1
    assert ds["error"].values[0] == "" and "voellmy_mu" in ds["error"].values[1]
    assert math.isnan(ds["runout_length"].values[1])
    good = ensemble.run_ensemble(config, [members[0], members[2]], scheduler="serial")
    np.testing.assert_array_equal(ds["reach_probability"].values, good["reach_probability"].values)


def test_a_killed_worker_is_replaced_and_the_results_are_complete(case, serial, tmp_path):
    """A worker plugin SIGKILLs its worker process when the first member starts executing there: the
    nanny starts a new worker, the scheduler runs the member again, and the result is the serial one."""
    distributed = pytest.importorskip("distributed")
    config, members, _ = case
    marker = str(tmp_path / "killed")

    class KillOnce(distributed.WorkerPlugin):  # defined here: pickled by value to the workers
        def __init__(self, marker):
            self.marker = marker

        def transition(self, key, start, finish, **kwargs):
            if finish == "executing" and "avalanche-member" in str(key):
                try:
                    fd = os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
                except FileExistsError:
                    return
                os.write(fd, f"{key} {os.getpid()}".encode())
                os.close(fd)
                import signal

                os.kill(os.getpid(), signal.SIGKILL)

    with _cluster() as cluster, distributed.Client(cluster) as c:
        before = set(c.run(os.getpid).values())
        c.register_plugin(KillOnce(marker))
        ds = ensemble.run_ensemble(config, members, scheduler=c)
        after = set(c.run(os.getpid).values())
    key, pid = open(marker).read().split()
    assert int(pid) in before and int(pid) not in after  # that worker process died and was replaced
    assert ds.attrs["members_failed"] == 0 and list(ds["error"].values) == [""] * len(members)
    xr.testing.assert_identical(_without_times(ds), _without_times(serial))


def test_without_dask_the_error_names_the_extra(case, monkeypatch):
    config, members, _ = case
    monkeypatch.setitem(__import__("sys").modules, "distributed", None)
    with pytest.raises(ValueError, match=r"pip install 'landlab_avalanche\[ensemble\]'.*scheduler=\"serial\""):
        ensemble.run_ensemble(config, members[:1], scheduler="local")


# ------------------------------------------------------------------ the command

def test_the_ensemble_command_writes_the_maps(tmp_path, capsys, case):
    _files(tmp_path)
    raw = _raw(tmp_path)
    text = dump_config(raw) + "\n[vary]\nvoellmy_mu = [0.2, 0.3]\nrelease_thickness = { range = [0.8, 1.2], count = 2 }\n"
    (tmp_path / "e.toml").write_text(text)
    status = main(["ensemble", str(tmp_path / "e.toml"), "--scheduler", "serial", "--pressure-thresholds", "1",
                   "--plot", "p.png"])
    out = capsys.readouterr().out
    assert status == 0, out
    assert "4 members (0 failed)" in out
    with xr.open_dataset(tmp_path / "out" / "ensemble.nc") as ds:
        assert ds["pressure_threshold"].values.tolist() == [1.0]
        assert ds["parameter_release_thickness"].values.tolist() == [0.8, 1.2, 0.8, 1.2]
    assert (tmp_path / "out" / "p.png").stat().st_size > 0
    (tmp_path / "bad.toml").write_text(dump_config(raw) + "\n[vary]\nvoellmy_mu = \"0.2\"\n")
    assert main(["ensemble", str(tmp_path / "bad.toml"), "--scheduler", "serial"]) == 1
    assert "vary.voellmy_mu: must be a list of values" in capsys.readouterr().err


def test_the_command_on_its_own_local_cluster(tmp_path, capsys, serial, case):
    """The default scheduler: a LocalCluster started and closed by the command (one worker here)."""
    _files(tmp_path)
    raw = _raw(tmp_path)
    (tmp_path / "e.toml").write_text(dump_config(raw) + "\n[vary]\nvoellmy_mu = [0.25, 0.35]\n")
    assert main(["ensemble", str(tmp_path / "e.toml"), "--workers", "1", "--out", str(tmp_path / "e.nc")]) == 0
    assert "2 members (0 failed)" in capsys.readouterr().out
    config, _, _ = case
    alone = ensemble.run_ensemble(config, [{"voellmy_mu": 0.25}, {"voellmy_mu": 0.35}], scheduler="serial")
    with xr.open_dataset(tmp_path / "e.nc") as ds:
        np.testing.assert_array_equal(ds["reach_probability"].values, alone["reach_probability"].values)


def test_a_scheduler_that_is_no_address_is_refused(case):
    pytest.importorskip("distributed")
    config, members, _ = case
    with pytest.raises(ValueError, match="scheduler: must be \"local\", \"serial\", the address"):
        ensemble.run_ensemble(config, members[:1], scheduler="lcoal")


def test_the_progress_counts_the_members_and_the_failures(case):
    import io

    config, _, _ = case
    out = io.StringIO()
    with pytest.warns(UserWarning, match="member 1"):
        ensemble.run_ensemble(config, [{"voellmy_mu": 0.3}, {"voellmy_mu": -1.0}], scheduler="serial", progress=out)
    lines = out.getvalue().splitlines()
    assert [line[:line.index(", wall")] for line in lines] == ["members 1 / 2 done", "members 2 / 2 done, 1 failed"]
    assert "\r" not in out.getvalue() and "\x1b" not in out.getvalue()
    with pytest.raises(ValueError, match="progress: must be True, False or a text stream"):
        ensemble.run_ensemble(config, [{"voellmy_mu": 0.3}], scheduler="serial", progress="yes")


def test_the_maps_do_not_depend_on_the_order_members_finish(case, serial):
    config, members, _ = case
    results = [ensemble.run_member(config, m, RUNOUT_THRESHOLD) for m in members]
    in_order = ensemble.aggregate(config, members, results, RUNOUT_THRESHOLD)
    order = np.random.default_rng(0).permutation(len(members))
    tally = ensemble._Tally(len(members), RUNOUT_THRESHOLD, ensemble.PRESSURE_THRESHOLDS, ensemble.PERCENTILES)
    for index in order:  # as they might arrive from the workers
        tally.add(int(index), results[index])
    shuffled = ensemble._dataset(config, members, tally)
    xr.testing.assert_identical(shuffled, in_order)
    xr.testing.assert_identical(in_order.drop_vars("wall_time"), _without_times(serial))
    # without percentiles: the same probabilities, no percentile maps
    lean = ensemble.aggregate(config, members, results, RUNOUT_THRESHOLD, percentiles=())
    assert "max_flow_depth_percentile" not in lean and "percentile" not in lean.coords
    xr.testing.assert_identical(lean["pressure_exceedance_probability"], in_order["pressure_exceedance_probability"])


def test_a_sigterm_keeps_the_finished_members_and_the_maps_say_how_many(tmp_path):
    """A serial ensemble in a child, SIGTERM once two members are done: exit 143, the maps of those finished."""
    import signal
    import subprocess
    import sys

    _files(tmp_path)
    mus = [0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5]
    (tmp_path / "e.toml").write_text(dump_config(_raw(tmp_path)) + f"\n[vary]\nvoellmy_mu = {mus}\n")
    child = subprocess.Popen([sys.executable, "-m", "landlab_avalanche", "ensemble", str(tmp_path / "e.toml"),
                              "--scheduler", "serial", "--progress"], stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        for line in child.stderr:  # a line per member done (8 members: every 12.5 %)
            lines.append(line)
            if line.startswith("members 2 / 8 done"):
                break
        child.send_signal(signal.SIGTERM)
        lines += child.stderr.readlines()
        child.wait(timeout=60)
    finally:
        child.kill()
    assert child.returncode == 143
    assert "Traceback" not in "".join(lines)
    assert lines[-1].startswith("landlab-avalanche ensemble: stopped by SIGTERM after "), lines
    with xr.open_dataset(tmp_path / "out" / "ensemble.nc") as ds:
        ds = ds.load()
    done = int(ds.attrs["members_in_maps"])
    assert 2 <= done < 8 and ds.attrs["members_not_run"] == 8 - done and ds.attrs["members_failed"] == 0
    assert f"maps of the {done} members that finished (0 failed, {8 - done} not run) of 8" in lines[-1]
    assert ds.attrs["stopped_by"] == "SIGTERM"
    assert list(ds["stop_reason"].values[done:]) == ["not_run"] * (8 - done)
    assert "not_run" not in list(ds["stop_reason"].values[:done])
    assert f"the {done} members run" in ds["reach_probability"].attrs["long_name"]
    # the maps are those of the finished members run on their own
    config = check_config(_raw(tmp_path), base=str(tmp_path))
    alone = ensemble.run_ensemble(config, [{"voellmy_mu": mu} for mu in mus[:done]], scheduler="serial")
    for name in ("reach_probability", "pressure_exceedance_probability", "max_flow_depth_percentile"):
        np.testing.assert_array_equal(ds[name].values, alone[name].values, err_msg=name)
