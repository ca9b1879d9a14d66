"""A plane tilted to both grid axes: the pressure tensor's cross term p_XY.

On a plane whose fall line is at an angle to the grid, the pressure tensor
P^ij in grid coordinates has an off-diagonal part p_XY; on a plane aligned
with x it is zero.  The exact V4 similarity solution (Hutter et al. 1993) is
written in bed coordinates, so it holds on any plane: the same pile released
on a plane falling at 30 or 45 deg to x must follow it as closely as on the
aligned plane.
"""
import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow, analytic

SLOPE, FRICTION, L, H = 35.0, 25.0, 80.0, 4.0


def _similarity_error_on_rotated_plane(azimuth, ds=2.5, t=10.0, half=170.0):
    """Relative L2 error of h against V4 at ``t`` on a plane whose fall line is ``azimuth`` (deg) off x.

    The grid is a square of horizontal side 2 ``half`` centred 60 m down the fall line
    from the release: it holds the pile from release (radius 80 m) to 10 s (centre 94 m
    down the slope, semi-axes about 110 m and 90 m) whatever the rotation.
    """
    phi, c = np.radians(azimuth), np.cos(np.radians(SLOPE))
    n = int(2.0 * half / ds) + 1
    centre = 60.0 * c * np.array([np.cos(phi), np.sin(phi)])
    grid = RasterModelGrid((n, n), xy_spacing=ds, xy_of_lower_left=tuple(centre - half))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x, y = grid.x_of_node, grid.y_of_node
    down = x * np.cos(phi) + y * np.sin(phi)  # horizontal distance along the fall line
    xi = down / c  # bed coordinates: along the fall line on the bed, and level across it
    eta = -x * np.sin(phi) + y * np.cos(phi)
    grid.add_field("topographic__elevation", -np.tan(np.radians(SLOPE)) * down, at="node")
    h = grid.add_field("avalanche__flow_depth", analytic.similarity_solution(xi, eta, 0.0, L, L, H, SLOPE, FRICTION)[0], at="node")
    h[grid.status_at_node != grid.BC_NODE_IS_CORE] = 0.0
    flow = AvalancheFlow(grid, basal_friction_angle=FRICTION, earth_pressure="hydrostatic")
    flow.run_one_step(t)
    h_ref = analytic.similarity_solution(xi, eta, t, L, L, H, SLOPE, FRICTION)[0]
    rim = h.reshape(grid.shape)
    assert not (rim[1].any() or rim[-2].any() or rim[:, 1].any() or rim[:, -2].any())  # the walls never met the flow
    return float(np.sqrt(np.sum((h - h_ref) ** 2) / np.sum(h_ref**2)))


@pytest.mark.parametrize("azimuth", [0.0, 30.0, 45.0])
def test_similarity_solution_holds_on_a_plane_rotated_to_the_grid(azimuth):
    """K = 1, 2.5 m cells, 10 s: L2 error of h within 2.6 %, 1.5 times the 1.7 % reached at every rotation.

    A flipped sign of p_XY tilts the spreading ellipse against the fall line and
    gives 11 % (30 deg) and 13 % (45 deg); the aligned plane (0 deg) has no p_XY
    and is the reference for the error the scheme reaches.
    """
    assert _similarity_error_on_rotated_plane(azimuth) <= 0.026
