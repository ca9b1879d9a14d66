"""Resistance areas (forest): the drag 0.5 rho c |u|^2 against its exact steady speed, and shorter runouts."""
import numpy as np
import pytest
from builders import forest_slope
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.physics.friction import drag_steady_speed

BETA, DELTA, H = 35.0, 25.0, 1.0


def _sheet(c, friction="coulomb", **kw):
    """A uniform layer H thick on a long plane of BETA deg, walls at the sides, open at the foot (x large)."""
    grid = RasterModelGrid((5, 220), xy_spacing=2.0)
    grid.set_closed_boundaries_at_grid_edges(False, True, True, True)
    grid.add_field("topographic__elevation", np.tan(np.radians(BETA)) * (440.0 - grid.x_of_node), at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    h[grid.status_at_node == grid.BC_NODE_IS_CORE] = H
    flow = AvalancheFlow(grid, basal_friction_angle=DELTA, earth_pressure="hydrostatic", basal_friction=friction,
                         resistance_coefficient=c, **kw)
    return grid, flow


@pytest.mark.parametrize("c", [0.2, 0.5])
def test_a_uniform_layer_reaches_the_exact_steady_speed_of_coulomb_friction_with_drag(c):
    grid, flow = _sheet(c)
    flow.run_one_step(25.0)  # relaxation time 1 / sqrt(a c / 2h) is under 2.5 s
    x = grid.x_of_node
    middle = (grid.status_at_node == 0) & (np.abs(x - 330.0) < 10.0)
    speed = grid.at_node["avalanche__speed"][middle]
    assert speed == pytest.approx(drag_steady_speed(H, BETA, DELTA, c), rel=1e-6)


def test_the_drag_adds_to_voellmy_as_a_second_turbulent_term():
    # Voellmy mu, xi with drag c: steady u^2 = (g sin b - mu g cos b) / (g / (xi h) + c / (2 h))
    mu, xi, c = 0.3, 2000.0, 0.1
    grid, flow = _sheet(c, friction="voellmy", voellmy_mu=mu, voellmy_xi=xi)
    flow.run_one_step(25.0)
    middle = (grid.status_at_node == 0) & (np.abs(grid.x_of_node - 330.0) < 10.0)
    b, g = np.radians(BETA), 9.81
    exact = np.sqrt((g * np.sin(b) - mu * g * np.cos(b)) / (g / (xi * H) + c / (2.0 * H)))
    assert grid.at_node["avalanche__speed"][middle] == pytest.approx(exact, rel=1e-6)


def _runout(c_forest):
    """Front of a block that slides from a 35 deg slope onto a flat with a forest (c_forest) on the flat."""
    grid = RasterModelGrid((9, 160), xy_spacing=2.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x = grid.x_of_node
    grid.add_field("topographic__elevation", np.maximum(np.tan(np.radians(35.0)) * (100.0 - x), 0.0), at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    core = grid.status_at_node == grid.BC_NODE_IS_CORE
    h[core & (x > 10.0) & (x < 30.0)] = 2.0
    c = np.where(x > 100.0, c_forest, 0.0)
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, resistance_coefficient=c)
    flow.run_until_stopped(200.0, kinetic_energy_fraction=0.0)
    assert flow.stop_reason == "stopped"
    assert abs(flow.volume - flow.initial_volume) < 1e-12 * flow.initial_volume  # drag takes no mass
    return x[core & (grid.at_node["avalanche__flow_depth"] > 0.01)].max()


def test_a_forest_on_the_runout_shortens_it_the_more_the_larger_its_coefficient():
    fronts = [_runout(c) for c in (0.0, 0.05, 0.2)]
    assert fronts[0] > fronts[1] > fronts[2] > 100.0


def test_a_negative_coefficient_is_refused_in_one_line():
    grid = RasterModelGrid((4, 4))
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    with pytest.raises(ValueError, match=r"^resistance_coefficient: must lie in \[0.0, inf\) \(-\) at core nodes"):
        AvalancheFlow(grid, resistance_coefficient=-0.1)


def test_a_run_file_puts_the_coefficient_inside_its_resistance_polygons(tmp_path, capsys):
    pytest.importorskip("shapefile")
    from landlab_avalanche.cli import main

    x, base = forest_slope(tmp_path)
    fronts = {}
    for name, extra in (("open", ""), ("forest", '[bed]\nresistance_polygons = "forest.shp"\n'
                                                 '[physics]\nresistance_coefficient = 0.2\n')):
        (tmp_path / f"{name}.toml").write_text(base + extra + f'[output]\ndirectory = "{name}"\n')
        assert main(["run", str(tmp_path / f"{name}.toml"), "--quiet"]) == 0
        from landlab_avalanche.io import read_raster_values

        depth = read_raster_values(str(tmp_path / name / "max_flow_depth_m.asc"))["values"].ravel()
        fronts[name] = float(np.max(np.where(depth > 0.01, x, -np.inf)))
    capsys.readouterr()
    assert 160.0 < fronts["forest"] <= fronts["open"] - 20.0, fronts  # 205 m without the forest, 185 m with
    (tmp_path / "bad.toml").write_text(base + '[bed]\nresistance_polygons = "forest.shp"\n')
    assert main(["run", str(tmp_path / "bad.toml"), "--quiet"]) == 1
    assert "physics.resistance_coefficient: needed > 0 with bed.resistance_polygons" in capsys.readouterr().err
