"""Planar column collapse (notebook 2's channel): the yield-set runout settles as the cells shrink.

The independent references: the capped law's runout drifted toward the K = 1
answer with every refinement (1.10, 1.40, 1.73, 2.03 at 10 to 80 cells, the
issue's measurement), and the associated law's stress in a stretching pile
is its active value, about a quarter of the weight; so the runout of a law
that converges must settle, monotonely, well short of K = 1's.
"""
import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow

L0, DELTA, PHI = 0.2, 28.0, 33.0


def _runout(cells, a=1.0, **kwargs):
    """(L_inf - L0) / L0 of a column of height a L0 against the back wall of a one-cell channel."""
    dx = L0 / cells
    n = int(round(L0 * (2.0 + 4.0 * a) / dx)) + 2
    grid = RasterModelGrid((3, n), xy_spacing=dx, xy_of_lower_left=(-0.5 * dx, -dx))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_zeros("topographic__elevation", at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    h[(grid.status_at_node == grid.BC_NODE_IS_CORE) & (grid.x_of_node < L0)] = a * L0
    flow = AvalancheFlow(grid, basal_friction_angle=DELTA, internal_friction_angle=PHI, **kwargs)
    flow.run_until_stopped(20.0)
    assert flow.stop_reason == "stopped"
    row = grid.nodes[1, 1:-1]
    x, depth = grid.x_of_node[row], h[row]
    front = x[depth > 0.01 * a * L0].max() + 0.5 * dx
    assert front < x.max() - 2 * dx
    return (front - L0) / L0


def test_the_yield_set_runout_settles_with_the_cells():
    runs = np.array([_runout(cells) for cells in (10, 20, 40, 80)])
    changes = np.diff(runs)
    assert np.all(changes > 0.0)  # monotone
    assert changes[2] < 0.5 * changes[1] and changes[1] < changes[0]  # each halving moves it less
    k_one = _runout(40, earth_pressure="hydrostatic")
    assert runs[-1] < 0.4 * k_one  # the active stress, not K = 1's


@pytest.mark.parametrize("cells", [20])
def test_the_capped_law_runs_further_than_the_yield_set(cells):
    # the cap lets the stress fade toward K = 1: at the same cells it runs out further
    assert _runout(cells, stress_solve="capped") > 1.5 * _runout(cells)
