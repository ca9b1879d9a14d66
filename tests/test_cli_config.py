"""``landlab-avalanche run CONFIG.toml`` and ``init``, the options of ``run``, and one-line errors with status 1."""
import math
import os
import subprocess
import sys
import tomllib

import numpy as np
import pytest
import xarray as xr
from builders import write_polygon
from landlab import RasterModelGrid

from landlab_avalanche.cli import main
from landlab_avalanche.config import EXAMPLE, check_config, dump_config
from landlab_avalanche.io import write_raster

CELL = 5.0
SLOPE = 35.0


def _dem(tmp_path):
    """A 35 deg plane falling toward +x onto flat ground (x >= 150 m), 24 x 60 nodes of 5 m, as ESRI ASCII."""
    grid = RasterModelGrid((24, 60), xy_spacing=CELL)
    z = 500.0 + math.tan(math.radians(SLOPE)) * np.maximum(150.0 - grid.x_of_node, 0.0)
    grid.add_field("topographic__elevation", z, at="node")
    return grid, write_raster(grid, "topographic__elevation", tmp_path / "dem.asc")




def _config(tmp_path, **tables):
    """A run file in tmp_path: the DEM and a polygon release (relative paths), and ``tables`` over them."""
    _dem(tmp_path)
    write_polygon(tmp_path, 22.0, 48.0, 42.0, 73.0, 1.0)  # 5 x 6 nodes
    config = {
        "dem": {"path": "dem.asc"},
        "release": {"polygons": "release.shp"},
        "run": {"max_time": 30.0, "output_interval": 2.0},
        "output": {"directory": "out"},
    }
    for table, keys in tables.items():
        config.setdefault(table, {}).update(keys)
    path = tmp_path / "run.toml"
    path.write_text(dump_config(config))
    return path


def _error(capsys, argv):
    """(status, stderr) of a rejected command: one line, no traceback."""
    status = main(argv)
    err = capsys.readouterr().err
    assert status == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("landlab-avalanche: error: ") and "Traceback" not in err
    return lines[0]


# ------------------------------------------------------------------ run files
def test_a_run_file_runs_and_its_record_repeats_the_run_exactly(capsys, tmp_path):
    path = _config(tmp_path, physics={"density": 300.0, "basal_friction": "voellmy", "voellmy_xi": 2000.0})
    assert main(["run", str(path), "--quiet"]) == 0
    out = tmp_path / "out"
    used = tomllib.loads((out / "config_used.toml").read_text())
    assert used["physics"]["density"] == 300.0 and used["physics"]["voellmy_xi"] == 2000.0
    assert used["physics"]["thin_layer"] == 0.01  # run's default, recorded
    assert used["dem"]["path"] == str(tmp_path / "dem.asc")  # absolute: the record runs from anywhere
    with xr.open_dataset(out / "run.nc") as ds:
        first = ds.load()
    # run the record from another directory, into another output directory
    used["output"]["directory"] = str(tmp_path / "again")
    again = tmp_path / "elsewhere" / "again.toml"
    again.parent.mkdir()
    again.write_text(dump_config(used))
    assert main(["run", str(again), "--quiet"]) == 0
    with xr.open_dataset(tmp_path / "again" / "run.nc") as ds:
        for name in ("avalanche__flow_depth", "avalanche__max_pressure", "volume", "kinetic_energy"):
            np.testing.assert_array_equal(ds[name].values, first[name].values)
    capsys.readouterr()


def test_options_override_the_run_file(capsys, tmp_path):
    path = _config(tmp_path)
    assert main(["run", str(path), "--quiet", "--max-time", "1", "--out", str(tmp_path / "short")]) == 0
    assert "flow stopped: no (max time reached)" in capsys.readouterr().out
    with xr.open_dataset(tmp_path / "short" / "run.nc") as ds:
        assert float(ds["time"][-1]) == pytest.approx(1.0)
    assert tomllib.loads((tmp_path / "short" / "config_used.toml").read_text())["run"]["max_time"] == 1.0


@pytest.mark.parametrize(
    "tables, message",
    [
        ({"physics": {"densty": 300.0}}, "physics.densty: unknown key; did you mean density?"),
        ({"physics": {"density": "300"}}, "physics.density: must be a number, got the string '300'"),
        ({"run": {"stop_fraction": 1.5}}, "run.stop_fraction: must lie in [0, 1) (got 1.5)"),
        ({"dem": {"path": "nowhere.asc"}}, "dem.path: no such file: "),
        ({"release": {"raster": "dem.asc"}}, "release: give exactly one of"),
        ({"colour": {"a": 1}}, "[colour]: unknown table"),
        ({"physics": {"basal_friction": "glue"}}, "physics.basal_friction: must be one of coulomb, voellmy"),
    ],
)
def test_bad_run_files_are_refused_naming_the_key(capsys, tmp_path, tables, message):
    line = _error(capsys, ["run", str(_config(tmp_path, **tables)), "--quiet"])
    assert message in line


def test_init_writes_a_commented_example_that_runs_once_its_paths_are_set(capsys, tmp_path):
    target = tmp_path / "avalanche.toml"
    assert main(["init", str(target)]) == 0
    text = target.read_text()
    assert text == EXAMPLE and text.count("#") > 20
    raw = tomllib.loads(text)
    assert set(raw) == {"dem", "release", "physics", "bed", "run", "output"}
    assert raw["physics"]["density"] == 200.0 and raw["physics"]["basal_friction"] == "voellmy"
    # the example's keys are all known; with files that exist it is a valid configuration
    _dem(tmp_path)
    write_polygon(tmp_path, 22.0, 48.0, 42.0, 73.0, 1.0)
    config = check_config(raw, base=str(tmp_path))
    assert config["release"]["polygons"] == str(tmp_path / "release.shp")
    # it runs (shortened)
    assert main(["run", str(target), "--quiet", "--max-time", "2"]) == 0
    assert (tmp_path / "avalanche_out" / "run.nc").exists()
    capsys.readouterr()
    # a second init does not overwrite it
    assert "exists; pass --force" in _error(capsys, ["init", str(target)])
    assert main(["init", str(target), "--force"]) == 0


# ------------------------------------------------------------------ the options of run
def test_density_scales_the_pressure_and_nothing_else(capsys, tmp_path):
    grid, dem = _dem(tmp_path)
    release = write_polygon(tmp_path, 22.0, 48.0, 42.0, 73.0, 1.0)
    peaks = {}
    for density in (300.0, 2000.0):
        out = tmp_path / f"rho{density:g}"
        assert main(["run", str(dem), str(release), "--out", str(out), "--max-time", "10", "--quiet",
                     "--density", str(density)]) == 0
        with xr.open_dataset(out / "run.nc") as ds:
            peaks[density] = (ds["avalanche__max_flow_depth"].values, ds["avalanche__max_pressure"].values)
    np.testing.assert_array_equal(peaks[300.0][0], peaks[2000.0][0])
    assert peaks[2000.0][1].max() > 0.0
    np.testing.assert_allclose(peaks[300.0][1], 0.15 * peaks[2000.0][1], rtol=1e-12)
    capsys.readouterr()


def test_release_by_the_slope_rule_and_by_a_mask(capsys, tmp_path):
    grid, dem = _dem(tmp_path)
    z = grid.at_node["topographic__elevation"]
    # the plane's core nodes above 560 m: its slope is 35 deg there, the flat ground's 0
    x, y = grid.x_of_node, grid.y_of_node
    core = grid.status_at_node == 0
    expected = core & (x < 150.0 - CELL) & (z >= 560.0)  # one cell off the kink, whose slope is in between
    out = tmp_path / "slope"
    assert main(["run", str(dem), "--release-slope", "30", "40", "--release-min-elevation", "560",
                 "--release-thickness", "0.5", "--out", str(out), "--max-time", "1", "--quiet"]) == 0
    with xr.open_dataset(out / "run.nc") as ds:
        volume = float(ds["volume"][0])
    assert volume == pytest.approx(0.5 * expected.sum() * CELL * CELL, rel=1e-12)  # vertical 0.5 m on each
    # the same nodes as a mask raster
    mask_path = write_raster(grid, expected.astype(float), tmp_path / "mask.asc")
    out = tmp_path / "mask"
    assert main(["run", str(dem), str(mask_path), "--release-mask", "--release-thickness", "0.5",
                 "--out", str(out), "--max-time", "1", "--quiet"]) == 0
    with xr.open_dataset(out / "run.nc") as ds:
        assert float(ds["volume"][0]) == pytest.approx(volume, rel=1e-12)
    capsys.readouterr()


def test_clip_to_core_and_plot(capsys, tmp_path):
    _, dem = _dem(tmp_path)
    release = write_polygon(tmp_path, -20.0, 30.0, 42.0, 73.0, 1.0)  # over the west edge
    line = _error(capsys, ["run", str(dem), str(release), "--out", str(tmp_path / "o"), "--quiet"])
    assert "pass --clip-to-core" in line and "clip_to_core=True" not in line
    out = tmp_path / "clipped"
    assert main(["run", str(dem), str(release), "--clip-to-core", "--out", str(out), "--max-time", "2",
                 "--plot", "maps.png", "--quiet"]) == 0
    assert (out / "maps.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {out / 'maps.png'}" in capsys.readouterr().out


def test_entrainment_from_the_command_line(capsys, tmp_path):
    _, dem = _dem(tmp_path)
    release = write_polygon(tmp_path, 22.0, 48.0, 42.0, 73.0, 1.0)
    assert "bed.erodible_depth" in _error(
        capsys, ["run", str(dem), str(release), "--entrainment-coefficient", "0.01", "--quiet"])
    out = tmp_path / "e"
    assert main(["run", str(dem), str(release), "--entrainment-coefficient", "0.01", "--erodible-depth", "0.3",
                 "--out", str(out), "--max-time", "10", "--quiet"]) == 0
    with xr.open_dataset(out / "run.nc") as ds:
        assert float(ds["volume_entrained"][-1]) > 0.0
        balance = ds["volume"] + ds["volume_out"] - ds["volume_entrained"]
        np.testing.assert_allclose(balance, float(ds["volume"][0]), rtol=1e-12)
    capsys.readouterr()


# ------------------------------------------------------------------ errors: one line, status 1
def test_missing_files_are_one_line_errors(capsys, tmp_path):
    _, dem = _dem(tmp_path)
    assert "no such file" in _error(capsys, ["run", str(tmp_path / "none.asc"), str(tmp_path / "r.shp"), "--quiet"])
    line = _error(capsys, ["run", str(dem), str(tmp_path / "none.shp"), "--quiet"])
    assert "none.shp" in line
    assert "no such file" in _error(capsys, ["run", str(tmp_path / "none.toml")])


def test_argument_errors_are_one_line_with_status_1(capsys, tmp_path):
    with pytest.raises(SystemExit) as info:
        main(["run", "dem.asc", "--max-time", "-3"])
    assert info.value.code == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "--max-time" in lines[0]


def test_warnings_are_one_line(capsys, tmp_path):
    """Mass leaving by the open east edge: the runout's warning is one line, not Python's warning format."""
    grid = RasterModelGrid((12, 30), xy_spacing=CELL)
    grid.add_field("topographic__elevation", 300.0 - math.tan(math.radians(SLOPE)) * grid.x_of_node, at="node")
    dem = write_raster(grid, "topographic__elevation", tmp_path / "dem.asc")
    release = write_polygon(tmp_path, 92.0, 118.0, 17.0, 38.0, 1.0)
    assert main(["run", str(dem), str(release), "--basal-friction", "voellmy", "--out", str(tmp_path / "o"),
                 "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "landlab-avalanche: warning: runout:" in err and "UserWarning" not in err and "summary =" not in err


def test_the_installed_command_exits_1_on_bad_input(tmp_path):
    done = subprocess.run([sys.executable, "-m", "landlab_avalanche", "run", str(tmp_path / "none.toml")],
                          capture_output=True, text=True, timeout=120, cwd=os.fspath(tmp_path))
    assert done.returncode == 1 and done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
