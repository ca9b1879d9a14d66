"""Cohesion in the yield criterion: the c = 0 limit, the Mohr-Coulomb criterion with c, and the cap."""
import numpy as np
import pytest
from builders import set_release
from landlab import RasterModelGrid

from landlab_avalanche import YIELD_CRITERIA, AvalancheFlow, earth_pressure_coefficients
from landlab_avalanche import generalized_friction_coefficient as ups

E3 = np.linspace(-2 / 27**0.5, 2 / 27**0.5, 9)


@pytest.mark.parametrize("criterion", YIELD_CRITERIA)
def test_zero_cohesion_is_the_cohesionless_criterion(criterion):
    np.testing.assert_array_equal(ups(32.0, criterion, E3, cohesion=0.0, mean_pressure=10.0), ups(32.0, criterion, E3))


@pytest.mark.parametrize("phi, c, p", [(30.0, 2000.0, 5e4), (35.0, 500.0, 2e4), (40.0, 10.0, 1e3)])
def test_mohr_coulomb_with_cohesion_holds_at_yield(phi, c, p):
    """Plane strain, principal stresses P (1 - u g_i) with g = (1, 0, -1): (s1 - s3)/2 = (s1 + s3)/2 sin(phi) + c cos(phi)."""
    u = float(ups(phi, "mohr_coulomb", 0.0, cohesion=c, mean_pressure=p, upsilon_max=1.0))
    s1, s3 = p * (1 + u), p * (1 - u)
    sin_phi, cos_phi = np.sin(np.radians(phi)), np.cos(np.radians(phi))
    assert (s1 - s3) / 2 == pytest.approx((s1 + s3) / 2 * sin_phi + c * cos_phi, rel=1e-12)


def test_cohesive_upsilon_is_capped_where_the_pressure_vanishes():
    pressures = np.logspace(-3, 7, 50)
    u = ups(35.0, "matsuoka_nakai", 0.0, cohesion=1000.0, mean_pressure=pressures, upsilon_max=0.9)
    assert np.all(u <= 0.9) and u[0] == 0.9
    assert np.all(np.diff(u) <= 0.0)  # falls toward the cohesionless value as P grows
    assert u[-1] == pytest.approx(float(ups(35.0, "matsuoka_nakai", 0.0)), rel=1e-3)
    with pytest.raises(ValueError, match="upsilon_max"):
        ups(35.0, "matsuoka_nakai", 0.0, cohesion=1.0, mean_pressure=1.0, upsilon_max=1.5)


def _collapse(**kwargs):
    grid = RasterModelGrid((41, 41), xy_spacing=1.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    r = np.hypot(grid.x_of_node - 20.0, grid.y_of_node - 20.0)
    h = set_release(grid, np.where(r < 5.0, 3.0, 0.0))
    flow = AvalancheFlow(grid, basal_friction_angle=15.0, **kwargs)
    flow.run_until_stopped(60.0)
    return grid, h, flow, r


def test_cohesion_widens_the_active_and_passive_earth_pressures():
    """1D extension / compression: K = (1 -+ u_c) / (1 +- u_c) with the cohesive upsilon u_c."""
    phi, c, p = 30.0, 3000.0, 2e4
    u_c = float(ups(phi, "drucker_prager_plane_strain", cohesion=c, mean_pressure=p))
    args = dict(internal_friction_angle=phi, yield_criterion="drucker_prager_plane_strain",
                strain_rate_regularization=1e-9, cohesion=c, mean_pressure=p)
    kx_ext, _ = earth_pressure_coefficients(1.0, 0.0, **args)
    kx_com, _ = earth_pressure_coefficients(-1.0, 0.0, **args)
    assert float(kx_ext) == pytest.approx((1 - u_c) / (1 + u_c), rel=1e-9)
    assert float(kx_com) == pytest.approx((1 + u_c) / (1 - u_c), rel=1e-9)
    assert float(kx_ext) < 1.0 / 3.0 and float(kx_com) > 3.0  # beyond the cohesionless Rankine values


def test_component_with_cohesion_conserves_mass_and_zero_cohesion_changes_nothing():
    # cohesion is a law of the pointwise (capped) solve; the implicit yield set is cohesionless
    _, h0, _, _ = _collapse(stress_solve="capped")
    _, hz, _, _ = _collapse(cohesion=0.0, stress_solve="capped")
    _, hc, fc, _ = _collapse(cohesion=5000.0, stress_solve="capped")
    np.testing.assert_array_equal(h0, hz)
    assert not np.array_equal(h0, hc)
    assert np.all(np.isfinite(hc)) and np.all(hc >= 0.0)
    assert fc.volume == pytest.approx(fc.initial_volume, rel=1e-12)


def test_the_implicit_solve_refuses_cohesion_in_one_line():
    grid = RasterModelGrid((5, 5), xy_spacing=1.0)
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    with pytest.raises(ValueError, match=r"^cohesion: the implicit yield-set solve is cohesionless \(got 5000(\.0)? Pa\)"):
        AvalancheFlow(grid, cohesion=5000.0, stress_solve="implicit")
