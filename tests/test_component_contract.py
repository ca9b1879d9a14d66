"""Landlab's component contract for every component of landlab_avalanche.

Metadata (``_info``, ``_name``, ``_unit_agnostic``, ``_cite_as``), field names
shared with Landlab's own components, ``run_one_step(dt)``, the citation
registry, the BMI wrapper, boundary-condition changes, the diagnostic
properties and the reaction to a DEM changed in place.
"""
import inspect
import math

import numpy as np
import pytest
from landlab import RasterModelGrid, registry
from landlab.bmi import wrap_as_bmi

import landlab_avalanche
from landlab_avalanche import AvalancheFlow

COMPONENTS = tuple(landlab_avalanche.COMPONENTS)
INFO_KEYS = {"dtype", "intent", "optional", "units", "mapping", "doc"}
G = 9.81


def _ids(cls):
    return cls.__name__


def _landlab_fields():
    """(doc, units) of every field name used by Landlab's own components."""
    import landlab.components

    seen = {}
    for cls in landlab.components.COMPONENTS:
        for name, info in getattr(cls, "_info", {}).items():
            seen.setdefault(name, set()).add((info["doc"], info["units"]))
    return seen


def _required_inputs(cls):
    return [
        (name, info["mapping"])
        for name, info in cls._info.items()
        if "in" in info["intent"] and not info["optional"]
    ]


def _build_default(cls):
    grid = RasterModelGrid((10, 10))
    for name, at in _required_inputs(cls):
        grid.add_zeros(name, at=at, dtype=np.float64)
    return grid, cls(grid)


def plane_grid(shape=(7, 12), spacing=(2.0, 2.0), slope=35.0, closed=False):
    """A plane descending toward +x at ``slope`` degrees."""
    grid = RasterModelGrid(shape, xy_spacing=spacing)
    if closed:
        grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_field("topographic__elevation", -math.tan(math.radians(slope)) * grid.x_of_node, at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    return grid


# ---------------------------------------------------------------------------
# metadata
# ---------------------------------------------------------------------------
def test_package_lists_its_components():
    assert AvalancheFlow in COMPONENTS
    import landlab

    for cls in COMPONENTS:
        assert issubclass(cls, landlab.Component)


@pytest.mark.parametrize("cls", COMPONENTS, ids=_ids)
def test_info_entries_have_exactly_the_six_keys(cls):
    assert cls._info
    for name, info in cls._info.items():
        assert set(info) == INFO_KEYS, name
        assert info["intent"] in ("in", "out", "inout"), name
        assert isinstance(info["optional"], bool), name
        assert info["mapping"] in RasterModelGrid.VALID_LOCATIONS, name
        assert isinstance(info["units"], str) and info["units"], name
        assert isinstance(info["doc"], str) and info["doc"].strip(), name
        # a numeric field type, as every field of Landlab's own components has
        assert np.dtype(info["dtype"]).kind in "biuf", name


@pytest.mark.parametrize("cls", COMPONENTS, ids=_ids)
def test_info_dtypes_are_landlabs_for_shared_fields(cls):
    """A field that Landlab's components also use has the dtype they give it (so they can share it)."""
    import landlab.components

    for name, info in cls._info.items():
        theirs = {
            np.dtype(other._info[name]["dtype"])
            for other in landlab.components.COMPONENTS
            if name in getattr(other, "_info", {})
        }
        if theirs:
            assert np.dtype(info["dtype"]) in theirs, (name, info["dtype"], theirs)


@pytest.mark.parametrize("cls", COMPONENTS, ids=_ids)
def test_fields_the_component_creates_have_the_documented_dtype(cls):
    """Every field the component adds to the grid when it is built has the dtype of its _info entry."""
    grid = RasterModelGrid((10, 10))
    for name, at in _required_inputs(cls):
        grid.add_zeros(name, at=at, dtype=np.float64)
    before = {(at, name) for at in RasterModelGrid.VALID_LOCATIONS for name in grid[at]}
    cls(grid)
    created = 0
    for name, info in cls._info.items():
        if (info["mapping"], name) in before:
            continue
        field = grid[info["mapping"]]
        if name in field:
            created += 1
            assert field[name].dtype == np.dtype(info["dtype"]), name
    assert created > 0 or all(not info["optional"] and "in" in info["intent"] for info in cls._info.values())


@pytest.mark.parametrize("cls", COMPONENTS, ids=_ids)
def test_name_unit_agnostic_and_citation(cls):
    assert cls._name == cls.__name__
    assert isinstance(cls._unit_agnostic, bool)
    assert isinstance(cls._cite_as, str) and cls._cite_as.strip()
    assert "@article" in cls._cite_as
    assert cls.cite_as == cls._cite_as


@pytest.mark.parametrize("cls", COMPONENTS, ids=_ids)
def test_field_names_have_a_double_underscore(cls):
    for name in cls._info:
        assert "__" in name, name
        assert not name.startswith("_") and not name.endswith("_"), name


@pytest.mark.parametrize("cls", COMPONENTS, ids=_ids)
def test_field_names_shared_with_landlab_keep_their_meaning(cls):
    landlab_fields = _landlab_fields()
    shared = [name for name in cls._info if name in landlab_fields]
    assert "topographic__elevation" in shared
    assert landlab_fields["topographic__elevation"] == {("Land surface topographic elevation", "m")}
    for name in shared:
        ours = (cls._info[name]["doc"], cls._info[name]["units"])
        assert ours in landlab_fields[name], (name, ours, landlab_fields[name])


@pytest.mark.parametrize("cls", COMPONENTS, ids=_ids)
def test_run_one_step_takes_dt(cls):
    params = inspect.signature(cls.run_one_step).parameters
    assert "dt" in params
    assert params["dt"].kind is inspect.Parameter.POSITIONAL_OR_KEYWORD


# ---------------------------------------------------------------------------
# a default build on a 10 x 10 raster
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("cls", COMPONENTS, ids=_ids)
def test_default_build_runs_and_provides_every_output(cls):
    grid, comp = _build_default(cls)
    comp.run_one_step(1.0)
    for name, info in cls._info.items():
        if "out" in info["intent"]:
            field = grid[info["mapping"]]
            assert name in field, name
            assert field[name].dtype == np.dtype(info["dtype"]), name
            assert field[name].shape == (grid.size(info["mapping"]),), name
            if "NaN where" in info["doc"]:  # documented missing values, e.g. never reached
                assert not np.any(np.isinf(field[name])), name
            else:
                assert np.all(np.isfinite(field[name])), name


def _created_fields():
    cases = []
    for cls in COMPONENTS:
        required = {name for name, _ in _required_inputs(cls)}
        for name, info in cls._info.items():
            if "out" in info["intent"] and name not in required:
                cases.append(pytest.param(cls, name, id=f"{cls.__name__}-{name}"))
    return cases


@pytest.mark.parametrize("cls, name", _created_fields())
def test_fields_created_by_the_component_carry_the_declared_units(cls, name):
    grid, _ = _build_default(cls)
    at = cls._info[name]["mapping"]
    assert grid.field_units(name, at=at) == cls._info[name]["units"]


def test_registry_holds_the_citation_after_instantiation():
    _build_default(AvalancheFlow)
    assert "AvalancheFlow" in registry.registered
    citations = registry.format_citations()
    assert "@article{fei2016yield" in citations
    assert "10.1016/j.mechrescom.2016.02.004" in citations
    own = registry.format_citation(AvalancheFlow)
    assert own.splitlines()[0] == "## AvalancheFlow"
    words = " ".join(own.split())  # the registry wraps long lines
    assert "A three-dimensional yield-criterion-based flow model for avalanches" in words


# ---------------------------------------------------------------------------
# BMI
# ---------------------------------------------------------------------------
BMI_CONFIG = """
avalanche_flow:
  basal_friction_angle: 25.0
  internal_friction_angle: 33.0
  earth_pressure: hydrostatic
clock:
  start: 0.0
  stop: 10.0
  step: 0.5
grid:
  RasterModelGrid:
    - [6, 9]
    - xy_spacing: [2.0, 2.0]
    - fields:
        node:
          topographic__elevation:
            plane:
              - point: [0.0, 0.0, 20.0]
                normal: [0.7, 0.0, 1.0]
          avalanche__flow_depth:
            constant:
              - where: CORE_NODE
                value: 1.5
    - boundary_conditions:
      - set_closed_boundaries_at_grid_edges: [true, true, true, true]
"""


def test_bmi_wrapper(tmp_path):
    path = tmp_path / "avalanche.yaml"
    path.write_text(BMI_CONFIG)
    bmi = wrap_as_bmi(AvalancheFlow)()
    bmi.initialize(str(path))

    assert bmi.get_component_name() == AvalancheFlow._name
    assert set(bmi.get_input_var_names()) == set(AvalancheFlow.input_var_names) | {"boundary_condition_flag"}
    assert set(bmi.get_output_var_names()) == set(AvalancheFlow.output_var_names) | {"boundary_condition_flag"}
    for name in AvalancheFlow.input_var_names + AvalancheFlow.output_var_names:
        assert bmi.get_var_units(name) == AvalancheFlow._info[name]["units"]
        assert bmi.get_var_location(name) == "node"
        assert bmi.get_var_type(name) == "float64"
    # the YAML section reached the component
    base = bmi._base
    assert base.internal_friction_angle == 33.0
    assert base.earth_pressure == "hydrostatic"
    np.testing.assert_allclose(base.basal_friction_angle[base.grid.core_nodes], 25.0)

    n = bmi.get_grid_size(0)
    h0 = np.empty(n)
    bmi.get_value("avalanche__flow_depth", h0)
    core = base.grid.core_nodes
    np.testing.assert_array_equal(h0[core], 1.5)
    assert bmi.get_current_time() == 0.0

    bmi.update()
    assert bmi.get_current_time() == 0.5
    assert base.elapsed_time == 0.5
    h1 = np.empty(n)
    assert bmi.get_value("avalanche__flow_depth", h1) is h1
    assert np.all(np.isfinite(h1)) and not np.array_equal(h1, h0)  # a 35 deg bed, delta 25: it slides

    # the same run done directly gives the same state
    grid = RasterModelGrid((6, 9), xy_spacing=2.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_field("topographic__elevation", 20.0 - 0.7 * grid.x_of_node, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    h[grid.core_nodes] = 1.5
    direct = AvalancheFlow(grid, basal_friction_angle=25.0, internal_friction_angle=33.0, earth_pressure="hydrostatic")
    direct.run_one_step(0.5)
    np.testing.assert_allclose(h1, h, rtol=1e-12, atol=1e-14)
    assert base.volume == pytest.approx(base.initial_volume, rel=1e-12)


# ---------------------------------------------------------------------------
# boundary conditions changed after creation
# ---------------------------------------------------------------------------
def _block_at_the_outlet(close_after):
    grid = plane_grid(shape=(6, 10), slope=35.0)
    h = grid.at_node["avalanche__flow_depth"]
    cols = grid.x_of_node >= grid.x_of_node.max() - 3 * grid.dx
    h[np.intersect1d(np.flatnonzero(cols), grid.core_nodes)] = 1.0
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, earth_pressure="hydrostatic")
    if close_after:
        grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    v0 = flow.volume
    for _ in range(4):
        flow.run_one_step(0.5)
    return flow, v0


def test_open_boundary_lets_mass_out():
    flow, v0 = _block_at_the_outlet(close_after=False)
    assert flow.volume_out > 0.0
    assert flow.volume + flow.volume_out == pytest.approx(v0, rel=1e-12)


def test_closing_the_edges_after_creation_is_honoured():
    flow, v0 = _block_at_the_outlet(close_after=True)
    assert flow.volume_out == 0.0
    assert flow.volume == pytest.approx(v0, rel=1e-12)
    h = flow.grid.at_node["avalanche__flow_depth"]
    assert np.all(h[flow.grid.boundary_nodes] == 0.0)


# ---------------------------------------------------------------------------
# diagnostic properties
# ---------------------------------------------------------------------------
@pytest.fixture
def sliding():
    grid = plane_grid(shape=(8, 14), spacing=(2.0, 3.0), slope=30.0, closed=True)
    grid.at_node["topographic__elevation"] += 0.2 * grid.y_of_node  # a plane oblique to the grid
    h = grid.at_node["avalanche__flow_depth"]
    rows, cols = grid.shape
    for r in range(2, 5):
        for c in range(3, 7):
            h[r * cols + c] = 1.2
    flow = AvalancheFlow(grid, basal_friction_angle=18.0, density=1800.0)
    return grid, flow


def test_elapsed_time_accumulates_the_steps(sliding):
    grid, flow = sliding
    assert flow.elapsed_time == 0.0
    assert flow.number_of_substeps == 0
    total = 0.0
    for dt in (0.1, 0.25, 0.05, 0.3):
        flow.run_one_step(dt)
        total += dt
        assert flow.elapsed_time == total
    assert flow.number_of_substeps >= 4


def test_volume_and_kinetic_energy_from_the_fields(sliding):
    grid, flow = sliding
    flow.run_one_step(0.4)
    h = grid.at_node["avalanche__flow_depth"]
    speed = grid.at_node["avalanche__speed"]
    beta = grid.at_node["topographic__slope_angle"]
    core = grid.core_nodes
    bed_area = grid.dx * grid.dy / np.cos(beta[core])
    assert flow.volume == pytest.approx(float(np.sum(h[core] * bed_area)), rel=1e-12)
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)
    ke = float(np.sum(0.5 * 1800.0 * h[core] * speed[core] ** 2 * bed_area))
    assert ke > 0.0
    assert flow.kinetic_energy == pytest.approx(ke, rel=1e-10)


def test_speed_is_the_magnitude_of_the_bed_parallel_velocity(sliding):
    grid, flow = sliding
    flow.run_one_step(0.4)
    u = grid.at_node["avalanche__x_velocity"]
    v = grid.at_node["avalanche__y_velocity"]
    z = grid.at_node["topographic__elevation"]
    bx = (z[1] - z[0]) / grid.dx  # a plane: exact gradient
    by = (z[grid.shape[1]] - z[0]) / grid.dy
    w = bx * u + by * v  # vertical component of a vector tangent to the bed
    np.testing.assert_allclose(grid.at_node["avalanche__speed"], np.sqrt(u * u + v * v + w * w), rtol=1e-12)


def test_calc_time_step(sliding):
    grid, flow = sliding
    dt = flow.calc_time_step()
    assert isinstance(dt, float) and 0.0 < dt < math.inf
    flow.run_one_step(0.2)
    assert 0.0 < flow.calc_time_step() < math.inf

    dry = plane_grid(shape=(5, 5), closed=True)
    assert AvalancheFlow(dry).calc_time_step() == math.inf


@pytest.mark.parametrize("earth_pressure", ["hydrostatic", "yield_criterion"])
def test_calc_time_step_of_a_column_at_rest_with_unequal_spacing(earth_pressure):
    # K = 1, and the yield criterion solved on its yield set: the stress is implicit, not bound by the CFL
    # condition, only the explicit K = 1 flux stage is
    dx, dy, h0 = 1.5, 4.0, 0.8
    grid = RasterModelGrid((5, 6), xy_spacing=(dx, dy))
    grid.add_zeros("topographic__elevation", at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    h[grid.core_nodes] = h0
    flow = AvalancheFlow(grid, earth_pressure=earth_pressure, basal_friction_angle=30.0, cfl=0.3)
    c = math.sqrt(G * h0)  # gravity-wave speed
    assert flow.calc_time_step() == pytest.approx(0.3 / (c / dx + c / dy), rel=1e-12)


@pytest.mark.parametrize("earth_pressure", ["yield_criterion", "savage_hutter"])
def test_time_step_takes_the_largest_k_of_the_law_not_the_k_at_rest(earth_pressure):
    # at rest K = 1, but an explicit law can switch to its passive value within a step (the yield
    # criterion explicitly: the capped scheme)
    from landlab_avalanche.physics.earth_pressure import (
        largest_savage_hutter_k,
        largest_yield_criterion_k,
    )
    from landlab_avalanche.physics.yield_criteria import upsilon_table

    dx, dy, h0, phi, delta = 1.5, 4.0, 0.8, 35.0, 30.0
    grid = RasterModelGrid((5, 6), xy_spacing=(dx, dy))
    grid.add_zeros("topographic__elevation", at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    h[grid.core_nodes] = h0
    flow = AvalancheFlow(
        grid, internal_friction_angle=phi, basal_friction_angle=delta, earth_pressure=earth_pressure, cfl=0.3,
        **({"stress_solve": "capped"} if earth_pressure == "yield_criterion" else {}),
    )
    if earth_pressure == "yield_criterion":
        k = largest_yield_criterion_k(upsilon_table(phi, "matsuoka_nakai"), 0.05, 20.0)
    else:
        k = largest_savage_hutter_k(math.cos(math.radians(phi)) ** 2, math.tan(math.radians(delta)))
    assert k > 3.0
    c = math.sqrt(k * G * h0)
    assert flow.calc_time_step() == pytest.approx(0.3 / (c / dx + c / dy), rel=1e-12)


@pytest.mark.parametrize(("earth_pressure", "speed"), [("yield_criterion", 3.0), ("none", 3.0), ("none", 0.0)])
def test_time_step_from_the_wet_box_pass_is_the_cfl_rate_to_the_last_bit(earth_pressure, speed):
    # the sub-step takes its CFL rate from the pass that refits the wet box (the largest
    # acceleration term from the steepest wet cell); on rough terrain with moving, resting
    # and thin cells it must be exactly what wet_region.cfl_rate gives (with speed 0 and no
    # pressure only the acceleration term is left)
    from landlab_avalanche.numerics import wet_region

    rng = np.random.default_rng(3)
    grid = RasterModelGrid((30, 40), xy_spacing=(2.0, 3.0))
    n = grid.number_of_nodes
    grid.add_field("topographic__elevation", 0.5 * grid.x_of_node + 3.0 * rng.random(n), at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    wet = (rng.random(n) < 0.4) & (grid.status_at_node == grid.BC_NODE_IS_CORE)
    h[wet] = rng.uniform(0.0, 2.0, wet.sum())
    flow = AvalancheFlow(grid, earth_pressure=earth_pressure, cfl=0.4)
    grid.at_node["avalanche__x_velocity"][wet] = speed * rng.standard_normal(wet.sum())
    grid.at_node["avalanche__y_velocity"][wet] = speed * rng.standard_normal(wet.sum())
    dt = flow.calc_time_step()
    s = flow._solver
    rate = wet_region.cfl_rate(
        s.U, s.T, s.status, G, s.wave_k, 0.4, grid.dx, grid.dy, np.array([0, grid.shape[0], 0, grid.shape[1]]),
        np.tile(np.array([0, grid.shape[1]]), (grid.shape[0], 1)),
    )
    assert 0.0 < dt == 0.4 / rate


def test_substeps_counted_after_a_wet_step(sliding):
    grid, flow = sliding
    flow.run_one_step(0.3)
    assert flow.number_of_substeps >= 1


# ---------------------------------------------------------------------------
# the DEM changed in place
# ---------------------------------------------------------------------------
def test_slope_follows_an_in_place_change_of_the_dem():
    grid = plane_grid(shape=(6, 8), slope=20.0, closed=False)
    h = grid.at_node["avalanche__flow_depth"]
    h[grid.core_nodes[:3]] = 0.5
    flow = AvalancheFlow(grid, basal_friction_angle=30.0)
    beta = grid.at_node["topographic__slope_angle"]
    core = grid.core_nodes
    np.testing.assert_allclose(beta[core], math.radians(20.0), rtol=1e-12)
    flow.run_one_step(0.1)
    z = grid.at_node["topographic__elevation"]
    z[:] = 0.4 * grid.x_of_node - 0.3 * grid.y_of_node  # |grad| = 0.5
    flow.run_one_step(0.1)
    expected = math.atan(0.5)
    np.testing.assert_allclose(grid.at_node["topographic__slope_angle"][core], expected, rtol=1e-12)
    assert grid.at_node["topographic__slope_angle"] is beta  # still the same field


# ---------------------------------------------------------------------------
# unequal node spacing
# ---------------------------------------------------------------------------
def test_unequal_spacing_slides_at_the_analytic_acceleration():
    """Pressureless sheet on a plane, clear of the walls: no internal force, the same
    Coulomb deceleration for all the (downslope-moving) mass, so its mass-weighted mean
    bed-parallel speed is a t with a = g (sin b - tan d cos b)."""
    beta, delta, t, n = 30.0, 20.0, 0.6, 6
    grid = RasterModelGrid((14, 16), xy_spacing=(1.5, 2.5))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    # the plane descends toward +y this time, across the longer spacing
    grid.add_field("topographic__elevation", -math.tan(math.radians(beta)) * grid.y_of_node, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    rows, cols = grid.shape
    block = [r * cols + c for r in range(2, 4) for c in range(4, 10)]
    h[block] = 1.0
    flow = AvalancheFlow(grid, basal_friction_angle=delta, earth_pressure="none")
    core = grid.core_nodes
    np.testing.assert_allclose(grid.at_node["topographic__slope_angle"][core], math.radians(beta), rtol=1e-12)
    for _ in range(n):
        flow.run_one_step(t / n)
    acc = G * (math.sin(math.radians(beta)) - math.tan(math.radians(delta)) * math.cos(math.radians(beta)))
    mass = h / np.cos(grid.at_node["topographic__slope_angle"])
    speed = grid.at_node["avalanche__speed"]
    assert np.sum(mass * speed) / np.sum(mass) == pytest.approx(acc * t, rel=1e-5)
    wet = h > 0.0
    assert np.all(h.reshape(grid.shape)[-4:] == 0.0)  # the sheet is clear of the downhill wall
    np.testing.assert_allclose(grid.at_node["avalanche__x_velocity"][wet], 0.0, atol=1e-12)
    assert np.all(grid.at_node["avalanche__y_velocity"][wet & (h > 1e-3)] > 0.0)  # downhill is +y
    # the body of the sheet moves at the analytic speed
    body = h > 0.5
    np.testing.assert_allclose(speed[body], acc * t, rtol=2e-2)
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)
