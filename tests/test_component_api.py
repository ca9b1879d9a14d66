"""The public methods that the Recorder and checkpoints use (issue 23): run_until, save_state/load_state, entrains, g.

Also what the component's properties give back, and that its checks have no side effects.
"""
import io

import numpy as np
import pytest
from builders import inclined_strip, set_release
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow, diagnostics
from landlab_avalanche.component import STATE_ARRAYS, STATE_SCALARS
from landlab_avalanche.io import read_checkpoint, write_checkpoint
from landlab_avalanche.stop_rule import StopRule, run_for

STATE_FIELDS = (
    "avalanche__flow_depth", "avalanche__x_velocity", "avalanche__y_velocity", "avalanche__speed",
    "avalanche__max_flow_depth", "avalanche__max_speed", "avalanche__max_pressure", "avalanche__arrival_time",
    "avalanche__erodible_depth",
)


def _strip(**kwargs):
    """A release sliding down a 35 degree strip between walls, with an erodible layer."""
    grid, s = inclined_strip(1.0, 35.0, -15.0, 25.0, rows=7)
    y = grid.y_of_node - grid.y_of_node.mean()
    set_release(grid, np.where((s < -5.0) & (np.abs(y) < 2.0), 1.0 + 0.1 * y, 0.0))
    grid.add_zeros("avalanche__erodible_depth", at="node")[grid.core_nodes] = 0.1
    keywords = dict(basal_friction_angle=24.0, entrainment_coefficient=0.005)
    keywords.update(kwargs)
    return grid, AvalancheFlow(grid, **keywords)


def _snapshot(flow):
    fields = {name: flow.grid.at_node[name].copy() for name in STATE_FIELDS}
    numbers = (flow.elapsed_time, flow.number_of_substeps, flow.volume, flow.volume_out, flow.volume_entrained,
               flow.initial_volume, flow.kinetic_energy)
    return fields, numbers


def _assert_same(a, b):
    for name in STATE_FIELDS:
        np.testing.assert_array_equal(a[0][name], b[0][name], err_msg=name)
    assert a[1] == b[1]


def _column(**kwargs):
    grid = RasterModelGrid((7, 7), xy_spacing=1.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")[24] = 0.5
    return grid, AvalancheFlow(grid, basal_friction_angle=30.0, **kwargs)


# ----------------------------------------------------------------------------- run_until
@pytest.mark.parametrize("times", [(0.5, 1.25, 2.0), (0.3, 0.7, 1.1)])
def test_run_until_stops_at_the_time_asked(times):
    grid, flow = _strip()
    start = 0.0
    for time in times:
        run = flow.run_until(time)
        assert run == time - start
        assert flow.elapsed_time == pytest.approx(time, abs=1e-12)
        assert flow.stop_reason == "max_time"
        start = flow.elapsed_time
    assert flow.number_of_substeps > len(times)
    assert flow.flowing_volume > 0.0  # still sliding: only the time ended the runs


def test_run_until_with_a_rule_is_run_until_stopped_bit_for_bit():
    grid_a, a = _strip()
    grid_b, b = _strip()
    a.run_one_step(0.5)
    b.run_one_step(0.5)
    run_a = a.run_until(0.5 + 30.0, StopRule(kinetic_energy_fraction=0.2))
    run_b = b.run_until_stopped(30.0, kinetic_energy_fraction=0.2)
    assert a.stop_reason == b.stop_reason == "kinetic_energy"
    assert run_a == pytest.approx(run_b, abs=1e-12) and run_a < 30.0
    _assert_same(_snapshot(a), _snapshot(b))


def test_one_rule_carries_its_peak_through_several_calls():
    grid, flow = _strip()
    rule = StopRule(kinetic_energy_fraction=0.5)
    flow.run_until(1.0, rule)
    assert flow.stop_reason == "max_time"
    peak = rule.peak_kinetic_energy
    assert peak is not None and peak >= flow.kinetic_energy > 0.0
    time = flow.elapsed_time
    while flow.stop_reason == "max_time" and time < 60.0:
        time += 1.0
        flow.run_until(time, rule)
    assert flow.stop_reason == "kinetic_energy"
    assert flow.kinetic_energy < 0.5 * rule.peak_kinetic_energy
    assert rule.peak_kinetic_energy >= peak


def test_run_until_ends_when_the_flow_stops_and_shows_why():
    grid, flow = _column()
    stream = io.StringIO()
    run = flow.run_until(60.0, StopRule(), progress=stream)
    assert flow.stop_reason == "stopped" and 0.0 < run < 60.0
    assert flow.elapsed_time == run
    assert not np.any(grid.at_node["avalanche__speed"])
    assert "ended: stopped" in stream.getvalue()


@pytest.mark.parametrize("time, message", [
    (0.0, "time: must be finite and later than elapsed_time (0.0 s) (got 0.0)"),
    (-1.0, "time: must be finite and later than elapsed_time (0.0 s) (got -1.0)"),
    (np.inf, "time: must be finite and later than elapsed_time (0.0 s) (got inf)"),
    ("5", "time: must be a number in s, got the string '5'"),
])
def test_run_until_refuses_a_time_that_is_not_ahead(time, message):
    grid, flow = _column()
    with pytest.raises(ValueError, match="^" + message.replace("(", r"\(").replace(")", r"\)") + "$"):
        flow.run_until(time)
    assert flow.elapsed_time == 0.0 and flow.number_of_substeps == 0


def test_run_until_refuses_what_is_not_a_stop_rule():
    grid, flow = _column()
    with pytest.raises(ValueError, match=r"^stop_rule: must be a StopRule or None \(got float\)$"):
        flow.run_until(1.0, 0.01)


def test_run_for_cuts_the_last_substep_and_closes_its_own_progress_only():
    taken = []

    def substep(max_dt):
        taken.append(min(0.3, max_dt))
        return taken[-1]

    stream = io.StringIO()
    assert run_for(1.0, substep, lambda: True, lambda: 1.0, progress=stream, measure=lambda: (1.0, 1.0)) == (
        1.0, "max_time")
    assert taken[-1] == pytest.approx(0.1) and len(taken) == 4
    assert "ended: max_time" in stream.getvalue()


# ----------------------------------------------------------------------------- save_state / load_state
@pytest.mark.parametrize("kwargs", [
    {}, {"earth_pressure": "savage_hutter", "basal_friction": "voellmy", "voellmy_mu": 0.3},
    {"earth_pressure": "hydrostatic", "curvature": True},
])
def test_save_run_load_run_is_bit_identical(kwargs):
    grid, flow = _strip(**kwargs)
    for _ in range(3):
        flow.run_one_step(0.4)
    state = flow.save_state()
    for _ in range(4):
        flow.run_one_step(0.4)
    first = _snapshot(flow)
    flow.load_state(state)
    assert flow.elapsed_time == pytest.approx(1.2) and flow.number_of_substeps == state["scalars"]["n_substeps"]
    for name, values in state["fields"].items():
        np.testing.assert_array_equal(grid.at_node[name], values, err_msg=name)
    for _ in range(4):
        flow.run_one_step(0.4)
    _assert_same(_snapshot(flow), first)
    flow.load_state(state)  # the state is a copy: the run after the first load left it alone
    for _ in range(4):
        flow.run_one_step(0.4)
    _assert_same(_snapshot(flow), first)


def test_a_state_continues_on_another_component_as_a_checkpoint_does(tmp_path):
    grid, flow = _strip()
    flow.run_one_step(1.0)
    state = flow.save_state()
    write_checkpoint(flow, tmp_path / "run.nc")
    flow.run_one_step(1.5)
    reference = _snapshot(flow)

    twin_grid, _ = _strip()
    twin = AvalancheFlow(twin_grid, **state["parameters"])
    twin.load_state(state)
    twin.run_one_step(1.5)
    _assert_same(_snapshot(twin), reference)

    again = read_checkpoint(tmp_path / "run.nc")
    again.run_one_step(1.5)
    _assert_same(_snapshot(again), reference)


def test_save_state_holds_what_it_says():
    grid, flow = _strip(stress_solve="implicit")
    flow.run_one_step(0.5)
    state = flow.save_state()
    assert set(state) == {"parameters", "arrays", "scalars", "fields", "fields_in_sync"}
    assert tuple(state["arrays"]) == STATE_ARRAYS and tuple(state["scalars"]) == STATE_SCALARS
    assert state["fields_in_sync"] is True
    assert state["scalars"]["elapsed"] == flow.elapsed_time and state["scalars"]["cfl"] == flow.cfl
    assert state["parameters"]["basal_friction_angle"] == 24.0
    assert state["arrays"]["stress_x"].shape[1:] == (grid.shape[0], grid.shape[1] - 1)  # the implicit solve's
    assert state["arrays"]["H"].shape == grid.shape
    assert set(state["fields"]) >= {"topographic__elevation", *STATE_FIELDS}
    state["arrays"]["H"][...] = 0.0  # a copy
    assert flow.volume > 0.0
    grid.at_node["avalanche__flow_depth"][grid.core_nodes[0]] += 0.1
    assert flow.save_state()["fields_in_sync"] is False


def test_a_state_saved_with_changed_fields_reads_them_at_the_next_call():
    grid, flow = _column()
    flow.run_one_step(0.2)
    grid.at_node["avalanche__flow_depth"][10] = 0.3  # a second release, not yet taken
    state = flow.save_state()
    flow.run_one_step(0.2)
    after = _snapshot(flow)
    flow.load_state(state)
    assert grid.at_node["avalanche__flow_depth"][10] == 0.3
    flow.run_one_step(0.2)
    _assert_same(_snapshot(flow), after)


def test_load_state_refuses_what_does_not_fit():
    grid, flow = _column()
    with pytest.raises(ValueError, match=r"^checkpoint: H has shape \(2, 2\), expected \(7, 7\)$"):
        flow.load_state({"arrays": {"H": np.zeros((2, 2))}, "scalars": {}, "fields": {}})
    with pytest.raises(ValueError, match="^state: unknown array 'h'; the state's arrays are H, QX, QY, P, mu"):
        flow.load_state({"arrays": {"h": np.zeros((7, 7))}, "scalars": {}, "fields": {}})
    with pytest.raises(ValueError, match="^state: unknown number 'time'; the state's numbers are elapsed, clock"):
        flow.load_state({"arrays": {}, "scalars": {"time": 1.0}, "fields": {}})
    with pytest.raises(ValueError, match="^state: the grid has no node field 'soil__depth'$"):
        flow.load_state({"arrays": {}, "scalars": {}, "fields": {"soil__depth": np.zeros(49)}})


# ----------------------------------------------------------------------------- properties
def test_properties_give_back_what_the_constructor_was_given():
    grid = RasterModelGrid((5, 6), xy_spacing=2.0)
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    delta = np.linspace(20.0, 30.0, grid.number_of_nodes)
    flow = AvalancheFlow(
        grid, internal_friction_angle=38.0, basal_friction_angle=delta, earth_pressure="savage_hutter",
        yield_criterion="lade_duncan", density=300.0, g=9.8, cfl=0.3, thin_layer=1e-4, basal_friction="voellmy",
        curvature=True, entrainment_coefficient=0.002,
    )
    assert flow.internal_friction_angle == 38.0 and flow.earth_pressure == "savage_hutter"
    assert flow.yield_criterion == "lade_duncan" and flow.density == 300.0 and flow.g == 9.8
    assert flow.cfl == 0.3 and flow.thin_layer == 1e-4 and flow.basal_friction == "voellmy"
    assert flow.curvature is True and flow.entrains is True
    core = grid.core_nodes
    np.testing.assert_allclose(flow.basal_friction_angle[core], delta[core], rtol=1e-13)
    plain = AvalancheFlow(grid)
    assert plain.entrains is False and plain.curvature is False and plain.g == 9.81


def test_the_diagnostics_are_the_components():
    grid, flow = _strip()
    flow.run_one_step(1.0)
    assert flow.kinetic_energy > 0.0
    assert flow.flowing_volume <= flow.volume
    assert flow.volume + flow.volume_out == pytest.approx(flow.initial_volume + flow.volume_entrained, rel=1e-12)
    x, y, z = flow.centre_of_mass
    h = grid.at_node["avalanche__flow_depth"]
    assert min(grid.x_of_node[h > 0]) <= x <= max(grid.x_of_node[h > 0])
    assert np.degrees(flow.slope_angle_x[grid.core_nodes]) == pytest.approx(35.0)
    assert np.allclose(flow.slope_angle_y, 0.0)
    assert diagnostics.volume.__module__ == "landlab_avalanche.diagnostics"


# ----------------------------------------------------------------------------- checks without side effects
def test_setting_a_parameter_after_the_boundaries_changed_still_rebuilds_the_terrain():
    """The check of a parameter at nodes does not take the grid's new boundaries: the next call does, terrain and all."""
    results, slopes = [], []
    for use_setter in (False, True):
        grid, flow = _strip()
        flow.run_one_step(0.5)
        wall = grid.nodes[3, 19]  # a wall put in the path, just ahead of the front
        assert grid.at_node["avalanche__flow_depth"][wall] == 0.0
        grid.status_at_node[wall] = grid.BC_NODE_IS_CLOSED
        if use_setter:
            flow.basal_friction_angle = 24.0  # the same value: only its check runs
        flow.run_one_step(2.0)
        assert grid.at_node["avalanche__max_flow_depth"][grid.nodes[3, 18]] > 0.0  # the flow came to the wall
        results.append(_snapshot(flow))
        slopes.append(grid.at_node["topographic__slope_angle"].copy())
    _assert_same(results[1], results[0])
    np.testing.assert_array_equal(slopes[1], slopes[0])


def test_a_refused_parameter_leaves_the_component_as_it_was():
    grid, flow = _strip(earth_pressure="savage_hutter", internal_friction_angle=30.0)
    flow.run_one_step(0.5)
    before = flow.basal_friction_angle.copy()
    with pytest.raises(ValueError, match="^basal_friction_angle: earth_pressure='savage_hutter' needs delta <= phi"):
        flow.basal_friction_angle = 31.0
    np.testing.assert_array_equal(flow.basal_friction_angle, before)
