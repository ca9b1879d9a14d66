"""Checkpoint and restart: continuing from a checkpoint is bit-identical to an uninterrupted run."""
import numpy as np
import pytest
from builders import inclined_strip, set_release

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.io import read_checkpoint, write_checkpoint

STATE_FIELDS = (
    "avalanche__flow_depth", "avalanche__x_velocity", "avalanche__y_velocity", "avalanche__speed",
    "avalanche__max_flow_depth", "avalanche__max_speed", "avalanche__max_pressure", "avalanche__arrival_time",
    "avalanche__erodible_depth",
)


def _build(earth_pressure, basal_friction):
    grid, s = inclined_strip(1.0, 35.0, -15.0, 25.0, rows=7)
    y = grid.y_of_node - grid.y_of_node.mean()
    set_release(grid, np.where((s < -5.0) & (np.abs(y) < 2.0), 1.0 + 0.1 * y, 0.0))
    grid.add_zeros("avalanche__erodible_depth", at="node")[grid.core_nodes] = 0.1
    xi = np.full(grid.number_of_nodes, 800.0)  # an array coefficient is saved with the run
    flow = AvalancheFlow(
        grid, earth_pressure=earth_pressure, basal_friction=basal_friction, basal_friction_angle=24.0,
        voellmy_mu=0.3, voellmy_xi=xi, entrainment_coefficient=0.005, curvature=True,
    )
    return grid, flow


def _snapshot(flow):
    fields = {name: flow.grid.at_node[name].copy() for name in STATE_FIELDS}
    scalars = (flow.elapsed_time, flow.number_of_substeps, flow.volume, flow.volume_out, flow.volume_entrained,
               flow.initial_volume, flow.kinetic_energy)
    return fields, scalars


@pytest.mark.parametrize("earth_pressure, basal_friction",
                         [("yield_criterion", "coulomb"), ("savage_hutter", "voellmy"), ("hydrostatic", "coulomb")])
def test_restart_is_bit_identical_to_an_uninterrupted_run(tmp_path, earth_pressure, basal_friction):
    grid, flow = _build(earth_pressure, basal_friction)
    for _ in range(3):
        flow.run_one_step(0.4)
    write_checkpoint(flow, tmp_path / "check.nc")
    for _ in range(4):
        flow.run_one_step(0.4)
    reference = _snapshot(flow)

    again = read_checkpoint(tmp_path / "check.nc")
    assert again.elapsed_time == pytest.approx(1.2)
    for _ in range(4):
        again.run_one_step(0.4)
    fields, scalars = _snapshot(again)
    for name in STATE_FIELDS:
        np.testing.assert_array_equal(fields[name], reference[0][name], err_msg=name)
    assert scalars == reference[1]
    assert again.basal_friction == basal_friction and again.earth_pressure == earth_pressure
    np.testing.assert_array_equal(again.grid.status_at_node, grid.status_at_node)
    np.testing.assert_array_equal(again.grid.at_node["topographic__elevation"], grid.at_node["topographic__elevation"])
    assert again.grid.xy_of_lower_left == grid.xy_of_lower_left


def test_a_field_edited_after_the_checkpointed_step_is_read_as_the_original_would(tmp_path):
    grid, flow = _build("hydrostatic", "coulomb")
    flow.run_one_step(0.5)
    grid.at_node["avalanche__flow_depth"][grid.core_nodes[0]] += 0.3  # the user adds mass between steps
    write_checkpoint(flow, tmp_path / "check.nc")
    again = read_checkpoint(tmp_path / "check.nc")
    flow.run_one_step(0.5)
    again.run_one_step(0.5)
    np.testing.assert_array_equal(again.grid.at_node["avalanche__flow_depth"], grid.at_node["avalanche__flow_depth"])


def test_bad_checkpoint_inputs_are_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="path"):
        read_checkpoint(tmp_path / "missing.nc")
    with pytest.raises(ValueError, match="flow"):
        write_checkpoint("not a flow", tmp_path / "x.nc")
    import xarray as xr

    (tmp_path / "junk.nc").write_text("not a netCDF file")
    with pytest.raises(ValueError, match="not a netCDF checkpoint"):
        read_checkpoint(tmp_path / "junk.nc")
    xr.Dataset({"a": ("x", [1.0])}).to_netcdf(tmp_path / "other.nc")
    with pytest.raises(ValueError, match="not a landlab_avalanche checkpoint"):
        read_checkpoint(tmp_path / "other.nc")


def test_zero_dimensional_and_array_parameters_round_trip(tmp_path):
    grid, s = inclined_strip(1.0, 35.0, -10.0, 10.0, rows=5)
    set_release(grid, np.where(s < 0.0, 1.0, 0.0))
    flow = AvalancheFlow(grid, basal_friction_angle=np.array(26.0), density=np.array(1800.0),
                         entrainment_coefficient=np.full(grid.number_of_nodes, 0.0))
    flow.run_one_step(0.5)
    write_checkpoint(flow, tmp_path / "c.nc")
    again = read_checkpoint(tmp_path / "c.nc")
    flow.run_one_step(0.5)
    again.run_one_step(0.5)
    np.testing.assert_array_equal(again.grid.at_node["avalanche__flow_depth"], grid.at_node["avalanche__flow_depth"])
    assert again.density == 1800.0


def test_field_units_and_grid_values_come_back(tmp_path):
    grid, flow = _build("hydrostatic", "coulomb")
    grid.at_grid["uplift_rate"] = 0.001
    grid.at_grid["site"] = "test slope"
    write_checkpoint(flow, tmp_path / "c.nc")
    again = read_checkpoint(tmp_path / "c.nc").grid
    for name in grid.at_node.keys():
        assert again.field_units(name, at="node") == grid.field_units(name, at="node"), name
    assert again.field_units("avalanche__x_velocity", at="node") == "m/s"
    assert float(again.at_grid["uplift_rate"]) == 0.001 and str(again.at_grid["site"]) == "test slope"


# ----------------------------------------------------------------- a recording continued from its checkpoint
def _interrupted_after(substeps):
    """An ``interrupt`` callable that asks to stop from its ``substeps``-th call on (one call per sub-step)."""
    calls = []

    def interrupt():
        calls.append(1)
        return "test" if len(calls) >= substeps else None

    return interrupt


@pytest.mark.parametrize("every, substeps", [(1, 150), (3, 200)])
def test_a_recording_resumed_from_its_checkpoint_is_the_uninterrupted_recording(tmp_path, every, substeps):
    """Stopped mid-interval, resumed from the last checkpoint: the file is bit-identical, mass log included."""
    import xarray as xr

    from landlab_avalanche.io import Recorder

    run = dict(duration=12.0, until_stopped=True, kinetic_energy_fraction=0.05)  # ends by the rule: its peak matters
    reference = Recorder(_build("yield_criterion", "voellmy")[1], interval=0.4, path=tmp_path / "ref.nc")
    reference.run(**run, checkpoint=tmp_path / "ref_check.nc", checkpoint_every=every)
    assert not (tmp_path / "ref_check.nc").exists()  # a finished run leaves no checkpoint

    stopped = Recorder(_build("yield_criterion", "voellmy")[1], interval=0.4, path=tmp_path / "run.nc")
    stopped.run(**run, checkpoint=tmp_path / "check.nc", checkpoint_every=every,
                interrupt=_interrupted_after(substeps))
    assert stopped.stop_reason == "interrupted"
    with xr.open_dataset(tmp_path / "run.nc") as ds:
        taken = ds.sizes["time"]
        assert ds.attrs["stop_reason"] == "interrupted" and taken >= 3
        at_stop = float(ds["time"][-1])
    again = Recorder.from_checkpoint(tmp_path / "check.nc")
    assert again.flow.elapsed_time < at_stop  # from the last checkpoint, before the stop
    assert len(again.times) % every == 0 and len(again.times) < taken
    assert again.resume() == pytest.approx(reference.flow.elapsed_time, rel=0, abs=0)
    assert again.stop_reason == reference.stop_reason == "kinetic_energy"
    assert not (tmp_path / "check.nc").exists()
    with xr.open_dataset(tmp_path / "run.nc") as a, xr.open_dataset(tmp_path / "ref.nc") as b:
        xr.testing.assert_identical(a.load(), b.load())
        balance = a["volume"] + a["volume_out"] - a["volume_entrained"]
        np.testing.assert_allclose(balance, float(a["volume"][0]), rtol=1e-12)
    for name in STATE_FIELDS:
        np.testing.assert_array_equal(again.flow.grid.at_node[name], reference.flow.grid.at_node[name], err_msg=name)


def test_resume_needs_a_checkpoint_of_a_recording(tmp_path):
    from landlab_avalanche.io import Recorder

    _, flow = _build("hydrostatic", "coulomb")
    write_checkpoint(flow, tmp_path / "plain.nc")
    with pytest.raises(ValueError, match="^checkpoint: .* was not written by Recorder.run"):
        Recorder.from_checkpoint(tmp_path / "plain.nc")
    with pytest.raises(ValueError, match="^checkpoint: only a streamed recording"):
        Recorder(flow, interval=1.0).run(1.0, checkpoint=tmp_path / "c.nc")
    with pytest.raises(ValueError, match="^checkpoint_every: must be an integer >= 1"):
        Recorder(flow, interval=1.0, path=tmp_path / "r.nc").run(1.0, checkpoint=tmp_path / "c.nc",
                                                                 checkpoint_every=0)
    recorder = Recorder(flow, interval=0.5, path=tmp_path / "r2.nc", )
    recorder.run(1.0, checkpoint=tmp_path / "c2.nc", interrupt=lambda: True)  # stops after the first interval
    assert recorder.stop_reason == "interrupted" and (tmp_path / "c2.nc").exists()
    (tmp_path / "r2.nc").unlink()
    with pytest.raises(ValueError, match="^checkpoint: the recording .* it continues is missing"):
        Recorder.from_checkpoint(tmp_path / "c2.nc")
    with pytest.raises(ValueError, match="^resume: this recording was not read from a checkpoint"):
        recorder.resume()
