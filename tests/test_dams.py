"""Dams and walls (AvalancheFlow.add_dam): the faces a line crosses, holding below the crest, passing above it.

References: the crossed faces against a segment intersection solved independently
(parametric, in plain Python) and against a flood fill (a line across the grid leaves
no gap); the physics against what a barrier must do whatever its orientation to the
grid: below the crest nothing crosses, above it some passes (less the higher the
crest), the volume balance exact to 1e-12 at every step and the flow's energy never
rising.
"""
import math

import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.fields import SLOPE_ANGLE
from landlab_avalanche.numerics.dams import faces_crossed


# ------------------------------------------------------------------ geometry
def _crosses(a, b, p, q):
    """Whether the segments a-b and p-q meet at one point, solved for the parameters (the reference)."""
    d1 = (b[0] - a[0], b[1] - a[1])
    d2 = (q[0] - p[0], q[1] - p[1])
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if den == 0.0:
        return False
    s = ((p[0] - a[0]) * d2[1] - (p[1] - a[1]) * d2[0]) / den
    t = ((p[0] - a[0]) * d1[1] - (p[1] - a[1]) * d1[0]) / den
    return 0.0 < s < 1.0 and 0.0 < t < 1.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_crossed_faces_are_the_links_the_line_meets(seed):
    rng = np.random.default_rng(seed)
    shape, dx, dy = (7, 9), 2.0, 3.0
    xy = rng.uniform([-1.0, -1.0], [17.0, 19.0], size=(4, 2))  # vertices off the nodes (no ties)
    fx, fy = faces_crossed(xy, shape, (dy, dx))
    for r in range(shape[0]):
        for c in range(shape[1]):
            p = (c * dx, r * dy)
            if c + 1 < shape[1]:
                hit = any(_crosses(a, b, p, ((c + 1) * dx, r * dy)) for a, b in zip(xy[:-1], xy[1:]))
                assert fx[r, c] == hit, (r, c)
            if r + 1 < shape[0]:
                hit = any(_crosses(a, b, p, (c * dx, (r + 1) * dy)) for a, b in zip(xy[:-1], xy[1:]))
                assert fy[r, c] == hit, (r, c)


@pytest.mark.parametrize("shift", [0.0, 0.37])
def test_a_line_across_the_grid_leaves_no_gap(shift):
    """A diagonal line through the nodes themselves (ties: on the line is on its left) or between them cuts the grid in two."""
    shape = (12, 12)
    fx, fy = faces_crossed([(-1.0 + shift, -1.0), (13.0 + shift, 13.0)], shape, (1.0, 1.0))
    rows, cols = np.mgrid[0:12, 0:12]
    left = rows - (cols - shift) >= 0.0  # y >= x - shift: the north-west side (and the line)
    seen = np.zeros(shape, dtype=bool)
    todo = [(11, 0)]  # the north-west corner
    while todo:
        r, c = todo.pop()
        if seen[r, c]:
            continue
        seen[r, c] = True
        if c + 1 < 12 and not fx[r, c]:
            todo.append((r, c + 1))
        if c > 0 and not fx[r, c - 1]:
            todo.append((r, c - 1))
        if r + 1 < 12 and not fy[r, c]:
            todo.append((r + 1, c))
        if r > 0 and not fy[r - 1, c]:
            todo.append((r - 1, c))
    np.testing.assert_array_equal(seen, left)


@pytest.mark.parametrize("angle", [0.0, 20.0, 45.0, 120.0])
def test_each_crossed_face_carries_the_line_s_unit_normal(angle):
    """At every crossed face, the normal of the segment, turned to point along the face's own axis (+x or +y)."""
    a = math.radians(angle)
    centre = np.array([10.3, 9.7])
    xy = np.array([centre - 30.0 * np.array([math.cos(a), math.sin(a)]), centre + 30.0 * np.array([math.cos(a), math.sin(a)])])
    fx, fy, nx, ny = faces_crossed(xy, (20, 22), (1.0, 1.0), normals=True)
    normal = np.array([math.sin(a), -math.cos(a)])
    along_x = normal * (1.0 if normal[0] >= 0.0 else -1.0)  # (n_x >= 0, n_y)
    along_y = normal * (1.0 if normal[1] >= 0.0 else -1.0)
    assert fx.any() or fy.any()
    np.testing.assert_allclose(nx[:, fx].T, np.tile(along_x, (fx.sum(), 1)), atol=1e-12)
    np.testing.assert_allclose(ny[:, fy].T, np.tile(along_y[::-1], (fy.sum(), 1)), atol=1e-12)
    assert not nx[:, ~fx].any() and not ny[:, ~fy].any()


# ------------------------------------------------------------------ physics
def _turned(angle, dx, length):
    """A closed square grid of side ``length`` (m) and its nodes' coordinates s, t (m) turned by ``angle`` degrees.

    Also the map coordinates of points given as (s, t) rows.
    """
    n = int(round(length / dx))
    grid = RasterModelGrid((n, n), xy_spacing=dx)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x, y = grid.x_of_node - length / 2, grid.y_of_node - length / 2
    a = math.radians(angle)
    s = x * math.cos(a) + y * math.sin(a)
    t = -x * math.sin(a) + y * math.cos(a)

    def in_map(st):
        st = np.asarray(st, dtype=float)
        return np.c_[st[:, 0] * math.cos(a) - st[:, 1] * math.sin(a),
                     st[:, 0] * math.sin(a) + st[:, 1] * math.cos(a)] + length / 2

    return grid, s, t, in_map


def _slope(angle, dx, crest=None, law=None, length=120.0):
    """A plane falling at 31 degrees along ``angle`` (degrees from +x) onto flat ground, a block on it, a dam across it."""
    grid, s, t, in_map = _turned(angle, dx, length)
    grid.add_field("topographic__elevation", np.maximum(0.6 * (10.0 - s), 0.0), at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    h[(s > -40) & (s < -28) & (np.abs(t) < 8) & (grid.status_at_node == 0)] = 1.5
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, **(law or {}))
    if crest is not None:
        flow.add_dam(in_map([[30.0, -45.0], [30.0, 45.0]]), crest_height=crest, name="dam")
    return grid, flow, s


def _run(grid, flow, s, seconds=40):
    """Run second by second; the share of the volume beyond the dam (s > 30 m) after each, and the energies (J)."""
    h = grid.at_node["avalanche__flow_depth"]
    z = grid.at_node["topographic__elevation"]
    core = grid.status_at_node == 0
    cos_b = np.cos(grid.at_node[SLOPE_ANGLE])
    area = grid.dx * grid.dy
    beyond, energy = [], []
    for _ in range(seconds):
        flow.run_one_step(1.0)
        H = h / cos_b
        assert abs(flow.volume + flow.volume_out - flow.initial_volume) <= 1e-12 * flow.initial_volume
        beyond.append(float(np.sum(H[(s > 30.5) & core])) * area / flow.initial_volume)
        potential = flow.density * flow.g * float(np.sum((H * (z + 0.5 * H))[core])) * area
        energy.append(flow.kinetic_energy + potential)
    return np.array(beyond), np.array(energy)


@pytest.mark.parametrize("angle", [0.0, 30.0, 45.0])
def test_a_dam_above_the_flow_holds_all_of_it_at_any_angle_to_the_grid(angle):
    grid, flow, s = _slope(angle, 2.0)
    free, _ = _run(grid, flow, s)
    assert free[-1] > 0.5  # without the dam most of the block runs past the line
    grid, flow, s = _slope(angle, 2.0, crest=4.0)
    held, energy = _run(grid, flow, s)
    assert held.max() == 0.0
    assert np.all(np.diff(energy) <= 1e-9 * energy[0])
    h = grid.at_node["avalanche__flow_depth"]
    assert h[(s > 22) & (s < 30)].max() > 1.0  # the deposit piles up against the dam


@pytest.mark.parametrize("angle", [0.0, 45.0])
def test_a_lower_crest_lets_more_over_the_top(angle):
    passed = []
    for crest in (2.0, 1.0, 0.5):
        grid, flow, s = _slope(angle, 2.0, crest=crest)
        beyond, energy = _run(grid, flow, s)
        assert np.all(np.diff(energy) <= 1e-9 * energy[0])  # no energy made at the crest
        passed.append(beyond[-1])
    grid, flow, s = _slope(angle, 2.0)
    free, _ = _run(grid, flow, s)
    assert 0.0 <= passed[0] < passed[1] < passed[2] < free[-1]
    assert passed[1] > 0.05


def test_an_explicit_earth_pressure_law_is_held_too():
    grid, flow, s = _slope(30.0, 2.0, crest=4.0, law={"earth_pressure": "savage_hutter"})
    held, _ = _run(grid, flow, s, seconds=30)
    assert held.max() == 0.0


def test_a_run_resumed_across_an_overtopping_is_the_run_uninterrupted():
    grid, flow, s = _slope(30.0, 2.0, crest=1.0)
    flow.run_one_step(6.0)
    state = flow.save_state()
    flow.run_one_step(6.0)
    expected = grid.at_node["avalanche__flow_depth"].copy()
    grid2, flow2, _ = _slope(30.0, 2.0, crest=1.0)
    flow2.load_state(state)
    flow2.run_one_step(6.0)
    np.testing.assert_array_equal(grid2.at_node["avalanche__flow_depth"], expected)


def _spill(dx, crest=1.0, head=0.5, delta=20.0, length=20.0):
    """A layer ``head`` m above a dam's crest at rest on flat ground, in a one-row channel: m3 per m of dam spilled."""
    n = int(round(length / dx)) + 1
    grid = RasterModelGrid((3, n), xy_spacing=dx)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x = grid.x_of_node
    grid.add_zeros("topographic__elevation", at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    wall = (math.floor(length / 2 / dx) + 0.5) * dx  # between two columns of nodes
    core = grid.status_at_node == 0
    h[(x < wall) & core] = crest + head
    flow = AvalancheFlow(grid, basal_friction_angle=delta, earth_pressure="hydrostatic")
    flow.add_dam([(wall, -1.0), (wall, 10.0)], crest_height=crest)
    flow.run_one_step(20.0)
    return float(np.sum(h[(x > wall) & core])) * dx  # one row of cells, dx wide


def test_a_layer_above_the_crest_spills_alike_at_any_cell_size():
    """The layer above the crest spills as over a weir, whatever the cells' width and the friction under it.

    Reference: at rest the layer keeps at most the heap whose surface falls
    at the friction angle to the crest's edge, so at least ``head^2 / (2 tan
    delta)`` per metre spills (the static wedge; the flow's inertia spills
    more).  A closed face that let only moving cells over held all of it at
    1 m cells, where the one-cell surface slope head / dx is below tan delta.
    """
    wedge = 0.5 ** 2 / (2.0 * math.tan(math.radians(20.0)))
    spilled = np.array([_spill(dx) for dx in (1.0, 0.5, 0.25)])
    assert np.all(spilled >= wedge)
    assert np.all(spilled <= 2.0 * wedge)
    assert spilled.max() - spilled.min() <= 0.1 * spilled.mean()


def _deflector(angle, mirrored=False, dx=1.0, crest=4.0, length=200.0, law=None):
    """A block down a 31 degree slope onto flat ground, turned by a wall at 37 degrees to the contours.

    The grid lies at ``angle`` to the fall line; ``mirrored``: the terrain, block and wall mirrored across the
    fall line (the wall turns the flow the other way).  Returns the deposit's centre of mass (m) along the fall
    line s and across it t (mirrored back), and the largest rise of the energy (kinetic and potential, the
    potential ``g H (z + cos^2(beta) H / 2)``) from one second to the next, as a fraction of the first.
    """
    grid, s, t, in_map = _turned(angle, dx, length)
    if mirrored:
        t = -t
    grid.add_field("topographic__elevation", np.maximum(-0.6 * s, 0.0), at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    block = (s > -50) & (s < -38) & (np.abs(t + 10) < 8) & (grid.status_at_node == 0)
    h[block] = 288.0 / (np.count_nonzero(block) * dx * dx)  # the same volume whatever the grid
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, **(law or {}))
    if crest is not None:
        ends = np.array([[-35.0, -30.0], [-5.0, 10.0]])
        flow.add_dam(in_map(ends * [1.0, -1.0] if mirrored else ends), crest_height=crest)
    z = grid.at_node["topographic__elevation"]
    cos_b = np.cos(grid.at_node[SLOPE_ANGLE])
    core = grid.status_at_node == 0
    energy = []
    for _ in range(40):
        flow.run_one_step(1.0)
        H = h / cos_b
        potential = flow.density * flow.g * float(np.sum((H * (z + 0.5 * cos_b**2 * H))[core])) * dx * dx
        energy.append(flow.kinetic_energy + potential)
    rise = float(np.max(np.diff(energy))) / energy[0]
    return float(np.sum(H * s) / np.sum(H)), float(np.sum(H * t) / np.sum(H)), rise


@pytest.mark.parametrize("angle", [0.0, 20.0, 37.0, 45.0, 60.0])
def test_a_uniform_flow_along_an_oblique_wall_stays_uniform(angle):
    """A layer sliding steadily along a straight wall stays as it is, whatever the wall's angle to the grid.

    Reference: the exact solution.  On a plane at the friction angle (20
    degrees) a uniform layer 1 m thick moving at 5 m/s down the fall line
    beside a wall along the fall line is steady (K = 1: no stress gradient,
    gravity and friction in balance).  The wall, 0.3 m off the nodes' rows at
    0 degrees, is a staircase of faces at the other angles.  After 2 s the
    layer near the wall, away from its ends, is unchanged to 1e-9.  Whole
    cells beside a staircase held back or hurried on what the line lets
    pass: with the steps' flux turned instead (the scheme before the faces'
    open share, ``_bed.face_weight``) H there ranged from 0.29 to 1.40 m at
    20 to 60 degrees.
    """
    grid, s, t, in_map = _turned(angle, 1.0, 120.0)
    grid.add_field("topographic__elevation", 100.0 - math.tan(math.radians(20.0)) * s, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    vx = grid.add_zeros("avalanche__x_velocity", at="node")
    vy = grid.add_zeros("avalanche__y_velocity", at="node")
    core = grid.status_at_node == 0
    wall = 0.3
    layer = (np.abs(s) < 40.0) & (t < wall) & (t > -40.0) & core
    h[layer] = 1.0
    vx[layer], vy[layer] = 5.0 * math.cos(math.radians(angle)), 5.0 * math.sin(math.radians(angle))
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, earth_pressure="hydrostatic")
    flow.add_dam(in_map([[-55.0, wall], [55.0, wall]]), crest_height=4.0)
    flow.run_one_step(2.0)
    near = (np.abs(s) < 10.0) & (t < wall) & (t > -8.0) & core
    assert np.count_nonzero(near) > 100
    assert np.max(np.abs(h[near] - 1.0)) < 1e-9
    assert np.max(np.abs(np.hypot(vx, vy)[near] - 5.0)) < 1e-9


def test_a_flow_slides_along_an_oblique_wall_alike_at_any_angle_to_the_grid():
    """The wall is the line, not its staircase of faces: the flow slides along it as along the line.

    Reference: the same terrain, block and wall, turned on the grid by 0,
    30 and 45 degrees and mirrored (the wall at 53, 83, 98, -53, -23 and
    -8 degrees to the grid's x axis: its staircase's steps jut into the
    flow along it or fall away from it).  Without the wall the block runs
    straight down the fall line (t = -10 m); the wall turns it across the
    slope, and the deposit's centre lies within 2.5 m wherever the grid is
    (measured 1.9 m along the fall line, 1.8 m across it; it shrinks with
    the cells, ``test_an_oblique_wall_s_grid_dependence_shrinks_with_the_cells``).
    Faces that stopped each grid component they were closed to made a rough
    wall of the staircase, the centres spread over 17 m; with the momentum
    taken up along the line's normal only, but the steps stopping the mass
    along the wall, over 6 m; with the steps' flux turned along the wall,
    over 2.3 m and 2.7 m, and as much at 0.5 m cells.

    The energy (kinetic and potential) never rises from one second to the
    next.  It rose by up to 4.3e-5 of its first value in the slow creep
    along the wall while the scheme's viscosity still carried mass up the
    slope out of the held cells of the pile against it (``advection._face``).
    """
    free_s, free_t, _ = _deflector(0.0, crest=None)
    assert abs(free_t + 10.0) < 0.5
    runs = np.array([_deflector(angle, mirrored) for angle in (0.0, 30.0, 45.0) for mirrored in (False, True)])
    centres = runs[:, :2]
    assert np.all(centres[:, 1] > free_t + 20.0)  # turned across the slope
    assert np.all(centres[:, 0] < free_s - 15.0)  # and stopped short of where it ran free
    assert np.ptp(centres[:, 0]) < 2.5 and np.ptp(centres[:, 1]) < 2.5
    assert np.all(runs[:, 2] <= 1e-9)  # and no energy made, in the slow creep along the wall either


@pytest.mark.slow
@pytest.mark.parametrize("law", [None, {"earth_pressure": "hydrostatic"}], ids=["yield_set", "k_equal_one"])
def test_an_oblique_wall_s_grid_dependence_shrinks_with_the_cells(law):
    """Halving the cells shrinks how far the deflector's deposit moves with the grid's angle.

    Reference: the deposit's centre over the six angles of
    ``test_a_flow_slides_along_an_oblique_wall_alike_at_any_angle_to_the_grid``
    at 1 m and 0.5 m cells: its spread along and across the fall line at
    0.5 m is below 0.75 of that at 1 m (measured: 1.9 and 1.8 m, then 1.1 and
    1.1 m with the yield set; 3.5 and 2.4 m, then 2.1 and 1.6 m with K = 1),
    and the energy never rises.  With the steps' flux turned along the wall
    instead, the yield set's spread stayed at 2.1 and 2.8 m at 0.5 m, and
    K = 1 spread over 8.2 and 8.9 m at 1 m.
    """
    spreads = []
    for dx in (1.0, 0.5):
        runs = np.array([_deflector(angle, mirrored, dx=dx, law=law)
                         for angle in (0.0, 30.0, 45.0) for mirrored in (False, True)])
        assert np.all(runs[:, 2] <= 1e-9)
        spreads.append(np.ptp(runs[:, :2], axis=0))
    assert np.all(spreads[1] < 0.75 * spreads[0]), spreads


def _channel_overtopping(dx, crest=1.0):
    """The share of a block that passes a dam across a one-row channel (no lateral spreading) after 40 s."""
    n = int(round(120.0 / dx))
    grid = RasterModelGrid((3, n), xy_spacing=dx)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    s = grid.x_of_node - 60.0
    grid.add_field("topographic__elevation", np.maximum(0.6 * (10.0 - s), 0.0), at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    core = grid.status_at_node == 0
    block = (s > -40) & (s < -28) & core
    h[block] = 18.0 / (np.count_nonzero(block) * dx)  # 18 m3 per metre of channel whatever the cells
    flow = AvalancheFlow(grid, basal_friction_angle=20.0)
    flow.add_dam([(90.0, -10.0), (90.0, 10.0)], crest_height=crest)
    flow.run_one_step(40.0)
    H = h / np.cos(grid.at_node[SLOPE_ANGLE])
    return float(np.sum(H[(s > 30.0) & core])) * dx * dx / flow.initial_volume


def test_the_share_passing_a_crest_converges_as_the_cells_shrink():
    """Halving the cells changes the share that passes less and less.

    Reference: the differences between successive cell sizes (2, 1, 0.5
    and 0.25 m) shrink each time, the last below 3 points (measured: 52, 63,
    68, 71 and, at 0.125 m, 71 %).
    """
    shares = np.array([_channel_overtopping(dx) for dx in (2.0, 1.0, 0.5, 0.25)])
    steps = np.abs(np.diff(shares))
    assert steps[0] > steps[1] > steps[2]
    assert steps[2] < 0.03
    assert 0.3 < shares[-1] < 0.8


# ------------------------------------------------------------------ input
def _flow():
    grid = RasterModelGrid((5, 6), xy_spacing=2.0)
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    return AvalancheFlow(grid)


@pytest.mark.parametrize("xy, crest, words", [
    ([(1.0, 1.0)], 1.0, "xy: must be the line's vertices as an (n, 2) array with n >= 2 (got shape (1, 2))"),
    ([(1.0, 1.0, 0.0), (2.0, 2.0, 0.0)], 1.0, "xy: must be the line's vertices as an (n, 2) array"),
    ([(1.0, 1.0), (1.0, 1.0)], 1.0, "xy: the line has one distinct vertex"),
    ([(1.0, np.nan), (5.0, 3.0)], 1.0, "xy: the vertices must be finite"),
    ([(3.0, -1.0), (3.0, 9.0)], -1.0, "crest_height: must be finite and >= 0 m (got -1.0)"),
    ([(3.0, -1.0), (3.0, 9.0)], math.inf, "crest_height: must be finite and >= 0 m (got inf)"),
    ([(100.0, -1.0), (100.0, 9.0)], 1.0, "xy: the dam 'dam 1' crosses no face between two core nodes"),
])
def test_bad_dams_get_a_one_line_error(xy, crest, words):
    with pytest.raises(ValueError) as error:
        _flow().add_dam(xy, crest)
    assert words in str(error.value) and "\n" not in str(error.value)


def test_the_dams_are_listed_with_the_faces_they_hold():
    flow = _flow()
    assert flow.add_dam([(5.0, -1.0), (5.0, 9.0)], 2.0) == 0  # between columns 2 and 3: three core rows
    assert flow.add_dam([(-1.0, 3.0), (11.0, 3.0)], 0.5, name="wall") == 1  # between rows 1 and 2: four core columns
    names = [(d.name, d.crest_height, d.faces) for d in flow.dams]
    assert names == [("dam 1", 2.0, 3), ("wall", 0.5, 4)]
