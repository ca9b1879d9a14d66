"""Dams and walls in (issue 24): io.read_dams on shapefiles of lines, [bed] dams / dam_crest_height, --dams, Inputs/DAM."""
import math
import re

import numpy as np
import pytest
import shapefile
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.cli import _configuration, build_parser, main
from landlab_avalanche.config import EXAMPLE, build_flow, check_config, dump_config, load_config, run_file_markdown
from landlab_avalanche.io import DamLine, read_case, read_dams, write_raster
from landlab_avalanche.io.dams import CREST_HEIGHT_FIELDS
from landlab_avalanche.runs import simulation_id

CELL = 5.0
ORIGIN = (1000.0, 3000.0)
ROWS, COLS = 12, 40
SLOPE = 30.0
REL = (ORIGIN[0] + 22.0, ORIGIN[0] + 48.0, ORIGIN[1] + 17.0, ORIGIN[1] + 38.0)  # x0, x1, y0, y1, between nodes
DAM_X = ORIGIN[0] + 102.5  # a wall across the whole slope, between two columns of nodes


def _grid():
    return RasterModelGrid((ROWS, COLS), xy_spacing=CELL, xy_of_lower_left=ORIGIN)


def _lines(path, records, *, shape_type=shapefile.POLYLINE, fields=(("name", "C"), ("crest_heig", "N"))):
    """A shapefile of ``records``: (parts, values); parts a list of vertex lists, values one per field."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with shapefile.Writer(str(path), shapeType=shape_type) as w:
        for name, kind in fields:
            w.field(name, kind, decimal=3) if kind == "N" else w.field(name, kind)
        for parts, values in records:
            if parts is None:
                w.null()
            elif shape_type == shapefile.POLYLINEZ:
                w.linez(parts)
            elif shape_type == shapefile.POLYLINEM:
                w.linem(parts)
            elif shape_type == shapefile.POLYGON:
                w.poly(parts)
            elif shape_type == shapefile.POINT:
                w.point(*parts[0][0])
            else:
                w.line(parts)
            w.record(*values)
    return path


def _one_line(error):
    message = str(error.value)
    assert "\n" not in message, message
    return message


# --- the reader --------------------------------------------------------------------------------------------------


def test_lines_are_read_back_exactly_with_their_names_and_crest_heights(tmp_path):
    a = [(1000.5, 3001.25), (1020.125, 3030.0), (1050.0, 3040.75)]
    b = [(1100.0, 3000.0), (1100.0, 3055.0)]
    path = _lines(tmp_path / "walls.shp", [([a], ("upper wall", 2.5)), ([b], ("lower wall", 4.0))])
    dams = read_dams(path)
    assert [d.name for d in dams] == ["upper wall", "lower wall"]
    assert [d.crest_height for d in dams] == [2.5, 4.0]
    assert all(isinstance(d, DamLine) and isinstance(d.crest_height, float) for d in dams)
    assert dams[0].xy.shape == (3, 2) and dams[0].xy.dtype == np.float64
    assert np.array_equal(dams[0].xy, np.array(a)) and np.array_equal(dams[1].xy, np.array(b))
    with pytest.raises(ValueError):  # read-only vertices, frozen fields
        dams[0].xy[0, 0] = 0.0
    with pytest.raises(AttributeError):
        dams[0].crest_height = 1.0
    # the path without .shp names the same file
    assert np.array_equal(read_dams(tmp_path / "walls")[1].xy, np.array(b))


def test_the_given_crest_height_serves_the_lines_without_an_attribute(tmp_path):
    line = [[(0.0, 0.0), (10.0, 0.0)]]
    bare = _lines(tmp_path / "bare.shp", [(line, ("x",)), (line, ("y",))], fields=(("name", "C"),))
    assert [d.crest_height for d in read_dams(bare, crest_height=3)] == [3.0, 3.0]
    # an attribute wins over the given value; an empty attribute takes it
    mixed = _lines(tmp_path / "mixed.shp", [(line, ("x", 1.5)), (line, ("y", None))])
    assert [d.crest_height for d in read_dams(mixed, crest_height=3.0)] == [1.5, 3.0]
    # 0 m is a crest height (a line level with the ground)
    assert read_dams(bare, crest_height=0.0)[0].crest_height == 0.0


@pytest.mark.parametrize("field", ["crest_heig", "CREST_HEIG", "h", "H"])
def test_the_crest_height_attribute_is_found_in_any_case(tmp_path, field):
    assert field.lower() in CREST_HEIGHT_FIELDS
    path = _lines(tmp_path / "d.shp", [([[(0.0, 0.0), (5.0, 5.0)]], (1.25,))], fields=((field, "N"),))
    assert read_dams(path)[0].crest_height == 1.25


def test_names_default_to_the_file_stem_and_record_index(tmp_path):
    line = [[(0.0, 0.0), (10.0, 0.0)]]
    path = _lines(tmp_path / "deflectors.shp", [(line, ("", 1.0)), (line, ("kept", 1.0)), (line, ("", 1.0))])
    assert [d.name for d in read_dams(path)] == ["deflectors 0", "kept", "deflectors 2"]
    plain = _lines(tmp_path / "plain.shp", [(line, (2.0,)), (line, (3.0,))], fields=(("h", "N"),))
    assert [d.name for d in read_dams(plain)] == ["plain 0", "plain 1"]


def test_each_part_of_a_multi_part_line_is_a_line_of_its_own(tmp_path):
    one, two = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)], [(20.0, 0.0), (20.0, 30.0)]
    path = _lines(tmp_path / "m.shp", [([one, two], ("split", 2.0)), ([[(5.0, 5.0), (6.0, 6.0)]], ("", 1.0))])
    dams = read_dams(path)
    assert [d.name for d in dams] == ["split part 0", "split part 1", "m 1"]
    assert np.array_equal(dams[0].xy, np.array(one)) and np.array_equal(dams[1].xy, np.array(two))
    assert [d.crest_height for d in dams] == [2.0, 2.0, 1.0]


@pytest.mark.parametrize("shape_type", [shapefile.POLYLINEZ, shapefile.POLYLINEM])
def test_z_and_m_lines_are_read_for_their_x_and_y(tmp_path, shape_type):
    xyz = [(1000.0, 3000.0, 812.5), (1010.0, 3020.0, 815.0)]
    path = _lines(tmp_path / "z.shp", [([xyz], ("crown", 3.0))], shape_type=shape_type)
    (dam,) = read_dams(path)
    assert np.array_equal(dam.xy, np.array(xyz)[:, :2]) and dam.crest_height == 3.0


def test_lines_partly_outside_the_grid_are_kept(tmp_path):
    grid = _grid()
    across = [(DAM_X, ORIGIN[1] - 100.0), (DAM_X, ORIGIN[1] + 500.0)]  # both ends beyond the grid
    corner = [(ORIGIN[0] - 50.0, ORIGIN[1] + 20.0), (ORIGIN[0] + 20.0, ORIGIN[1] + 20.0)]
    path = _lines(tmp_path / "p.shp", [([across], ("a", 5.0)), ([corner], ("b", 5.0))])
    dams = read_dams(path, grid=grid)
    assert [d.name for d in dams] == ["a", "b"] and np.array_equal(dams[0].xy, np.array(across))


# --- the reader's errors: one line naming the file, the record and what is allowed -----------------------------


def _bad(tmp_path, kind):
    line = [[(1000.0, 3000.0), (1050.0, 3050.0)]]
    far = [[(9000.0, 9000.0), (9100.0, 9000.0)]]
    # around the grid's lower-left corner: its extent meets the grid's, none of its segments does
    around = [[(ORIGIN[0] - 30.0, ORIGIN[1] + 20.0), (ORIGIN[0] - 30.0, ORIGIN[1] - 30.0),
               (ORIGIN[0] + 20.0, ORIGIN[1] - 30.0)]]
    path = tmp_path / "bad.shp"
    if kind == "polygons":
        _lines(path, [([[(0, 0), (0, 5), (5, 5), (0, 0)]], ("p", 1.0))], shape_type=shapefile.POLYGON)
    elif kind == "points":
        _lines(path, [([[(0.0, 0.0)]], ("p", 1.0))], shape_type=shapefile.POINT)
    elif kind == "null":
        _lines(path, [(line, ("ok", 1.0)), (None, ("gone", 1.0))])
    elif kind == "one vertex":
        _lines(path, [(line, ("ok", 1.0)), ([[(3.0, 4.0), (3.0, 4.0), (3.0, 4.0)]], ("dot", 1.0))])
    elif kind == "negative":
        _lines(path, [(line, ("ok", 1.0)), (line, ("low", -0.5))])
    elif kind == "text":
        _lines(path, [(line, ("high",))], fields=(("H", "C"),))
    elif kind == "no height":
        _lines(path, [(line, ("x",))], fields=(("name", "C"), ("height_m", "C")))
    elif kind == "empty":
        _lines(path, [])
    elif kind in ("outside", "around"):
        _lines(path, [(line, ("ok", 1.0)), (far if kind == "outside" else around, ("off", 1.0))])
    return path


@pytest.mark.parametrize("kind, pattern", [
    ("polygons", r"^path: '.*bad\.shp' must hold polylines, got polygons \(shape type 5; need polylines: type 3, 13 "
                 r"or 23\)$"),
    ("points", r"^path: '.*bad\.shp' must hold polylines, got points \(shape type 1; need polylines"),
    ("null", r"^path: '.*bad\.shp', record 1 is a null shape \(no vertices\); every record must be a line of >= 2 "
             r"distinct vertices$"),
    ("one vertex", r"^path: '.*bad\.shp', record 1: a line needs >= 2 distinct vertices \(got 3 vertices, 1 "
                   r"distinct\)$"),
    ("negative", r"^path: '.*bad\.shp', record 1: attribute 'crest_heig' must be a finite crest height >= 0 m "
                 r"\(got -0\.5\)$"),
    ("text", r"^path: '.*bad\.shp', record 0: attribute 'H' must be a finite crest height >= 0 m \(got 'high'\)$"),
    ("no height", r"^path: '.*bad\.shp' has no crest height attribute \(looked for crest_heig, h, in any case; "
                  r"attributes: \['name', 'height_m'\]\) and no crest_height was given"),
    ("empty", r"^path: '.*bad\.shp' holds no lines$"),
    ("outside", r"^path: '.*bad\.shp', record 1 lies wholly outside the grid \(line extent x 9000\.\.9100, y "
                r"9000\.\.9000, the grid's core nodes span x 1005\.\.1190, y 3005\.\.3050\); check that both use the "
                r"same coordinate system$"),
    ("around", r"^path: '.*bad\.shp', record 1 lies wholly outside the grid \(line extent x 970\.\.1020"),
])
def test_bad_lines_are_one_line_errors(tmp_path, kind, pattern):
    path = _bad(tmp_path, kind)
    with pytest.raises(ValueError) as error:
        read_dams(path, grid=_grid())
    assert re.search(pattern, _one_line(error)), str(error.value)


@pytest.mark.parametrize("value, shown", [(-1.0, "-1.0"), (math.inf, "inf"), (math.nan, "nan")])
def test_a_bad_given_crest_height_is_refused(tmp_path, value, shown):
    path = _lines(tmp_path / "d.shp", [([[(0.0, 0.0), (1.0, 0.0)]], ("x",))], fields=(("name", "C"),))
    with pytest.raises(ValueError) as error:
        read_dams(path, crest_height=value)
    assert _one_line(error) == f"crest_height: must be a finite number >= 0 m (got {shown})"
    with pytest.raises(ValueError, match=r"^crest_height: must be a number in m, got the string '2'$"):
        read_dams(path, crest_height="2")


def test_a_missing_shapefile_is_a_file_not_found_error(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"^path: no such shapefile '.*none\.shp'$"):
        read_dams(tmp_path / "none")


# --- polygons outside the DEM (the existing polygon inputs) --------------------------------------------------------


def _case(tmp_path, dams=()):
    """A case folder on a 30 deg slope falling toward +x: Inputs/dem.asc, REL/relA.shp, and DAM/<name>.shp."""
    case = tmp_path / "avaDam"
    grid = _grid()
    z = 500.0 + math.tan(math.radians(SLOPE)) * (ORIGIN[0] + CELL * (COLS - 1) - grid.x_of_node)
    grid.add_field("topographic__elevation", z, at="node")
    (case / "Inputs" / "REL").mkdir(parents=True)
    write_raster(grid, "topographic__elevation", case / "Inputs" / "dem.asc")
    x0, x1, y0, y1 = REL
    with shapefile.Writer(str(case / "Inputs" / "REL" / "relA.shp"), shapeType=shapefile.POLYGON) as w:
        w.field("thickness", "N", decimal=3)
        w.poly([[(x0, y0), (x0, y1), (x1, y1), (x1, y0), (x0, y0)]])
        w.record(1.0)
    for name, records in dams:
        _lines(case / "Inputs" / "DAM" / f"{name}.shp", records)
    return case


def _polygon(path, box):
    x0, x1, y0, y1 = box
    with shapefile.Writer(str(path), shapeType=shapefile.POLYGON) as w:
        w.field("thickness", "N", decimal=3)
        w.poly([[(x0, y0), (x0, y1), (x1, y1), (x1, y0), (x0, y0)]])
        w.record(0.5)
    return path


@pytest.mark.parametrize("option, key", [
    ("RELEASE", "release.polygons"), ("--secondary-release", "release.secondary"),
    ("--erodible-polygons", "bed.erodible_polygons"), ("--resistance-polygons", "bed.resistance_polygons"),
])
def test_a_polygon_outside_the_dem_is_a_one_line_error_naming_its_key(capsys, tmp_path, option, key):
    case = _case(tmp_path)
    dem, rel = case / "Inputs" / "dem.asc", case / "Inputs" / "REL" / "relA.shp"
    off = _polygon(tmp_path / "off.shp", (5000.0, 5050.0, 5000.0, 5050.0))
    argv = ["run", str(dem), str(off if option == "RELEASE" else rel), "--out", str(tmp_path / "o"), "--quiet",
            "--max-time", "1", "--resistance-coefficient", "0.1", "--entrainment-coefficient", "0.01",
            "--erodible-depth", "0.2"]
    if option != "RELEASE":
        argv += [option, str(off)]
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    line = [e for e in err if "warning:" not in e]
    assert len(line) == 1, err
    assert re.fullmatch(rf"landlab-avalanche: error: {re.escape(key)}: polygon 0 of '.*off\.shp' lies wholly outside "
                        r"the DEM \(polygon extent x 5000\.\.5050, y 5000\.\.5050, .*\); check that both use the same "
                        r"coordinate system", line[0]), line[0]


# --- the run file and the command line -----------------------------------------------------------------------------


def test_the_run_file_keys_are_checked_and_recorded(tmp_path):
    case = _case(tmp_path)
    dams = _lines(tmp_path / "dams.shp", [([[(DAM_X, 3000.0), (DAM_X, 3060.0)]], ("w", 2.0))])
    more = _lines(tmp_path / "more.shp", [([[(DAM_X, 3000.0), (DAM_X, 3060.0)]], ("v", 2.0))])
    base = {"dem": {"path": str(case / "Inputs" / "dem.asc")},
            "release": {"polygons": str(case / "Inputs" / "REL" / "relA.shp")}}
    config = check_config({**base, "bed": {"dams": "dams.shp", "dam_crest_height": 3}}, base=str(tmp_path))
    assert config["bed"]["dams"] == [str(dams)] and config["bed"]["dam_crest_height"] == 3.0
    config = check_config({**base, "bed": {"dams": ["dams.shp", "more.shp"]}}, base=str(tmp_path))
    assert config["bed"]["dams"] == [str(dams), str(more)] and config["bed"]["dam_crest_height"] is None
    assert check_config(base)["bed"]["dams"] is None
    # the record of a run repeats the list
    (tmp_path / "used.toml").write_text(dump_config(config))
    assert load_config(tmp_path / "used.toml")["bed"]["dams"] == [str(dams), str(more)]
    for bed, message in [
        ({"dams": "none.shp"}, r"^bed\.dams: no such file: .*none\.shp$"),
        ({"dams": ["dams.shp", "none.shp"]}, r"^bed\.dams\[1\]: no such file: .*none\.shp$"),
        ({"dams": []}, r"^bed\.dams: must be a path or a list of paths \(strings\), got \[\]$"),
        ({"dams": 3}, r"^bed\.dams: must be a path or a list of paths"),
        ({"dams": "dams.shp", "dam_crest_height": 0}, r"^bed\.dam_crest_height: must be finite and > 0 \(got 0\)$"),
        ({"dams": "dams.shp", "dam_crest_height": "2"}, r"^bed\.dam_crest_height: must be a number, got the string"),
        ({"dam_crest_height": 2.0}, r"^bed\.dam_crest_height: the crest height of dam lines; only with bed\.dams"),
    ]:
        with pytest.raises(ValueError, match=message):
            check_config({**base, "bed": bed}, base=str(tmp_path))


def test_the_reference_and_the_template_show_the_keys():
    text = run_file_markdown()
    assert "| `dams` |  | an existing file or a list of them | shapefile(s) of dams and walls" in text
    assert "| `dam_crest_height` |  | a number > 0 | crest height (m above the ground)" in text
    assert '# dams = "dams.shp"  # shapefile(s) of dams and walls' in EXAMPLE
    assert "# dam_crest_height = 3.0  # crest height" in EXAMPLE


def test_the_options_go_into_the_configuration(tmp_path):
    case = _case(tmp_path)
    a = _lines(tmp_path / "a.shp", [([[(DAM_X, 3000.0), (DAM_X, 3060.0)]], ("w", 2.0))])
    b = _lines(tmp_path / "b.shp", [([[(DAM_X, 3000.0), (DAM_X, 3060.0)]], ("v", 2.0))])
    args = build_parser().parse_args(["run", str(case / "Inputs" / "dem.asc"), str(case / "Inputs" / "REL" / "relA.shp"),
                                      "--dams", str(a), "--dams", str(b), "--dam-crest-height", "2.5"])
    config = _configuration(args)
    assert config["bed"]["dams"] == [str(a), str(b)] and config["bed"]["dam_crest_height"] == 2.5
    with pytest.raises(SystemExit):
        build_parser().parse_args(["run", "x.toml", "--dam-crest-height", "-1"])


@pytest.fixture
def recorded(monkeypatch):
    """AvalancheFlow.add_dam replaced by a recorder of its calls (so the calls are seen with or without it)."""
    calls = []
    monkeypatch.setattr(AvalancheFlow, "add_dam", lambda self, xy, crest_height, name=None:
                        calls.append((np.array(xy), crest_height, name)), raising=False)
    return calls


def test_build_flow_adds_each_line_with_its_crest_height_and_name(tmp_path, recorded):
    across = [(DAM_X, ORIGIN[1] - 10.0), (DAM_X, ORIGIN[1] + 70.0)]
    bend = [(DAM_X + 20.0, ORIGIN[1] + 5.0), (DAM_X + 30.0, ORIGIN[1] + 25.0), (DAM_X + 20.0, ORIGIN[1] + 45.0)]
    case = _case(tmp_path, dams=[("damA", [([across], ("", 4.0))]), ("damB", [([bend], ("deflector", None))])])
    config = check_config({"case": {"directory": str(case)}, "bed": {"dam_crest_height": 1.5}})
    build_flow(config)
    assert [(c[1], c[2]) for c in recorded] == [(4.0, "damA 0"), (1.5, "deflector")]
    assert np.array_equal(recorded[0][0], np.array(across)) and np.array_equal(recorded[1][0], np.array(bend))


@pytest.mark.parametrize("records, extra, pattern", [
    ([([[(9000.0, 9000.0), (9100.0, 9000.0)]], ("far", 2.0))], [],
     r"bed\.dams: '.*far\.shp', record 0 lies wholly outside the grid \(line extent x 9000\.\.9100"),
    ([([[(DAM_X, 3000.0), (DAM_X, 3060.0)]], ("tall", None))], [],
     r"bed\.dams: '.*tall\.shp', record 0: attribute 'crest_heig' must be a finite crest height >= 0 m \(got None\)"),
    ([([[(DAM_X, 3000.0), (DAM_X, 3060.0)]], ("bare",))], [],
     r"bed\.dams: '.*bare\.shp' has no crest height attribute .* and no --dam-crest-height M \(bed\.dam_crest_height\) "
     r"was given"),
])
def test_bad_dams_of_a_run_are_one_line_errors_before_any_step(capsys, tmp_path, recorded, records, extra, pattern):
    case = _case(tmp_path)
    name = records[0][1][0]
    fields = (("name", "C"),) if len(records[0][1]) == 1 else (("name", "C"), ("crest_heig", "N"))
    path = _lines(tmp_path / f"{name}.shp", records, fields=fields)
    assert main(["run", str(case / "Inputs" / "dem.asc"), str(case / "Inputs" / "REL" / "relA.shp"), "--dams",
                 str(path), "--out", str(tmp_path / "o"), "--quiet", *extra]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and re.search(pattern, err), err
    assert recorded == [] and not (tmp_path / "o" / "run.nc").exists()


# --- the case folder -----------------------------------------------------------------------------------------------


def test_a_case_folders_dam_shapefiles_are_all_read(tmp_path, recorded):
    across = [(DAM_X, ORIGIN[1] - 10.0), (DAM_X, ORIGIN[1] + 70.0)]
    case = _case(tmp_path, dams=[("wallB", [([across], ("b", 3.0))]), ("wallA", [([across], ("a", 2.0))])])
    found = read_case(case)
    dam = case / "Inputs" / "DAM"
    assert found.dams == (str(dam / "wallA.shp"), str(dam / "wallB.shp")) and found.ignored == ()
    assert read_case(_case(tmp_path / "none")).dams == ()
    config = check_config({"case": {"directory": str(case)}})
    assert config["bed"]["dams"] == [str(dam / "wallA.shp"), str(dam / "wallB.shp")]
    build_flow(config)
    assert [(c[1], c[2]) for c in recorded] == [(2.0, "a"), (3.0, "b")]
    # a run file naming the same files agrees with the folder; other files are a conflict
    same = check_config({"case": {"directory": str(case)}, "bed": {"dams": [str(dam / "wallA.shp"),
                                                                             str(dam / "wallB.shp")]}})
    assert same["bed"]["dams"] == config["bed"]["dams"]
    with pytest.raises(ValueError, match=r"^bed\.dams: the case folder .* gives \[.*wallA\.shp.*\]; remove bed\.dams "
                                         r"or case\.directory$"):
        check_config({"case": {"directory": str(case)}, "bed": {"dams": str(dam / "wallA.shp")}})
    # the simulation id holds the dams relative to the folder: the same wherever the folder lies
    moved = {**config, "case": {**config["case"], "directory": "/elsewhere/avaDam"},
             "bed": {**config["bed"], "dams": ["/elsewhere/avaDam/Inputs/DAM/wallA.shp",
                                               "/elsewhere/avaDam/Inputs/DAM/wallB.shp"]},
             "dem": {**config["dem"], "path": "/elsewhere/avaDam/Inputs/dem.asc"},
             "release": {**config["release"], "polygons": "/elsewhere/avaDam/Inputs/REL/relA.shp"}}
    assert simulation_id(moved) == simulation_id(config)
    assert simulation_id({**config, "bed": {**config["bed"], "dams": config["bed"]["dams"][:1]}}) != \
        simulation_id(config)


def test_a_case_folders_dams_without_a_crest_height_need_the_option(capsys, tmp_path, recorded):
    # AvaFrame's DAM lines: POLYLINEZ, the crest as the vertices' z (an elevation), attributes name and slope
    case = tmp_path / "avaZ"
    _case(tmp_path)
    (tmp_path / "avaDam").rename(case)
    crown = [(DAM_X, ORIGIN[1] - 10.0, 560.0), (DAM_X, ORIGIN[1] + 70.0, 560.0)]
    _lines(case / "Inputs" / "DAM" / "dam.shp", [([crown], ("damA", 60.0))], shape_type=shapefile.POLYLINEZ,
           fields=(("name", "C"), ("slope", "N")))
    line = main(["run", "--case", str(case), "--quiet"])
    err = capsys.readouterr().err
    assert line == 1 and err.count("\n") == 1
    assert "bed.dams: '" in err and "dam.shp' has no crest height attribute" in err and "--dam-crest-height M" in err
    assert main(["run", "--case", str(case), "--dam-crest-height", "4", "--max-time", "1", "--quiet"]) == 0
    capsys.readouterr()
    assert [(c[1], c[2]) for c in recorded] == [(4.0, "damA")]
    assert np.array_equal(recorded[0][0], np.array(crown)[:, :2])
    used = load_config(case / "Outputs" / "landlab_avalanche" / "config_used.toml")
    assert used["bed"]["dams"] == [str(case / "Inputs" / "DAM" / "dam.shp")] and used["bed"]["dam_crest_height"] == 4.0


def test_a_wall_across_the_slope_holds_the_flow_end_to_end(tmp_path):
    """A 30 m wall across the whole slope below the release: no mass passes it (the run file's path to add_dam)."""
    across = [(DAM_X, ORIGIN[1] - 10.0), (DAM_X, ORIGIN[1] + 70.0)]
    case = _case(tmp_path, dams=[("wall", [([across], ("wall", 30.0))])])
    flow = build_flow(check_config({"case": {"directory": str(case)}, "physics": {"basal_friction_angle": 20.0}}))
    volume = flow.initial_volume
    for _ in range(30):
        flow.run_one_step(1.0)
    grid = flow.grid
    below = grid.x_of_node > DAM_X
    depth = np.asarray(grid.at_node["avalanche__flow_depth"])
    assert depth[grid.x_of_node < DAM_X].max() > 0.0
    assert np.all(depth[below] == 0.0)
    assert volume > 0.0


def test_a_run_lists_its_dams_and_draws_them_on_its_maps(capsys, tmp_path):
    across = [(DAM_X, ORIGIN[1] - 10.0), (DAM_X, ORIGIN[1] + 70.0)]
    case = _case(tmp_path, dams=[("wall", [([across], ("wall", 30.0))])])
    assert main(["run", "--case", str(case), "--max-time", "1", "--quiet", "--plot", "maps.png"]) == 0
    out = capsys.readouterr().out
    faces = re.search(r"^dam wall: crest 30 m above the ground, on (\d+) faces$", out, re.M)
    assert faces and int(faces.group(1)) > 0
    assert (case / "Outputs" / "landlab_avalanche" / "maps.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
