"""Deposits held by walls on beds steeper than delta come to a true stop (every speed exactly 0)."""
import numpy as np
import pytest
from builders import set_release
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow

FRICTION = {
    "coulomb": {"basal_friction_angle": 22.0},
    "voellmy": {"voellmy_mu": float(np.tan(np.radians(22.0))), "voellmy_xi": 1000.0, "density": 300.0},
    # L = 0.5 m: h_stop(30 deg) = 0.14 m, so the tail comes to rest at that depth instead of flowing on as a film
    "pouliquen_forterre": {"pouliquen_delta1": 22.0, "pouliquen_delta2": 32.0, "pouliquen_length": 0.5},
}


def _strip(slope, ds, length=100.0):
    """A 3-row strip of cells ``ds`` wide falling toward +x at ``slope`` (deg), closed all round."""
    grid = RasterModelGrid((3, int(round(length / ds)) + 2), xy_spacing=ds)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_field("topographic__elevation", -np.tan(np.radians(slope)) * grid.x_of_node, at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    return grid


def _stops(grid, max_time, **kwargs):
    flow = AvalancheFlow(grid, **kwargs)
    ran = flow.run_until_stopped(max_time)
    return flow, ran


NOT_YET = [
    pytest.mark.xfail(
        strict=True,
        raises=AssertionError,
        reason="measured: at thin_layer 1e-6 the wedge's upslope tail film (0.1-10 mm) is braked by the "
        "passive stress of the resting deposit to a steady ~0.02 m/s and drains only exponentially "
        "(time constant dx / u, about 50 s); the deviatoric exchange with resting cells, which keeps the "
        "stopping shock smooth, holds it (issue 11 open). With the film rule at 0.01 m it stops.",
    ),
    pytest.mark.slow,  # each runs to its max_time
]
def _law(name):
    """Keywords of an earth-pressure law; "capped" is the yield criterion's pointwise law capped face by face."""
    if name == "capped":
        return {"earth_pressure": "yield_criterion", "stress_solve": "capped"}
    return {"earth_pressure": name}


#: thin_layer of real-terrain runs (landlab-avalanche run's default): layers below 1 cm are deposited
FILM = 0.01


@pytest.mark.parametrize(
    "earth_pressure, ds, thin_layer",
    [
        pytest.param("capped", 1.0, 1e-6, marks=NOT_YET),
        pytest.param("capped", 0.5, 1e-6, marks=NOT_YET),
        ("savage_hutter", 1.0, 1e-6),
        pytest.param("savage_hutter", 0.5, 1e-6, marks=NOT_YET),
        ("hydrostatic", 1.0, 1e-6),
        ("hydrostatic", 0.5, 1e-6),
        ("none", 1.0, 1e-6),
        ("none", 0.5, 1e-6),
    ]
    + [(law, ds, FILM) for law in ("capped", "savage_hutter", "hydrostatic", "none") for ds in (1.0, 0.5)],
)
def test_wedge_against_the_lower_wall_stops(earth_pressure, ds, thin_layer):
    """A 20 m block of 2 m on a 28 deg bed, delta = 22 deg, released against the wall, slumps onto it and rests.

    (The yield set solved implicitly holds this block where it is released: the wall's passive support,
    K up to 4.5, is more than it needs; see the next test for that law.)
    """
    grid = _strip(28.0, ds)
    x = grid.x_of_node
    set_release(grid, np.where(x > x.max() - 20.0, 2.0, 0.0))
    flow, ran = _stops(grid, 300.0, basal_friction_angle=22.0, thin_layer=thin_layer, **_law(earth_pressure))
    assert ran < 100.0  # a true stop well before max_time
    assert not np.any(grid.at_node["avalanche__speed"])
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)
    h = grid.at_node["avalanche__flow_depth"].reshape(grid.shape)[1]
    assert h[-2] == h.max()  # the deposit leans on the wall


@pytest.mark.parametrize("ds, prototype", [(1.0, 15.30), (0.5, 14.73)])
def test_wedge_sliding_onto_the_wall_stops_under_the_yield_set(ds, prototype):
    """A block released 70 m above the wall slides onto it and stops for good.

    The independent figures: the numpy prototype of the same method (friction and stress solved together
    in each stage) stops at 15.30 s on 1 m cells and 14.73 s on 0.5 m cells; the deposit is flat-topped
    against the wall.
    """
    grid = _strip(28.0, ds)
    x = grid.x_of_node
    set_release(grid, np.where((x > 10.0) & (x < 30.0), 2.0, 0.0))
    flow, ran = _stops(grid, 300.0, basal_friction_angle=22.0, thin_layer=FILM)
    assert ran == pytest.approx(prototype, rel=0.1)
    assert not np.any(grid.at_node["avalanche__speed"])
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)
    h = grid.at_node["avalanche__flow_depth"].reshape(grid.shape)[1]
    # flat-topped against the wall: the wall cell within 10 % of the deepest, that one within 8 m of it
    assert h[-2] >= 0.9 * h.max() and np.argmax(h) >= len(h) - 2 - round(8.0 / ds)


def test_a_block_the_wall_can_hold_is_held_where_it_is_released():
    # released against the wall, the block needs K = 2.5 at the wall to stay (its weight beyond friction,
    # 44 m3/s2 per m of width, over 0.5 g cos(28) h^2 = 17.3): within K_p = 4.5, so the associated law
    # holds it rigidly from the first steps, with no slumping
    grid = _strip(28.0, 1.0)
    x = grid.x_of_node
    set_release(grid, np.where(x > x.max() - 20.0, 2.0, 0.0))
    h0 = grid.at_node["avalanche__flow_depth"].copy()
    flow, ran = _stops(grid, 300.0, basal_friction_angle=22.0, thin_layer=FILM)
    assert ran < 2.0
    assert np.max(np.abs(grid.at_node["avalanche__flow_depth"] - h0)) < 0.01
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)


@pytest.mark.parametrize(
    "law, thin_layer",
    [
        ("coulomb", 1e-6),
        pytest.param(
            "voellmy", 1e-6,
            marks=[
                pytest.mark.xfail(
                    strict=True, raises=AssertionError,
                    reason="a Voellmy film without yield stress flows for ever at sqrt(xi h (sin b - mu cos b)) "
                    "(measured: 0.1 mm films at 0.01-0.1 m/s after 300 s); the film rule stops it",
                ),
                pytest.mark.slow,
            ],
        ),
        ("voellmy", FILM),
        ("pouliquen_forterre", 1e-6),
    ],
)
def test_every_friction_law_rests_against_a_wall(law, thin_layer):
    """Released mid-slope, the block slides down onto the wall; at rest only the dry friction acts."""
    grid = _strip(30.0, 1.0)
    x = grid.x_of_node
    set_release(grid, np.where((x > 40.0) & (x < 60.0), 2.0, 0.0))
    flow, ran = _stops(
        grid, 300.0, earth_pressure="hydrostatic", basal_friction=law, thin_layer=thin_layer, **FRICTION[law]
    )
    assert ran < 150.0
    assert not np.any(grid.at_node["avalanche__speed"])
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)


@pytest.mark.parametrize("earth_pressure", [
    "yield_criterion",
    "hydrostatic",
    pytest.param("capped", marks=pytest.mark.xfail(
        strict=True, raises=AssertionError,
        reason="measured: since the rest test takes the inverse metric's cross term p_XY (the bed falls at 29 deg "
        "to the grid), 1-4 cells of films a hair above thin_layer beside the deposit still creep at 0.01-0.04 m/s "
        "after 300 s (the run stops at 360 s): the margin cells next to them move by the local test, are held at zero speed by the "
        "capped exchange's shear, and refill them through the flux's diffusion; the implicit solve and K = 1 stop within the bound")),
])
def test_mass_in_a_closed_tilted_box_stops_in_its_corner(earth_pressure):
    """A cap on a 30 deg plane falling obliquely to both grid axes into the corner of a walled box."""
    grid = RasterModelGrid((40, 40), xy_spacing=1.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    s = np.tan(np.radians(30.0))
    grid.add_field(
        "topographic__elevation", -s * (grid.x_of_node * np.cos(0.5) + grid.y_of_node * np.sin(0.5)), at="node"
    )
    grid.add_zeros("avalanche__flow_depth", at="node")
    r = np.hypot(grid.x_of_node - 12.0, grid.y_of_node - 12.0)
    set_release(grid, np.where(r < 8.0, 1.0, 0.0))
    flow, ran = _stops(grid, 400.0, basal_friction_angle=22.0, thin_layer=0.01, **_law(earth_pressure))
    assert ran < 300.0
    assert not np.any(grid.at_node["avalanche__speed"])
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)


@pytest.mark.parametrize("law", ["yield_criterion", "capped"])
def test_basin_with_walls_steeper_than_delta_holds_its_deposit(law):
    """A bowl whose sides (35 deg) are steeper than delta (25 deg): a release on one side ends in the bottom."""
    grid = RasterModelGrid((41, 41), xy_spacing=1.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    r = np.hypot(grid.x_of_node - 20.0, grid.y_of_node - 20.0)
    grid.add_field("topographic__elevation", np.tan(np.radians(35.0)) * np.maximum(r - 4.0, 0.0), at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    set_release(grid, np.where(np.hypot(grid.x_of_node - 30.0, grid.y_of_node - 20.0) < 4.0, 1.0, 0.0))
    flow, ran = _stops(grid, 300.0, basal_friction_angle=25.0, thin_layer=0.01, **_law(law))
    assert ran < 200.0
    assert not np.any(grid.at_node["avalanche__speed"])
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="measured: after 300 s films on the 30 deg slope above the deposit still run down (up to 5.6 m/s "
    "at thin_layer 1e-6) and deposit cells in the pockets of the ragged margin (walls on two sides) creep "
    "out along the wall at 0.06 m/s; with thin_layer 0.01 m it stops at 672 s (issue 11 open)",
)
def test_flow_against_a_closed_nodata_margin_stops(tmp_path):
    """A DEM as users bring it: 5 m cells, an irregular nodata margin kept as a wall, a 30 deg slope into it."""
    from landlab_avalanche.io.dem import load_dem

    shape, cell = (30, 60), 5.0
    rows, cols = np.indices(shape)
    east = 48 + np.round(3.0 * np.sin(0.6 * rows)).astype(int)  # a ragged lower end of the data
    data = (cols >= 2) & (cols <= east) & (rows >= 3) & (rows <= 26)
    x = cell * (np.arange(shape[1]) + 0.5)
    z = np.where(data, 400.0 - np.tan(np.radians(30.0)) * x, -9999.0)
    lines = [f"NCOLS {shape[1]}", f"NROWS {shape[0]}", "XLLCORNER 0", "YLLCORNER 0", f"CELLSIZE {cell}",
             "NODATA_VALUE -9999"] + [" ".join(repr(float(v)) for v in row) for row in z[::-1]]
    (tmp_path / "dem.asc").write_text("\n".join(lines) + "\n")
    grid = load_dem(tmp_path / "dem.asc", nodata_boundaries="closed")
    grid.add_zeros("avalanche__flow_depth", at="node")
    release = (np.hypot(grid.x_of_node - 150.0, grid.y_of_node - 75.0) < 30.0) & (grid.status_at_node == 0)
    grid.at_node["avalanche__flow_depth"][release] = 2.0
    flow, ran = _stops(grid, 300.0, basal_friction_angle=24.0)
    assert ran < 200.0
    assert not np.any(grid.at_node["avalanche__speed"])
    assert flow.volume_out == 0.0
    assert flow.volume == pytest.approx(flow.initial_volume, rel=1e-12)
    # the deposit leans on the margin: its thickest node is next to a closed node
    h = grid.at_node["avalanche__flow_depth"]
    thickest = int(np.argmax(h))
    assert np.any(grid.status_at_node[grid.adjacent_nodes_at_node[thickest]] == grid.BC_NODE_IS_CLOSED)
