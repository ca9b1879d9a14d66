"""Forest detrainment: slow, thin flow in resistance areas leaves snow behind at detrainment_rate x c.

The references are independent of the scheme: on flat ground without
lateral pressure a uniform layer sliding along x keeps each row uniform and
independent of the others, so its thickness falls by exactly
``rate * c * t`` while it moves below the thresholds; the kernel is checked
against a NumPy transcription of its rule; the balance
``volume + volume_out + volume_detrained == initial_volume + volume_entrained``
is checked at every sub-step of a flow into a forest.
"""
import numpy as np
import pytest
from builders import forest_slope
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.fields import DEPOSIT_DEPTH, DETRAINED_DEPTH, FLOW_DEPTH
from landlab_avalanche.numerics.codes import CLOSED, CORE
from landlab_avalanche.numerics.sources import detrain

ROWS, COLS = 11, 41
CENTRE = 5 * COLS + 20


def _layer(h0=0.3, u0=2.0, c=0.01, rate=2.0, delta=3.0, **kw):
    """A uniform layer h0 thick sliding at u0 along x on flat ground (1 m cells, open edges), no lateral pressure.

    ``c`` is a number or one value per node; Coulomb friction of ``delta`` deg and the drag slow it.
    """
    grid = RasterModelGrid((ROWS, COLS))
    grid.add_zeros("topographic__elevation", at="node")
    core = grid.status_at_node == grid.BC_NODE_IS_CORE
    grid.add_zeros("avalanche__flow_depth", at="node")[core] = h0
    grid.add_zeros("avalanche__x_velocity", at="node")[core] = u0
    flow = AvalancheFlow(grid, basal_friction_angle=delta, earth_pressure="none", resistance_coefficient=c,
                         detrainment_rate=rate, **kw)
    return grid, flow


def _balance(flow):
    return (flow.volume + flow.volume_out + flow.volume_detrained - flow.initial_volume
            - flow.volume_entrained) / flow.initial_volume


def test_a_slow_thin_layer_thins_by_exactly_rate_times_c_times_t():
    h0, c, rate = 0.3, 0.01, 2.0  # 2 cm/s
    grid, flow = _layer(h0=h0, c=c, rate=rate)
    assert flow.detrains
    h, u, left = (grid.at_node[name] for name in (FLOW_DEPTH, "avalanche__x_velocity", DETRAINED_DEPTH))
    for _ in range(8):
        flow.run_one_step(0.25)
        t = flow.elapsed_time
        assert 0.0 < u[CENTRE] < 6.0  # moving, below the speed threshold throughout
        assert h[CENTRE] == pytest.approx(h0 - rate * c * t, rel=1e-12, abs=0.0)
        assert left[CENTRE] == pytest.approx(rate * c * t, rel=1e-12, abs=0.0)
        assert abs(_balance(flow)) < 1e-12
    assert flow.elapsed_time == 2.0 and h[CENTRE] == pytest.approx(0.26, rel=1e-12)


def test_the_rate_is_proportional_to_c_and_zero_where_c_is_zero():
    # rows 1-3 have no forest, 4-6 c, 7-9 2c: without lateral pressure and sideways motion the rows are independent
    row = np.arange(ROWS * COLS) // COLS
    c = np.select([row >= 7, row >= 4], [0.02, 0.01], 0.0)
    grid, flow = _layer(c=c, rate=1.5)
    flow.run_one_step(1.5)
    left = grid.at_node[DETRAINED_DEPTH].reshape(ROWS, COLS)[:, 20]
    assert np.all(left[1:4] == 0.0)
    assert left[5] == pytest.approx(1.5 * 0.01 * 1.5, rel=1e-12)
    assert left[8] == pytest.approx(2.0 * left[5], rel=1e-12)
    assert grid.at_node[FLOW_DEPTH].reshape(ROWS, COLS)[2, 20] == 0.3  # no forest: nothing leaves
    assert abs(_balance(flow)) < 1e-12


def test_no_detrainment_above_the_speed_threshold_and_it_starts_once_the_flow_is_slower():
    # 8 m/s slowed by 20 deg of Coulomb friction (3.6 m/s2): above 6 m/s for about 0.55 s
    grid, flow = _layer(u0=8.0, delta=20.0, c=0.001, rate=10.0, detrainment_max_speed=6.0)
    h, speed = grid.at_node[FLOW_DEPTH], grid.at_node["avalanche__speed"]
    fast = slow = 0
    for _ in range(30):
        flow.run_one_step(0.05)
        if speed[CENTRE] > 6.0:  # the speed only falls: every sub-step so far was above the threshold
            fast += 1
            assert h[CENTRE] == 0.3 and grid.at_node[DETRAINED_DEPTH][CENTRE] == 0.0
        elif speed[CENTRE] > 0.0:
            slow += 1
    assert fast >= 5 and slow >= 5
    assert 0.3 - 0.01 * 1.5 < h[CENTRE] < 0.3 - 0.01 * 0.9  # detrained from about 0.55 s on, at 1 cm/s
    assert abs(_balance(flow)) < 1e-12


@pytest.mark.parametrize("h0, max_thickness, detrains", [(0.8, 0.6, False), (0.8, 1.0, True), (0.5, 0.6, True)])
def test_no_detrainment_above_the_thickness_threshold(h0, max_thickness, detrains):
    grid, flow = _layer(h0=h0, detrainment_max_thickness=max_thickness)
    flow.run_one_step(1.0)
    left = grid.at_node[DETRAINED_DEPTH][CENTRE]
    assert left == (pytest.approx(0.02, rel=1e-12) if detrains else 0.0)
    assert grid.at_node[FLOW_DEPTH][CENTRE] == pytest.approx(h0 - left, rel=1e-12)


def test_a_layer_at_rest_in_the_forest_detrains_nothing():
    grid, flow = _layer(u0=0.0, delta=10.0)
    flow.run_one_step(2.0)
    assert np.all(grid.at_node[DETRAINED_DEPTH] == 0.0) and flow.volume_detrained == 0.0
    assert np.all(grid.at_node[FLOW_DEPTH][grid.core_nodes] == 0.3)


def _into_forest(**kw):
    """A block sliding from a 35 deg slope onto a flat with a forest on the flat (walls all round)."""
    grid = RasterModelGrid((9, 120), xy_spacing=2.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x = grid.x_of_node
    grid.add_field("topographic__elevation", np.maximum(np.tan(np.radians(35.0)) * (100.0 - x), 0.0), at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    core = grid.status_at_node == grid.BC_NODE_IS_CORE
    h[core & (x > 10.0) & (x < 30.0)] = 1.0
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, resistance_coefficient=np.where(x > 90.0, 0.02, 0.0),
                         detrainment_rate=1.0, detrainment_max_speed=8.0, **kw)
    return grid, flow


def test_the_volume_balance_closes_at_every_sub_step_of_a_flow_into_a_forest():
    grid, flow = _into_forest()
    cos_beta = np.cos(grid.at_node["topographic__slope_angle"])
    worst = 0.0
    while flow.elapsed_time < 40.0:
        n = flow.number_of_substeps
        dt = flow.calc_time_step()
        flow.run_one_step(min(dt, 2.0))
        assert flow.number_of_substeps - n <= 1  # one sub-step per call: the balance is checked after each
        worst = max(worst, abs(_balance(flow)))
    assert worst < 1e-12
    assert flow.volume_detrained > 0.05 * flow.initial_volume  # the forest took a good part of it
    left = grid.at_node[DETRAINED_DEPTH]
    assert np.all(left[grid.x_of_node < 90.0] == 0.0)
    volume = float(np.sum(left / cos_beta)) * grid.dx * grid.dy
    assert volume == pytest.approx(flow.volume_detrained, rel=1e-12)


def test_a_run_stopped_and_resumed_from_a_checkpoint_is_the_uninterrupted_run(tmp_path):
    from landlab_avalanche.io import read_checkpoint, write_checkpoint

    names = (FLOW_DEPTH, "avalanche__x_velocity", "avalanche__y_velocity", "avalanche__max_flow_depth",
             DETRAINED_DEPTH)
    grid, flow = _into_forest()
    flow.run_one_step(12.0)
    assert flow.volume_detrained > 0.0
    write_checkpoint(flow, tmp_path / "check.nc")
    flow.run_one_step(12.0)
    again = read_checkpoint(tmp_path / "check.nc")
    again.run_one_step(12.0)
    for name in names:
        np.testing.assert_array_equal(again.grid.at_node[name], grid.at_node[name], err_msg=name)
    assert (again.volume_detrained, again.volume, again.number_of_substeps) == (
        flow.volume_detrained, flow.volume, flow.number_of_substeps)
    # and in memory: save_state / load_state on a new component
    grid2, other = _into_forest()
    other.run_one_step(6.0)
    state = other.save_state()
    other.run_one_step(6.0)
    expected = other.grid.at_node[DETRAINED_DEPTH].copy(), other.volume_detrained
    _, fresh = _into_forest()
    fresh.load_state(state)
    fresh.run_one_step(6.0)
    np.testing.assert_array_equal(fresh.grid.at_node[DETRAINED_DEPTH], expected[0])
    assert fresh.volume_detrained == expected[1]


def test_the_recorder_shows_the_detrained_snow_as_deposit():
    from landlab_avalanche.io import Recorder

    grid, flow = _into_forest()
    recorder = Recorder(flow, interval=10.0)
    recorder.run(30.0)
    ds = recorder.to_dataset()
    h, left = ds[FLOW_DEPTH].values[-1], ds[DETRAINED_DEPTH].values
    assert left.max() > 0.01
    np.testing.assert_array_equal(ds[DEPOSIT_DEPTH].values, h + left)
    assert ds["volume_detrained"].values[-1] == flow.volume_detrained
    # without detrainment neither the field nor anything added to the deposit
    plain = _layer(rate=0.0)[1]
    ds = Recorder(plain, interval=1.0)
    ds.run(1.0)
    ds = ds.to_dataset()
    assert DETRAINED_DEPTH not in ds and np.all(ds["volume_detrained"].values == 0.0)
    np.testing.assert_array_equal(ds[DEPOSIT_DEPTH].values, ds[FLOW_DEPTH].values[-1])


def _reference(U, T, status, deposit, c, rate, max_speed, max_thickness, dt, area):
    """The kernel's rule in NumPy, on the whole grid."""
    U, deposit = U.copy(), deposit.copy()
    H, QX, QY = U
    bx, by, cos_b = T[0], T[1], T[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.sqrt(QX**2 + QY**2 + (bx * QX + by * QY) ** 2) / H
    h = H * cos_b
    on = (status == CORE) & (c > 0.0) & (H > 0.0) & (h <= max_thickness) & (speed > 0.0) & (speed <= max_speed)
    left = np.where(on, np.minimum(dt * rate * c, h), 0.0)
    new_H = np.where(left >= h, 0.0, H - left / cos_b)
    f = np.where(on, new_H / np.where(H > 0.0, H, 1.0), 1.0)
    removed = np.where(on, H - new_H, 0.0)
    deposit += removed * cos_b
    U[0] = np.where(on, new_H, H)
    U[1], U[2] = f * QX, f * QY
    return U, deposit, float(removed.sum()) * area


@pytest.mark.parametrize("seed", range(4))
def test_the_kernel_is_its_rule_in_numpy(seed):
    from landlab_avalanche.numerics.codes import Terrain

    rng = np.random.default_rng(seed)
    n_rows, n_cols = 8, 9
    status = np.full((n_rows, n_cols), CORE, dtype=np.int8)
    status[0], status[-1], status[:, 0], status[:, -1] = CLOSED, CLOSED, CLOSED, CLOSED
    H = np.where(rng.random((n_rows, n_cols)) < 0.2, 0.0, rng.uniform(0.0, 1.2, (n_rows, n_cols)))
    speed = np.where(rng.random((n_rows, n_cols)) < 0.2, 0.0, rng.uniform(0.0, 10.0, (n_rows, n_cols)))
    angle = rng.uniform(0.0, 2.0 * np.pi, (n_rows, n_cols))
    U = np.ascontiguousarray([H, H * speed * np.cos(angle), H * speed * np.sin(angle)])
    T = np.zeros((len(Terrain), n_rows, n_cols))
    T[Terrain.B_X], T[Terrain.B_Y] = rng.uniform(-0.6, 0.6, (2, n_rows, n_cols))
    T[Terrain.COS_BETA] = 1.0 / np.sqrt(1.0 + T[Terrain.B_X] ** 2 + T[Terrain.B_Y] ** 2)
    c = np.where(rng.random((n_rows, n_cols)) < 0.3, 0.0, rng.uniform(0.0, 0.05, (n_rows, n_cols)))
    deposit = rng.uniform(0.0, 0.1, (n_rows, n_cols))
    box = np.array([0, n_rows, 0, n_cols], dtype=np.int64)
    spans = np.tile(np.array([0, n_cols], dtype=np.int64), (n_rows, 1))
    args = (c, 4.0, 6.0, 0.6, 0.5, 4.0)
    expected = _reference(U, np.stack([T[Terrain.B_X], T[Terrain.B_Y], T[Terrain.COS_BETA]]), status, deposit,
                          *args)
    volume = detrain(U, T, status, deposit, *args, box, spans)
    np.testing.assert_allclose(U, expected[0], rtol=1e-14, atol=0.0)
    np.testing.assert_allclose(deposit, expected[1], rtol=1e-14, atol=0.0)
    assert volume == pytest.approx(expected[2], rel=1e-12)
    changed = U[0] != H
    assert changed.any() and (~changed).any()  # some cells detrained, some not
    emptied = changed & (U[0] == 0.0)
    assert np.all(U[1][emptied] == 0.0) and np.all(U[2][emptied] == 0.0)
    # velocity unchanged where mass is left
    kept = changed & (U[0] > 0.0)
    np.testing.assert_allclose((U[1] / np.where(U[0] > 0, U[0], 1.0))[kept], (speed * np.cos(angle))[kept],
                               rtol=1e-12)


@pytest.mark.parametrize("name, value, message", [
    ("detrainment_rate", -0.1, "detrainment_rate: must be finite and >= 0 m/s (got -0.1)"),
    ("detrainment_max_speed", 0.0, "detrainment_max_speed: must be finite and > 0 m/s (got 0.0)"),
    ("detrainment_max_thickness", float("inf"), "detrainment_max_thickness: must be finite and > 0 m (got inf)"),
])
def test_bad_input_is_refused_in_one_line_naming_the_parameter(name, value, message):
    grid = RasterModelGrid((4, 4))
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    with pytest.raises(ValueError) as error:
        AvalancheFlow(grid, **{name: value})
    assert str(error.value) == message


def test_a_run_file_with_a_forest_detrains_end_to_end_and_its_deposit_holds_the_detrained_snow(tmp_path, capsys):
    pytest.importorskip("shapefile")
    import xarray as xr

    from landlab_avalanche.cli import main

    x, base = forest_slope(tmp_path)
    (tmp_path / "forest.toml").write_text(
        base + '[bed]\nresistance_polygons = "forest.shp"\n'
        '[physics]\nresistance_coefficient = 0.05\ndetrainment_rate = 0.5\n[output]\ndirectory = "out"\n')
    assert main(["run", str(tmp_path / "forest.toml")]) == 0
    printed = capsys.readouterr().out
    assert "detrained in resistance areas" in printed
    with xr.open_dataset(tmp_path / "out" / "run.nc") as ds:
        left = ds[DETRAINED_DEPTH].values
        deposit = ds[DEPOSIT_DEPTH].values
        h = ds[FLOW_DEPTH].values[-1]
        log = ds["volume_detrained"].values
    inside = (x >= 160.0) & (x <= 390.0)
    assert left.ravel()[inside].max() > 0.01 and np.all(left.ravel()[~inside] == 0.0)
    np.testing.assert_array_equal(deposit, h + left)
    assert log[-1] > 0.0
    volume = float(log[-1])
    assert f"{volume:.1f} m3" in printed
    # a negative rate in the run file: one line naming the key
    (tmp_path / "bad.toml").write_text(
        '[dem]\npath = "dem.asc"\n[release]\npolygons = "release.shp"\n[physics]\ndetrainment_rate = -1.0\n')
    assert main(["run", str(tmp_path / "bad.toml"), "--quiet"]) == 1
    assert "physics.detrainment_rate: must be finite and >= 0 m/s (got -1.0)" in capsys.readouterr().err


def test_the_deposition_component_turns_the_detrained_snow_into_terrain_too():
    from landlab_avalanche import AvalancheDeposition

    grid, flow = _into_forest()
    flow.run_one_step(30.0)
    assert flow.volume_detrained > 0.0
    z = grid.at_node["topographic__elevation"]
    core = grid.status_at_node == grid.BC_NODE_IS_CORE
    before = float(np.sum(z[core])) * grid.dx * grid.dy
    deposition = AvalancheDeposition(grid, if_moving="deposit")
    deposition.run_one_step(1.0)
    grown = float(np.sum(z[core])) * grid.dx * grid.dy - before
    assert deposition.deposited_volume == pytest.approx(flow.volume + flow.volume_detrained, rel=1e-12)
    assert grown == pytest.approx(flow.initial_volume, rel=1e-12)  # walls: all of it is terrain now
    assert np.all(grid.at_node[DETRAINED_DEPTH] == 0.0)
