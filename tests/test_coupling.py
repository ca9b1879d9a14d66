"""AvalancheRelease and AvalancheDeposition: where the trigger fires, exact volume transfer, and a landscape loop."""
import itertools
import math

import numpy as np
import pytest
from landlab import HexModelGrid, RasterModelGrid, registry
from landlab.components import FastscapeEroder, FlowAccumulator, LinearDiffuser

from landlab_avalanche import AvalancheDeposition, AvalancheFlow, AvalancheRelease

STEEP = 50.0  # deg


@pytest.fixture(scope="module", autouse=True)
def _restore_the_citation_registry():
    """Take the components this module registers back out of Landlab's citation registry.

    Landlab 2.11's ``registry.format_citations()`` raises IndexError once a
    component with an empty ``_cite_as`` (LinearDiffuser, FlowAccumulator,
    FastscapeEroder, ...) has been instantiated, which would break later tests
    in the same process that format the citations.
    """
    before = list(registry._registered)
    yield
    registry._registered[:] = before


def ramp_grid(soil=1.0):
    """9 x 12 raster, dx = 2 m: flat, then a 50 degree ramp rising toward +x over 6 <= x <= 14 m, then flat.

    Nodes strictly inside the ramp (x = 8, 10, 12 m) are 50 degrees steep;
    the two break nodes (x = 6, 14 m) see about 25 degrees, the rest 0.
    """
    grid = RasterModelGrid((9, 12), xy_spacing=2.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x = grid.x_of_node
    grid.add_field("topographic__elevation", math.tan(math.radians(STEEP)) * np.clip(x - 6.0, 0.0, 8.0), at="node")
    grid.add_field("soil__depth", np.full(grid.number_of_nodes, soil), at="node")
    return grid


def node(grid, row, col):
    return row * grid.shape[1] + col


# ---------------------------------------------------------------------------
# AvalancheRelease
# ---------------------------------------------------------------------------
def test_release_exactly_where_the_criterion_holds():
    grid = ramp_grid()
    soil = grid.at_node["soil__depth"]
    z = grid.at_node["topographic__elevation"]
    thin, at_limit = node(grid, 4, 5), node(grid, 3, 4)
    soil[thin] = 0.05  # below min_soil_depth: stays
    soil[at_limit] = 0.1  # exactly min_soil_depth: goes
    soil[node(grid, 5, 6)] = 2.5
    z0, s0 = z.copy(), soil.copy()

    release = AvalancheRelease(grid, critical_angle=35.0, min_soil_depth=0.1)
    release.run_one_step(1.0)

    # by hand: core rows 1..7, the ramp's inner columns 4..6, except the thin-soil node
    expected = sorted(node(grid, r, c) for r in range(1, 8) for c in (4, 5, 6) if node(grid, r, c) != thin)
    assert sorted(release.released_nodes.tolist()) == expected
    removed = s0 - soil
    assert np.all(removed[expected] == s0[expected])  # release_fraction 1: all the soil goes
    others = np.setdiff1d(np.arange(grid.number_of_nodes), expected)
    assert np.all(soil[others] == s0[others]) and np.all(z[others] == z0[others])
    np.testing.assert_allclose(z0[expected] - z[expected], s0[expected], rtol=0, atol=1e-13)
    area = grid.dx * grid.dy
    assert release.released_volume == pytest.approx(float(np.sum(removed)) * area, rel=1e-14)
    assert release.released_volume == pytest.approx((18 * 1.0 + 0.1 + 2.5) * area, rel=1e-14)  # 7 x 3 - 1 nodes


def test_release_honours_the_angle_and_depth_thresholds():
    grid = ramp_grid()
    release = AvalancheRelease(grid, critical_angle=STEEP + 1.0)
    assert release.unstable_nodes().size == 0
    release.run_one_step(1.0)
    assert release.released_volume == 0.0 and release.released_nodes.size == 0
    release.critical_angle = 20.0  # now the break nodes (about 25 deg) go too
    cols = set((release.unstable_nodes() % grid.shape[1]).tolist())
    assert cols == {3, 4, 5, 6, 7}
    release.min_soil_depth = 1.5  # more than there is
    assert release.unstable_nodes().size == 0


def test_released_thickness_is_the_flows_volume_per_horizontal_area():
    """h / cos(beta) with AvalancheFlow's own beta of the lowered DEM is the released thickness d."""
    grid = ramp_grid()
    soil = grid.at_node["soil__depth"]
    z = grid.at_node["topographic__elevation"]
    soil[:] = np.linspace(0.5, 1.5, grid.number_of_nodes)
    s0, z0 = soil.copy(), z.copy()
    release = AvalancheRelease(grid, critical_angle=35.0, release_fraction=0.4)
    release.run_one_step(1.0)
    nodes = release.released_nodes
    d = 0.4 * s0[nodes]
    np.testing.assert_allclose(s0[nodes] - soil[nodes], d, rtol=1e-13)
    np.testing.assert_allclose(z0[nodes] - z[nodes], d, rtol=1e-13)

    flow = AvalancheFlow(grid, basal_friction_angle=30.0)
    beta = grid.at_node["topographic__slope_angle"]
    h = grid.at_node["avalanche__flow_depth"]
    np.testing.assert_allclose(h[nodes] / np.cos(beta[nodes]), d, rtol=1e-13)
    assert flow.volume == pytest.approx(release.released_volume, rel=1e-13)
    assert release.released_volume == pytest.approx(float(np.sum(d)) * grid.dx * grid.dy, rel=1e-13)
    # the lowering changed the slope: the bed-normal thickness on the old DEM would be wrong
    grid_old = RasterModelGrid(grid.shape, xy_spacing=2.0)
    grid_old.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid_old.add_field("topographic__elevation", z0, at="node")
    grid_old.add_zeros("avalanche__flow_depth", at="node")
    AvalancheFlow(grid_old)
    cos_old = np.cos(grid_old.at_node["topographic__slope_angle"][nodes])
    assert np.max(np.abs(d * cos_old - h[nodes])) > 1e-3


def test_release_into_a_moving_flow_keeps_its_volume_and_momentum():
    grid = ramp_grid()
    core = grid.status_at_node == grid.BC_NODE_IS_CORE
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    u = grid.add_zeros("avalanche__x_velocity", at="node")
    cols = grid.x_of_node
    wet = core & (cols >= 6.0) & (cols <= 14.0)  # ramp columns 3..7, breaks included
    h[wet] = 0.5
    u[wet] = -2.0
    flow = AvalancheFlow(grid, basal_friction_angle=30.0)
    beta = grid.at_node["topographic__slope_angle"]
    H0 = h / np.cos(beta)
    q0 = H0 * u
    v0 = flow.volume

    release = AvalancheRelease(grid, critical_angle=35.0)
    release.run_one_step(1.0)
    flow.calc_time_step()  # the flow reads the fields and re-derives its slopes
    H1 = h / np.cos(beta)
    assert flow.volume == pytest.approx(v0 + release.released_volume, rel=1e-13)
    np.testing.assert_allclose((H1 * u)[core], q0[core], rtol=1e-13, atol=1e-15)  # mass joins at rest
    nodes = release.released_nodes
    np.testing.assert_allclose(H1[nodes], H0[nodes] + 1.0, rtol=1e-13)
    breaks = np.flatnonzero(wet & ((cols == 6.0) | (cols == 14.0)))  # slope changed, nothing released
    np.testing.assert_allclose(H1[breaks], H0[breaks], rtol=1e-13)
    assert not np.allclose(h[breaks], 0.5)


def test_release_creates_the_flow_fields_with_units():
    grid = ramp_grid()
    AvalancheRelease(grid)
    for name in ("avalanche__flow_depth", "avalanche__x_velocity", "avalanche__y_velocity"):
        assert name in grid.at_node
        assert grid.field_units(name, at="node") == AvalancheRelease._info[name]["units"]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"critical_angle": 90.0}, "critical_angle"),
        ({"critical_angle": "steep"}, "critical_angle"),
        ({"min_soil_depth": -0.1}, "min_soil_depth"),
        ({"min_soil_depth": math.nan}, "min_soil_depth"),
        ({"release_fraction": 0.0}, "release_fraction"),
        ({"release_fraction": 1.5}, "release_fraction"),
    ],
)
def test_release_rejects_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        AvalancheRelease(ramp_grid(), **kwargs)


def test_release_rejects_bad_inputs():
    grid = ramp_grid()
    release = AvalancheRelease(grid)
    for dt in (0.0, -1.0, math.inf, "soon"):
        with pytest.raises(ValueError, match="dt"):
            release.run_one_step(dt)
    grid.at_node["soil__depth"][node(grid, 4, 4)] = -1.0
    with pytest.raises(ValueError, match=r"soil__depth: must be >= 0 m \(found -1.0 at node 52\)"):
        release.run_one_step(1.0)
    with pytest.raises(ValueError, match="RasterModelGrid"):
        hexgrid = HexModelGrid((4, 4))
        hexgrid.add_zeros("topographic__elevation", at="node")
        hexgrid.add_zeros("soil__depth", at="node")
        AvalancheRelease(hexgrid)


# ---------------------------------------------------------------------------
# AvalancheDeposition
# ---------------------------------------------------------------------------
def plane_with_flow(seed=1):
    """A 3-in-4 plane (cos beta = 0.8 exactly) walled all round, random resting flow on the core."""
    grid = RasterModelGrid((6, 7), xy_spacing=(2.0, 3.0))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_field("topographic__elevation", 0.75 * grid.x_of_node + 10.0, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    h[grid.core_nodes] = np.random.default_rng(seed).uniform(0.0, 2.0, grid.core_nodes.size)
    return grid


def test_deposit_adds_H_at_each_node_on_a_hand_computed_plane():
    grid = plane_with_flow()
    z = grid.at_node["topographic__elevation"]
    h = grid.at_node["avalanche__flow_depth"]
    z0, h0 = z.copy(), h.copy()
    soil = grid.add_field("soil__depth", np.full(grid.number_of_nodes, 0.3), at="node")
    deposition = AvalancheDeposition(grid)
    deposition.run_one_step(1.0)
    core = grid.core_nodes
    np.testing.assert_allclose(z[core] - z0[core], h0[core] / 0.8, rtol=1e-13)
    np.testing.assert_allclose(soil[core], 0.3 + h0[core] / 0.8, rtol=1e-13)
    boundary = grid.boundary_nodes
    assert np.all(z[boundary] == z0[boundary]) and np.all(soil[boundary] == 0.3)
    assert deposition.deposited_volume == pytest.approx(float(np.sum(h0)) / 0.8 * 6.0, rel=1e-13)
    assert deposition.eroded_volume == 0.0 and deposition.deposited
    for name in ("avalanche__flow_depth", "avalanche__x_velocity", "avalanche__y_velocity", "avalanche__speed"):
        assert np.all(grid.at_node[name] == 0.0), name


def test_deposit_conserves_the_flows_volume_on_rough_terrain():
    grid = RasterModelGrid((12, 10), xy_spacing=3.0)
    grid.set_closed_boundaries_at_grid_edges(True, False, True, True)  # top edge open
    rng = np.random.default_rng(3)
    z = grid.add_field("topographic__elevation", 0.4 * grid.y_of_node + rng.normal(0.0, 0.8, grid.number_of_nodes), at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    h[grid.core_nodes] = rng.uniform(0.0, 1.0, grid.core_nodes.size)
    flow = AvalancheFlow(grid)
    cos_b = np.cos(grid.at_node["topographic__slope_angle"])
    expected = h / cos_b
    z0 = z.copy()
    deposition = AvalancheDeposition(grid)
    deposition.run_one_step(1.0)
    np.testing.assert_allclose(z - z0, expected, rtol=1e-13, atol=1e-15)
    area = grid.dx * grid.dy
    assert deposition.deposited_volume == pytest.approx(flow.volume, rel=1e-13)
    assert float(np.sum(z - z0)) * area == pytest.approx(flow.volume, rel=1e-12)
    # the flow picks up the emptied fields on its next step
    flow.run_one_step(0.1)
    assert flow.volume == 0.0


def test_entrained_bed_is_taken_out_of_the_terrain_and_the_soil():
    grid = plane_with_flow()
    z = grid.at_node["topographic__elevation"]
    h = grid.at_node["avalanche__flow_depth"]
    h[:] = 0.0
    soil = grid.add_field("soil__depth", np.full(grid.number_of_nodes, 1.0), at="node")
    erodible = grid.add_field("avalanche__erodible_depth", np.full(grid.number_of_nodes, 0.5), at="node")
    deposition = AvalancheDeposition(grid)
    a, b = node(grid, 2, 2), node(grid, 3, 4)
    h[a] = 0.4  # H = 0.5
    erodible[a] = 0.3  # 0.2 bed-normal taken: 0.25 vertical
    erodible[b] = 0.0  # 0.5 taken: 0.625 vertical, more than the 0.1 of soil
    soil[b] = 0.1
    z0 = z.copy()
    deposition.run_one_step(1.0)
    assert z[a] - z0[a] == pytest.approx(0.5 - 0.25, rel=1e-13)
    assert z[b] - z0[b] == pytest.approx(-0.625, rel=1e-13)
    assert soil[a] == pytest.approx(1.0 - 0.25 + 0.5, rel=1e-13)
    assert soil[b] == 0.0  # the soil is gone, the rest came out of the bedrock
    others = np.setdiff1d(np.arange(grid.number_of_nodes), [a, b])
    assert np.all(z[others] == z0[others])
    assert deposition.eroded_volume == pytest.approx((0.25 + 0.625) * 6.0, rel=1e-13)
    assert deposition.deposited_volume == pytest.approx(0.5 * 6.0, rel=1e-13)
    np.testing.assert_array_equal(deposition.erodible_reference, erodible)
    # a layer that grows afterwards is not mistaken for anything
    erodible[a] = 0.6
    with pytest.raises(ValueError, match="avalanche__erodible_depth: grew since the reference"):
        deposition.run_one_step(1.0)
    deposition.reset_erodible_reference()
    deposition.run_one_step(1.0)
    assert deposition.eroded_volume == 0.0


def test_release_flow_deposit_balances_with_entrainment_and_an_open_edge():
    """Terrain volume change + volume_out = 0; eroded volume = the flow's entrained volume."""
    grid = RasterModelGrid((10, 14), xy_spacing=4.0)
    grid.set_closed_boundaries_at_grid_edges(False, True, True, True)  # right edge open
    x = grid.x_of_node
    rng = np.random.default_rng(11)
    z = grid.add_field(
        "topographic__elevation",
        np.tan(np.radians(42.0)) * np.clip(24.0 - x, 0.0, None) + 0.3 * (52.0 - x) + rng.uniform(0, 0.2, x.size),
        at="node",
    )
    soil = grid.add_field("soil__depth", np.full(grid.number_of_nodes, 0.8), at="node")
    release = AvalancheRelease(grid, critical_angle=35.0)
    deposition = AvalancheDeposition(grid, if_moving="deposit")
    flow = AvalancheFlow(grid, basal_friction_angle=22.0, entrainment_coefficient=0.002)
    z0, s0 = z.copy(), soil.copy()
    release.run_one_step(1.0)
    deposition.make_soil_erodible()
    flow.run_until_stopped(60.0, kinetic_energy_fraction=1e-3)
    volume_before = flow.volume
    deposition.run_one_step(1.0)
    area = grid.dx * grid.dy
    assert release.released_volume > 100.0
    assert flow.volume_out > 1.0 and flow.volume_entrained > 1.0
    assert deposition.deposited_volume == pytest.approx(volume_before, rel=1e-13)
    assert deposition.eroded_volume == pytest.approx(flow.volume_entrained, rel=1e-12)
    scale = release.released_volume
    assert abs(float(np.sum(z - z0)) * area + flow.volume_out) < 1e-12 * scale
    assert abs(float(np.sum(soil - s0)) * area + flow.volume_out) < 1e-12 * scale
    assert np.all(soil >= 0.0)


def test_moving_flow_raise_skip_or_deposit():
    grid = plane_with_flow()
    u = grid.add_zeros("avalanche__x_velocity", at="node")
    u[node(grid, 2, 3)] = 1.5
    z = grid.at_node["topographic__elevation"]
    z0, h0 = z.copy(), grid.at_node["avalanche__flow_depth"].copy()
    with pytest.raises(ValueError, match="the flow has not stopped"):
        AvalancheDeposition(grid).run_one_step(1.0)
    skip = AvalancheDeposition(grid, if_moving="skip")
    skip.run_one_step(1.0)
    assert not skip.deposited and skip.deposited_volume == 0.0
    assert np.all(z == z0) and np.all(grid.at_node["avalanche__flow_depth"] == h0)
    force = AvalancheDeposition(grid, if_moving="deposit")
    force.run_one_step(1.0)
    assert force.deposited and np.all(u == 0.0)
    assert force.deposited_volume == pytest.approx(float(np.sum(h0)) / 0.8 * 6.0, rel=1e-13)


def test_deposition_rejects_bad_inputs():
    grid = plane_with_flow()
    with pytest.raises(ValueError, match="if_moving: unknown value 'wait'; valid values are raise, skip, deposit"):
        AvalancheDeposition(grid, if_moving="wait")
    deposition = AvalancheDeposition(grid)
    with pytest.raises(ValueError, match="dt"):
        deposition.run_one_step(math.nan)
    h = grid.at_node["avalanche__flow_depth"]
    h[0] = 0.2
    with pytest.raises(ValueError, match="avalanche__flow_depth: must be 0 at boundary nodes"):
        deposition.run_one_step(1.0)
    h[0] = 0.0
    h[node(grid, 2, 2)] = -0.1
    with pytest.raises(ValueError, match="avalanche__flow_depth: must be >= 0 m"):
        deposition.run_one_step(1.0)


# ---------------------------------------------------------------------------
# a landscape loop with Landlab's own components
# ---------------------------------------------------------------------------
N, DX, DT = 40, 10.0, 500.0
UPLIFT, SOIL_PRODUCTION = 1e-3, 2e-4  # m/yr


def _landscape(seed=7):
    """A noisy ramp rising north from an open southern edge, with a 45 degree band in it."""
    grid = RasterModelGrid((N, N), xy_spacing=DX)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, False)
    y = grid.y_of_node
    z0 = 0.5 * y + 0.5 * np.clip(y - 150.0, 0.0, 100.0) + np.random.default_rng(seed).uniform(0, 1.0, y.size)
    grid.add_field("topographic__elevation", z0, at="node")
    grid.add_field("soil__depth", np.full(grid.number_of_nodes, 1.0), at="node")
    return grid


def _erosion(grid):
    return FlowAccumulator(grid, flow_director="D8"), FastscapeEroder(grid, K_sp=2e-4, m_sp=0.5, n_sp=1.0)


def _grow(grid, fa, sp, ld):
    """One landscape step: routing, fluvial incision, hillslope diffusion, uplift, soil production."""
    fa.run_one_step()
    sp.run_one_step(DT)
    ld.run_one_step(DT)
    core = grid.core_nodes
    grid.at_node["topographic__elevation"][core] += UPLIFT * DT
    grid.at_node["soil__depth"][core] += SOIL_PRODUCTION * DT


def _grow_copy(grid, z, soil):
    """One landscape step (``_grow``) on a fresh grid holding ``z`` and ``soil``: an independent reference."""
    fresh = RasterModelGrid(grid.shape, xy_spacing=DX)
    fresh.set_closed_boundaries_at_grid_edges(True, True, True, False)
    fresh.add_field("topographic__elevation", z.copy(), at="node")
    fresh.add_field("soil__depth", soil.copy(), at="node")
    fa, sp = _erosion(fresh)
    _grow(fresh, fa, sp, LinearDiffuser(fresh, linear_diffusivity=0.01))
    return fresh.at_node["topographic__elevation"]


def _erode_copy(grid, z):
    """Routing and one FastscapeEroder step on a fresh grid holding ``z``: an independent reference."""
    fresh = RasterModelGrid(grid.shape, xy_spacing=DX)
    fresh.set_closed_boundaries_at_grid_edges(True, True, True, False)
    fresh.add_field("topographic__elevation", z.copy(), at="node")
    fa, sp = _erosion(fresh)
    fa.run_one_step()
    area = fresh.at_node["drainage_area"].copy()
    sp.run_one_step(DT)
    return fresh.at_node["topographic__elevation"], area


@pytest.fixture(scope="module")
def landscape_run():
    grid = _landscape()
    z = grid.at_node["topographic__elevation"]
    soil = grid.at_node["soil__depth"]
    fa, sp = _erosion(grid)
    ld = LinearDiffuser(grid, linear_diffusivity=0.01)
    release = AvalancheRelease(grid, critical_angle=35.0, min_soil_depth=0.3)
    deposition = AvalancheDeposition(grid, if_moving="deposit")
    flow = AvalancheFlow(grid, basal_friction_angle=30.0, entrainment_coefficient=2e-4)
    area = grid.dx * grid.dy
    records = []
    for _ in range(5):
        z_start, soil_start = z.copy(), soil.copy()
        _grow(grid, fa, sp, ld)
        rec = {"z_start": z_start, "soil_start": soil_start, "z_before": z.copy(), "soil_before": soil.copy()}
        out0, entrained0 = flow.volume_out, flow.volume_entrained
        release.run_one_step(DT)
        deposition.make_soil_erodible()
        rec["z_flow"] = z.copy()
        flow.run_until_stopped(120.0, kinetic_energy_fraction=1e-3)
        rec["beta"] = grid.at_node["topographic__slope_angle"].copy()
        deposition.run_one_step(DT)
        rec.update(
            released=release.released_volume,
            deposited=deposition.deposited_volume,
            eroded=deposition.eroded_volume,
            out=flow.volume_out - out0,
            entrained=flow.volume_entrained - entrained0,
            dz=float(np.sum(z - rec["z_before"])) * area,
            dsoil=float(np.sum(soil - rec["soil_before"])) * area,
            z_after=z.copy(),
            soil_after=soil.copy(),
        )
        records.append(rec)
    # the next eroder step, on the terrain the last deposit left
    fa.run_one_step()
    area_next = grid.at_node["drainage_area"].copy()
    sp.run_one_step(DT)
    return grid, records, z.copy(), area_next


def test_landscape_loop_has_avalanches(landscape_run):
    _, records, _, _ = landscape_run
    released = [r["released"] for r in records]
    assert released[0] > 0.0
    assert sum(v > 0.0 for v in released) >= 3  # incision keeps making new over-steep slopes


def test_every_avalanche_balances_terrain_soil_and_outflow(landscape_run):
    _, records, _, _ = landscape_run
    for r in records:
        scale = max(r["released"], 1.0)
        # terrain: - released + deposited - eroded, and deposited = released + entrained - out
        assert abs(r["dz"] + r["out"]) <= 1e-10 * scale, r
        assert abs(r["dsoil"] + r["out"]) <= 1e-10 * scale, r  # the flow entrains only soil
        assert r["eroded"] == pytest.approx(r["entrained"], rel=1e-10, abs=1e-9)
        assert r["deposited"] == pytest.approx(r["released"] + r["entrained"] - r["out"], rel=1e-10, abs=1e-9)
    assert any(r["out"] > 0.0 for r in records)  # some mass left through the open edge
    assert any(r["eroded"] > 0.0 for r in records)


def test_flow_rederives_its_slope_after_erosion(landscape_run):
    """The slope the flow used in each avalanche is that of the DEM it was handed (eroded, then released)."""
    grid, records, _, _ = landscape_run
    rows, cols = grid.shape
    inner = np.zeros(grid.shape, dtype=bool)
    inner[1 : rows - 2, 2 : cols - 2] = True  # nodes whose four neighbours are not closed
    inner = inner.ravel()
    for r in records:
        zz = r["z_flow"].reshape(grid.shape)
        gy, gx = np.gradient(zz, DX, DX)
        beta = np.arctan(np.hypot(gx, gy)).ravel()
        np.testing.assert_allclose(r["beta"][inner], beta[inner], rtol=1e-12, atol=1e-14)
    assert not np.allclose(records[1]["beta"], records[0]["beta"])


def test_eroder_works_on_the_terrain_the_deposit_left(landscape_run):
    grid, records, z_next, area_next = landscape_run
    last = records[-1]
    assert last["deposited"] > 0.0
    # the coupled eroder step is the same as one on a fresh grid holding the deposited terrain
    z_ref, area_ref = _erode_copy(grid, last["z_after"])
    np.testing.assert_array_equal(z_next, z_ref)
    np.testing.assert_array_equal(area_next, area_ref)
    # and not the one on the terrain before the avalanche: the deposit rerouted the drainage
    z_pre, area_pre = _erode_copy(grid, last["z_before"])
    assert not np.array_equal(area_next, area_pre)
    assert not np.allclose(z_next, z_pre)
    # every landscape step of the coupled run worked on the terrain the previous deposit left: what
    # it made is what the same step makes on a fresh grid holding that terrain (the first one: the
    # initial landscape) ...
    start = _landscape()
    np.testing.assert_array_equal(records[0]["z_start"], start.at_node["topographic__elevation"])
    ends = [(start.at_node["topographic__elevation"], start.at_node["soil__depth"])]
    ends += [(r["z_after"], r["soil_after"]) for r in records[:-1]]
    for (z_end, soil_end), rec in zip(ends, records):
        np.testing.assert_array_equal(rec["z_before"], _grow_copy(grid, z_end, soil_end))
    # ... and not the terrain before that avalanche: the deposits made a difference
    for prev, rec in itertools.pairwise(records):
        if prev["deposited"] > 0.0:
            assert not np.array_equal(rec["z_before"], _grow_copy(grid, prev["z_before"], prev["soil_before"]))


def test_avalanches_change_the_landscape_against_a_run_without_them(landscape_run):
    grid, records, z_next, _ = landscape_run
    plain = _landscape()
    fa, sp = _erosion(plain)
    ld = LinearDiffuser(plain, linear_diffusivity=0.01)
    for _ in records:
        _grow(plain, fa, sp, ld)
    fa.run_one_step()
    sp.run_one_step(DT)
    z_plain = plain.at_node["topographic__elevation"]
    core = grid.core_nodes
    assert np.max(np.abs(z_next[core] - z_plain[core])) > 0.5
    # uplift and incision are the same in both; the avalanches only moved mass downhill or out
    y = grid.y_of_node[core]
    steep_band = (y > 150.0) & (y < 250.0)
    assert np.mean(z_next[core][steep_band]) < np.mean(z_plain[core][steep_band])
