"""The bed geometry of numerics.terrain against surfaces whose derivatives are known by hand."""
import numpy as np
import pytest

from landlab_avalanche.numerics.terrain import bed_geometry

# z = A X Y + B X^2 + C Y^2 + D X + E Y: central differences are exact on a quadratic
A, B, C, D, E = 0.03, -0.02, 0.05, 0.4, -0.3


def _quadratic(dx, dy, shape=(9, 12)):
    rows, cols = np.indices(shape)
    x, y = cols * dx - 3.0, rows * dy - 2.0
    return x, y, A * x * y + B * x**2 + C * y**2 + D * x + E * y


@pytest.mark.parametrize("dx, dy", [(1.0, 2.0), (2.0, 0.5)])
def test_gradient_and_curvature_of_a_quadratic_surface(dx, dy):
    x, y, z = _quadratic(dx, dy)
    geo = bed_geometry(z, np.zeros(z.shape, dtype=int), dx, dy)
    inner = (slice(1, -1), slice(1, -1))
    b_x, b_y = 2.0 * B * x + A * y + D, 2.0 * C * y + A * x + E  # by hand
    np.testing.assert_allclose(geo["b_x"][inner], b_x[inner], rtol=0, atol=1e-12)
    np.testing.assert_allclose(geo["b_y"][inner], b_y[inner], rtol=0, atol=1e-12)
    np.testing.assert_allclose(geo["b_xx"][inner], 2.0 * B, rtol=0, atol=1e-12)
    np.testing.assert_allclose(geo["b_yy"][inner], 2.0 * C, rtol=0, atol=1e-12)
    np.testing.assert_allclose(geo["b_xy"][inner], A, rtol=0, atol=1e-12)
    # the inclination and the two bed-parallel angles of the module's definitions
    cos_beta = 1.0 / np.sqrt(1.0 + b_x**2 + b_y**2)
    np.testing.assert_allclose(geo["cos_beta"][inner], cos_beta[inner], rtol=1e-12)
    np.testing.assert_allclose(np.cos(geo["beta"][inner]), cos_beta[inner], rtol=1e-12)
    s_z, s_t = np.sin(geo["zeta"]), np.sin(geo["theta"])
    np.testing.assert_allclose((1.0 - s_z**2 - s_t**2)[inner], cos_beta[inner] ** 2, rtol=1e-12)
    assert np.all(np.sign(geo["zeta"][inner]) == -np.sign(b_x[inner]))  # positive where the bed descends


def test_the_cross_term_is_symmetric():
    """b_XY of z(X, Y) is b_YX of the transposed surface z(Y, X), with the spacings swapped."""
    x, y, z = _quadratic(1.0, 2.0)
    geo = bed_geometry(z, np.zeros(z.shape, dtype=int), 1.0, 2.0)
    swapped = bed_geometry(z.T.copy(), np.zeros(z.T.shape, dtype=int), 2.0, 1.0)
    np.testing.assert_allclose(swapped["b_xy"].T[1:-1, 1:-1], geo["b_xy"][1:-1, 1:-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(swapped["b_xx"].T, geo["b_yy"], rtol=0, atol=1e-12)


def test_closed_neighbours_give_one_sided_slopes_and_no_curvature():
    """Next to a wall (whose elevation may be nodata) the slope is one-sided and the curvature zero."""
    dx, dy = 1.0, 2.0
    x, y, z = _quadratic(dx, dy)
    status = np.zeros(z.shape, dtype=int)
    status[:, 6] = 4  # a closed column
    z = z.copy()
    z[:, 6] = -9999.0
    geo = bed_geometry(z, status, dx, dy)
    r = 4
    assert geo["b_x"][r, 5] == pytest.approx((z[r, 5] - z[r, 4]) / dx, abs=1e-12)
    assert geo["b_x"][r, 7] == pytest.approx((z[r, 8] - z[r, 7]) / dx, abs=1e-12)
    assert geo["b_xx"][r, 5] == 0.0 and geo["b_xx"][r, 7] == 0.0
    # the column's own neighbours along Y are valid: b_y and b_yy there stay exact away from the wall
    assert geo["b_yy"][r, 5] == pytest.approx(2.0 * C, abs=1e-12)
    assert np.all(np.abs(geo["b_x"]) < 10.0)  # no nodata leaks into any slope
