"""Unit tests of the compiled kernels, each against a NumPy reference or an exact property.

The kernels are called directly on small arrays laid out as the solver lays
them out (``numerics.solver.FlowSolver``): the packed state U (3, n_rows,
n_cols) and terrain T (5, n_rows, n_cols) float64,
status and states of motion int8, face fluxes FX (4, n_rows, n_cols - 1) and
FY (4, n_rows - 1, n_cols), ``box`` int64 [r0, r1, c0, c1).  A ring of
boundary nodes surrounds the core cells, as on a Landlab raster (the kernels
read the neighbours of core cells without bounds checks).
"""
import numpy as np
import pytest

from landlab_avalanche.numerics import advection, rest, sources, state, wet_region
from landlab_avalanche.numerics.codes import WET_HALO
from landlab_avalanche.numerics.fluxes import central_upwind_flux

CORE, OPEN, CLOSED = 0, 1, 4  # Landlab node status: core, fixed value (open), closed
REST, PUSHED, MOVING = 0, 1, 2
G = 9.81


# ------------------------------------------------------------------ helpers
def _status(n_rows, n_cols, edge=CLOSED):
    status = np.full((n_rows, n_cols), edge, dtype=np.int8)
    status[1:-1, 1:-1] = CORE
    return status


def _box(n_rows, n_cols):
    return np.array([0, n_rows, 0, n_cols], dtype=np.int64)


def _spans(box, n_rows):
    """The row spans of the rectangle ``box`` as the kernels take them: [c0, c1) in its rows, empty elsewhere."""
    spans = np.zeros((n_rows, 2), dtype=np.int64)
    spans[box[0]:box[1]] = (box[2], box[3])
    return spans


def _fluxes(n_rows, n_cols):
    return np.zeros((4, n_rows, n_cols - 1)), np.zeros((4, n_rows - 1, n_cols))


def _U(H, QX, QY):
    """The packed state the kernels take (a copy), and its three parts H, QX, QY as views of it."""
    U = np.stack([H, QX, QY])
    return U, U[0], U[1], U[2]


def _T(b_x, b_y, cos_beta=None, PXX=None, PYY=None):
    """The packed terrain (b_X, b_Y, cos(beta), p_XX, p_YY); the parts not given from the gradient."""
    if cos_beta is None:
        cos_beta = 1.0 / np.sqrt(1.0 + b_x**2 + b_y**2)
    if PXX is None:
        PXX, PYY = _pressure(b_x, b_y)
    return np.stack([b_x, b_y, cos_beta, PXX, PYY])


def _pressure(b_x, b_y, g=G):
    """p_XX, p_YY at K = 1 from the bed gradient (as ``FlowSolver.set_terrain``)."""
    cos2 = 1.0 / (1.0 + b_x * b_x + b_y * b_y)
    return 0.5 * g * cos2 * (1.0 - b_x * b_x * cos2), 0.5 * g * cos2 * (1.0 - b_y * b_y * cos2)


def _random_case(rng, n_rows=6, n_cols=7, edge=CLOSED, walls=2, dry=0.3):
    """A random state on a random bed, random states of motion, closed ring and a few inner walls."""
    shape = (n_rows, n_cols)
    status = _status(n_rows, n_cols, edge)
    for _ in range(walls):
        status[rng.integers(1, n_rows - 1), rng.integers(1, n_cols - 1)] = CLOSED
    H = rng.uniform(0.1, 2.0, shape) * (rng.random(shape) > dry)
    QX = rng.normal(0.0, 1.0, shape) * H
    QY = rng.normal(0.0, 1.0, shape) * H
    b_x = rng.uniform(-0.6, 0.6, shape)
    b_y = rng.uniform(-0.6, 0.6, shape)
    PXX, PYY = _pressure(b_x, b_y)
    moving = rng.integers(0, 3, shape).astype(np.int8)
    return dict(H=H, QX=QX, QY=QY, PXX=PXX, PYY=PYY, b_x=b_x, b_y=b_y, status=status, moving=moving)


def _face_fluxes(case, dx=1.0, dy=1.0):
    n_rows, n_cols = case["H"].shape
    FX, FY = _fluxes(n_rows, n_cols)
    FX[:] = np.nan  # every face must be written
    FY[:] = np.nan
    U, _, _, _ = _U(case["H"], case["QX"], case["QY"])
    T = _T(case["b_x"], case["b_y"], PXX=case["PXX"], PYY=case["PYY"])
    advection.face_fluxes(U, T, case["status"], case["moving"], FX, FY, dx, dy, _box(n_rows, n_cols),
                          _spans(_box(n_rows, n_cols), n_rows))
    return FX, FY


def _c(a):
    return np.ascontiguousarray(a)


def _mirror_x(case):
    """The mirror image X -> -X: X components of vectors change sign."""
    out = {k: _c(v[:, ::-1]) for k, v in case.items()}
    out["QX"] = -out["QX"]
    out["b_x"] = -out["b_x"]
    return out


def _transpose(case):
    """The swap X <-> Y of the axes (rows and columns, X and Y components)."""
    t = {k: _c(v.T) for k, v in case.items()}
    t["QX"], t["QY"] = t["QY"], t["QX"]
    t["b_x"], t["b_y"] = t["b_y"], t["b_x"]
    t["PXX"], t["PYY"] = t["PYY"], t["PXX"]
    return t


def _divergence(FX, FY, dx, dy):
    """Flux divergence of component 0 at every node that has four faces (NaN on the ring)."""
    div = np.full((FX.shape[1], FY.shape[2]), np.nan)
    div[1:-1, 1:-1] = (FX[0, 1:-1, 1:] - FX[0, 1:-1, :-1]) / dx + (FY[0, 1:, 1:-1] - FY[0, :-1, 1:-1]) / dy
    return div


def _kp_flux(left, right):
    """NumPy central-upwind flux (Kurganov-Petrova, docstring of numerics.fluxes) of side states (h, u_n, u_t, u_z, c)."""
    hl, ul, tl, zl, cl = (np.asarray(x, float) for x in left)
    hr, ur, tr, zr, cr = (np.asarray(x, float) for x in right)
    a_p = np.maximum(np.maximum(ul + cl, ur + cr), 0.0)
    a_m = np.minimum(np.minimum(ul - cl, ur - cr), 0.0)
    s = a_p - a_m
    UL = np.array([hl, hl * ul, hl * tl, hl * zl])
    UR = np.array([hr, hr * ur, hr * tr, hr * zr])
    return (a_p * UL * ul - a_m * UR * ur) / s + a_p * a_m / s * (UR - UL)


# ------------------------------------------------------------------ face fluxes
def test_central_upwind_flux_matches_numpy_formula():
    """Kurganov-Petrova flux (docstring of numerics.fluxes) against a vectorised NumPy reference."""
    rng = np.random.default_rng(1)
    n = 200
    hl, hr = rng.uniform(0.0, 2.0, n), rng.uniform(0.0, 2.0, n)
    ul, ur, tl, tr, zl, zr = rng.normal(0.0, 2.0, (6, n))
    cl, cr = np.sqrt(G * hl), np.sqrt(G * hr)
    ref = _kp_flux((hl, ul, tl, zl, cl), (hr, ur, tr, zr, cr))
    got = np.array([central_upwind_flux(hl[i], ul[i], tl[i], zl[i], cl[i], hr[i], ur[i], tr[i], zr[i], cr[i])
                    for i in range(n)]).T
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)
    # no speed at all (two dry sides at rest): no flux
    assert central_upwind_flux(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) == (0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("u, v", [(0.7, -0.4), (-1.3, 0.2), (9.0, 0.5), (-0.1, -8.0), (0.0, 0.0)])
def test_face_fluxes_uniform_state_is_the_physical_advective_flux(u, v):
    """Equal states either side of a face: the flux is the physical one, F = (H u_n, H u_n u_n, H u_n u_t, H u_n u_z).

    The face fluxes carry no pressure (it acts on the cells, ``pressure_force``).
    Sub- and supercritical states, either direction, on a plane oblique to the grid.
    """
    n_rows, n_cols = 6, 7
    shape = (n_rows, n_cols)
    h = 1.3
    bx, by = 0.35, -0.2
    case = dict(
        H=np.full(shape, h), QX=np.full(shape, h * u), QY=np.full(shape, h * v),
        b_x=np.full(shape, bx), b_y=np.full(shape, by), status=_status(n_rows, n_cols),
        moving=np.full(shape, MOVING, dtype=np.int8),
    )
    case["PXX"], case["PYY"] = _pressure(case["b_x"], case["b_y"])
    FX, FY = _face_fluxes(case)
    uz = bx * u + by * v
    ref_x = np.array([h * u, h * u * u, h * u * v, h * u * uz])
    ref_y = np.array([h * v, h * v * v, h * v * u, h * v * uz])
    inner_x = FX[:, 1:-1, 1:-1]  # faces between two core cells
    inner_y = FY[:, 1:-1, 1:-1]
    np.testing.assert_allclose(inner_x, np.broadcast_to(ref_x[:, None, None], inner_x.shape), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(inner_y, np.broadcast_to(ref_y[:, None, None], inner_y.shape), rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("seed", range(4))
def test_face_fluxes_mirror_symmetry(seed):
    """Mirroring the state X -> -X mirrors the fluxes: the X-normal mass flux changes sign, magnitudes are kept."""
    rng = np.random.default_rng(seed)
    case = _random_case(rng, edge=[CLOSED, OPEN][seed % 2])
    FX, FY = _face_fluxes(case)
    GX, GY = _face_fluxes(_mirror_x(case))
    # X faces: mass and the tangential and vertical momentum change sign, the normal momentum flux does not
    sign_x = np.array([-1.0, 1.0, -1.0, -1.0])[:, None, None]
    np.testing.assert_array_equal(GX, sign_x * FX[:, :, ::-1])
    # Y faces: only the flux of the X momentum (their tangential component) changes sign
    sign_y = np.array([1.0, 1.0, -1.0, 1.0])[:, None, None]
    np.testing.assert_array_equal(GY, sign_y * FY[:, :, ::-1])
    assert np.any(FX[0] != 0.0) and np.any(FY[0] != 0.0)


@pytest.mark.parametrize("seed", range(4))
def test_face_fluxes_transposition_maps_fx_to_fy(seed):
    """Swapping the axes X <-> Y swaps the X and Y faces (component by component: normal, tangential, vertical)."""
    rng = np.random.default_rng(10 + seed)
    case = _random_case(rng, n_rows=6, n_cols=8, edge=[CLOSED, OPEN][seed % 2])
    FX, FY = _face_fluxes(case)
    GX, GY = _face_fluxes(_transpose(case))
    np.testing.assert_array_equal(GX, FY.transpose(0, 2, 1))
    np.testing.assert_array_equal(GY, FX.transpose(0, 2, 1))


def test_face_fluxes_zero_between_cells_at_rest():
    """No flux between cells at rest, whatever their state; a resting (PUSHED) cell gives nothing."""
    rng = np.random.default_rng(3)
    case = _random_case(rng, walls=0, dry=0.0)
    case["moving"][:] = REST
    FX, FY = _face_fluxes(case)
    assert np.all(FX == 0.0) and np.all(FY == 0.0)
    case["moving"][:] = PUSHED
    FX, FY = _face_fluxes(case)
    assert np.all(FX == 0.0) and np.all(FY == 0.0)

    # one moving cell (3, 3) among pushed ones, uniform H: it gives its own outflow across the faces
    # its velocity points through, and nothing across the others
    n_rows, n_cols = case["H"].shape
    h, u, v = 0.8, 0.6, -0.3
    case["b_x"][:], case["b_y"][:] = 0.3, -0.45  # a plane: u_z is uniform too
    case["PXX"], case["PYY"] = _pressure(case["b_x"], case["b_y"])
    case["H"][:] = h
    case["QX"][:] = h * u
    case["QY"][:] = h * v
    case["moving"][:] = PUSHED
    case["moving"][3, 3] = MOVING
    FX, FY = _face_fluxes(case)
    uz = case["b_x"][3, 3] * u + case["b_y"][3, 3] * v
    np.testing.assert_allclose(FX[:, 3, 3], [h * u, h * u * u, h * u * v, h * u * uz], rtol=1e-14)  # east face
    np.testing.assert_allclose(FY[:, 2, 3], [h * v, h * v * v, h * v * u, h * v * uz], rtol=1e-14)  # south face
    assert np.all(FX[:, 3, 2] == 0.0) and np.all(FY[:, 3, 3] == 0.0)  # west and north faces: flow points away
    others_x = np.ones(FX.shape[1:], bool)
    others_x[3, 3] = False
    others_y = np.ones(FY.shape[1:], bool)
    others_y[2, 3] = False
    assert np.all(FX[:, others_x] == 0.0) and np.all(FY[:, others_y] == 0.0)


def _held_pair(h_a, h_b, slope, q_b=0.0, d=2.0):
    """Two moving core cells a (west) and b (east) side by side on a plane rising ``slope`` toward b, first order.

    Cell a has no momentum; b has ``q_b`` along X.  Returns the mass flux on the face between them (a to b
    positive) and the NumPy central-upwind flux of the two cell states (its mass part, and the viscosity's
    share of it, ``a+ a- / (a+ - a-) (H_b - H_a)``).
    """
    case = dict(H=np.zeros((3, 4)), QX=np.zeros((3, 4)), QY=np.zeros((3, 4)), b_x=np.full((3, 4), slope),
                b_y=np.zeros((3, 4)), status=_status(3, 4), moving=np.full((3, 4), MOVING, dtype=np.int8))
    case["H"][1, 1:3] = h_a, h_b
    case["QX"][1, 2] = q_b
    case["PXX"], case["PYY"] = _pressure(case["b_x"], case["b_y"])
    FX, _ = _face_fluxes(case, d, d)
    p = case["PXX"][1, 1]
    c_a, c_b = np.sqrt(2.0 * p * h_a), np.sqrt(2.0 * p * h_b)
    u_b = q_b / h_b
    a_p, a_m = max(c_a, u_b + c_b, 0.0), min(-c_a, u_b - c_b, 0.0)
    viscosity = a_p * a_m / (a_p - a_m) * (h_b - h_a)
    kp = _kp_flux((h_a, 0.0, 0.0, 0.0, c_a), (h_b, u_b, 0.0, slope * u_b, c_b))[0]
    return FX[0, 1, 1], kp, viscosity


def test_a_held_cell_gives_no_mass_up_the_head_through_the_viscosity():
    """Mass leaves a cell without momentum through the scheme's viscosity only down the hydrostatic head.

    Reference: the head is ``z + cos^2(beta) H`` (the potential energy a
    column gains per unit of mass added, over g).  On flat ground, or a held
    cell thicker than its neighbour downslope, the flux is the full
    central-upwind one (NumPy reference); a held cell thicker than its
    neighbour *upslope* (the neighbour's head higher) gives it nothing, and
    a moving neighbour upslope takes only its own advective flux.
    """
    flat = _held_pair(1.0, 0.4, 0.0)
    assert flat[0] > 0.0 and flat[0] == pytest.approx(flat[1], rel=1e-14)
    down = _held_pair(1.0, 0.4, -0.5)  # b lies 1 m lower: its head is lower
    assert down[0] > 0.0 and down[0] == pytest.approx(down[1], rel=1e-14)
    up = _held_pair(1.0, 0.4, 0.5)  # b lies 1 m higher: its head 1 - 0.6 cos^2(beta) = 0.52 m above a's
    assert up[0] == 0.0 and up[1] > 0.0
    # a moving neighbour upslope: its advective flux stays, the viscosity's lift from the held cell goes
    moving_up = _held_pair(1.0, 0.4, 0.5, q_b=-0.2)
    assert moving_up[0] == pytest.approx(moving_up[1] - moving_up[2], rel=1e-12, abs=1e-15)
    assert moving_up[0] < moving_up[1]
    # a held cell upslope of a thicker one takes what its neighbour's viscosity brings (nothing to lift)
    into = _held_pair(0.4, 1.0, -0.5, q_b=0.0)  # a: thin and higher, held; b: thick, held, lower
    assert into[0] == 0.0  # b's mass would climb to a
    assert _held_pair(0.4, 1.0, 0.5)[0] < 0.0  # b thick and higher: mass goes down to a, as the full flux
    assert _held_pair(0.4, 1.0, 0.5)[0] == pytest.approx(_held_pair(0.4, 1.0, 0.5)[1], rel=1e-14)


@pytest.mark.parametrize("seed", range(4))
def test_face_fluxes_no_mass_through_walls_and_only_out_of_open_edges(seed):
    """Mass flux exactly 0 on every face to a closed node; open boundaries let mass out, never in."""
    rng = np.random.default_rng(20 + seed)
    case = _random_case(rng, n_rows=7, n_cols=8, walls=4, dry=0.2)
    case["moving"][:] = MOVING
    status = case["status"]
    status[:, -1] = np.where(np.arange(status.shape[0]) % 2 == 0, OPEN, CLOSED)  # east edge: open and closed
    status[0, 1:-1] = OPEN  # south edge open
    FX, FY = _face_fluxes(case)
    closed_x = (status[:, :-1] == CLOSED) | (status[:, 1:] == CLOSED)
    closed_y = (status[:-1, :] == CLOSED) | (status[1:, :] == CLOSED)
    assert np.all(FX[0][closed_x] == 0.0) and np.all(FY[0][closed_y] == 0.0)
    # the walls still take momentum: the normal momentum flux on wall faces next to wet moving cells is not 0
    assert np.any(FX[1][closed_x] != 0.0)
    east_open = (status[:, 1:] == OPEN) & (status[:, :-1] == CORE)
    south_open = (status[:-1, :] == OPEN) & (status[1:, :] == CORE)
    assert np.all(FX[0][east_open] >= 0.0) and np.all(FY[0][south_open] <= 0.0)
    assert np.any(FX[0][east_open] > 0.0) and np.any(FY[0][south_open] < 0.0)
    # faces between two boundary nodes carry nothing
    both_x = (status[:, :-1] != CORE) & (status[:, 1:] != CORE)
    assert np.all(FX[:, both_x] == 0.0)


@pytest.mark.parametrize("edge", [CLOSED, OPEN])
@pytest.mark.parametrize("u, v", [(0.7, -0.4), (-1.3, 2.2), (6.0, 0.1)])
def test_face_fluxes_at_the_edges_are_those_of_the_ghost_states(edge, u, v):
    """Uniform moving state on a plane: each boundary face carries the central-upwind flux of the cell and its ghost.

    The ghost copies H, u_t and the pressure; its normal velocity is the mirror image at a wall and for
    inflow, a copy for outflow, and its u_z follows from it (u_z + b_n (u_n,ghost - u_n)).  Mass:
    none through a wall or inward through an open edge.  (Reference built from the docstrings in NumPy.)
    """
    n_rows, n_cols = 5, 6
    shape = (n_rows, n_cols)
    h, bx, by = 1.1, 0.25, -0.4
    case = dict(
        H=np.full(shape, h), QX=np.full(shape, h * u), QY=np.full(shape, h * v),
        b_x=np.full(shape, bx), b_y=np.full(shape, by), status=_status(n_rows, n_cols, edge),
        moving=np.full(shape, MOVING, dtype=np.int8),
    )
    case["PXX"], case["PYY"] = _pressure(case["b_x"], case["b_y"])
    FX, FY = _face_fluxes(case)
    uz = bx * u + by * v
    cx = np.sqrt(2.0 * case["PXX"][0, 0] * h)
    cy = np.sqrt(2.0 * case["PYY"][0, 0] * h)

    def ghost(un, bn, outward):
        ug = un if edge != CLOSED and un * outward > 0.0 else -un
        return ug, uz + bn * (ug - un)

    # (face array, its cells, normal and tangential velocity, slope along the normal, wave speed, ghost side)
    for F, index, un, ut, bn, c, outward in (
        (FX, (slice(None), slice(1, -1), -1), u, v, bx, cx, 1.0),  # east edge
        (FX, (slice(None), slice(1, -1), 0), u, v, bx, cx, -1.0),  # west edge
        (FY, (slice(None), -1, slice(1, -1)), v, u, by, cy, 1.0),  # north edge
        (FY, (slice(None), 0, slice(1, -1)), v, u, by, cy, -1.0),  # south edge
    ):
        ug, uzg = ghost(un, bn, outward)
        cell, other = (h, un, ut, uz, c), (h, ug, ut, uzg, c)
        ref = _kp_flux(cell, other) if outward > 0.0 else _kp_flux(other, cell)
        if edge == CLOSED or ref[0] * outward < 0.0:
            ref[0] = 0.0
        got = F[index]
        np.testing.assert_allclose(got, np.broadcast_to(ref[:, None], got.shape), rtol=1e-13, atol=1e-14)


# ------------------------------------------------------------------ mass update
def _random_face_fluxes(rng, status, scale):
    """Arbitrary large face fluxes; 0 where face_fluxes gives no mass flux (a closed side, no core side)."""
    n_rows, n_cols = status.shape
    FX, FY = _fluxes(n_rows, n_cols)
    FX[:] = rng.normal(0.0, scale, FX.shape)
    FY[:] = rng.normal(0.0, scale, FY.shape)
    for F, a, b, axis_sign in ((FX, status[:, :-1], status[:, 1:], 1), (FY, status[:-1, :], status[1:, :], 1)):
        dead = (a == CLOSED) | (b == CLOSED) | ((a != CORE) & (b != CORE))
        F[:, dead] = 0.0
        # open boundaries only let mass out (as face_fluxes): negative toward an open right side, ...
        F[0][(b == OPEN) & (a == CORE)] = np.abs(F[0][(b == OPEN) & (a == CORE)])
        F[0][(a == OPEN) & (b == CORE)] = -np.abs(F[0][(a == OPEN) & (b == CORE)])
    return FX, FY


def _outflow(FX, FY, dt, dx, dy):
    """dt times the outgoing mass flux of every node with four faces (the volume per area it gives)."""
    out = np.zeros((FX.shape[1], FY.shape[2]))
    out[1:-1, 1:-1] = dt * (
        (np.maximum(FX[0, 1:-1, 1:], 0.0) + np.maximum(-FX[0, 1:-1, :-1], 0.0)) / dx
        + (np.maximum(FY[0, 1:, 1:-1], 0.0) + np.maximum(-FY[0, :-1, 1:-1], 0.0)) / dy
    )
    return out


@pytest.mark.parametrize("seed", range(5))
def test_limit_outflow_keeps_H_non_negative_and_update_mass_conserves(seed):
    """Huge fluxes and step: no cell gives more than it has, and with closed edges the volume is exact."""
    rng = np.random.default_rng(30 + seed)
    n_rows, n_cols, dx, dy, dt = 7, 8, 2.0, 3.0, 10.0
    status = _status(n_rows, n_cols)
    status[2, 3] = status[4, 5] = CLOSED
    H = rng.uniform(0.0, 2.0, status.shape) * (rng.random(status.shape) > 0.25) * (status == CORE)
    FX, FY = _random_face_fluxes(rng, status, 50.0)
    FX0, FY0 = FX.copy(), FY.copy()
    H0 = H.copy()
    factor = np.zeros(H.shape, dtype=np.float32)
    box = _box(n_rows, n_cols)
    U, H, _, _ = _U(H, H, H)
    advection.limit_outflow(U, status, FX, FY, factor, dt, dx, dy, box, _spans(box, n_rows))
    core = status == CORE
    given = _outflow(FX, FY, dt, dx, dy)
    # no cell gives more than its volume; the drained ones give all of it (within the float32 factor)
    assert np.all(given[core] <= H0[core])
    limited = core & (_outflow(FX0, FY0, dt, dx, dy) > H0)
    assert limited.sum() >= 5
    np.testing.assert_allclose(given[limited], H0[limited], rtol=1e-6)
    # each face is scaled by its donor's factor (all four components), the others are untouched
    donor_x = np.where(FX0[0] > 0.0, factor[:, :-1], factor[:, 1:])
    np.testing.assert_allclose(FX, FX0 * np.minimum(donor_x, 1.0), rtol=1e-15)
    donor_y = np.where(FY0[0] > 0.0, factor[:-1, :], factor[1:, :])
    np.testing.assert_allclose(FY, FY0 * np.minimum(donor_y, 1.0), rtol=1e-15)
    # the unclamped update is non-negative: the clamp of update_mass never has to act
    ref = H0 - dt * _divergence(FX, FY, dx, dy)
    assert np.all(ref[core] >= -1e-14 * H0.max())
    out = advection.update_mass(U, status, FX, FY, dt, dx, dy, box, _spans(box, n_rows))
    assert np.all(H >= 0.0)
    np.testing.assert_allclose(H[core], np.maximum(ref[core], 0.0), rtol=0, atol=1e-14 * H0.max())
    assert np.array_equal(H[~core], H0[~core])
    assert out == 0.0
    volume0 = H0.sum() * dx * dy
    assert abs(H.sum() * dx * dy - volume0) <= 1e-14 * volume0


@pytest.mark.parametrize("seed", range(4))
def test_update_mass_open_edge_outflow_is_the_volume_lost(seed):
    """With open edges the returned outflow rate times dt is the volume lost, to round-off."""
    rng = np.random.default_rng(40 + seed)
    n_rows, n_cols, dx, dy, dt = 6, 7, 1.5, 2.5, 4.0
    status = _status(n_rows, n_cols)
    status[:, -1] = OPEN  # east edge open
    status[1:-1, 0] = [OPEN, CLOSED, OPEN, CLOSED]  # west edge: alternating
    status[-1, 2:5] = OPEN  # part of the north edge
    H = rng.uniform(0.2, 2.0, status.shape) * (status == CORE)
    FX, FY = _random_face_fluxes(rng, status, 5.0)
    H0 = H.copy()
    box = _box(n_rows, n_cols)
    U, H, _, _ = _U(H, H, H)
    advection.limit_outflow(U, status, FX, FY, np.zeros(H.shape, dtype=np.float32), dt, dx, dy, box, _spans(box, n_rows))
    out = advection.update_mass(U, status, FX, FY, dt, dx, dy, box, _spans(box, n_rows))
    # the NumPy reference of the outflow: mass fluxes through the faces to open nodes
    ref_out = dy * (FX[0][(status[:, 1:] == OPEN) & (status[:, :-1] == CORE)].sum()
                    - FX[0][(status[:, :-1] == OPEN) & (status[:, 1:] == CORE)].sum())
    ref_out += dx * (FY[0][(status[1:, :] == OPEN) & (status[:-1, :] == CORE)].sum()
                     - FY[0][(status[:-1, :] == OPEN) & (status[1:, :] == CORE)].sum())
    np.testing.assert_allclose(out, ref_out, rtol=1e-13)
    volume0 = H0.sum() * dx * dy
    lost = volume0 - H.sum() * dx * dy
    assert out > 0.0 and lost > 0.0
    assert abs(out * dt - lost) <= 1e-14 * volume0


@pytest.mark.parametrize("seed", range(3))
def test_one_stage_of_fluxes_conserves_mass_and_stays_positive(seed):
    """face_fluxes -> limit_outflow -> update_mass on a random state, closed edges, a much too long step."""
    rng = np.random.default_rng(50 + seed)
    case = _random_case(rng, n_rows=7, n_cols=8, walls=3)
    n_rows, n_cols = case["H"].shape
    case["H"] *= case["status"] == CORE
    case["QX"] *= 5.0
    FX, FY = _face_fluxes(case)
    H = case["H"].copy()
    dx, dy, dt, box = 1.0, 2.0, 3.0, _box(n_rows, n_cols)
    U, H, _, _ = _U(H, H, H)
    advection.limit_outflow(U, case["status"], FX, FY, np.zeros(H.shape, dtype=np.float32), dt, dx, dy, box,
                            _spans(box, n_rows))
    ref = case["H"] - dt * _divergence(FX, FY, dx, dy)
    core = case["status"] == CORE
    assert np.all(ref[core] >= -1e-14)
    out = advection.update_mass(U, case["status"], FX, FY, dt, dx, dy, box, _spans(box, n_rows))
    assert out == 0.0 and np.all(H >= 0.0)
    assert abs(H.sum() - case["H"].sum()) <= 1e-14 * case["H"].sum()


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("model", [0, 1, 2], ids=["no_exchange", "yield_criterion", "savage_hutter"])
def test_fused_flux_stage_is_the_kernels_one_after_the_other(model, threads):
    """advection.flux_stage (one parallel region) gives the same bits as the five kernels called in turn."""
    from landlab_avalanche.numerics import exchange
    from landlab_avalanche.physics.yield_criteria import upsilon_table

    rng = np.random.default_rng(70 + model)
    case = _random_case(rng, n_rows=40, n_cols=33, edge=1, walls=12, dry=0.2)  # open edges (FIXED_VALUE)
    n_rows, n_cols = case["H"].shape
    T = _T(case["b_x"], case["b_y"], PXX=case["PXX"], PYY=case["PYY"])
    rest = rng.integers(0, 3, case["H"].shape).astype(np.int8)
    mu = np.full(case["H"].shape, 0.5)
    table = upsilon_table(35.0, "matsuoka_nakai")
    law = (model, 1e-3, 0.05, 20.0, 0.0, 0.95, np.cos(np.radians(35.0)) ** 2)
    box = np.array([2, n_rows - 3, 0, n_cols], dtype=np.int64)
    spans = _spans(box, n_rows)
    spans[box[0]:box[1], 0] = rng.integers(0, 6, box[1] - box[0])  # ragged rows, as a tracked flow gives
    spans[box[0]:box[1], 1] = n_cols - rng.integers(0, 6, box[1] - box[0])
    dt, dx, dy = 0.05, 2.0, 2.5
    results = []
    for fused in (False, True):
        U, _, _, _ = _U(case["H"], case["QX"], case["QY"])
        FX, FY = _fluxes(n_rows, n_cols)
        factor = np.zeros(case["H"].shape, dtype=np.float32)
        if fused:
            out = advection.flux_stage(U, T, case["status"], case["moving"], rest, FX, FY, factor, mu, table, law,
                                       model != 0, dt, dx, dy, box, spans, threads)
        else:
            advection.face_fluxes(U, T, case["status"], case["moving"], FX, FY, dx, dy, box, spans)
            advection.limit_outflow(U, case["status"], FX, FY, factor, dt, dx, dy, box, spans)
            if model:
                exchange.deviatoric_exchange(U, T, case["status"], case["moving"], FX, FY, mu, table, law, dt, dx, dy,
                                             box, spans)
            advection.advect_momentum(U, T, case["status"], case["moving"], rest, FX, FY, dt, dx, dy, box, spans)
            out = advection.update_mass(U, case["status"], FX, FY, dt, dx, dy, box, spans)
        results.append((U, FX, FY, out))
    (U0, FX0, FY0, out0), (U1, FX1, FY1, out1) = results
    assert not np.array_equal(U0, _U(case["H"], case["QX"], case["QY"])[0])  # the stage did something
    np.testing.assert_array_equal(U1, U0)
    np.testing.assert_array_equal(FX1, FX0)
    np.testing.assert_array_equal(FY1, FY0)
    assert out1 == out0 != 0.0  # mass leaves by the open edges


# ------------------------------------------------------------------ turn onto the bed
def _onto_bed_reference(q, b):
    """NumPy: remove the component of q along the bed normal (-b_x, -b_y, 1), rescale to |q|."""
    n = np.array([-b[0], -b[1], 1.0])
    n /= np.linalg.norm(n)
    t = q - (q @ n) * n
    return t * np.linalg.norm(q) / np.linalg.norm(t)


def test_onto_bed_keeps_magnitude_and_is_tangent():
    rng = np.random.default_rng(60)
    for _ in range(300):
        q = rng.normal(0.0, 3.0, 3)
        b = rng.normal(0.0, 1.0, 2) * rng.choice([0.0, 0.1, 1.0, 3.0])
        tx, ty = advection.onto_bed(q[0], q[1], q[2], b[0], b[1])
        tz = b[0] * tx + b[1] * ty  # the vertical component of a bed-parallel vector
        # magnitude under the bed metric is that of the 3D vector
        assert np.sqrt(tx * tx + ty * ty + tz * tz) == pytest.approx(np.linalg.norm(q), rel=1e-13)
        np.testing.assert_allclose([tx, ty, tz], _onto_bed_reference(q, b), rtol=1e-10, atol=1e-12)


def test_onto_bed_leaves_tangent_vectors_and_zeroes_normal_ones():
    rng = np.random.default_rng(61)
    for _ in range(100):
        qx, qy = rng.normal(0.0, 2.0, 2)
        bx, by = rng.normal(0.0, 1.0, 2)
        tx, ty = advection.onto_bed(qx, qy, bx * qx + by * qy, bx, by)
        np.testing.assert_allclose([tx, ty], [qx, qy], rtol=1e-13, atol=1e-15)
    assert advection.onto_bed(0.0, 0.0, 0.0, 0.3, 0.2) == (0.0, 0.0)
    assert advection.onto_bed(0.0, 0.0, 2.0, 0.0, 0.0) == (0.0, 0.0)  # purely normal on a flat bed: nothing tangent left
    # flat bed: a vertical part is turned into the horizontal direction, the length kept
    assert advection.onto_bed(3.0, 4.0, 12.0, 0.0, 0.0) == pytest.approx((3.0 * 13.0 / 5.0, 4.0 * 13.0 / 5.0), rel=1e-15)


# ------------------------------------------------------------------ walls
DIRECTIONS = {"east": (0, 1, (1.0, 0.0)), "west": (0, -1, (-1.0, 0.0)),
              "north": (1, 0, (0.0, 1.0)), "south": (-1, 0, (0.0, -1.0))}


@pytest.mark.parametrize("config", range(16))
def test_wall_reaction_removes_only_the_part_into_closed_neighbours(config):
    """Each of the 16 wall configurations around a cell, random vectors; open neighbours are no walls."""
    rng = np.random.default_rng(70 + config)
    status = np.full((3, 3), OPEN, dtype=np.int8)
    status[1, 1] = CORE
    closed = [name for k, name in enumerate(DIRECTIONS) if config >> k & 1]
    for name in closed:
        dr, dc, _ = DIRECTIONS[name]
        status[1 + dr, 1 + dc] = CLOSED
    status[0, 0] = status[2, 2] = CLOSED  # diagonal neighbours do not count
    for q in np.vstack([rng.normal(0.0, 1.0, (40, 2)), [[0.0, 0.0], [1.0, 0.0], [0.0, -1.0]]]):
        ref = q.copy()
        for name in closed:
            e = np.array(DIRECTIONS[name][2])
            into = ref @ e
            if into > 0.0:
                ref -= into * e
        got = np.array(advection.wall_reaction_of(q[0], q[1], status, 1, 1))
        np.testing.assert_array_equal(got, ref)
        for name in closed:  # nothing left into a wall
            assert got @ np.array(DIRECTIONS[name][2]) <= 0.0


def test_advect_momentum_leaves_no_momentum_into_walls_and_rest_untouched():
    """After a stage's momentum update no cell moves into a closed neighbour; cells at rest are not touched."""
    rng = np.random.default_rng(80)
    case = _random_case(rng, n_rows=7, n_cols=8, walls=5, dry=0.1)
    n_rows, n_cols = case["H"].shape
    case["moving"][3, :] = REST
    FX, FY = _face_fluxes(case)
    QX, QY = case["QX"].copy(), case["QY"].copy()
    cos_beta = 1.0 / np.sqrt(1.0 + case["b_x"] ** 2 + case["b_y"] ** 2)
    U, _, QX, QY = _U(case["H"], QX, QY)
    T = _T(case["b_x"], case["b_y"], cos_beta, case["PXX"], case["PYY"])
    advection.advect_momentum(
        U, T, case["status"], case["moving"], np.zeros(case["H"].shape, dtype=np.int8), FX, FY, 0.05, 1.0, 1.0,
        _box(n_rows, n_cols), _spans(_box(n_rows, n_cols), n_rows),
    )
    status = case["status"]
    core = status == CORE
    untouched = ~core | (case["moving"] == REST)
    assert np.array_equal(QX[untouched], case["QX"][untouched]) and np.array_equal(QY[untouched], case["QY"][untouched])
    assert np.any(QX[~untouched] != case["QX"][~untouched])
    for r, c in zip(*np.nonzero(core & ~untouched)):
        assert not (status[r, c + 1] == CLOSED and QX[r, c] > 0.0)
        assert not (status[r, c - 1] == CLOSED and QX[r, c] < 0.0)
        assert not (status[r + 1, c] == CLOSED and QY[r, c] > 0.0)
        assert not (status[r - 1, c] == CLOSED and QY[r, c] < 0.0)


# ------------------------------------------------------------------ pressure
def _pressure_force(H, PXX, PYY, b_x, b_y, cos_beta, status, rest, r, c, dx, dy):
    """The pressure force of cell (r, c), and the same from ``pressure_forces`` (the solved exchange's), bit for bit."""
    U, _, _, _ = _U(H, np.zeros(H.shape), np.zeros(H.shape))
    T = _T(b_x, b_y, cos_beta, PXX, PYY)
    force = advection.pressure_force_at(U, T, status, rest, r, c, dx, dy)
    out = np.full((2,) + H.shape, np.nan)
    advection.pressure_forces(U, T, status, np.full(H.shape, 2, dtype=np.int8), rest, dx, dy,
                              np.array([r, r + 1, c, c + 1], dtype=np.int64), out)
    assert (H[r, c] <= 0.0 or status[r, c] != CORE) or tuple(out[:, r, c]) == force
    return force


def test_pressure_force_is_minus_the_divergence_of_the_pressure_tensor():
    """H linear on a plane: -d_j P^ij = -g cos^2(beta) g^ij H d_j H (docstring of the module), interior cells."""
    n_rows, n_cols, dx, dy = 7, 8, 1.5, 0.7
    bx, by = 0.4, -0.25
    shape = (n_rows, n_cols)
    b_x, b_y = np.full(shape, bx), np.full(shape, by)
    PXX, PYY = _pressure(b_x, b_y)
    cos2 = 1.0 / (1.0 + bx * bx + by * by)
    cos_beta = np.full(shape, np.sqrt(cos2))
    X, Y = np.meshgrid(np.arange(n_cols) * dx, np.arange(n_rows) * dy)
    sx, sy = 0.13, -0.08
    H = 2.0 + sx * X + sy * Y
    status = _status(n_rows, n_cols)
    rest = np.zeros(shape, dtype=np.int8)
    g_inv = np.eye(2) - cos2 * np.outer([bx, by], [bx, by])  # g^ij
    for r in range(2, n_rows - 2):
        for c in range(2, n_cols - 2):
            ref = -G * cos2 * H[r, c] * (g_inv @ [sx, sy])
            got = _pressure_force(H, PXX, PYY, b_x, b_y, cos_beta, status, rest, r, c, dx, dy)
            np.testing.assert_allclose(got, ref, rtol=1e-12)
    # p_XY of a cell from p_XX, p_YY: 0.5 g cos^2 g^XY
    assert advection.pxy_at(_T(b_x, b_y, cos_beta, PXX, PYY), 3, 3) == pytest.approx(0.5 * G * cos2 * g_inv[0, 1],
                                                                                 rel=1e-13)
    # a uniform layer feels no pressure force
    H[:] = 1.7
    for r, c in ((1, 1), (3, 3), (n_rows - 2, n_cols - 2)):  # next to the walls as well
        assert _pressure_force(H, PXX, PYY, b_x, b_y, cos_beta, status, rest, r, c, dx, dy) == (0.0, 0.0)


def test_pressure_forces_of_a_pile_sum_to_zero():
    """Constant coefficients, a pile surrounded by dry cells: the pressure forces are internal (sum 0)."""
    rng = np.random.default_rng(90)
    n_rows, n_cols = 9, 10
    shape = (n_rows, n_cols)
    H = np.zeros(shape)
    H[3:6, 3:7] = rng.uniform(0.5, 2.0, (3, 4))
    b = np.zeros(shape)
    PXX, PYY = _pressure(b, b)
    status = _status(n_rows, n_cols)
    rest = np.zeros(shape, dtype=np.int8)
    forces = np.array([[_pressure_force(H, PXX, PYY, b, b, np.ones(shape), status, rest, r, c, 1.0, 1.0)
                        for c in range(1, n_cols - 1)] for r in range(1, n_rows - 1)])
    total = forces.reshape(-1, 2).sum(axis=0)
    assert np.all(np.abs(total) <= 1e-13 * np.abs(forces).sum())
    assert np.abs(forces).sum() > 1.0


# ------------------------------------------------------------------ cheap exact kernels
def test_heun_average_on_core_cells_in_the_box_only():
    rng = np.random.default_rng(100)
    shape = (6, 7)
    status = _status(*shape)
    status[2, 2] = CLOSED
    U = [rng.normal(size=shape) for _ in range(6)]
    H, QX, QY, H0, QX0, QY0 = (u.copy() for u in U)
    box = np.array([0, 5, 1, 7], dtype=np.int64)
    S, H, QX, QY = _U(H, QX, QY)
    S0, H0, QX0, QY0 = _U(H0, QX0, QY0)
    state.heun_average(S, S0, status, box, _spans(box, shape[0]))
    inside = np.zeros(shape, bool)
    inside[0:5, 1:7] = True
    done = inside & (status == CORE)
    for new, old, start in ((H, U[0], U[3]), (QX, U[1], U[4]), (QY, U[2], U[5])):
        np.testing.assert_array_equal(new[done], 0.5 * (start[done] + old[done]))
        np.testing.assert_array_equal(new[~done], old[~done])
    np.testing.assert_array_equal(H0, U[3])


def test_zero_thin_layers_zeroes_momentum_below_the_threshold_only():
    rng = np.random.default_rng(101)
    shape = (6, 7)
    status = _status(*shape, edge=OPEN)
    status[3, 3] = CLOSED
    H = rng.uniform(0.0, 0.2, shape)
    H[1, 1] = 0.0
    cos_beta = rng.uniform(0.5, 1.0, shape)
    QX0, QY0 = rng.normal(size=shape), rng.normal(size=shape)
    QX, QY = QX0.copy(), QY0.copy()
    thin = 0.05
    box = np.array([0, 6, 0, 6], dtype=np.int64)
    U, H, QX, QY = _U(H, QX, QY)
    T = _T(np.zeros(shape), np.zeros(shape), cos_beta)
    changed = state.zero_thin_layers(U, T, status, thin, box, _spans(box, shape[0]))
    inside = np.zeros(shape, bool)
    inside[:, :6] = True
    zero = inside & ((status != CORE) | (H * cos_beta < thin) | (H <= 0.0))
    assert changed and zero.sum() > 5 and (~zero & (status == CORE)).sum() > 5
    assert np.all(QX[zero] == 0.0) and np.all(QY[zero] == 0.0)
    np.testing.assert_array_equal(QX[~zero], QX0[~zero])
    np.testing.assert_array_equal(QY[~zero], QY0[~zero])
    assert not state.zero_thin_layers(U, T, status, thin, box, _spans(box, shape[0]))  # nothing left to zero


def test_save_state_copies_the_box():
    rng = np.random.default_rng(102)
    shape = (5, 6)
    H, QX, QY = (rng.normal(size=shape) for _ in range(3))
    H0, QX0, QY0 = (np.full(shape, 7.0) for _ in range(3))
    U, H, QX, QY = _U(H, QX, QY)
    U0, H0, QX0, QY0 = _U(H0, QX0, QY0)
    box = np.array([1, 4, 2, 5], dtype=np.int64)
    state.save_state(U, U0, box, _spans(box, shape[0]))
    inside = np.zeros(shape, bool)
    inside[1:4, 2:5] = True
    for a, a0 in ((H, H0), (QX, QX0), (QY, QY0)):
        np.testing.assert_array_equal(a0[inside], a[inside])
        assert np.all(a0[~inside] == 7.0)


def test_any_momentum_in_the_box():
    shape = (5, 6)
    QX, QY = np.zeros(shape), np.zeros(shape)
    box = np.array([1, 4, 1, 5], dtype=np.int64)
    U, _, QX, QY = _U(np.zeros(shape), QX, QY)
    assert not state.any_momentum(U, box, _spans(box, shape[0]))
    QX[0, 0] = QY[4, 5] = 1.0  # outside the box
    assert not state.any_momentum(U, box, _spans(box, shape[0]))
    QY[3, 4] = -1e-300
    assert state.any_momentum(U, box, _spans(box, shape[0]))
    QY[3, 4] = 0.0
    QX[1, 1] = 2.0
    assert state.any_momentum(U, box, _spans(box, shape[0]))


def test_momentum_energy_matches_numpy_sum():
    rng = np.random.default_rng(103)
    shape = (6, 7)
    status = _status(*shape)
    status[2, 4] = CLOSED
    H = rng.uniform(0.0, 2.0, shape) * (rng.random(shape) > 0.3)
    QX, QY, b_x, b_y = (rng.normal(size=shape) for _ in range(4))
    box = np.array([0, 6, 1, 6], dtype=np.int64)
    inside = np.zeros(shape, bool)
    inside[:, 1:6] = True
    wet = inside & (status == CORE) & (H > 0.0)
    qz = b_x * QX + b_y * QY
    ref = np.sum((QX**2 + QY**2 + qz**2)[wet] / H[wet])
    U, _, _, _ = _U(H, QX, QY)
    assert state.momentum_energy(U, _T(b_x, b_y), status, box, _spans(box, shape[0])) == pytest.approx(ref, rel=1e-13)


def test_cfl_rate_and_track_wet_region_match_numpy():
    """The CFL rate from its docstring formula; the box fits the wet core cells plus WET_HALO."""
    rng = np.random.default_rng(104)
    n_rows, n_cols = 16, 18
    shape = (n_rows, n_cols)
    status = _status(n_rows, n_cols)
    H = np.zeros(shape)
    H[6:9, 7:11] = rng.uniform(0.1, 2.0, (3, 4))
    H[0, 5] = 5.0  # wet boundary node: not counted
    QX, QY = rng.normal(size=shape) * H, rng.normal(size=shape) * H
    b_x, b_y = rng.uniform(-0.5, 0.5, shape), rng.uniform(-0.5, 0.5, shape)
    PXX, PYY = _pressure(b_x, b_y)
    cos_beta = 1.0 / np.sqrt(1.0 + b_x**2 + b_y**2)
    g, k_sup, cfl, dx, dy = G, 1.7, 0.4, 2.0, 3.0
    wet = (status == CORE) & (H > 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        wave = ((np.abs(QX / H) + np.sqrt(2 * k_sup * PXX * H)) / dx + (np.abs(QY / H) + np.sqrt(2 * k_sup * PYY * H)) / dy)
    sin_max = np.sqrt(1.0 - cos_beta[wet].min() ** 2)
    ref = max(wave[wet].max(), np.sqrt(cfl * g * sin_max / min(dx, dy)))
    box = _box(n_rows, n_cols)
    U, H, QX, QY = _U(H, QX, QY)
    T = _T(b_x, b_y, cos_beta, PXX, PYY)
    assert wet_region.cfl_rate(U, T, status, g, k_sup, cfl, dx, dy, box, _spans(box, n_rows)) == pytest.approx(ref, rel=1e-14)
    moving = np.full(shape, MOVING, dtype=np.int8)
    start = np.ones(shape, dtype=np.int8)
    spans, row_wet = _spans(box, n_rows), np.zeros((n_rows, 2), dtype=np.int64)
    FX, FY = _fluxes(n_rows, n_cols)
    FX[:] = 1.0
    FY[:] = 1.0
    any_wet, rate = wet_region.track_wet_region(
        U, T, status, moving, start, FX, FY, g, k_sup, cfl, dx, dy, box, spans, row_wet
    )
    assert any_wet and rate == pytest.approx(ref, rel=1e-14)
    halo = WET_HALO
    expected = [max(6 - halo, 0), min(9 + halo, n_rows), max(7 - halo, 0), min(11 + halo, n_cols)]
    assert list(box) == expected
    inside = np.zeros(shape, bool)
    inside[expected[0]:expected[1], expected[2]:expected[3]] = True
    assert np.all(moving[~inside] == 0) and np.all(moving[inside] == MOVING)
    # faces touching a cell that left the box are cleared, the faces inside kept
    assert np.all(FX[:, ~(inside[:, :-1] & inside[:, 1:])] == 0.0) and np.all(FX[:, inside[:, :-1] & inside[:, 1:]] == 1.0)
    assert np.all(FY[:, ~(inside[:-1] & inside[1:])] == 0.0) and np.all(FY[:, inside[:-1] & inside[1:]] == 1.0)
    # at rest without lateral pressure the acceleration rate of the steepest wet cell sets the step
    zeros = np.zeros(shape)
    accel = np.sqrt(cfl * g * sin_max / min(dx, dy))
    still, _, _, _ = _U(H, zeros, zeros)
    full = _box(n_rows, n_cols)
    assert wet_region.cfl_rate(still, _T(b_x, b_y, cos_beta, zeros, zeros), status, g, k_sup, cfl, dx, dy,
                               full, _spans(full, n_rows)) == pytest.approx(accel, rel=1e-14)
    # nothing wet: rate 0, empty box
    H[:] = 0.0
    assert wet_region.cfl_rate(U, T, status, g, k_sup, cfl, dx, dy, full, _spans(full, n_rows)) == 0.0
    any_wet, rate = wet_region.track_wet_region(
        U, T, status, moving, start, FX, FY, g, k_sup, cfl, dx, dy, box, spans, row_wet
    )
    assert not any_wet and rate == 0.0 and list(box) == [0, 0, 0, 0]


def test_rest_state_and_fields_in_sync():
    rng = np.random.default_rng(105)
    shape = (5, 6)
    status = _status(*shape)
    H = rng.uniform(0.0, 2.0, shape) * (rng.random(shape) > 0.3)
    QX, QY = rng.normal(size=shape) * H, rng.normal(size=shape) * H
    QX[2, 2] = QY[2, 2] = 0.0
    H[2, 2] = H[3, 3] = H[1, 4] = 0.5
    QX[3, 3], QY[3, 3] = 0.0, 0.2  # moving along Y only
    QX[1, 4], QY[1, 4] = -0.1, 0.0  # along X only
    start = np.full(shape, 9, dtype=np.int8)
    U, H, QX, QY = _U(H, QX, QY)
    rest.rest_state(U, status, start, _box(*shape), _spans(_box(*shape), shape[0]))
    wet = (status == CORE) & (H > 0.0)
    still = (QX == 0.0) & (QY == 0.0)
    np.testing.assert_array_equal(start, np.where(wet, np.where(still, 1, 2), 0))
    assert start[2, 2] == 1 and start[3, 3] == 2 and start[1, 4] == 2
    cos_beta = rng.uniform(0.5, 1.0, shape)
    T = _T(np.zeros(shape), np.zeros(shape), cos_beta)
    h = H * cos_beta
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(H > 0.0, QX / H, 0.0)
        v = np.where(H > 0.0, QY / H, 0.0)
    assert state.fields_in_sync(h, u, v, U, T)
    for field in (h, u, v):
        field[3, 4] = np.nextafter(field[3, 4], np.inf)
        assert not state.fields_in_sync(h, u, v, U, T)
        field[3, 4] = np.nextafter(field[3, 4], -np.inf)
    dry = np.argwhere(H == 0.0)[0]
    u[tuple(dry)] = 1.0  # a velocity on a dry node
    assert not state.fields_in_sync(h, u, v, U, T)


def test_checksum_is_fnv1a_of_the_bits():
    z = np.random.default_rng(106).normal(size=(4, 5))
    value = 14695981039346656037
    for word in z.ravel().view(np.uint64):
        value = ((value ^ int(word)) * 1099511628211) % 2**64
    assert int(state.checksum(z)) == value
    y = z.copy()
    y[2, 3] = np.nextafter(y[2, 3], np.inf)
    assert state.checksum(y) != state.checksum(z)


def test_entrain_adds_mass_at_rest():
    """Entrained mass joins at rest: Q unchanged, H gains taken / cos(beta), the bed loses taken."""
    rng = np.random.default_rng(107)
    shape = (6, 7)
    status = _status(*shape)
    H = rng.uniform(0.0, 1.0, shape) * (rng.random(shape) > 0.2)
    QX, QY = rng.normal(size=shape) * H, rng.normal(size=shape) * H
    erodible = rng.uniform(0.0, 0.05, shape) * (rng.random(shape) > 0.2)
    coefficient = rng.uniform(0.0, 0.02, shape)
    b_x, b_y = rng.uniform(-0.5, 0.5, shape), rng.uniform(-0.5, 0.5, shape)
    cos_beta = 1.0 / np.sqrt(1.0 + b_x**2 + b_y**2)
    thin, dt = 0.05, 0.7
    H0, QX0, QY0, E0 = H.copy(), QX.copy(), QY.copy(), erodible.copy()
    U, H, QX, QY = _U(H, QX, QY)
    total = sources.entrain(
        U, _T(b_x, b_y, cos_beta), status, erodible, coefficient, thin, dt, _box(*shape), _spans(_box(*shape), shape[0])
    )
    act = (status == CORE) & (coefficient > 0) & (E0 > 0) & (H0 > 0) & (H0 * cos_beta >= thin)
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.sqrt(QX0**2 + QY0**2 + (b_x * QX0 + b_y * QY0) ** 2) / H0
    taken = np.where(act, np.minimum(coefficient * speed * dt, E0), 0.0)
    assert np.any(taken == E0) and np.any((taken > 0) & (taken < E0))  # both branches of the cap
    np.testing.assert_array_equal(QX, QX0)
    np.testing.assert_array_equal(QY, QY0)
    np.testing.assert_allclose(erodible, E0 - taken, rtol=0, atol=1e-16)
    np.testing.assert_allclose(H, H0 + taken / cos_beta, rtol=1e-15)
    assert total == pytest.approx((taken / cos_beta).sum(), rel=1e-13)


def test_track_wet_region_spans_follow_a_diagonal_flow():
    """Each row's span is the row's part of the wet cells dilated by WET_HALO (a NumPy reference); cells left are cleared."""
    n = 40
    shape = (n, n)
    status = _status(n, n)
    H = np.zeros(shape)
    for k in range(5, 30):  # a diagonal band, two cells wide
        H[k, k:k + 2] = 1.0
    U, H, QX, QY = _U(H, np.zeros(shape), np.zeros(shape))
    T = _T(np.full(shape, 0.3), np.full(shape, 0.3))
    box, spans = _box(n, n), _spans(_box(n, n), n)
    moving = np.full(shape, MOVING, dtype=np.int8)
    start = np.full(shape, 2, dtype=np.int8)
    FX, FY = _fluxes(n, n)
    FX[:] = FY[:] = 1.0
    wet_region.track_wet_region(U, T, status, moving, start, FX, FY, G, 1.0, 0.4, 1.0, 1.0, box, spans,
                                np.zeros((n, 2), dtype=np.int64))
    wet = (H > 0.0) & (status == CORE)
    near = np.zeros(shape, bool)  # Chebyshev dilation by WET_HALO
    for r, c in np.argwhere(wet):
        near[max(r - WET_HALO, 0):r + WET_HALO + 1, max(c - WET_HALO, 0):c + WET_HALO + 1] = True
    for r in range(n):
        cols = np.flatnonzero(near[r])
        expected = (cols.min(), cols.max() + 1) if cols.size else (0, 0)
        assert tuple(spans[r]) == expected, r
    rows = np.flatnonzero(near.any(axis=1))
    assert list(box) == [rows.min(), rows.max() + 1, np.flatnonzero(near.any(axis=0)).min(),
                         np.flatnonzero(near.any(axis=0)).max() + 1]
    inside = np.zeros(shape, bool)
    for r in range(n):
        inside[r, spans[r, 0]:spans[r, 1]] = True
    assert inside.sum() < 0.3 * n * n  # the region follows the diagonal, not its bounding square
    assert np.all(moving[~inside] == 0) and np.all(start[~inside] == 0) and np.all(moving[inside] == MOVING)
    both = inside[:, :-1] & inside[:, 1:]
    assert np.all(FX[:, ~both] == 0.0) and np.all(FX[:, both] == 1.0)


# ------------------------------------------------------------------ dams
def _metric(b):
    """The bed metric G = I + b b^T of the bed slopes b = (b_X, b_Y)."""
    return np.eye(2) + np.outer(b, b)


def _kkt_off_line(q, n, b):
    """NumPy: the p minimising (p - q)^T G (p - q) subject to p . n = 0, from the KKT system of the problem."""
    g = _metric(b)
    kkt = np.zeros((3, 3))
    kkt[:2, :2] = 2.0 * g
    kkt[:2, 2] = kkt[2, :2] = n
    return np.linalg.solve(kkt, np.concatenate([2.0 * g @ q, [0.0]]))[:2]


def _unit_normals(rng, k):
    a = rng.uniform(0.0, 2.0 * np.pi, k)
    return np.cos(a), np.sin(a)


def _dam_line(xy, shape, H, crest=1.5, z=None):
    """The solver's ``dams`` (barrier bytes, sills, normals, reach) of one dam along ``xy`` on a closed raster of unit spacing.

    Built as ``AvalancheFlow.add_dam`` builds them (``numerics.dams``), the faces then closed or opened for
    the depths H by ``state.close_barriers`` (as at the start of a sub-step).  Also returns the crossed
    X and Y faces between core cells (the reference of where the dam stands).
    """
    from landlab_avalanche.numerics.dams import barrier_arrays, faces_crossed, on_core_faces

    status = _status(*shape)
    z = np.zeros(shape) if z is None else z
    fx, fy, *geometry = faces_crossed(xy, shape, (1.0, 1.0), normals=True, crossings=True)
    barrier, sill, normal, reach, faces = barrier_arrays([(fx, fy, crest, *geometry)], z, status == CORE)
    dams = (barrier, sill, normal, reach)
    U, _, _, _ = _U(np.broadcast_to(H, shape), np.zeros(shape), np.zeros(shape))
    state.close_barriers(U, dams, faces)
    fx, fy = on_core_faces(fx, fy, status == CORE)
    return dams, fx, fy


#: a line oblique to the grid (its faces a staircase), one bent in a V (cells at the bend beside two normals), and
#: a sharper V, whose inside corner has normals more than 90 degrees apart (projecting off one after the other
#: pushed the vector back across the first)
STRAIGHT = [(0.3, 1.2), (8.2, 5.9)]
BENT = [(2.3, 8.6), (4.6, 2.3), (7.4, 8.7)]
SHARP = [(1.3, 8.6), (4.6, 2.3), (8.4, 8.7)]


def _closed_normals(dams, fx, fy, H, r, c):
    """NumPy: the outward unit normals of the dam at the closed faces of cell (r, c) (``_bed.Dams``, ``numerics.dams``).

    A face is closed when the dam crosses it and H is at or below the sill on both its sides; the
    normal of an X face (planes 0, 1 at its west cell: along X, along Y) and of a Y face (planes 2, 3
    at its south cell: along Y, along X) points east or north, so the west and south faces' are negated.
    """
    _, sill, normal, _ = dams
    below = H <= sill  # (4, rows, cols): each side of each cell at or below its sill
    out = []
    if fx[r, c] and below[0, r, c] and below[2, r, c + 1]:
        out.append((normal[0, r, c], normal[1, r, c]))
    if fx[r, c - 1] and below[2, r, c] and below[0, r, c - 1]:
        out.append((-normal[0, r, c - 1], -normal[1, r, c - 1]))
    if fy[r, c] and below[1, r, c] and below[3, r + 1, c]:
        out.append((normal[3, r, c], normal[2, r, c]))
    if fy[r - 1, c] and below[3, r, c] and below[1, r - 1, c]:
        out.append((-normal[3, r - 1, c], -normal[2, r - 1, c]))
    return np.array(out).reshape(-1, 2)


def _wall_normals(dams, fx, fy, H, status, r, c):
    """NumPy: ``_closed_normals`` and, where there are any, the outward normals of the cell's closed grid neighbours."""
    out = _closed_normals(dams, fx, fy, H, r, c)
    if len(out) == 0:
        return out
    grid = [n for n, (rr, cc) in zip([(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)],
                                      [(r, c + 1), (r, c - 1), (r + 1, c), (r - 1, c)]) if status[rr, cc] == CLOSED]
    return np.concatenate([out, np.array(grid).reshape(-1, 2)])


def test_off_normal_is_the_bed_metric_projection_off_the_normal():
    """``_bed.off_normal`` against the constrained least-squares problem solved in NumPy (its KKT system).

    Reference: the nearest p to q in the bed metric G = I + b b^T with p . n = 0.  Also: nothing is left
    across n, the metric norm never grows (Pythagoras in G), a vector along the line is left as it is, and
    on flat ground (b = 0) it is the removal of the normal component; taking off the horizontal component
    instead would add energy on some beds sloping obliquely to n (the docstring's reason for the metric).
    """
    rng = np.random.default_rng(200)
    gains = 0
    for _ in range(400):
        q = rng.normal(0.0, 2.0, 2)
        n = np.array(_unit_normals(rng, 1)).ravel()
        b = rng.normal(0.0, 1.0, 2) * rng.choice([0.0, 0.3, 1.0, 3.0])
        g = _metric(b)
        p = np.array(advection.off_normal_of(q[0], q[1], n[0], n[1], b[0], b[1]))
        np.testing.assert_allclose(p, _kkt_off_line(q, n, b), rtol=1e-10, atol=1e-12 * np.linalg.norm(q))
        assert abs(p @ n) <= 1e-14 * np.abs(q).sum()
        assert p @ g @ p <= q @ g @ q * (1.0 + 1e-14)
        assert p @ g @ p + (q - p) @ g @ (q - p) == pytest.approx(q @ g @ q, rel=1e-12)
        t = np.array([-n[1], n[0]])  # along the line: t . n = 0 exactly
        assert advection.off_normal_of(t[0], t[1], n[0], n[1], b[0], b[1]) == (t[0], t[1])
        flat = np.array(advection.off_normal_of(q[0], q[1], n[0], n[1], 0.0, 0.0))
        np.testing.assert_allclose(flat, q - (q @ n) * n, rtol=1e-14, atol=1e-15 * np.abs(q).sum())
        horizontal = q - (q @ n) * n
        gains += horizontal @ g @ horizontal > q @ g @ q * (1.0 + 1e-12)
    assert gains > 10


@pytest.mark.parametrize("line", [STRAIGHT, BENT, SHARP], ids=["straight", "bent", "sharp"])
def test_barrier_reaction_leaves_nothing_across_the_closed_dams(line):
    """``_bed.barrier_reaction`` at every cell beside a closed oblique dam, random vectors and bed slopes.

    Reference: the dam's normals at the cell's closed faces read in NumPy from the arrays ``numerics.dams``
    builds, with the grid's closed neighbours where the cell lies on the ring (``_wall_normals``), and the
    nearest admissible vector of the NumPy cone projection (``_cone_reference``).  Nothing across any of
    them is left, also in the sharp V's inside corner and where the dam meets the grid's wall; a vector
    pointing away from all of them, or along the line, is kept bit for bit; where one normal acts the
    result is the bed-metric projection off it, so the momentum along the line (its metric component
    along the line's direction) is kept; the metric norm never grows.
    """
    rng = np.random.default_rng(201)
    shape, H = (10, 10), 0.5
    status = _status(*shape)
    dams, fx, fy = _dam_line(line, shape, H)
    Hs = np.full(shape, H)
    beside, pairs, ring = 0, 0, 0
    for r in range(1, shape[0] - 1):
        for c in range(1, shape[1] - 1):
            normals = _wall_normals(dams, fx, fy, Hs, status, r, c)
            if len(normals) == 0:
                continue
            beside += 1
            pairs += len(normals) > 1 and not np.allclose(normals, normals[0], atol=1e-12)
            ring += len(normals) > len(_closed_normals(dams, fx, fy, Hs, r, c))
            for _ in range(30):
                q = rng.normal(0.0, 2.0, 2)
                b = rng.normal(0.0, 0.5, 2)
                g = _metric(b)
                p = np.array(advection.barrier_reaction_of(q[0], q[1], dams, status, r, c, b[0], b[1]))
                assert np.all(normals @ p <= 1e-12 * np.abs(q).sum())
                assert p @ g @ p <= q @ g @ q * (1.0 + 1e-14)
                np.testing.assert_allclose(p, _cone_reference(q, normals[:, 0], normals[:, 1], b), rtol=1e-9,
                                           atol=1e-10 * np.abs(q).sum())
                if np.all(normals @ q <= 0.0):
                    assert tuple(p) == tuple(q)
                elif np.allclose(normals, normals[0], atol=1e-12):  # one line: the projection off its normal
                    n = normals[0]
                    np.testing.assert_allclose(p, _kkt_off_line(q, n, b), rtol=1e-10, atol=1e-12 * np.abs(q).sum())
                    t = np.array([-n[1], n[0]])
                    assert t @ g @ p == pytest.approx(t @ g @ q, rel=1e-10, abs=1e-12 * np.abs(q).sum())
            for n in normals:  # along the line and away from it
                for q in (np.array([-n[1], n[0]]), -n, -0.3 * n + np.array([n[1], -n[0]])):
                    if np.all(normals @ q <= 0.0):
                        assert advection.barrier_reaction_of(q[0], q[1], dams, status, r, c, 0.4, -0.3) == tuple(q)
    assert beside >= 10
    assert pairs >= (0 if line is STRAIGHT else 2)
    assert ring >= 1  # the line's ends meet the grid's wall


def test_barrier_reaction_does_nothing_without_closed_faces():
    """No closed face (the flow above the crest on a side of each face, or no dams): every vector is kept bit for bit.

    Reference: the identity; with the faces closed the same vectors are changed at the cells beside the dam.
    """
    rng = np.random.default_rng(202)
    shape = (10, 10)
    closed, _, _ = _dam_line(STRAIGHT, shape, 0.5)
    opened, _, _ = _dam_line(STRAIGHT, shape, 2.0)  # H above every sill (1.5): all faces open
    assert np.all(opened[0] & 15 == 0) and np.any(opened[0] != 0)
    status = _status(*shape, edge=OPEN)  # no grid walls either
    changed = 0
    for r in range(1, shape[0] - 1):
        for c in range(1, shape[1] - 1):
            for _ in range(10):
                q = rng.normal(0.0, 2.0, 2)
                b = rng.normal(0.0, 0.5, 2)
                assert advection.barrier_reaction_of(q[0], q[1], opened, status, r, c, b[0], b[1]) == tuple(q)
                assert advection.barrier_reaction_of(q[0], q[1], None, status, r, c, b[0], b[1]) == tuple(q)
                changed += advection.barrier_reaction_of(q[0], q[1], closed, status, r, c, b[0], b[1]) != tuple(q)
    assert changed > 20


def _over_crest_reference(dams, H, pn, pt, pnt, axis, r, c, un_l, ut_l, un_r, ut_r):
    """NumPy: the central-upwind mass flux (``_kp_flux``) of the layers above the crest along the dam's normal nu.

    The layers are ``min(max(H - sill, 0), H)`` on each side of the face (``_bed.above_crest``), their
    velocities along nu ``u . nu``, their wave speeds ``sqrt(2 p_nu a)`` with the pressure coefficient
    along nu, ``nu^T p nu`` (p the cell's 2 x 2 tensor of ``pn`` along the face's normal, ``pt`` along
    the face and ``pnt``); a dry side takes the other's velocity (it bounds no speed).  The flux is the
    line's, times nu's component along the face's normal.
    """
    _, sill, normal, _ = dams
    rb, cb = (r, c + 1) if axis == 0 else (r + 1, c)
    east, west = (0, 2) if axis == 0 else (1, 3)
    nu_n, nu_t = normal[2 * axis, r, c], normal[2 * axis + 1, r, c]
    a_l = min(max(H[r, c] - sill[east, r, c], 0.0), H[r, c])
    a_r = min(max(H[rb, cb] - sill[west, rb, cb], 0.0), H[rb, cb])
    if a_l <= 0.0 and a_r <= 0.0:
        return 0.0
    w_l, w_r = un_l * nu_n + ut_l * nu_t, un_r * nu_n + ut_r * nu_t
    if a_l <= 0.0:
        w_l = w_r
    if a_r <= 0.0:
        w_r = w_l
    nu = np.array([nu_n, nu_t])

    def p_nu(i, j):
        return nu @ np.array([[pn[i, j], pnt[i, j]], [pnt[i, j], pt[i, j]]]) @ nu

    left = (a_l, w_l, 0.0, 0.0, np.sqrt(2.0 * p_nu(r, c) * a_l))
    right = (a_r, w_r, 0.0, 0.0, np.sqrt(2.0 * p_nu(rb, cb) * a_r))
    return _kp_flux(left, right)[0] * nu_n


def _dam_faces(fx, fy):
    """(axis, r, c) of every dam face: X faces (axis 0) between (r, c) and (r, c + 1), Y faces (1) to (r + 1, c)."""
    return [(0, r, c) for r, c in np.argwhere(fx)] + [(1, r, c) for r, c in np.argwhere(fy)]


def test_over_crest_is_the_central_upwind_flux_of_the_layers_above_the_crest():
    """``advection._over_crest`` on every face of an oblique dam on a sloping bed, random states.

    Reference: ``_over_crest_reference`` (the NumPy central-upwind flux ``_kp_flux`` of the layers above
    the crest along the dam's normal, times its cosine with the face's normal).  The states mix both
    sides above the crest, one side only (a spill into a dry or low side) and neither (no flux, exactly 0).
    """
    rng = np.random.default_rng(203)
    shape = (10, 10)
    rows, cols = np.mgrid[0:shape[0], 0:shape[1]].astype(float)
    z = 0.3 * cols - 0.2 * rows  # sills differ on the two sides of a face
    dams, fx, fy = _dam_line(STRAIGHT, shape, 0.0, crest=1.0, z=z)
    faces = _dam_faces(fx, fy)
    assert {a for a, _, _ in faces} == {0, 1}
    kinds, passed = {"both": 0, "one": 0, "none": 0}, 0
    for _ in range(40):
        H = rng.uniform(0.0, 2.5, shape) * (rng.random(shape) > 0.15)
        pn, pt = rng.uniform(2.0, 5.0, (2, *shape))
        pnt = rng.uniform(-0.9, 0.9, shape) * np.sqrt(pn * pt)  # a positive definite tensor
        for axis, r, c in faces:
            un_l, ut_l, un_r, ut_r = rng.normal(0.0, 2.0, 4)
            got = advection.over_crest(dams, H, pn, pt, pnt, axis, r, c, un_l, ut_l, un_r, ut_r)
            ref = _over_crest_reference(dams, H, pn, pt, pnt, axis, r, c, un_l, ut_l, un_r, ut_r)
            assert got == pytest.approx(ref, rel=1e-12, abs=1e-14)
            rb, cb = (r, c + 1) if axis == 0 else (r + 1, c)
            above = int(H[r, c] > dams[1][axis, r, c]) + int(H[rb, cb] > dams[1][axis + 2, rb, cb])
            kinds[["none", "one", "both"][above]] += 1
            if above == 0:
                assert got == 0.0
            assert (got == 0.0) == (ref == 0.0)  # a side above passes nothing only when the flow leaves it too fast
            passed += got != 0.0
    assert min(kinds.values()) >= 20 and passed >= 200, (kinds, passed)


def _mirror_dams_x(dams):
    """The mirror image X -> -X of the dams: columns reversed, east and west swapped, X components negated."""
    barrier, sill, normal, reach = dams
    ew = 0b01010101  # the bits of the east and west sides (closed, and dam)
    b = barrier[:, ::-1]
    mirrored = (b & (0xFF ^ ew)) | ((b & 0b00010001) << 2) | ((b & 0b01000100) >> 2)
    s = sill[[2, 1, 0, 3], :, ::-1]
    n = np.zeros_like(normal)
    n[0:2, :, :-1] = normal[0:2, :, -2::-1]  # an X face's normal is kept at its west cell
    n[2:4] = normal[2:4, :, ::-1]
    n[1] *= -1.0  # the X components: along the X faces' tangent, along the Y faces' normal
    n[3] *= -1.0
    return _c(mirrored.astype(np.uint8)), _c(s), _c(n), _c(reach[[2, 1, 0, 3], :, ::-1])


def test_over_crest_zero_below_the_crest_along_the_dam_and_odd_under_mirroring():
    """``advection._over_crest``: exact properties of a weir.

    Reference: exact values.  Both sides at or below the crest: 0, whatever the velocities.  Equal layers
    above the crest moving along the dam: 0 (nothing crosses the line).  A layer at rest above the crest
    beside a dry or low side spills toward it.  The mirror image X -> -X of the dams and the state
    reverses the flux over the X faces and keeps that over the Y faces, bit for bit.
    """
    rng = np.random.default_rng(204)
    shape = (10, 10)
    dams, fx, fy = _dam_line(STRAIGHT, shape, 0.0, crest=1.0)  # flat bed: every sill is 1
    _, sill, normal, _ = dams
    pn, pt = rng.uniform(2.0, 5.0, (2, *shape))
    pnt = rng.uniform(-0.9, 0.9, shape) * np.sqrt(pn * pt)
    faces = _dam_faces(fx, fy)
    for axis, r, c in faces:
        nu_n, nu_t = normal[2 * axis, r, c], normal[2 * axis + 1, r, c]
        below = rng.uniform(0.0, 1.0, shape)
        below[0, 0] = 1.0  # at the sill is below it
        for un_l, ut_l, un_r, ut_r in rng.normal(0.0, 3.0, (5, 4)):
            assert advection.over_crest(dams, below, pn, pt, pnt, axis, r, c, un_l, ut_l, un_r, ut_r) == 0.0
        level = np.full(shape, 1.4)
        along = (-nu_t, nu_n)  # u . nu = 0 exactly
        assert advection.over_crest(dams, level, pn, pt, pnt, axis, r, c, *along, *along) == 0.0
        rb, cb = (r, c + 1) if axis == 0 else (r + 1, c)
        spill = np.full(shape, 0.3)
        spill[r, c] = 1.6
        assert advection.over_crest(dams, spill, pn, pt, pnt, axis, r, c, 0.0, 0.0, 0.0, 0.0) > 0.0
        spill[r, c], spill[rb, cb] = 0.0, 1.6
        assert advection.over_crest(dams, spill, pn, pt, pnt, axis, r, c, 0.0, 0.0, 0.0, 0.0) < 0.0
    mirrored = _mirror_dams_x(dams)
    n_cols = shape[1]
    for _ in range(20):
        H = rng.uniform(0.0, 2.0, shape) * (rng.random(shape) > 0.15)
        H_m = _c(H[:, ::-1])
        pn_m, pt_m, pnt_m = _c(pn[:, ::-1]), _c(pt[:, ::-1]), _c(-pnt[:, ::-1])  # p_XY is odd in X
        for axis, r, c in faces:
            un_l, ut_l, un_r, ut_r = rng.normal(0.0, 2.0, 4)
            got = advection.over_crest(dams, H, pn, pt, pnt, axis, r, c, un_l, ut_l, un_r, ut_r)
            if axis == 0:  # the face between columns n - 2 - c and n - 1 - c, its sides swapped
                image = advection.over_crest(mirrored, H_m, pn_m, pt_m, pnt_m, 0, r, n_cols - 2 - c, -un_r, ut_r,
                                             -un_l, ut_l)
                assert image == -got
            else:
                image = advection.over_crest(mirrored, H_m, pn_m, pt_m, pnt_m, 1, r, n_cols - 1 - c, un_l, -ut_l,
                                             un_r, -ut_r)
                assert image == got
    assert np.array_equal(_mirror_dams_x(mirrored)[0], dams[0])


def _crossing(xy, p, q):
    """NumPy: where the polyline ``xy`` first crosses the segment from p to q, as the fraction of it from p (None: nowhere)."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    hits = []
    for a, b in zip(np.asarray(xy[:-1], dtype=float), np.asarray(xy[1:], dtype=float)):
        m = np.array([q - p, a - b]).T  # p + s (q - p) = a + t (b - a)
        if abs(np.linalg.det(m)) < 1e-12:
            continue
        s_, t_ = np.linalg.solve(m, a - p)
        if 0.0 <= s_ <= 1.0 and 0.0 <= t_ <= 1.0:
            hits.append(float(s_))
    return min(hits) if hits else None


@pytest.mark.parametrize("line", [STRAIGHT, BENT], ids=["straight", "bent"])
def test_face_weight_is_the_least_reach_of_the_closed_dam_faces_across(line):
    """``_bed.face_weight`` at every face between core cells, beside a dam partly closed.

    Reference: the docstring's rule in NumPy, from the line's geometry.  For each of the face's two cells,
    its closed dam faces across the other axis (north and south for an X face, east and west for a Y face;
    closed: crossed by the line, both sides at or below their sills) and, for each, where the line crosses
    the link from the cell's node to that neighbour (intersected here; the nearest, where the bent line
    crosses a link twice); the weight is the least such
    fraction of either cell, 1 where they have none, and 1 without dams.  The random depths leave some
    crossed faces open (above the crest), which then set no weight.
    """
    rng = np.random.default_rng(207)
    shape = (10, 10)
    steps = {0: (0, 1), 1: (1, 0), 2: (0, -1), 3: (-1, 0)}  # side: (dr, dc), EAST, NORTH, WEST, SOUTH
    weighted = 0
    for _ in range(6):
        H = rng.uniform(0.2, 2.0, shape)
        dams, fx, fy = _dam_line(line, shape, H, crest=1.4)
        below = H <= dams[1]

        def closed_reach(r, c, side):
            dr, dc = steps[side]
            rb, cb = r + dr, c + dc
            if not (0 < rb < shape[0] - 1 and 0 < cb < shape[1] - 1):
                return None
            crossed = fx[r, min(c, cb)] if dr == 0 else fy[min(r, rb), c]
            if not (crossed and below[side, r, c] and below[(side + 2) % 4, rb, cb]):
                return None
            return _crossing(line, (c, r), (cb, rb))  # map (x, y) of unit spacing: column, row

        for axis in (0, 1):
            across = (1, 3) if axis == 0 else (0, 2)
            for r in range(1, shape[0] - 1 - axis):
                for c in range(1, shape[1] - 1 - (1 - axis)):
                    rb, cb = (r, c + 1) if axis == 0 else (r + 1, c)
                    reaches = [closed_reach(rr, cc, side) for rr, cc in ((r, c), (rb, cb)) for side in across]
                    reaches = [x for x in reaches if x is not None]
                    ref = min(reaches + [1.0])
                    got = advection.face_weight_of(dams, r, c, rb, cb, axis)
                    assert got == pytest.approx(ref, abs=1e-12), (axis, r, c)
                    assert advection.face_weight_of(dams, rb, cb, r, c, axis) == got  # the face's, either way
                    assert advection.face_weight_of(None, r, c, rb, cb, axis) == 1.0
                    weighted += ref < 1.0
    assert weighted >= 20


def _cone_reference(u, nx, ny, b):
    """NumPy: the nearest admissible velocity (u . n <= 0 for every normal) in the bed metric, from the KKT candidates.

    In the plane the nearest point of the cone is u itself, its metric projection onto one of the lines
    u . n = 0 (``_kkt_off_line``), or the apex 0: the admissible candidate of least metric distance.
    """
    g = _metric(b)
    normals = np.stack([nx, ny], axis=1)
    tol = 1e-12 * np.abs(u).sum()
    candidates = [u] + [_kkt_off_line(u, n, b) for n in normals] + [np.zeros(2)]
    admissible = [p for p in candidates if np.all(normals @ p <= tol)]
    return min(admissible, key=lambda p: (u - p) @ g @ (u - p))


@pytest.mark.parametrize("k", [1, 2, 3])
def test_cone_projection_is_the_nearest_admissible_velocity(k):
    """``_bed.cone_projection`` against the brute-force nearest point of the cone, random normals and beds.

    Reference: ``_cone_reference`` (the KKT candidates, solved in NumPy), and the variational inequality
    of a projection onto a convex set: (x - p)^T G (u - p) <= 0 for admissible velocities x sampled at
    random and on the cone's edges.  The result is admissible; the velocity itself, a line's projection
    and (with two normals or more) rest are all met.
    """
    rng = np.random.default_rng(206 + k)
    kinds = {"kept": 0, "line": 0, "rest": 0}
    for _ in range(300):
        nx, ny = _unit_normals(rng, k)
        normals = np.stack([nx, ny], axis=1)
        u = rng.normal(0.0, 2.0, 2)
        b = rng.normal(0.0, 1.0, 2) * rng.choice([0.0, 0.5, 2.0])
        g = _metric(b)
        p = np.array(advection.cone_projection_of(u[0], u[1], nx, ny, b[0], b[1]))
        scale = np.abs(u).sum()
        assert np.all(normals @ p <= 1e-12 * scale)
        ref = _cone_reference(u, nx, ny, b)
        d, d_ref = (u - p) @ g @ (u - p), (u - ref) @ g @ (u - ref)
        assert d <= d_ref * (1.0 + 1e-10) + 1e-24 * scale**2
        np.testing.assert_allclose(p, ref, rtol=1e-9, atol=1e-10 * scale)
        x = rng.normal(0.0, 3.0, (200, 2))
        edges = np.array([[-n[1], n[0]] for n in normals] + [[n[1], -n[0]] for n in normals])
        x = np.concatenate([x, edges * rng.uniform(0.0, 3.0, (len(edges), 1))])
        x = x[np.all(x @ normals.T <= 1e-12 * np.abs(x).sum(axis=1, keepdims=True), axis=1)]
        assert np.all((x - p) @ g @ (u - p) <= 1e-10 * scale * (1.0 + np.abs(x).sum(axis=1)))
        if np.array_equal(p, u):
            kinds["kept"] += 1
        elif np.all(p == 0.0):
            kinds["rest"] += 1
        else:
            kinds["line"] += 1
    assert kinds["kept"] >= 20 and kinds["line"] >= 20 and (k == 1 or kinds["rest"] >= 20), kinds
