"""Bad input is refused with a message that names the parameter or field (and the value),
and good input is taken as given: nothing is silently clipped or rewritten."""
import math

import numpy as np
import pytest
from landlab import FieldError, HexModelGrid, RasterModelGrid

from landlab_avalanche import YIELD_CRITERIA, AvalancheFlow

DEPTH = "avalanche__flow_depth"
ELEV = "topographic__elevation"
LOOPED = 3


def make_grid(shape=(6, 7), slope=0.3, release=1.0):
    grid = RasterModelGrid(shape, xy_spacing=2.0)
    grid.add_field(ELEV, slope * grid.x_of_node, at="node")
    h = grid.add_zeros(DEPTH, at="node")
    h[grid.core_nodes[len(grid.core_nodes) // 2]] = release
    return grid


def core_node(grid):
    return int(grid.core_nodes[0])


# ---------------------------------------------------------------------------
# fields
# ---------------------------------------------------------------------------
def test_missing_elevation():
    grid = RasterModelGrid((5, 5))
    grid.add_zeros(DEPTH, at="node")
    with pytest.raises(FieldError, match=ELEV):
        AvalancheFlow(grid)
    assert issubclass(FieldError, KeyError)


def test_missing_depth():
    grid = RasterModelGrid((5, 5))
    grid.add_zeros(ELEV, at="node")
    with pytest.raises(FieldError, match=DEPTH):
        AvalancheFlow(grid)


@pytest.mark.parametrize("name", (ELEV, DEPTH, "avalanche__x_velocity"))
def test_float32_fields_are_refused(name):
    grid = RasterModelGrid((5, 5))
    for n in (ELEV, DEPTH):
        if n != name:
            grid.add_zeros(n, at="node")
    grid.add_zeros(name, at="node", dtype=np.float32)
    # Landlab's Component.__init__ checks the declared dtype
    with pytest.raises(FieldError, match=name) as info:
        AvalancheFlow(grid)
    assert "float32" in str(info.value)


@pytest.mark.parametrize("bad", (np.nan, np.inf, -np.inf))
def test_non_finite_elevation_at_a_core_node(bad):
    grid = make_grid()
    node = core_node(grid)
    grid.at_node[ELEV][node] = bad
    with pytest.raises(ValueError, match=ELEV) as info:
        AvalancheFlow(grid)
    assert f"node {node}" in str(info.value)


def test_non_finite_elevation_at_an_open_boundary_node():
    grid = make_grid()
    grid.at_node[ELEV][0] = np.nan  # a corner: fixed value, not closed
    with pytest.raises(ValueError, match=ELEV):
        AvalancheFlow(grid)


def test_nodata_elevation_is_fine_at_closed_nodes():
    grid = make_grid()
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.at_node[ELEV][grid.boundary_nodes] = np.nan
    flow = AvalancheFlow(grid)
    flow.run_one_step(0.1)
    core = grid.core_nodes
    assert np.all(np.isfinite(grid.at_node[DEPTH]))
    np.testing.assert_allclose(grid.at_node["topographic__slope_angle"][core], math.atan(0.3), rtol=1e-12)


@pytest.mark.parametrize("bad", (np.nan, np.inf))
def test_non_finite_depth(bad):
    grid = make_grid()
    node = core_node(grid)
    grid.at_node[DEPTH][node] = bad
    with pytest.raises(ValueError, match=DEPTH) as info:
        AvalancheFlow(grid)
    assert str(bad) in str(info.value)


def test_negative_depth():
    grid = make_grid()
    node = core_node(grid)
    grid.at_node[DEPTH][node] = -0.25
    with pytest.raises(ValueError, match=DEPTH) as info:
        AvalancheFlow(grid)
    assert "-0.25" in str(info.value)


@pytest.mark.parametrize("field, bad", ((DEPTH, np.nan), (DEPTH, -1.0), (ELEV, np.inf)))
def test_bad_fields_written_between_steps(field, bad):
    grid = make_grid()
    flow = AvalancheFlow(grid)
    flow.run_one_step(0.1)
    grid.at_node[field][core_node(grid)] = bad
    with pytest.raises(ValueError, match=field):
        flow.run_one_step(0.1)


def test_velocity_where_depth_is_zero():
    grid = make_grid()
    u = grid.add_zeros("avalanche__x_velocity", at="node")
    dry = [n for n in grid.core_nodes if grid.at_node[DEPTH][n] == 0.0][0]
    u[dry] = 1.5
    with pytest.raises(ValueError, match="velocity") as info:
        AvalancheFlow(grid)
    assert "avalanche__x_velocity" in str(info.value) and DEPTH in str(info.value)
    assert f"node {dry}" in str(info.value)


def test_depth_on_a_boundary_node():
    grid = make_grid()
    grid.at_node[DEPTH][3] = 0.5  # bottom edge
    with pytest.raises(ValueError, match=DEPTH) as info:
        AvalancheFlow(grid)
    assert "boundary" in str(info.value) and "node 3" in str(info.value)


# ---------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("phi", (0.0, 90.0, -5.0, np.nan, np.inf))
def test_internal_friction_angle(phi):
    with pytest.raises(ValueError, match="internal_friction_angle") as info:
        AvalancheFlow(make_grid(), internal_friction_angle=phi)
    assert str(float(phi)) in str(info.value)


@pytest.mark.parametrize("delta", (0.0, 95.0, 90.0, -3.0, np.nan))
def test_basal_friction_angle_scalar(delta):
    with pytest.raises(ValueError, match="basal_friction_angle"):
        AvalancheFlow(make_grid(), basal_friction_angle=delta)


def test_basal_friction_angle_array_with_one_bad_value():
    grid = make_grid()
    delta = np.full(grid.number_of_nodes, 25.0)
    delta[core_node(grid)] = 95.0
    with pytest.raises(ValueError, match="basal_friction_angle") as info:
        AvalancheFlow(grid, basal_friction_angle=delta)
    assert "95" in str(info.value)


def test_basal_friction_angle_only_matters_at_core_nodes():
    grid = make_grid()
    delta = np.full(grid.number_of_nodes, 25.0)
    delta[grid.boundary_nodes] = -999.0  # never used: no flow cell there
    flow = AvalancheFlow(grid, basal_friction_angle=delta)
    np.testing.assert_allclose(flow.basal_friction_angle[grid.core_nodes], 25.0, rtol=1e-12)


def test_basal_friction_angle_from_a_missing_field():
    with pytest.raises(ValueError, match="basal_friction_angle") as info:
        AvalancheFlow(make_grid(), basal_friction_angle="basal__friction_angle")
    assert "basal__friction_angle" in str(info.value)


def test_basal_friction_angle_from_a_field_with_a_bad_value():
    grid = make_grid()
    field = grid.add_ones("basal__friction_angle", at="node")
    field *= 20.0
    field[core_node(grid)] = 0.0
    with pytest.raises(ValueError, match="basal_friction_angle"):
        AvalancheFlow(grid, basal_friction_angle="basal__friction_angle")


def test_basal_friction_angle_array_of_the_wrong_length():
    with pytest.raises(ValueError, match="basal_friction_angle"):
        AvalancheFlow(make_grid(), basal_friction_angle=np.full(5, 25.0))


def test_basal_friction_above_internal_friction_with_savage_hutter():
    with pytest.raises(ValueError, match="basal_friction_angle") as info:
        AvalancheFlow(make_grid(), internal_friction_angle=30.0, basal_friction_angle=32.0,
                      earth_pressure="savage_hutter")
    assert "savage_hutter" in str(info.value) and "32" in str(info.value)
    # the yield-criterion law has no such restriction
    AvalancheFlow(make_grid(), internal_friction_angle=30.0, basal_friction_angle=32.0)


def test_unknown_yield_criterion_lists_all_six():
    with pytest.raises(ValueError, match="yield_criterion") as info:
        AvalancheFlow(make_grid(), yield_criterion="tresca")
    message = str(info.value)
    assert "tresca" in message
    assert len(YIELD_CRITERIA) == 6
    for name in YIELD_CRITERIA:
        assert name in message


def test_unknown_earth_pressure():
    with pytest.raises(ValueError, match="earth_pressure") as info:
        AvalancheFlow(make_grid(), earth_pressure="rankine")
    message = str(info.value)
    assert "rankine" in message
    for name in ("yield_criterion", "savage_hutter", "hydrostatic", "none"):
        assert name in message


@pytest.mark.parametrize("dt", (0.0, -1.0, np.nan, np.inf))
def test_bad_dt(dt):
    grid = make_grid()
    flow = AvalancheFlow(grid)
    h = grid.at_node[DEPTH].copy()
    with pytest.raises(ValueError, match="dt") as info:
        flow.run_one_step(dt)
    assert str(float(dt)) in str(info.value)
    assert flow.elapsed_time == 0.0
    np.testing.assert_array_equal(grid.at_node[DEPTH], h)


def test_non_numeric_dt():
    with pytest.raises(ValueError, match="dt"):
        AvalancheFlow(make_grid()).run_one_step("soon")


def test_hex_grid():
    grid = HexModelGrid((4, 4))
    grid.add_zeros(ELEV, at="node")
    grid.add_zeros(DEPTH, at="node")
    with pytest.raises(ValueError, match="RasterModelGrid") as info:
        AvalancheFlow(grid)
    assert "HexModelGrid" in str(info.value)


@pytest.mark.parametrize("cfl", (0.0, 0.6, -0.1, np.nan))
def test_cfl(cfl):
    with pytest.raises(ValueError, match="cfl"):
        AvalancheFlow(make_grid(), cfl=cfl)
    flow = AvalancheFlow(make_grid(), cfl=0.5)  # the upper bound itself is valid
    with pytest.raises(ValueError, match="cfl"):
        flow.cfl = cfl
    assert flow.cfl == 0.5


@pytest.mark.parametrize("density", (0.0, -300.0, np.nan, np.inf))
def test_density(density):
    with pytest.raises(ValueError, match="density"):
        AvalancheFlow(make_grid(), density=density)


@pytest.mark.parametrize("thin", (0.0, -1e-4, np.nan))
def test_thin_layer(thin):
    with pytest.raises(ValueError, match="thin_layer"):
        AvalancheFlow(make_grid(), thin_layer=thin)


@pytest.mark.parametrize("name", ("g", "strain_rate_regularization", "k_min", "k_max"))
def test_other_positive_parameters(name):
    with pytest.raises(ValueError, match=name):
        AvalancheFlow(make_grid(), **{name: 0.0})


def test_k_min_above_k_max():
    with pytest.raises(ValueError, match="k_min") as info:
        AvalancheFlow(make_grid(), k_min=3.0, k_max=2.0)
    assert "k_max" in str(info.value)


@pytest.mark.parametrize("kwds", ({"internal_friction_angle": "steep"}, {"internal_friction_angle": None}, {"cfl": "fast"}))
def test_non_numeric_parameters_are_named(kwds):
    (name,) = kwds
    with pytest.raises(ValueError, match=name):
        AvalancheFlow(make_grid(), **kwds)


def test_looped_boundaries_at_creation():
    grid = make_grid()
    grid.status_at_node[grid.nodes_at_left_edge] = LOOPED
    with pytest.raises(ValueError, match="looped"):
        AvalancheFlow(grid)


def test_looped_boundaries_set_after_creation():
    grid = make_grid()
    flow = AvalancheFlow(grid)
    grid.set_status_at_node_on_edges(right=LOOPED, left=LOOPED)
    with pytest.raises(ValueError, match="looped"):
        flow.run_one_step(0.1)


# ---------------------------------------------------------------------------
# nothing is silently clipped or rewritten
# ---------------------------------------------------------------------------
def _state(grid):
    return {name: grid.at_node[name].copy() for name in grid.at_node}


def _valid_release(grid, rng):
    core = grid.core_nodes
    h = grid.at_node[DEPTH]
    h[core] = rng.uniform(0.0, 4.0, core.size)
    h[core[::4]] = 0.0
    h[core[1]] = 3e-5  # below the thin-layer thickness: still a valid depth
    h[core[2]] = 250.0  # very thick: not clipped either
    wet = h > 0.0
    u = grid.add_zeros("avalanche__x_velocity", at="node")
    v = grid.add_zeros("avalanche__y_velocity", at="node")
    u[wet] = rng.normal(0.0, 3.0, wet.sum())
    v[wet] = rng.normal(0.0, 3.0, wet.sum())


def test_construction_keeps_depth_and_elevation_on_flat_ground():
    grid = make_grid(slope=0.0)
    _valid_release(grid, np.random.default_rng(7))
    delta = np.full(grid.number_of_nodes, 27.0)
    delta_before = delta.copy()
    before = _state(grid)
    AvalancheFlow(grid, basal_friction_angle=delta)
    for name in (ELEV, DEPTH):
        np.testing.assert_array_equal(grid.at_node[name], before[name], err_msg=name)
    for name in ("avalanche__x_velocity", "avalanche__y_velocity"):
        np.testing.assert_allclose(grid.at_node[name], before[name], rtol=1e-15, atol=0.0, err_msg=name)
    np.testing.assert_array_equal(delta, delta_before)


def test_construction_does_not_clip_inputs_on_a_slope():
    grid = make_grid(slope=0.6)
    grid.at_node[ELEV] += 0.25 * grid.y_of_node
    _valid_release(grid, np.random.default_rng(8))
    before = _state(grid)
    AvalancheFlow(grid)
    for name, values in before.items():
        # at most a few units in the last place
        np.testing.assert_allclose(grid.at_node[name], values, rtol=1e-15, atol=0.0, err_msg=name)
    assert grid.at_node[DEPTH][grid.core_nodes[1]] > 0.0
    assert grid.at_node[DEPTH][grid.core_nodes[2]] > 249.0


@pytest.mark.parametrize("slope", (0.0, 0.6))
def test_construction_keeps_the_inputs_bit_for_bit(slope):
    grid = make_grid(slope=slope)
    grid.at_node[ELEV] += 0.25 * slope * grid.y_of_node
    _valid_release(grid, np.random.default_rng(8))
    before = _state(grid)
    AvalancheFlow(grid)
    for name, values in before.items():
        np.testing.assert_array_equal(grid.at_node[name], values, err_msg=name)


def test_running_never_changes_the_elevation():
    grid = make_grid(slope=0.6)
    z = grid.at_node[ELEV].copy()
    flow = AvalancheFlow(grid)
    flow.run_one_step(0.5)
    np.testing.assert_array_equal(grid.at_node[ELEV], z)


@pytest.mark.parametrize("bad", (0.0, -1.0, np.nan, np.inf, "ten"))
def test_run_durations_name_their_parameter(bad):
    flow = AvalancheFlow(make_grid())
    with pytest.raises(ValueError, match=r"^dt: "):
        flow.run_one_step(bad)
    with pytest.raises(ValueError, match=r"^max_time: "):
        flow.run_until_stopped(bad)
    assert flow.elapsed_time == 0.0
