"""The yield set of the earth-pressure law (physics.yield_set) and its compiled projection and support point.

The references here are independent of the package's code: the criteria are written again from their
invariants (``_criterion``), the exact boundary is found by a denser radial bisection of those
(``_exact_boundary``), and nearest points and support points by brute force over every edge or vertex.
"""
import functools

import numpy as np
import pytest

from landlab_avalanche.physics.yield_criteria import YIELD_CRITERIA, generalized_friction_coefficient
from landlab_avalanche.physics.yield_set import (
    project,
    project_pair,
    section_extremes,
    support,
    yield_set_table,
)

PHI = 35.0
K_MIN, K_MAX = 0.05, 20.0
#: Largest distance (in K) from the exact boundary to the table's polygon at n = 1024, away from the corners
#: the polygon cuts (measured 2.2e-5 for Matsuoka-Nakai, 4.4e-5 for the plane-strain cone).
SMOOTH_RESOLUTION = 1e-4


def _criterion(criterion, phi, k1, k2):
    """Relative violation of the criterion by the principal stresses (k1, k2, 1): <= 0 admissible."""
    s = np.sin(np.radians(phi))
    sig = np.stack(np.broadcast_arrays(np.asarray(k1, float), np.asarray(k2, float), 1.0))
    i1 = sig.sum(0)
    i2 = sig[0] * sig[1] + sig[1] * sig[2] + sig[2] * sig[0]
    i3 = sig.prod(0)
    if criterion.startswith("drucker_prager"):
        upsilon = {"compression": 2 * np.sqrt(3) * s / (3 - s), "extension": 2 * np.sqrt(3) * s / (3 + s),
                   "plane_strain": s}[criterion[len("drucker_prager_"):]]
        dev = sig - i1 / 3.0
        return np.sqrt(0.5 * (dev**2).sum(0)) / (upsilon * i1 / 3.0) - 1.0
    if criterion == "mohr_coulomb":
        hi, lo = sig.max(0), sig.min(0)
        return (hi - lo) / (s * (hi + lo)) - 1.0
    if criterion == "matsuoka_nakai":
        return i1 * i2 / i3 / ((9 - s * s) / (1 - s * s)) - 1.0
    return i1**3 / i3 / ((3 - s) ** 3 / ((1 + s) * (1 - s) ** 2)) - 1.0


@functools.lru_cache(maxsize=None)
def _exact_boundary(criterion, phi=PHI, k_min=K_MIN, k_max=K_MAX, m=40001):
    """Dense samples of the whole exact boundary (both halves) by radial bisection of the criterion and the box."""
    angle = np.linspace(-np.pi, np.pi, m)
    ex, ey = np.cos(angle), np.sin(angle)
    lo, hi = np.zeros(m), np.full(m, 3.0 * k_max)
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        k1, k2 = 1 + mid * ex, 1 + mid * ey
        ok = (_criterion(criterion, phi, k1, k2) <= 0) & (np.minimum(k1, k2) >= k_min) & (np.maximum(k1, k2) <= k_max)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return np.stack([1 + lo * ex, 1 + lo * ey], 1)


def _radius(criterion, angle, phi=PHI, k_min=K_MIN, k_max=K_MAX):
    """Distance from (1, 1) to the exact boundary along each polar angle (bisection of criterion and box)."""
    ex, ey = np.cos(angle), np.sin(angle)
    lo, hi = np.zeros_like(angle), np.full_like(angle, 3.0 * k_max)
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        k1, k2 = 1 + mid * ex, 1 + mid * ey
        ok = (_criterion(criterion, phi, k1, k2) <= 0) & (np.minimum(k1, k2) >= k_min) & (np.maximum(k1, k2) <= k_max)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return lo


def _exact_distance(criterion, points):
    """Distance of each outside point to the exact set: brute force over dense boundary samples, then a golden
    section search of the polar angle between the best sample's neighbours on the exact boundary."""
    angle = np.linspace(-np.pi, np.pi, 4001)
    boundary = _exact_boundary(criterion, m=4001)
    best = np.argmin(((points[:, None, :] - boundary[None]) ** 2).sum(2), 1)
    a, b = angle[np.maximum(best - 1, 0)], angle[np.minimum(best + 1, angle.size - 1)]

    def distance(t):
        r = _radius(criterion, t)
        return np.hypot(1 + r * np.cos(t) - points[:, 0], 1 + r * np.sin(t) - points[:, 1])

    golden = (np.sqrt(5.0) - 1) / 2
    c, d = b - golden * (b - a), a + golden * (b - a)
    fc, fd = distance(c), distance(d)
    for _ in range(45):  # the bracket shrinks by 0.618 each: 3e-3 rad to 1e-12
        left = fc < fd
        a, b = np.where(left, a, c), np.where(left, d, b)
        c, d = np.where(left, b - golden * (b - a), d), np.where(left, c, a + golden * (b - a))
        fc, fd = np.where(left, distance(c), fd), np.where(left, fc, distance(d))
    return np.minimum(fc, fd)


@functools.lru_cache(maxsize=None)
def _table(criterion, phi=PHI, k_min=K_MIN, k_max=K_MAX, n=1024):
    table = yield_set_table(criterion, phi, k_min, k_max, n=n)
    table.flags.writeable = False
    return table


def _polygon(table):
    """Vertices of the full symmetric polygon, counter-clockwise (the half and its mirror image)."""
    return np.concatenate([table, table[-2:0:-1, ::-1]])


def _nearest_on_polygon(poly, p):
    """Brute-force nearest point of the polygon's boundary to each point p (m, 2): every edge tried."""
    v, w = poly, np.roll(poly, -1, 0)
    t = w - v
    tau = np.clip(np.einsum("mej,ej->me", p[:, None, :] - v[None], t) / (t * t).sum(1), 0.0, 1.0)
    cand = v[None] + tau[..., None] * t[None]
    d2 = ((cand - p[:, None, :]) ** 2).sum(2)
    return cand[np.arange(p.shape[0]), d2.argmin(1)]


def _inside_polygon(poly, p):
    """Whether each point lies inside the convex counter-clockwise polygon (left of every edge)."""
    v, t = poly, np.roll(poly, -1, 0) - poly
    cross = t[None, :, 0] * (p[:, None, 1] - v[None, :, 1]) - t[None, :, 1] * (p[:, None, 0] - v[None, :, 0])
    return (cross >= 0).all(1)


def _eig(xx, yy, xy):
    """Eigenvalues (larger, smaller) of symmetric 2x2 tensors, by numpy."""
    w = np.linalg.eigvalsh(np.stack([np.stack([xx, xy], -1), np.stack([xy, yy], -1)], -2))
    return w[..., 1], w[..., 0]


def _rotate(xx, yy, xy, theta):
    c, s = np.cos(theta), np.sin(theta)
    q = np.array([[c, -s], [s, c]])
    k = np.stack([np.stack([xx, xy], -1), np.stack([xy, yy], -1)], -2)
    r = q @ k @ q.T
    return r[..., 0, 0], r[..., 1, 1], r[..., 0, 1]


def _random_tensors(rng, m, spread=12.0):
    """m tensors around I, inside and outside the set (eigenvalues from about -spread/2 to spread)."""
    mean = rng.uniform(-2.0, spread, m)
    half = rng.uniform(0.0, spread / 2, m) * rng.choice([0.05, 1.0], m)
    theta = rng.uniform(0, np.pi, m)
    return mean + half * np.cos(2 * theta), mean - half * np.cos(2 * theta), half * np.sin(2 * theta)


def _frobenius(a, b):
    return np.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + 2 * (a[2] - b[2]) ** 2)


# ------------------------------------------------------------------------------------------- the table
@pytest.mark.parametrize("criterion", YIELD_CRITERIA)
def test_table_layout(criterion):
    table = _table(criterion)
    assert table.shape == (1024, 2) and table.dtype == np.float64 and table.flags["C_CONTIGUOUS"]
    assert table[0, 0] == table[0, 1] and table[-1, 0] == table[-1, 1]  # both ends on the diagonal
    assert table[-1, 0] > 1.0 > table[0, 0]  # extension end first, compression end last
    assert np.all(table[:, 0] >= table[:, 1])
    angle = np.arctan2(table[:, 1] - 1, table[:, 0] - 1)
    angle[0] = -0.75 * np.pi  # arctan2 of the exact diagonal may give -3 pi / 4 + 1 ulp
    np.testing.assert_allclose(angle, np.linspace(-0.75 * np.pi, 0.25 * np.pi, 1024), atol=1e-12)


@pytest.mark.parametrize("criterion", YIELD_CRITERIA)
def test_table_on_the_exact_boundary(criterion):
    """Every vertex is admissible and on the boundary: a step of 1e-9 outwards leaves the set."""
    table = _table(criterion)
    f = _criterion(criterion, PHI, table[:, 0], table[:, 1])
    in_box = (table >= K_MIN).all(1) & (table <= K_MAX).all(1)
    assert np.all(f <= 1e-12) and in_box.all()
    out = 1 + (table - 1) * (1 + 1e-9)
    leaves = (_criterion(criterion, PHI, out[:, 0], out[:, 1]) > 0) | (out < K_MIN).any(1) | (out > K_MAX).any(1)
    assert leaves.all()


@pytest.mark.parametrize("criterion", YIELD_CRITERIA)
def test_section_extremes_against_a_dense_search(criterion):
    exact = _exact_boundary(criterion)
    lo, hi = section_extremes(_table(criterion))
    # the table's vertices are on the boundary, so its extremes lie inside by at most the sag of its edges
    assert -1e-12 <= lo - exact[:, 0].min() < 3e-5
    assert -1e-12 <= exact[:, 0].max() - hi < 3e-5


@pytest.mark.parametrize("criterion, lo, hi", [("matsuoka_nakai", 0.2217, 4.511), ("mohr_coulomb", 0.2710, 3.690)])
def test_section_extremes_published(criterion, lo, hi):
    """The 1-D (plane-strain) range of K_xx at phi = 35 deg."""
    smallest, largest = section_extremes(_table(criterion))
    assert round(smallest, 4) == lo and round(largest, 3) == hi
    if criterion == "mohr_coulomb":  # (1 -+ sin phi) / (1 +- sin phi)
        s = np.sin(np.radians(PHI))
        assert smallest == pytest.approx((1 - s) / (1 + s), rel=1e-12)
        assert largest == pytest.approx((1 + s) / (1 - s), rel=1e-12)


@pytest.mark.parametrize("criterion", YIELD_CRITERIA)
def test_identity_strictly_inside(criterion):
    table = _table(criterion)
    poly = _polygon(table)
    assert _inside_polygon(poly, np.array([[1.0, 1.0]]))[0]
    gap = np.hypot(*(_nearest_on_polygon(poly, np.array([[1.0, 1.0]]))[0] - 1.0))
    assert gap > 0.2
    out = project(table, 1.0, 1.0, 0.0)
    assert [float(o[0]) for o in out] == [1.0, 1.0, 0.0]


def test_box_respected():
    """Drucker-Prager's compression cone reaches K ~ 27 at phi = 35 deg (and below 0.05): the box clips it."""
    wide = _table("drucker_prager_compression", k_min=0.001, k_max=100.0)
    assert wide[:, 0].max() > 26.0 and wide[:, 1].min() < 0.05
    table = _table("drucker_prager_compression")
    assert section_extremes(table) == (K_MIN, K_MAX)
    assert table[-1].tolist() == [K_MAX, K_MAX]
    rng = np.random.default_rng(5)
    k = _random_tensors(rng, 2000, spread=60.0)
    big, small = _eig(*project(table, *k))
    assert big.max() <= K_MAX * (1 + 1e-14) and small.min() >= K_MIN * (1 - 1e-14)
    assert big.max() > K_MAX - 1e-9  # some did need the clip


@pytest.mark.parametrize("criterion", YIELD_CRITERIA)
@pytest.mark.parametrize("shape", ["plane_strain", "triaxial_compression", "triaxial_extension"])
def test_law_on_the_boundary(criterion, shape):
    """The law's K at its own strain-rate shapes, upsilon from yield_criteria, lies on the table's boundary."""
    g = {"plane_strain": [1.0, 0.0, -1.0], "triaxial_compression": [-2.0, 1.0, 1.0],
         "triaxial_extension": [2.0, -1.0, -1.0]}[shape]
    g = np.array(g) / np.sqrt(0.5 * np.sum(np.square(g)))
    e3 = float(np.prod(g))
    upsilon = float(generalized_friction_coefficient(PHI, criterion, e3=e3))
    # Mohr-Coulomb's section has corners at polar angles 0 and -pi/2 (TC and TE): on vertices when n - 1 is a
    # multiple of 4, cut by up to 4.2e-3 at n = 1024 (test_projection_is_the_nearest_point)
    n, tolerance = (1025, 1e-12) if criterion == "mohr_coulomb" else (1024, SMOOTH_RESOLUTION)
    table = _table(criterion, k_min=1e-3, k_max=100.0, n=n)
    poly = _polygon(table)
    points = []
    for z in range(3):  # each principal axis as the bed normal, both orders in the plane
        k = (1 - upsilon * np.delete(g, z)) / (1 - upsilon * g[z])
        points += [k, k[::-1]]
    points = np.array(points)
    assert np.all((points > 1e-3) & (points < 100.0))
    nearest = _nearest_on_polygon(poly, points)
    assert np.hypot(*(nearest - points).T).max() < tolerance


def test_table_arguments():
    good = dict(criterion="matsuoka_nakai", internal_friction_angle=35.0, k_min=0.05, k_max=20.0, n=64)
    bad = [("criterion", "coulomb"), ("internal_friction_angle", 90.0), ("internal_friction_angle", 0.0),
           ("internal_friction_angle", "35"), ("k_min", 0.0), ("k_min", 1.0), ("k_min", "0.05"),
           ("k_max", 1.0), ("k_max", np.inf), ("k_max", np.nan), ("n", 2), ("n", 64.0), ("n", True)]
    for name, value in bad:
        with pytest.raises(ValueError) as caught:
            yield_set_table(**{**good, name: value})
        message = str(caught.value)
        assert "\n" not in message
        assert message.split(":")[0] == {"criterion": "yield_criterion"}.get(name, name), message
        assert str(value) in message or repr(value) in message, message
    with pytest.raises(ValueError, match="^table: "):
        project(np.zeros((5, 3)), 1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="^table: "):
        section_extremes(np.zeros(4))


# ------------------------------------------------------------------------------------------- the projection
@pytest.mark.parametrize("criterion", ["matsuoka_nakai", "drucker_prager_compression", "mohr_coulomb"])
def test_projection_commutes_with_rotations(criterion):
    table = _table(criterion)
    rng = np.random.default_rng(1)
    k = _random_tensors(rng, 200)
    p = project(table, *k)
    scale = np.maximum(1.0, np.sqrt(p[0] ** 2 + p[1] ** 2 + 2 * p[2] ** 2))
    assert not np.allclose(p, k)  # most were outside
    for theta in (0.3, np.pi / 4, 1.1, 2.5):
        rotated_first = project(table, *_rotate(*k, theta))
        projected_first = _rotate(*p, theta)
        assert np.max(_frobenius(rotated_first, projected_first) / scale) < 1e-12


@pytest.mark.parametrize("criterion", YIELD_CRITERIA)
def test_projection_idempotent_inside_and_unchanged_inside(criterion):
    table = _table(criterion)
    rng = np.random.default_rng(2)
    k = _random_tensors(rng, 3000)
    p = project(table, *k)
    again = project(table, *p)
    assert all(np.array_equal(a, b) for a, b in zip(again, p))
    big, small = _eig(*p)
    assert np.max(np.maximum(_criterion(criterion, PHI, big, small), 0.0)) < 1e-9
    assert big.max() <= K_MAX * (1 + 1e-14) and small.min() >= K_MIN * (1 - 1e-14)
    # strictly inside (shrunk towards I): returned bit for bit
    inner = tuple(i + 0.97 * (q - i) for q, i in zip(p, (1.0, 1.0, 0.0)))
    assert all(np.array_equal(a, b) for a, b in zip(project(table, *inner), inner))
    moved = ~np.isclose(_frobenius(p, k), 0.0, atol=1e-13)
    assert moved.sum() > 1000 and (~moved).sum() > 100  # both kinds were exercised


@pytest.mark.parametrize("criterion", YIELD_CRITERIA)
def test_projection_non_expansive(criterion):
    table = _table(criterion)
    rng = np.random.default_rng(3)
    a = _random_tensors(rng, 3000)
    near = tuple(x + rng.normal(0.0, s, x.size) for x, s in zip(a, (0.05, 0.05, 0.02)))
    far = _random_tensors(rng, 3000)
    for b in (near, far):
        assert np.all(_frobenius(project(table, *a), project(table, *b)) <= _frobenius(a, b) * (1 + 1e-12) + 1e-13)


@pytest.mark.parametrize("criterion", YIELD_CRITERIA)
def test_projection_is_the_nearest_point(criterion):
    """Against brute force: every edge of the table's polygon (exact), and the dense exact boundary."""
    table = _table(criterion)
    poly = _polygon(table)
    rng = np.random.default_rng(4)
    k1, k2 = rng.uniform(-3.0, 30.0, (2, 600))
    p1, p2 = project_pair(table, k1, k2)
    outside = ~_inside_polygon(poly, np.stack([k1, k2], 1))
    assert outside.sum() > 200
    brute = _nearest_on_polygon(poly, np.stack([k1, k2], 1)[outside])
    np.testing.assert_allclose(np.stack([p1, p2], 1)[outside], brute, rtol=0, atol=1e-11)
    assert np.array_equal(p1[~outside], k1[~outside]) and np.array_equal(p2[~outside], k2[~outside])
    # the independent reference: the distance to the exact set (the table's polygon is inscribed: never nearer;
    # it cuts the corners where the box meets the criterion and Mohr-Coulomb's edges, by up to 2.2e-2 and 4.2e-3)
    q = np.stack([k1, k2], 1)[outside]
    d_exact = _exact_distance(criterion, q)
    d_table = np.hypot(p1[outside] - q[:, 0], p2[outside] - q[:, 1])
    assert np.all(d_table >= d_exact - 1e-9)
    tolerance = {"drucker_prager_compression": 3e-2, "mohr_coulomb": 5e-3}.get(criterion, SMOOTH_RESOLUTION)
    assert np.all(d_table <= d_exact + tolerance)


def test_project_pair_order_and_tensor_agree():
    table = _table("lade_duncan")
    k1, k2 = project_pair(table, [6.0, 0.1, 0.2], [0.1, 6.0, 0.2])
    assert k1[0] == k2[1] and k2[0] == k1[1]  # symmetric: the order of the pair is kept
    assert k1[2] == k2[2]  # isotropic stays isotropic
    xx, yy, xy = project(table, [6.0, 0.1], [0.1, 6.0], [0.0, 0.0])
    np.testing.assert_allclose([xx[0], yy[0]], [k1[0], k2[0]], rtol=1e-14)
    assert xy[0] == 0.0


# ------------------------------------------------------------------------------------------- the support point
@pytest.mark.parametrize("criterion", ["matsuoka_nakai", "drucker_prager_compression", "mohr_coulomb"])
def test_support_minimises_dissipation(criterion):
    table = _table(criterion)
    rng = np.random.default_rng(6)
    d = rng.normal(size=(3, 20))
    d[:, :3] = [[1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 0.0, 1.0]]  # isotropic extension, compression, shear
    kxx, kyy, kxy = support(table, *d)
    value = kxx * d[0] + kyy * d[1] + 2 * kxy * d[2]
    # brute force: every vertex of the full polygon, in every frame of a fine grid of angles
    poly = _polygon(table)
    theta = np.linspace(0.0, np.pi, 721)[:, None]
    c2, s2 = np.cos(2 * theta), np.sin(2 * theta)
    mean, half = 0.5 * (poly[:, 0] + poly[:, 1]), 0.5 * (poly[:, 0] - poly[:, 1])
    bxx, byy, bxy = mean + half * c2, mean - half * c2, half * s2  # (angles, vertices)
    brute = np.array([np.min(bxx * a + byy * b + 2 * bxy * c) for a, b, c in d.T])
    norm = np.sqrt(d[0] ** 2 + d[1] ** 2 + 2 * d[2] ** 2)
    assert np.all(value <= brute + 1e-12 * norm)
    assert np.all(value >= brute - 2e-4 * norm * K_MAX)  # the angle grid's own error
    # coaxial (K D = D K) and admissible (unchanged by the projection)
    commutator = (kxx - kyy) * d[2] - kxy * (d[0] - d[1])
    assert np.max(np.abs(commutator)) < 1e-12 * K_MAX * norm.max()
    assert all(np.array_equal(a, b) for a, b in zip(project(table, kxx, kyy, kxy), (kxx, kyy, kxy)))
    # the smaller eigenvalue of K on the larger of D: K's eigenvalue along D's major axis is its smaller one
    big, small = _eig(kxx, kyy, kxy)
    dbig, _ = _eig(*d)
    w, v = np.linalg.eigh(np.stack([np.stack([d[0], d[2]], -1), np.stack([d[2], d[1]], -1)], -2))
    major = v[..., :, 1]
    along = kxx * major[:, 0] ** 2 + kyy * major[:, 1] ** 2 + 2 * kxy * major[:, 0] * major[:, 1]
    assert np.allclose(along[3:], small[3:], atol=1e-12 * K_MAX)
    assert [float(x[0]) for x in (kxx, kyy, kxy)] == [float(table[0, 0]), float(table[0, 0]), 0.0]
    assert [float(x[1]) for x in (kxx, kyy, kxy)] == [float(table[-1, 0]), float(table[-1, 0]), 0.0]


def test_support_of_zero_is_identity():
    out = support(_table("matsuoka_nakai"), [0.0, 1e-300], [0.0, 0.0], [0.0, 0.0])
    assert [float(o[0]) for o in out] == [1.0, 1.0, 0.0]
    assert out[0][1] < 0.3  # a tiny extension is still an extension


# ------------------------------------------------------------------------------------------- searches from hints
@pytest.mark.parametrize("criterion", ["matsuoka_nakai", "mohr_coulomb", "drucker_prager_compression"])
def test_searches_from_hints_give_the_binary_searches_answers(criterion):
    # the kernels start each face's searches at its last answer (last_holding gallops from it); the answer is
    # the only index where the search's predicate turns, so any start gives the binary search's result, bit
    # for bit, and the hint left behind is an index of the table's edges
    table = _table(criterion)
    rng = np.random.default_rng(7)
    k = _random_tensors(rng, 5000)
    d = tuple(rng.standard_normal(5000) for _ in range(3))
    left = {}
    for base in (
        np.zeros(5000, np.int64),
        np.full(5000, len(table) - 2, np.int64),
        rng.integers(-50, len(table) + 50, 5000).astype(np.int64),  # out of range: clamped
    ):
        for f, args in ((project, k), (support, d)):
            hints = base
            h = hints.copy()
            out = f(table, *args, hints=h)
            assert all(np.array_equal(a, b) for a, b in zip(out, f(table, *args)))
            # an edge index, or the hint as it was where no search ran (a support point at the first vertex, a
            # tensor inside the set: the projection keeps the nearest point's hint, its inside test starts from
            # the tensor's polar angle)
            assert np.all(((h >= 0) & (h <= len(table) - 2)) | (h == hints))
            left.setdefault(f.__name__, []).append((h, h != hints))
    # where a search wrote its hint from every start, it wrote the same edge (its unique answer)
    for name, runs in left.items():
        written = np.logical_and.reduce([w for _, w in runs])
        assert np.mean(written) > 0.25
        assert all(np.array_equal(h[written], runs[0][0][written]) for h, _ in runs)
    # a hint from a nearby point (a face's next iterate), twice: the same answers again
    h = np.zeros(5000, np.int64)
    project(table, *k, hints=h)
    near = tuple(a + 1e-3 * rng.standard_normal(5000) for a in k)
    assert all(np.array_equal(a, b) for a, b in zip(project(table, *near, hints=h), project(table, *near)))


def test_hints_must_be_an_int64_array_per_entry():
    table = _table("matsuoka_nakai")
    with pytest.raises(ValueError, match="^hints: "):
        project(table, [1.0, 2.0], 1.0, 0.0, hints=np.zeros(2))
    with pytest.raises(ValueError, match="^hints: "):
        project(table, [1.0, 2.0], 1.0, 0.0, hints=np.zeros((2, 2), np.int64))
    with pytest.raises(ValueError, match="^hints: "):
        support(table, [1.0, 2.0], 1.0, 0.0, hints=np.zeros(3, np.int64))


def test_the_inside_tests_angle_start_is_only_a_start_on_a_table_not_uniform_in_angle():
    # with hints the inside test starts at the edge of the tensor's polar angle, which assumes the vertices of
    # yield_set_table (evenly spaced in polar angle); on any other convex table the search corrects the start
    table = _table("matsuoka_nakai")
    uneven = np.ascontiguousarray(np.concatenate([table[:600], table[600:-1:7], table[-1:]]))
    rng = np.random.default_rng(5)
    k = _random_tensors(rng, 5000)
    h = np.zeros(5000, np.int64)
    hinted, binary = project(uneven, *k, hints=h), project(uneven, *k)
    assert all(np.array_equal(a, b) for a, b in zip(hinted, binary))
    assert not all(np.array_equal(a, b) for a, b in zip(binary, project(table, *k)))  # a different set
