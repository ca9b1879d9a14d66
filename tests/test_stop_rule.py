"""One stop rule everywhere: run_until_stopped, Recorder.run and the command line end for the stated reason."""
import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.io import Recorder
from landlab_avalanche.stop_rule import STOP_REASONS, StopRule

DENSITY = 2000.0


def _flat_box():
    """A paraboloid on flat ground between walls; Coulomb 30 deg: it spreads and stops for good."""
    grid = RasterModelGrid((15, 15), xy_spacing=1.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_zeros("topographic__elevation", at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    r = np.hypot(grid.x_of_node - 7.0, grid.y_of_node - 7.0)
    h[:] = np.where(grid.status_at_node == 0, np.clip(0.6 * (1.0 - (r / 3.0) ** 2), 0.0, None), 0.0)
    return AvalancheFlow(grid, basal_friction_angle=30.0, density=DENSITY)


def _open_slope():
    """A 30 deg slope, walls but for the open downhill (east) end; Voellmy: it runs off and never stops."""
    grid = RasterModelGrid((5, 60), xy_spacing=5.0)
    grid.set_closed_boundaries_at_grid_edges(False, True, True, True)
    grid.add_field("topographic__elevation", -np.tan(np.radians(30.0)) * grid.x_of_node, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    h[(grid.status_at_node == 0) & (grid.x_of_node >= 20.0) & (grid.x_of_node <= 40.0)] = 1.0
    return AvalancheFlow(grid, basal_friction="voellmy", voellmy_mu=0.155, voellmy_xi=1000.0, density=DENSITY)


def _energy(flow):
    """Kinetic energy from the fields: sum of rho h |u|^2 / 2 x bed area (J)."""
    grid = flow.grid
    h, speed = grid.at_node["avalanche__flow_depth"], grid.at_node["avalanche__speed"]
    area = grid.dx * grid.dy / np.cos(grid.at_node["topographic__slope_angle"])
    return float(np.sum(0.5 * DENSITY * h * speed**2 * area))


def _energy_history(make, dt, t_end):
    """(times, kinetic energies) of a twin run stepped by ``dt``, measured from the fields."""
    flow = make()
    times, energies = [0.0], [_energy(flow)]
    while times[-1] < t_end:
        flow.run_one_step(dt)
        times.append(flow.elapsed_time)
        energies.append(_energy(flow))
    return np.array(times), np.array(energies)


def test_the_reasons_are_four():
    assert STOP_REASONS == ("stopped", "kinetic_energy", "max_time", "interrupted")


def test_an_interrupt_ends_the_run_after_the_sub_step_it_is_seen_in():
    asked = []
    rule = StopRule(0.0, interrupt=lambda: len(asked) >= 3)
    rule.begin(0.0)
    reasons = []
    for _ in range(5):
        reasons.append(rule.reason(True, None))
        asked.append(1)
    assert reasons == [None, None, None, "interrupted", "interrupted"]
    assert StopRule(0.0, interrupt=lambda: True).reason(False, None) == "stopped"  # a true stop says so
    with pytest.raises(ValueError, match="^interrupt: must be a callable"):
        StopRule(0.0, interrupt="SIGTERM")


@pytest.mark.parametrize("bad", (-0.1, 1.0, 2.0, np.nan, np.inf, "ten"))
def test_a_bad_fraction_is_named(bad):
    with pytest.raises(ValueError, match=r"^kinetic_energy_fraction: must "):
        StopRule(bad)
    flow = _flat_box()
    with pytest.raises(ValueError, match=r"^kinetic_energy_fraction: "):
        flow.run_until_stopped(1.0, kinetic_energy_fraction=bad)
    with pytest.raises(ValueError, match=r"^kinetic_energy_fraction: "):
        Recorder(flow).run(1.0, until_stopped=True, kinetic_energy_fraction=bad)
    assert flow.elapsed_time == 0.0 and flow.stop_reason is None


def test_a_fraction_without_until_stopped_is_refused():
    with pytest.raises(ValueError, match=r"^kinetic_energy_fraction: .*until_stopped=True"):
        Recorder(_flat_box()).run(1.0, kinetic_energy_fraction=0.01)


# ---------------------------------------------------------------------------- run_until_stopped
def test_run_until_stopped_true_stop():
    flow = _flat_box()
    t = flow.run_until_stopped(60.0, kinetic_energy_fraction=1e-12)
    assert flow.stop_reason == "stopped"
    assert 0.0 < t < 60.0
    assert not np.any(flow.grid.at_node["avalanche__speed"])  # every speed exactly zero


def test_run_until_stopped_max_time():
    flow = _open_slope()
    t = flow.run_until_stopped(2.0, kinetic_energy_fraction=0.01)
    assert flow.stop_reason == "max_time"
    assert t == 2.0
    # still speeding up: the energy is at its peak, far above 1 % of it
    times, energies = _energy_history(_open_slope, 0.25, 2.0)
    assert np.all(np.diff(energies) > 0.0)
    assert _energy(flow) == pytest.approx(energies[-1], rel=1e-3)  # the twin, sub-stepped differently


def test_run_until_stopped_kinetic_energy():
    flow = _open_slope()
    t = flow.run_until_stopped(200.0, kinetic_energy_fraction=0.01)
    assert flow.stop_reason == "kinetic_energy"
    assert np.any(flow.grid.at_node["avalanche__speed"] > 0.0)  # not a true stop
    # the twin run, measured from the fields: the energy first falls below 1 % of its peak at about t
    times, energies = _energy_history(_open_slope, 0.25, t + 1.0)
    below = energies < 0.01 * np.maximum.accumulate(energies)
    t_ref = times[np.argmax(below)]
    assert below.any() and 5.0 < t_ref < 200.0
    # the energy falls slowly there; the twin's sub-steps end at its 0.25 s steps, so the two differ a little
    assert t == pytest.approx(t_ref, abs=0.5)
    assert _energy(flow) < 0.011 * energies.max()
    # a true-stop run of the same flow goes on to max_time: the mass keeps running off
    again = _open_slope()
    assert again.run_until_stopped(t + 5.0) == t + 5.0 and again.stop_reason == "max_time"


# ---------------------------------------------------------------------------- Recorder.run
def test_recorder_true_stop():
    recorder = Recorder(_flat_box(), interval=0.5)
    t = recorder.run(60.0, until_stopped=True, kinetic_energy_fraction=1e-12)
    ds = recorder.to_dataset()
    assert recorder.stop_reason == ds.attrs["stop_reason"] == "stopped"
    assert ds.attrs["stop_kinetic_energy_fraction"] == 1e-12
    assert t < 60.0 and float(ds["time"][-1]) == pytest.approx(t, abs=1e-12)
    assert not np.any(recorder.flow.grid.at_node["avalanche__speed"])


def test_recorder_max_time():
    recorder = Recorder(_open_slope(), interval=0.5)
    assert recorder.run(2.0, until_stopped=True, kinetic_energy_fraction=0.01) == pytest.approx(2.0, abs=1e-12)
    assert recorder.stop_reason == recorder.to_dataset().attrs["stop_reason"] == "max_time"
    plain = Recorder(_open_slope(), interval=0.5)
    plain.run(1.0)
    assert plain.stop_reason == "max_time" and "stop_kinetic_energy_fraction" not in plain.to_dataset().attrs


def test_recorder_kinetic_energy_keeps_one_peak_across_its_records():
    """Output every 0.5 s: the peak is that of the whole run, not of each interval (else it would never end)."""
    alone = _open_slope()
    t_alone = alone.run_until_stopped(200.0, kinetic_energy_fraction=0.01)
    recorder = Recorder(_open_slope(), interval=0.5)
    t = recorder.run(200.0, until_stopped=True, kinetic_energy_fraction=0.01)
    ds = recorder.to_dataset()
    assert recorder.stop_reason == ds.attrs["stop_reason"] == "kinetic_energy"
    assert t == pytest.approx(t_alone, abs=0.5)  # the same rule (sub-steps differ at the output times)
    ke = ds["kinetic_energy"].values
    assert ke[-1] < 0.01 * ke.max() and np.all(ke[:-1] >= 0.01 * np.maximum.accumulate(ke)[:-1])
