"""Inputs that are probably mistakes warn, strings are never numbers, and messages show plain numbers.

The rule (``landlab_avalanche._validation``): a numeric parameter takes a
number (an int, a float or a NumPy number) and refuses a string and a bool;
a string names a node field where a field is accepted, and nowhere else.
Legal values that look like mistakes (an angle in radians, a DEM in degrees)
run, with a UserWarning that names the parameter and the value.
"""
import math
import warnings

import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow
from landlab_avalanche._validation import SMALL_ANGLE, SMALL_CELL
from landlab_avalanche.analytic import energy_line_stop_distance, sliding_mass_position, travel_angle
from landlab_avalanche.coupling import AvalancheDeposition, AvalancheRelease
from landlab_avalanche.examples import inclined_plane_to_flat, plane_to_flat_profile
from landlab_avalanche.io import load_dem, release_from_mask, write_raster
from landlab_avalanche.io.release import release_from_slope
from landlab_avalanche.runout import runout
from landlab_avalanche.stop_rule import StopRule

DEPTH = "avalanche__flow_depth"
ELEV = "topographic__elevation"


def make_grid(spacing=5.0, shape=(6, 7), xy_of_lower_left=(0.0, 0.0)):
    """A 30 % slope with a 1 m release on one core node."""
    grid = RasterModelGrid(shape, xy_spacing=spacing, xy_of_lower_left=xy_of_lower_left)
    grid.add_field(ELEV, 0.3 * (grid.x_of_node - grid.x_of_node.min()), at="node")
    h = grid.add_zeros(DEPTH, at="node")
    h[grid.core_nodes[len(grid.core_nodes) // 2]] = 1.0
    return grid


def caught_warnings(action, *args, **kwargs):
    """The UserWarnings ``action(*args, **kwargs)`` issues, and its result."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = action(*args, **kwargs)
    return [w for w in caught if issubclass(w.category, UserWarning)], result


def no_warning(action, *args, **kwargs):
    """``action(*args, **kwargs)`` with every warning made an error: it must issue none."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return action(*args, **kwargs)


# ---------------------------------------------------------------------------
# angles that look like radians
# ---------------------------------------------------------------------------
ANGLE_CASES = (
    ("internal_friction_angle", {}),
    ("basal_friction_angle", {}),
    ("pouliquen_delta1", {"basal_friction": "pouliquen_forterre", "pouliquen_delta2": 32.0}),
    ("pouliquen_delta2", {"basal_friction": "pouliquen_forterre", "pouliquen_delta1": 0.3}),
)


@pytest.mark.parametrize("name, extra", ANGLE_CASES)
def test_an_angle_in_radians_warns_and_still_runs(name, extra):
    grid = make_grid()
    value = 0.52 if name != "pouliquen_delta1" else 0.36  # 30 and 20.6 deg in radians
    caught, flow = caught_warnings(AvalancheFlow, grid, **{name: value, **extra})
    mine = [w for w in caught if str(w.message).startswith(f"{name}:")]
    assert len(mine) == 1, [str(w.message) for w in caught]
    message = str(mine[0].message)
    assert f"{value} deg" in message and "radians?" in message
    assert f"{math.degrees(value):.4g} deg" in message  # what the value would be, read as radians
    assert mine[0].filename == __file__  # shown at the caller's line, not inside the package
    flow.run_one_step(0.5)  # legal: it runs
    assert flow.elapsed_time == 0.5


def test_the_radians_bound_is_documented_and_typical_angles_are_silent():
    assert SMALL_ANGLE == 2.0 and 0.5 * math.pi < SMALL_ANGLE  # every angle of (0, 90) deg in radians lies below
    caught, _ = caught_warnings(AvalancheFlow, make_grid(), internal_friction_angle=1.99)
    assert [str(w.message).split(":")[0] for w in caught] == ["internal_friction_angle"]
    no_warning(AvalancheFlow, make_grid(), internal_friction_angle=SMALL_ANGLE, basal_friction_angle=SMALL_ANGLE)
    no_warning(AvalancheFlow, make_grid(), internal_friction_angle=35.0, basal_friction_angle=30.0)
    no_warning(AvalancheFlow, make_grid(), basal_friction="pouliquen_forterre", pouliquen_delta1=20.9,
               pouliquen_delta2=32.76)


@pytest.mark.parametrize("as_field", (False, True))
def test_a_friction_map_in_radians_warns_once_with_the_count_and_the_smallest(as_field):
    grid = make_grid()
    delta = np.full(grid.number_of_nodes, 30.0)
    core = grid.core_nodes
    delta[core[:3]] = [0.52, 0.35, 0.61]
    delta[grid.boundary_nodes] = 0.1  # not used: no cell there
    if as_field:
        grid.add_field("basal__friction_angle", delta, at="node")
    caught, flow = caught_warnings(
        AvalancheFlow, grid, basal_friction_angle="basal__friction_angle" if as_field else delta
    )
    assert len(caught) == 1
    message = str(caught[0].message)
    assert message.startswith("basal_friction_angle:")
    assert f"3 of {core.size} core nodes" in message and "smallest 0.35 deg" in message and "radians?" in message
    np.testing.assert_allclose(flow.basal_friction_angle[core[:3]], [0.52, 0.35, 0.61], rtol=1e-12)  # not clipped


def test_a_friction_map_in_degrees_is_silent():
    grid = make_grid()
    delta = np.linspace(20.0, 35.0, grid.number_of_nodes)
    no_warning(AvalancheFlow, grid, basal_friction_angle=delta)


def test_setting_the_basal_friction_angle_in_radians_warns():
    flow = AvalancheFlow(make_grid())
    with pytest.warns(UserWarning, match=r"^basal_friction_angle: 0\.61 deg .*radians\?"):
        flow.basal_friction_angle = 0.61
    np.testing.assert_allclose(flow.basal_friction_angle, 0.61, rtol=1e-12)


def test_a_critical_release_angle_in_radians_warns():
    grid = make_grid()
    grid.add_ones("soil__depth", at="node")
    with pytest.warns(UserWarning, match=r"^critical_angle: 0\.61 deg .*radians\?"):
        release = AvalancheRelease(grid, critical_angle=0.61)
    assert release.critical_angle == 0.61
    no_warning(AvalancheRelease, grid, critical_angle=35.0)


# ---------------------------------------------------------------------------
# cells below a centimetre, DEMs in degrees
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("spacing", ((4.5e-5, 4.5e-5), (5.0, 0.005)))
def test_cells_below_a_centimetre_warn_and_still_run(spacing):
    grid = make_grid(spacing=spacing)
    caught, flow = caught_warnings(AvalancheFlow, grid)
    assert len(caught) == 1
    message = str(caught[0].message)
    assert message.startswith("grid:") and f"dx = {spacing[0]}, dy = {spacing[1]} m" in message
    assert "degrees?" in message and "projected CRS in metres" in message
    flow.run_one_step(1e-4)
    assert flow.elapsed_time == 1e-4


def test_centimetre_and_five_metre_cells_are_silent():
    assert SMALL_CELL == 0.01
    no_warning(AvalancheFlow, make_grid(spacing=SMALL_CELL))
    flow = no_warning(AvalancheFlow, make_grid(spacing=5.0, xy_of_lower_left=(273550.0, 5189300.0)))
    no_warning(flow.run_one_step, 1.0)


def write_asc(path, *, x0, y0, cell, prj=None):
    values = "\n".join(" ".join(str(100.0 - 3 * c - r) for c in range(4)) for r in range(3))
    path.write_text(
        f"NCOLS 4\nNROWS 3\nXLLCORNER {x0}\nYLLCORNER {y0}\nCELLSIZE {cell}\nNODATA_VALUE -9999\n{values}\n"
    )
    if prj is not None:
        path.with_suffix(".prj").write_text(prj)
    return path


WKT_UTM32 = (
    'PROJCS["WGS 84 / UTM zone 32N",GEOGCS["WGS 84",DATUM["WGS_1984",'
    'SPHEROID["WGS 84",6378137,298.257223563]],PRIMEM["Greenwich",0],'
    'UNIT["degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],'
    'PARAMETER["latitude_of_origin",0],PARAMETER["central_meridian",9],'
    'PARAMETER["scale_factor",0.9996],PARAMETER["false_easting",500000],'
    'PARAMETER["false_northing",0],UNIT["metre",1],AUTHORITY["EPSG","32632"]]'
)


def test_a_dem_in_degrees_without_a_crs_warns_that_it_looks_geographic(tmp_path):
    path = write_asc(tmp_path / "ll.asc", x0=9.0, y0=47.0, cell=4.5e-5)
    caught, grid = caught_warnings(load_dem, path)
    assert len(caught) == 1
    message = str(caught[0].message)
    assert message.startswith("path:") and "ll.asc" in message
    assert "no CRS" in message and "look geographic" in message
    assert "degrees?" in message and "projected CRS in metres" in message
    assert "within [-180, 180]" in message and "within [-90, 90]" in message
    assert grid.dx == 4.5e-5  # legal: the grid is returned as read
    # the practitioner's run: the component warns about the cells too
    grid.add_zeros(DEPTH, at="node")
    caught, _ = caught_warnings(AvalancheFlow, grid)
    assert [str(w.message).split(":")[0] for w in caught] == ["grid"]


def test_small_cells_with_a_projected_crs_or_far_coordinates_warn_only_of_the_cell_size(tmp_path):
    for path in (
        write_asc(tmp_path / "utm.asc", x0=9.0, y0=47.0, cell=0.005, prj=WKT_UTM32),
        write_asc(tmp_path / "far.asc", x0=273550.0, y0=5189300.0, cell=0.005),
    ):
        caught, _ = caught_warnings(load_dem, path)
        assert len(caught) == 1
        message = str(caught[0].message)
        assert "below 0.01 m" in message and "degrees?" in message and "look geographic" not in message


@pytest.mark.parametrize(
    "x0, y0, cell, prj",
    (
        (273550.0, 5189300.0, 5.0, WKT_UTM32),  # UTM coordinates, 5 m cells
        (273550.0, 5189300.0, 5.0, None),
        (9.0, 47.0, 5.0, None),  # a local grid near the origin with 5 m cells
        (0.0, 0.0, SMALL_CELL, None),
    ),
)
def test_typical_dems_load_without_a_warning(tmp_path, x0, y0, cell, prj):
    grid = no_warning(load_dem, write_asc(tmp_path / "dem.asc", x0=x0, y0=y0, cell=cell, prj=prj))
    assert grid.dx == cell


# ---------------------------------------------------------------------------
# strings are never numbers
# ---------------------------------------------------------------------------
SCALAR_PARAMETERS = {
    "internal_friction_angle": ("35", "deg"),
    "density": ("2000", "kg/m3"),
    "g": ("9.81", "m/s2"),
    "cfl": ("0.4", "(-)"),
    "thin_layer": ("1e-6", "m"),
    "strain_rate_regularization": ("1e-3", "1/s"),
    "k_min": ("0.05", "(-)"),
    "k_max": ("20", "(-)"),
    "peak_threshold": ("0.01", "m"),
    "cohesion": ("0", "Pa"),
    "upsilon_max": ("0.95", "(-)"),
}


@pytest.mark.parametrize("name", sorted(SCALAR_PARAMETERS))
def test_a_number_as_a_string_is_refused_by_every_scalar_parameter(name):
    text, units = SCALAR_PARAMETERS[name]
    with pytest.raises(ValueError) as info:
        AvalancheFlow(make_grid(), **{name: text})
    where = "(-)" if units == "(-)" else f"in {units}"
    assert str(info.value) == f"{name}: must be a number {where}, got the string '{text}'"


def test_the_message_of_the_issue():
    with pytest.raises(ValueError) as info:
        AvalancheFlow(make_grid(), density="2000")
    assert str(info.value) == "density: must be a number in kg/m3, got the string '2000'"


NODE_PARAMETERS = {
    "basal_friction_angle": {},
    "voellmy_mu": {"basal_friction": "voellmy"},
    "voellmy_xi": {"basal_friction": "voellmy"},
    "yield_stress": {"basal_friction": "voellmy"},
    "pouliquen_delta1": {"basal_friction": "pouliquen_forterre"},
    "pouliquen_delta2": {"basal_friction": "pouliquen_forterre"},
    "pouliquen_beta": {"basal_friction": "pouliquen_forterre"},
    "pouliquen_length": {"basal_friction": "pouliquen_forterre"},
    "entrainment_coefficient": {},
}


@pytest.mark.parametrize("name", sorted(NODE_PARAMETERS))
def test_a_string_names_a_node_field_and_a_missing_one_is_named(name):
    extra = NODE_PARAMETERS[name]
    with pytest.raises(ValueError) as info:
        AvalancheFlow(make_grid(), **{name: "30", **extra})
    message = str(info.value)
    assert message.startswith(f"{name}: no node field named '30'")
    assert "not as a string" in message and "names a node field" in message
    with pytest.raises(ValueError) as info:
        AvalancheFlow(make_grid(), **{name: "friction__map", **extra})
    assert str(info.value).startswith(f"{name}: no node field named 'friction__map'")
    assert ELEV in str(info.value)  # the fields there are


@pytest.mark.parametrize("name, value", (("voellmy_mu", 0.2), ("entrainment_coefficient", 0.01)))
def test_a_node_parameter_from_a_field(name, value):
    grid = make_grid()
    grid.at_node["map"] = np.full(grid.number_of_nodes, value)
    kwargs = {name: "map", **NODE_PARAMETERS[name]}
    by_field = AvalancheFlow(grid, **kwargs)
    grid_2 = make_grid()
    by_number = AvalancheFlow(grid_2, **{**kwargs, name: value})
    by_field.run_one_step(1.0)
    by_number.run_one_step(1.0)
    np.testing.assert_array_equal(grid.at_node[DEPTH], grid_2.at_node[DEPTH])


@pytest.mark.parametrize(
    "values",
    (["30"] * 42, [True] * 42, np.full(42, "30"), [30.0] * 41 + [None]),
    ids=("strings", "bools", "string-array", "with-None"),
)
def test_a_node_array_must_hold_numbers(values):
    grid = make_grid()
    assert grid.number_of_nodes == 42
    with pytest.raises(ValueError, match=r"^basal_friction_angle: must be a number in deg, an array"):
        AvalancheFlow(grid, basal_friction_angle=values)


@pytest.mark.parametrize("name", ("density", "internal_friction_angle", "cfl", "basal_friction_angle", "voellmy_mu"))
@pytest.mark.parametrize("flag", (True, np.bool_(False)))
def test_bools_are_not_numbers(name, flag):
    with pytest.raises(ValueError) as info:
        AvalancheFlow(make_grid(), **{name: flag, "basal_friction": "voellmy"})
    assert str(info.value).startswith(f"{name}: must be a number") and f"the bool {bool(flag)}" in str(info.value)


def test_numpy_numbers_and_ints_are_numbers():
    grid = make_grid()
    flow = no_warning(
        AvalancheFlow, grid, internal_friction_angle=np.int64(35), basal_friction_angle=np.float32(25.0),
        density=2000, g=np.float64(9.81), cfl=np.array(0.4), cohesion=np.int32(0),
    )
    assert (flow.internal_friction_angle, flow.density, flow.g, flow.cfl) == (35.0, 2000.0, 9.81, 0.4)
    assert all(type(v) is float for v in (flow.internal_friction_angle, flow.density, flow.g, flow.cfl))
    flow.run_one_step(np.int64(1))
    flow.run_until_stopped(np.float32(2.0), kinetic_energy_fraction=np.float64(0.01))
    assert flow.elapsed_time > 1.0


@pytest.mark.parametrize("bad, shown", (("5", "the string '5'"), (True, "the bool True"), ([5.0], "list [5.0]")))
def test_run_arguments_take_numbers_only(bad, shown):
    flow = AvalancheFlow(make_grid())
    with pytest.raises(ValueError) as info:
        flow.run_one_step(bad)
    assert str(info.value) == f"dt: must be a number in s, got {shown}"
    with pytest.raises(ValueError) as info:
        flow.run_until_stopped(bad)
    assert str(info.value) == f"max_time: must be a number in s, got {shown}"
    with pytest.raises(ValueError) as info:
        flow.run_until_stopped(10.0, kinetic_energy_fraction=bad)
    assert str(info.value) == f"kinetic_energy_fraction: must be a number (-), got {shown}"
    assert flow.elapsed_time == 0.0


def test_setters_take_numbers_only():
    flow = AvalancheFlow(make_grid())
    with pytest.raises(ValueError, match=r"^cfl: must be a number \(-\), got the string '0\.3'$"):
        flow.cfl = "0.3"
    with pytest.raises(ValueError, match=r"^basal_friction_angle: no node field named '30'"):
        flow.basal_friction_angle = "30"
    assert flow.cfl == 0.4
    np.testing.assert_allclose(flow.basal_friction_angle, 25.0, rtol=1e-12)


def test_the_other_public_functions_take_numbers_only(tmp_path):
    grid = make_grid()
    grid.add_ones("soil__depth", at="node")
    cases = (
        ("critical_angle", lambda: AvalancheRelease(grid, critical_angle="35")),
        ("min_soil_depth", lambda: AvalancheRelease(grid, min_soil_depth="0.1")),
        ("release_fraction", lambda: AvalancheRelease(grid, release_fraction="1")),
        ("dt", lambda: AvalancheRelease(grid).run_one_step("1")),
        ("dt", lambda: AvalancheDeposition(grid).run_one_step("1")),
        ("cell_size", lambda: inclined_plane_to_flat(cell_size="10")),
        ("slope_angle", lambda: inclined_plane_to_flat(cell_size=10.0, slope_angle="35")),
        ("release_size[0]", lambda: inclined_plane_to_flat(cell_size=10.0, release_size=("100", 100.0))),
        ("bend_radius", lambda: plane_to_flat_profile(0.0, bend_radius="100")),
        ("thickness_threshold", lambda: runout(None, thickness_threshold="0.1")),
        ("thickness", lambda: release_from_mask(grid, np.ones(grid.number_of_nodes, dtype=bool), "1.0")),
        ("thickness", lambda: release_from_slope(grid, "1.0", 10.0)),
        ("min_angle", lambda: release_from_slope(grid, 1.0, "10")),
        ("nodata", lambda: write_raster(grid, ELEV, tmp_path / "z.asc", nodata="-9999")),
        ("nodata", lambda: load_dem(write_asc(tmp_path / "d.asc", x0=0.0, y0=0.0, cell=5.0), nodata="-9999")),
        ("kinetic_energy_fraction", lambda: StopRule("0.01")),
        ("horizontal_distance", lambda: travel_angle(100.0, 0.0, "300")),
        ("friction_angle", lambda: energy_line_stop_distance(100.0, "30")),
        ("t", lambda: sliding_mass_position("2", 35.0, 25.0)),
    )
    for name, call in cases:
        with pytest.raises(ValueError) as info:
            call()
        message = str(info.value)
        assert message.startswith(f"{name}: must be a number") and "the string '" in message, message


def test_the_command_line_checks_still_read_text():
    from landlab_avalanche.cli import build_parser

    args = build_parser().parse_args(["example", "--friction-angle", "30"])
    assert args.friction_angle == 30.0


# ---------------------------------------------------------------------------
# messages show plain numbers
# ---------------------------------------------------------------------------
def test_messages_show_numpy_scalars_as_plain_numbers(tmp_path):
    cases = (
        lambda: AvalancheFlow(make_grid(), earth_pressure=np.float64(273550.0)),
        lambda: AvalancheFlow(make_grid(), curvature=np.float64(273550.0)),
        lambda: inclined_plane_to_flat(release_size=(np.float64(273550.0),)),
        lambda: load_dem(write_asc(tmp_path / "d.asc", x0=0.0, y0=0.0, cell=5.0), boundaries=np.float64(273550.0)),
        lambda: release_from_mask(make_grid(), np.ones(42, dtype=bool), 1.0, measured=np.float64(273550.0)),
        lambda: AvalancheDeposition(make_grid(), if_moving=np.float64(273550.0)),
    )
    for call in cases:
        with pytest.raises(ValueError) as info:
            call()
        message = str(info.value)
        assert "273550.0" in message and "np.float64" not in message, message
