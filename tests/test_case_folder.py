"""``landlab-avalanche run --case DIR``: a case folder in AvaFrame's layout in, its peak files out; entrainment polygons."""
import math
import re
import tomllib

import numpy as np
import pytest
import shapefile
import xarray as xr
from landlab import RasterModelGrid

from landlab_avalanche.cli import main
from landlab_avalanche.config import build_flow, dump_config, load_config
from landlab_avalanche.io import load_dem, write_raster
from landlab_avalanche.runs import simulation_id

CELL = 5.0
SLOPE = 35.0
ORIGIN = (2000.0, 5000.0)  # the lower-left node: the polygons are in the DEM's own coordinates
ROWS, COLS = 20, 60
# the plane falls toward +x at SLOPE down to x = ORIGIN[0] + 200 m, then it is flat
BEND = ORIGIN[0] + 200.0
REL = (ORIGIN[0] + 22.0, ORIGIN[0] + 48.0, ORIGIN[1] + 37.0, ORIGIN[1] + 63.0)  # edges between nodes
ENT = (ORIGIN[0] + 82.0, ORIGIN[0] + 138.0, ORIGIN[1] + 27.0, ORIGIN[1] + 73.0)
THICKNESS, DEPTH = 1.5, 0.4


def _rectangle(path, box, value, field="thickness", shape_type=shapefile.POLYGON):
    """A shapefile ``path`` of one rectangle ``box`` = (x0, x1, y0, y1) (m) with ``field`` = ``value``."""
    x0, x1, y0, y1 = box
    path.parent.mkdir(parents=True, exist_ok=True)
    with shapefile.Writer(str(path), shapeType=shape_type) as w:
        w.field(field, "N", decimal=3)
        if shape_type == shapefile.POLYLINE:
            w.line([[(x0, y0), (x1, y1)]])
        else:
            w.poly([[(x0, y0), (x0, y1), (x1, y1), (x1, y0), (x0, y0)]])
        w.record(value)
    return path


def _case(tmp_path, name="avaSynthetic", ent=True):
    """A case folder: Inputs/dem.asc, Inputs/REL/relA.shp (thickness 1.5 m), Inputs/ENT/entA.shp (0.4 m)."""
    case = tmp_path / name
    grid = RasterModelGrid((ROWS, COLS), xy_spacing=CELL, xy_of_lower_left=ORIGIN)
    z = 800.0 + math.tan(math.radians(SLOPE)) * np.maximum(BEND - grid.x_of_node, 0.0)
    grid.add_field("topographic__elevation", z, at="node")
    (case / "Inputs").mkdir(parents=True)
    write_raster(grid, "topographic__elevation", case / "Inputs" / "dem.asc")
    _rectangle(case / "Inputs" / "REL" / "relA.shp", REL, THICKNESS)
    if ent:
        _rectangle(case / "Inputs" / "ENT" / "entA.shp", ENT, DEPTH)
    return case


def _inside(box):
    """The nodes strictly inside box (x0, x1, y0, y1), from the node coordinates alone."""
    x = ORIGIN[0] + CELL * np.tile(np.arange(COLS), ROWS)
    y = ORIGIN[1] + CELL * np.repeat(np.arange(ROWS), COLS)
    x0, x1, y0, y1 = box
    return (x > x0) & (x < x1) & (y > y0) & (y < y1)


def _error(capsys, argv):
    """The one line on standard error of a rejected command (status 1, no traceback)."""
    status = main(argv)
    err = capsys.readouterr().err
    assert status == 1, err
    lines = [line for line in err.strip().splitlines() if "warning:" not in line]
    assert len(lines) == 1 and lines[0].startswith("landlab-avalanche: error: ") and "Traceback" not in err, err
    return lines[0]


RUN = ["--max-time", "20", "--output-interval", "2", "--quiet", "--basal-friction", "voellmy",
       "--entrainment-coefficient", "0.02"]


def test_a_case_folder_runs_end_to_end_and_writes_the_layouts_peak_files(capsys, tmp_path):
    case = _case(tmp_path)
    assert main(["run", "--case", str(case), *RUN]) == 0
    text = capsys.readouterr().out
    out = case / "Outputs" / "landlab_avalanche"  # the default results directory of a case
    for name in ("run.nc", "config_used.toml", "max_flow_depth_m.asc", "max_speed_m_per_s.asc",
                 "max_pressure_kpa.asc", "arrival_time_s.asc"):
        assert (out / name).is_file(), name
    assert "release relA" in text

    # the release: 5 x 5 nodes of 1.5 m measured normal to the bed (AvaFrame's thickness), on a cell
    # whose bed area is dx dy / cos(35 deg)
    released = np.count_nonzero(_inside(REL))
    assert released == 25
    cos_b = math.cos(math.radians(SLOPE))
    with xr.open_dataset(out / "run.nc") as ds:
        volume, gone = ds["volume"].values, ds["volume_out"].values
        entrained = ds["volume_entrained"].values
        max_pressure = ds["avalanche__max_pressure"].values
        max_depth = ds["avalanche__max_flow_depth"].values
        left = ds["avalanche__erodible_depth"].values.ravel()
    assert volume[0] == pytest.approx(released * THICKNESS * CELL * CELL / cos_b, rel=1e-12)
    # mass balance at every entry of the log: what is in and what left is what was released and entrained
    assert entrained[-1] > 0.0
    np.testing.assert_allclose(volume + gone, volume[0] + entrained, rtol=1e-12, atol=0.0)

    # the erodible bed: 0.4 m in the ENT polygon (11 x 9 nodes), 0 outside; the flow took some of it
    config = load_config(out / "config_used.toml")
    assert config["bed"]["erodible_polygons"] == str(case / "Inputs" / "ENT" / "entA.shp")
    erodible = build_flow(config).grid.at_node["avalanche__erodible_depth"]
    ent = _inside(ENT)
    assert np.count_nonzero(ent) == 11 * 9
    assert np.all(erodible[ent] == DEPTH) and np.all(erodible[~ent] == 0.0)
    assert np.all(left[~ent] == 0.0) and left[ent].min() < DEPTH
    available = np.count_nonzero(ent) * DEPTH * CELL * CELL / cos_b  # the polygon lies on the 35 deg plane
    assert entrained[-1] == pytest.approx(available - left[ent].sum() * CELL * CELL / cos_b, rel=1e-9)

    # the peak files: under the layout's names, the values of the other rasters, pressure in kPa
    peaks = case / "Outputs" / "landlab_avalanche" / "peakFiles"
    names = sorted(p.name for p in peaks.iterdir())
    sim = simulation_id(config)
    assert re.fullmatch(r"[0-9a-f]{10}", sim)
    assert names == sorted(f"relA_{sim}_ent_dfa_{kind}.asc" for kind in ("ppr", "pft", "pfv"))
    for kind, today in (("ppr", "max_pressure_kpa"), ("pft", "max_flow_depth_m"), ("pfv", "max_speed_m_per_s")):
        assert (peaks / f"relA_{sim}_ent_dfa_{kind}.asc").read_bytes() == (out / f"{today}.asc").read_bytes()
    ppr = load_dem(peaks / f"relA_{sim}_ent_dfa_ppr.asc", name="p")
    np.testing.assert_allclose(ppr.at_node["p"].reshape(ppr.shape), max_pressure / 1000.0, rtol=1e-12)
    pft = load_dem(peaks / f"relA_{sim}_ent_dfa_pft.asc", name="h")
    np.testing.assert_array_equal(pft.at_node["h"].reshape(pft.shape), max_depth)
    assert tuple(ppr.xy_of_lower_left) == ORIGIN

    # the record repeats the run: the same simulation id, the same peaks
    again = tmp_path / "again.toml"
    used = tomllib.loads((out / "config_used.toml").read_text())
    used["output"]["directory"] = str(tmp_path / "again")
    again.write_text(dump_config(used))
    assert main(["run", str(again), "--quiet"]) == 0
    capsys.readouterr()
    assert sorted(p.name for p in peaks.iterdir()) == names
    assert (tmp_path / "again" / "max_pressure_kpa.asc").read_bytes() == (out / "max_pressure_kpa.asc").read_bytes()


def test_a_vertical_thickness_and_another_run_get_their_own_volume_and_id(capsys, tmp_path):
    case = _case(tmp_path, ent=False)
    out = tmp_path / "out"
    assert main(["run", "--case", str(case), "--out", str(out), "--max-time", "1", "--quiet",
                 "--thickness-measured", "vertical"]) == 0
    capsys.readouterr()
    with xr.open_dataset(out / "run.nc") as ds:
        # 1.5 m measured vertically: the volume of the prisms, whatever the slope
        assert float(ds["volume"][0]) == pytest.approx(25 * THICKNESS * CELL * CELL, rel=1e-12)
    peaks = case / "Outputs" / "landlab_avalanche" / "peakFiles"
    first = {p.name for p in peaks.iterdir()}
    assert len(first) == 3 and all(re.fullmatch(r"relA_[0-9a-f]{10}_null_dfa_p(pr|ft|fv)\.asc", n) for n in first)
    assert not (case / "Outputs" / "landlab_avalanche" / "run.nc").exists()  # --out: the results went there
    assert main(["run", "--case", str(case), "--out", str(out), "--max-time", "2", "--quiet",
                 "--thickness-measured", "vertical"]) == 0
    capsys.readouterr()
    assert len({p.name for p in peaks.iterdir()} - first) == 3  # another run, another simulation id


def test_a_run_file_names_the_case_folder_and_gives_the_physics(capsys, tmp_path):
    case = _case(tmp_path)
    path = tmp_path / "run.toml"
    path.write_text(dump_config({"case": {"directory": case.name}, "physics": {"entrainment_coefficient": 0.02},
                                 "bed": {"erodible_depth": 0.1}, "run": {"max_time": 2.0}}))
    assert main(["run", str(path), "--quiet"]) == 0
    capsys.readouterr()
    config = load_config(case / "Outputs" / "landlab_avalanche" / "config_used.toml")
    assert config["case"] == {"directory": str(case), "release": "relA", "ignore_unsupported": False}
    assert config["release"]["measured"] == "bed_normal"
    # bed.erodible_depth, a number, is every polygon's depth instead of their attribute
    erodible = build_flow(config).grid.at_node["avalanche__erodible_depth"]
    assert np.all(erodible[_inside(ENT)] == 0.1) and np.all(erodible[~_inside(ENT)] == 0.0)
    # --case given with a run file replaces its DEM and release
    other = tmp_path / "other"
    (other / "rel").mkdir(parents=True)
    write_raster(RasterModelGrid((5, 5), xy_spacing=1.0), np.zeros(25), other / "dem.asc")
    path.write_text(dump_config({"dem": {"path": "other/dem.asc"}, "release": {"raster": "other/dem.asc"},
                                 "run": {"max_time": 1.0}, "output": {"directory": "o"}}))
    assert main(["run", str(path), "--case", str(case), "--quiet", "--entrainment-coefficient", "0.02"]) == 0
    capsys.readouterr()
    assert load_config(tmp_path / "o" / "config_used.toml")["dem"]["path"] == str(case / "Inputs" / "dem.asc")


def test_several_releases_need_a_name_and_the_named_one_runs(capsys, tmp_path):
    case = _case(tmp_path, ent=False)
    box = (REL[0], REL[1], REL[2] - 10.0, REL[3] - 10.0)
    _rectangle(case / "Inputs" / "REL" / "relB.shp", box, 1.0)
    line = _error(capsys, ["run", "--case", str(case), "--quiet"])
    assert "holds 2 release shapefiles (relA.shp, relB.shp)" in line and "--release NAME" in line
    assert "no relC.shp" in _error(capsys, ["run", "--case", str(case), "--release", "relC", "--quiet"])
    assert main(["run", "--case", str(case), "--release", "relB", "--max-time", "1", "--quiet",
                 "--thickness-measured", "vertical"]) == 0
    capsys.readouterr()
    with xr.open_dataset(case / "Outputs" / "landlab_avalanche" / "run.nc") as ds:
        assert float(ds["volume"][0]) == pytest.approx(np.count_nonzero(_inside(box)) * CELL * CELL, rel=1e-12)
    assert all(p.name.startswith("relB_") for p in (case / "Outputs" / "landlab_avalanche" / "peakFiles").iterdir())


def test_nothing_is_unsupported_now_and_the_option_is_kept(capsys, tmp_path, monkeypatch):
    from landlab_avalanche.io import case as case_module

    assert case_module.UNSUPPORTED == {}  # Inputs/DAM is read (tests/test_dam_input.py)
    case = _case(tmp_path, ent=False)
    assert main(["run", "--case", str(case), "--ignore-unsupported", "--max-time", "1", "--quiet"]) == 0
    assert "warning" not in capsys.readouterr().err
    # the refusal stays for a folder that a later version might not read
    monkeypatch.setitem(case_module.UNSUPPORTED, "WALLS", "walls")
    _rectangle(case / "Inputs" / "WALLS" / "extra.shp", ENT, 1.0)
    line = _error(capsys, ["run", "--case", str(case), "--quiet"])
    assert "Inputs/WALLS" in line and "walls are not supported yet by --case" in line
    assert "--ignore-unsupported" in line
    assert main(["run", "--case", str(case), "--ignore-unsupported", "--max-time", "1", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "warning:" in err and "Inputs/WALLS" in err and "running without them" in err


def _bad_ent(case, kind):
    """Make the case's entrainment polygons bad in one way."""
    ent = case / "Inputs" / "ENT"
    for path in ent.iterdir():
        path.unlink()
    if kind == "line":
        _rectangle(ent / "ent.shp", ENT, DEPTH, shape_type=shapefile.POLYLINE)
    elif kind == "outside":
        _rectangle(ent / "ent.shp", (100.0, 200.0, 100.0, 200.0), DEPTH)  # not in the DEM's coordinates
    elif kind == "negative":
        _rectangle(ent / "ent.shp", ENT, -0.5)
    elif kind == "no attribute":
        _rectangle(ent / "ent.shp", ENT, DEPTH, field="depth")
    else:
        _rectangle(ent / "ent.shp", ENT, DEPTH)
        _rectangle(ent / "ent2.shp", ENT, DEPTH)


@pytest.mark.parametrize("kind, message", [
    ("line", r"bed\.erodible_polygons: '.*ent\.shp' must hold polygons, got polylines"),
    ("outside", r"bed\.erodible_polygons: polygon 0 of '.*ent\.shp' lies wholly outside the DEM"),
    ("negative", r"bed\.erodible_polygons: attribute 'thickness' of '.*ent\.shp', polygon 0: must be a finite "
                 r"number >= 0 m \(got -0\.5\)"),
    ("no attribute", r"bed\.erodible_polygons: .*'thickness' is not an attribute .*give bed\.erodible_depth"),
    ("two", r"case\.directory: '.*Inputs/ENT' holds 2 shapefiles \(ent\.shp, ent2\.shp\)"),
])
def test_bad_entrainment_polygons_are_one_line_errors_naming_the_key(capsys, tmp_path, kind, message):
    case = _case(tmp_path)
    _bad_ent(case, kind)
    line = _error(capsys, ["run", "--case", str(case), *RUN])
    assert re.search(message, line), line


def _no_inputs(case):
    for path in sorted(case.rglob("*"), reverse=True):
        path.rmdir() if path.is_dir() else path.unlink()


@pytest.mark.parametrize("change, message", [
    (_no_inputs, r"case\.directory: '.*' has no Inputs folder"),
    (lambda case: (case / "Inputs" / "dem.asc").unlink(), r"case\.directory: no DEM in '.*Inputs'"),
    (lambda case: (case / "Inputs" / "dem2.tif").write_bytes(b""),
     r"case\.directory: '.*Inputs' holds 2 DEMs \(dem\.asc, dem2\.tif\); it must hold exactly one"),
    (lambda case: [p.unlink() for p in (case / "Inputs" / "REL").iterdir()],
     r"case\.directory: no release shapefile in '.*Inputs/REL'"),
])
def test_a_case_folder_not_in_the_layout_is_refused(capsys, tmp_path, change, message):
    case = _case(tmp_path)
    change(case)
    assert re.search(message, _error(capsys, ["run", "--case", str(case), "--quiet"]))


def test_conflicting_inputs_are_refused(capsys, tmp_path):
    case = _case(tmp_path)
    dem = case / "Inputs" / "dem.asc"
    assert "both give the erodible bed" in _error(capsys, ["run", "--case", str(case), "--erodible-depth", str(dem),
                                                           *RUN])
    assert "--case: the case folder gives the DEM and the release" in _error(
        capsys, ["run", "--case", str(case), str(dem), "--quiet"])
    assert "--release-slope: the case folder gives the release" in _error(
        capsys, ["run", "--case", str(case), "--release-slope", "20", "40", "--quiet"])
    assert "case.release: names a release shapefile of a case folder; only with --case DIR" in _error(
        capsys, ["run", str(dem), str(case / "Inputs" / "REL" / "relA.shp"), "--release", "relA", "--quiet"])
    path = tmp_path / "run.toml"
    path.write_text(dump_config({"case": {"directory": str(case)}, "dem": {"path": str(tmp_path / "x.asc")}}))
    write_raster(RasterModelGrid((3, 3)), np.zeros(9), tmp_path / "x.asc")
    assert "dem.path: the case folder" in _error(capsys, ["run", str(path), "--quiet"])
    assert "case.directory: no such directory" in _error(capsys, ["run", "--case", str(tmp_path / "no"), "--quiet"])


def test_erodible_polygons_without_a_case(capsys, tmp_path):
    """--erodible-polygons on a DEM and a release of one's own; a polygon beside the DEM is refused."""
    case = _case(tmp_path)
    inputs = case / "Inputs"
    out = tmp_path / "out"
    assert main(["run", str(inputs / "dem.asc"), str(inputs / "REL" / "relA.shp"), "--out", str(out),
                 "--erodible-polygons", str(inputs / "ENT" / "entA.shp"), *RUN]) == 0
    capsys.readouterr()
    assert not (case / "Outputs").exists()  # no case: no peak files
    with xr.open_dataset(out / "run.nc") as ds:
        np.testing.assert_allclose(ds["volume"] + ds["volume_out"], ds["volume"][0] + ds["volume_entrained"],
                                   rtol=1e-12, atol=0.0)
        assert float(ds["volume_entrained"][-1]) > 0.0
    beside = _rectangle(tmp_path / "beside.shp", (ORIGIN[0] + 400.0, ORIGIN[0] + 450.0, ORIGIN[1], ORIGIN[1] + 50.0),
                        DEPTH)
    line = _error(capsys, ["run", str(inputs / "dem.asc"), str(inputs / "REL" / "relA.shp"), "--out", str(out),
                           "--erodible-polygons", str(beside), *RUN])
    assert "bed.erodible_polygons: polygon 0 of" in line and "lies wholly outside the DEM" in line


def test_the_case_folders_forest_and_secondary_release_are_read(capsys, tmp_path):
    case = _case(tmp_path, ent=False)
    _rectangle(case / "Inputs" / "RES" / "forest.shp", ENT, 1.0)
    _rectangle(case / "Inputs" / "SECREL" / "slab.shp", ENT, 0.3)
    line = _error(capsys, ["run", "--case", str(case), "--quiet"])
    assert "physics.resistance_coefficient: needed > 0 with bed.resistance_polygons" in line
    assert main(["run", "--case", str(case), "--resistance-coefficient", "0.1", "--max-time", "60"]) == 0
    out = capsys.readouterr().out
    assert "secondary release slab: released at" in out
    used = (case / "Outputs" / "landlab_avalanche" / "config_used.toml").read_text()
    assert "forest.shp" in used and "slab.shp" in used and "resistance_coefficient = 0.1" in used
