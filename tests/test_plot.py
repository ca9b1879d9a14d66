"""Plots: maps of the deposit and peaks, and the mass log, written as images."""
import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from builders import inclined_strip, set_release  # noqa: E402

from landlab_avalanche import AvalancheFlow  # noqa: E402
from landlab_avalanche.io import Recorder  # noqa: E402
from landlab_avalanche.plot import plot_mass_log, plot_maps  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


def _run():
    grid, s = inclined_strip(2.0, 30.0, -20.0, 40.0, rows=9)
    set_release(grid, np.where(s < 0.0, 1.0, 0.0))
    flow = AvalancheFlow(grid, basal_friction_angle=25.0)
    recorder = Recorder(flow, interval=1.0)
    recorder.run(4.0)
    return grid, recorder


def test_maps_show_one_panel_per_field_with_the_blank_where_no_flow(tmp_path):
    grid, _ = _run()
    fields = ("avalanche__flow_depth", "avalanche__max_pressure", "avalanche__arrival_time")
    fig = plot_maps(grid, fields=fields)
    maps = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in maps] == ["Deposit (bed-normal thickness)", "Peak pressure", "First arrival"]
    shown = maps[1].images[0].get_array()
    p = grid.at_node["avalanche__max_pressure"].reshape(grid.shape) / 1e3
    reached = grid.at_node["avalanche__max_flow_depth"].reshape(grid.shape) >= 0.01
    np.testing.assert_allclose(shown[~shown.mask], p[reached & (grid.status_at_node.reshape(grid.shape) != 4)])
    assert plot_maps(grid, path=tmp_path / "maps.png") is None
    assert (tmp_path / "maps.png").read_bytes()[:8] == PNG
    with pytest.raises(ValueError, match="fields"):
        plot_maps(grid, fields=("no_such_field",))


def test_mass_log_plot(tmp_path):
    _, recorder = _run()
    assert plot_mass_log(recorder.to_dataset(), path=tmp_path / "log.png") is None
    assert (tmp_path / "log.png").read_bytes()[:8] == PNG
