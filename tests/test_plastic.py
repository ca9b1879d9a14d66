"""The implicit yield-set solve (numerics.plastic): its stencils are exact adjoints, it never adds energy.

Independent references: the stress power computed two ways (face by face from
the strain rates, cell by cell from the forces) must agree to round-off for
any velocity and stress; the kinetic energy after a solve, summed here from
the state, never exceeds the trial velocity's; every force stencil sums to
zero (momentum is exchanged, not created, on a plane).
"""
import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.numerics.codes import MOVING
from landlab_avalanche.numerics.plastic import plastic_solve, stencils


def _flow(bed, seed, shape=(14, 17)):
    rng = np.random.default_rng(seed)
    grid = RasterModelGrid(shape, xy_spacing=(1.5, 2.0))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    x, y = grid.x_of_node, grid.y_of_node
    z = 0.5 * x + 0.3 * y if bed == "tilted" else 0.5 * x + 0.3 * y + 0.02 * (x - 10.0) ** 2 - 0.015 * x * y
    grid.add_field("topographic__elevation", z, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    core = grid.status_at_node == 0
    h[core] = np.where(rng.random(core.sum()) < 0.8, rng.uniform(0.05, 3.0, core.sum()), 0.0)
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, thin_layer=1e-6, stress_solve="implicit")
    s = flow._solver
    s.track()
    s.moving[...] = MOVING
    return flow, s, rng


def _frobenius(S, D):
    return S[0] * D[0] + S[1] * D[1] + 2.0 * S[2] * D[2]


@pytest.mark.parametrize("bed", ["tilted", "curved"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_forces_are_the_exact_adjoint_of_the_strain_rates(bed, seed):
    flow, s, rng = _flow(bed, seed)
    n_rows, n_cols = s.shape
    ux, uy = rng.normal(size=(2, n_rows, n_cols))
    SX = rng.normal(size=(3, n_rows, n_cols - 1))
    SY = rng.normal(size=(3, n_rows - 1, n_cols))
    DX, DY, F, WX, WY = stencils(s.U, s.T, s.status, s.moving, s.plastic_work, s.g, s.dx, s.dy, 1e-6, ux, uy, SX, SY)
    faces = np.sum(WX * _frobenius(SX, DX)) + np.sum(WY * _frobenius(SY, DY))
    cells = np.sum(ux * F[0] + uy * F[1])
    assert np.count_nonzero(WX) > 50 and np.count_nonzero(WY) > 50
    assert cells == pytest.approx(faces, rel=1e-13, abs=1e-13 * np.sum(np.abs(F)))
    # a constant velocity has no strain rate, and every force stencil sums to zero (momentum is exchanged)
    DX1, DY1, _, _, _ = stencils(s.U, s.T, s.status, s.moving, s.plastic_work, s.g, s.dx, s.dy, 1e-6,
                                 np.full_like(ux, 0.7), np.full_like(uy, -0.3), SX, SY)
    assert np.max(np.abs(DX1)) < 1e-13 and np.max(np.abs(DY1)) < 1e-13
    np.testing.assert_allclose(F.sum(axis=(1, 2)), 0.0, atol=1e-12 * np.sum(np.abs(F)))


def _energy(s):
    """sum H |u|_G^2 over the cells, from the state (independent of the kernel's own sums)."""
    H = s.H
    ux = np.divide(s.QX, H, out=np.zeros_like(H), where=H > 0)
    uy = np.divide(s.QY, H, out=np.zeros_like(H), where=H > 0)
    uz = s.b_x * ux + s.b_y * uy
    return float(np.sum(H * (ux * ux + uy * uy + uz * uz)))


@pytest.mark.parametrize("max_iter", [0, 1, 10])
@pytest.mark.parametrize("warm", ["zero", "random"])
def test_a_solve_never_adds_kinetic_energy(max_iter, warm):
    flow, s, rng = _flow("curved", 7)
    s.QX[...] = s.H * rng.normal(scale=3.0, size=s.shape)
    s.QY[...] = s.H * rng.normal(scale=3.0, size=s.shape)
    if warm == "random":  # a warm start far from the answer (it is projected, then compared with the others)
        for F in s.plastic_work[2:4]:
            F[:3] = rng.normal(scale=50.0, size=F[:3].shape)
    before = _energy(s)
    iterations, e_start, e_end = plastic_solve(
        s.U, s.T, s.status, s.moving, s.mu, s.yield_set, s.plastic_work,
        (s.g, s.dx, s.dy, 1e-6, 0.05, max_iter, 0.0, 0.0, 0.0), s.box, s.spans, 1,
    )
    after = _energy(s)
    assert iterations == max_iter
    assert e_start <= before * (1.0 + 1e-12)  # the walls only take energy away
    assert after <= e_end * (1.0 + 1e-12) and e_end <= e_start
    assert after < before  # the stress does work on a random velocity field


def test_a_resting_pile_stays_exactly_at_rest():
    # a heap below its friction angle on a flat bed: the solve's warm start is a fixed point, no cell moves
    grid = RasterModelGrid((25, 25), xy_spacing=1.0)
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    grid.add_zeros("topographic__elevation", at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    r = np.hypot(grid.x_of_node - 12.0, grid.y_of_node - 12.0)
    h[:] = np.where(grid.status_at_node == 0, np.clip(0.1 * (8.0 - r), 0.0, None), 0.0)  # a cone, 5.7 deg sides
    flow = AvalancheFlow(grid, basal_friction_angle=25.0, stress_solve="implicit")
    h0 = h.copy()
    for _ in range(50):
        flow.run_one_step(1.0)
    assert not np.any(grid.at_node["avalanche__speed"])
    np.testing.assert_array_equal(h, h0)


def test_one_and_two_threads_give_the_same_bits():
    # every pass writes its own row's faces or cells and the energies are summed row by row in order
    results = []
    for threads in (1, 2):
        flow, s, rng = _flow("curved", 5, shape=(60, 70))
        s.QX[...] = s.H * rng.normal(scale=3.0, size=s.shape)
        s.QY[...] = s.H * rng.normal(scale=3.0, size=s.shape)
        s.plastic_work[5][2] = 0.05 * s.H  # a friction bound
        out = plastic_solve(s.U, s.T, s.status, s.moving, s.mu, s.yield_set, s.plastic_work,
                            (s.g, s.dx, s.dy, 1e-6, 0.05, 10, 0.0, 0.0, 1e-3), s.box, s.spans, threads)
        results.append((out, s.U.copy(), s.plastic_work[2][:5].copy(), s.plastic_work[3][:5].copy()))
    (o1, *a1), (o2, *a2) = results
    assert o1 == o2
    for x, y in zip(a1, a2):
        assert np.array_equal(x, y)
