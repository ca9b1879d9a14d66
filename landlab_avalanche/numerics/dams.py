"""Dams and walls as barriers on the faces a line crosses: which faces, and the crest each face holds to.

A dam is a polyline in map coordinates with a crest height above the ground.
The barrier stands on every face (Landlab's link between two core nodes) whose
link the line crosses: a link from node a to node b is crossed by a segment
from A to B when a and b lie on opposite sides of the segment's line and A and
B on opposite sides of the link's (a point on a line counts as on its left, so
a line through a node or along a link is counted once and leaves no gap: any
path of links from one side of the line to the other crosses a marked one).

The face's crest elevation is the mean bed elevation of its two nodes plus the
crest height.  The kernels see a face through its *sills*: the volume per
horizontal area H a cell needs before its surface ``z + H`` reaches the crest,
``sill = z_crest - z_cell``, one per side of each cell (``_bed.Dams``).  At the
start of every sub-step ``state.close_barriers`` closes a dam face whose two
sides are both at or below their sills: a closed face is a wall (no flux, no
stress across it in the stress solve), and what it takes up is the momentum
along the *line's* normal, which each face keeps from the segment crossing it
(``_bed.closed_dam_normals``): flow along an oblique dam slides along its
staircase of faces as along a smooth wall.  The cells beside the staircase
are whole cells the line runs through, so a flow along the line crosses the
faces between them over only part of their width: each keeps where the line
crosses its links (``reach``), and a face beside a closed dam passes the share
``_bed.face_weight`` gives it, which keeps a uniform flow along a straight
line steady at any angle to the grid.  An open face passes only what lies
above the crest, as over a weir: ``advection._over_crest`` solves the layers
above the crest on its two sides as a Riemann problem along the line's normal
(a layer at rest spills at the rate its head sets, whatever the cells' width)
and gives each face of the staircase its share of the line's flux; the
pressure sees across the face the hydrostatic reconstruction of Audusse et
al. (2004), ``H_i - above_i + above_j`` (``_bed.across_dam``).
"""
import numpy as np

#: The sides of a cell in the order of the sill planes (``_bed.pxd``: EAST, NORTH, WEST, SOUTH) and the bits of
#: its barrier byte: ``1 << side`` closed now, ``DAM_BIT << side`` a dam stands on that face.
EAST, NORTH, WEST, SOUTH = 0, 1, 2, 3
DAM_BIT = 16


def _left(ax, ay, bx, by, px, py):
    """Whether the points (px, py) lie on the left of (or on) the line from (ax, ay) to (bx, by)."""
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax) >= 0.0


def faces_crossed(xy, shape, spacing, origin=(0.0, 0.0), *, normals=False, crossings=False):
    """The X faces (between columns c and c + 1) and Y faces (rows r, r + 1) of a raster that a polyline crosses.

    Parameters
    ----------
    xy : array_like of shape (n, 2)
        The line's vertices in map coordinates (m), n >= 2.
    shape : (int, int)
        Rows and columns of nodes.
    spacing : (float, float)
        Node spacing along y (rows) and x (columns) (m), as Landlab's ``(dy, dx)``.
    origin : (float, float), optional
        Map coordinates (y, x) of node 0 (m).
    normals : bool, optional
        Also give the line's unit normal at each crossed face.
    crossings : bool, optional
        Also give where the line crosses each crossed face's link.

    Returns
    -------
    (ndarray of bool, ndarray of bool)
        The crossed X faces, shape (rows, cols - 1), and Y faces, shape (rows - 1, cols).
    (ndarray of float, ndarray of float)
        With ``normals``: the line's unit normal at each X face, shape (2, rows, cols - 1), and Y face,
        (2, rows - 1, cols), as its components along the face's own normal (x for an X face, y for a Y
        face; >= 0) and along the face (y, x); where segments meet on a face, their mean.  0 elsewhere.
    (ndarray of float, ndarray of float)
        With ``crossings``: where the line crosses the link of each crossed X face, shape
        (2, rows, cols - 1), as the fraction of the link from its west node, and each Y face's, shape
        (2, rows - 1, cols), from its south node: [0] the crossing nearest that node, [1] the one
        nearest the other (the same where one segment crosses the link).  0 elsewhere.

    Examples
    --------
    A line from south to north between the second and third columns crosses
    the X faces of column 1 on the rows it spans, and no Y face:

    >>> from landlab_avalanche.numerics.dams import faces_crossed
    >>> fx, fy = faces_crossed([(1.5, -0.5), (1.5, 2.5)], (3, 4), (1.0, 1.0))
    >>> fx.astype(int)
    array([[0, 1, 0],
           [0, 1, 0],
           [0, 1, 0]])
    >>> int(fy.sum())
    0

    It crosses those links halfway:

    >>> fx, fy, ax, ay = faces_crossed([(1.5, -0.5), (1.5, 2.5)], (3, 4), (1.0, 1.0), crossings=True)
    >>> ax[0, :, 1].tolist()
    [0.5, 0.5, 0.5]
    """
    xy = np.asarray(xy, dtype=float)
    n_rows, n_cols = shape
    dy, dx = spacing
    y0, x0 = origin
    fx = np.zeros((n_rows, n_cols - 1), dtype=bool)
    fy = np.zeros((n_rows - 1, n_cols), dtype=bool)
    nx = np.zeros((2, n_rows, n_cols - 1))
    ny = np.zeros((2, n_rows - 1, n_cols))
    at_x = np.stack([np.full((n_rows, n_cols - 1), np.inf), np.full((n_rows, n_cols - 1), -np.inf)])
    at_y = np.stack([np.full((n_rows - 1, n_cols), np.inf), np.full((n_rows - 1, n_cols), -np.inf)])
    for (ax, ay), (bx, by) in zip(xy[:-1], xy[1:]):
        if ax == bx and ay == by:
            continue
        # the nodes whose links may meet the segment: its bounding box, one node more each way
        c_lo = max(int(np.floor((min(ax, bx) - x0) / dx)) - 1, 0)
        c_hi = min(int(np.ceil((max(ax, bx) - x0) / dx)) + 2, n_cols)
        r_lo = max(int(np.floor((min(ay, by) - y0) / dy)) - 1, 0)
        r_hi = min(int(np.ceil((max(ay, by) - y0) / dy)) + 2, n_rows)
        if c_lo >= c_hi or r_lo >= r_hi:
            continue
        cols = np.arange(c_lo, c_hi)
        rows = np.arange(r_lo, r_hi)
        x = x0 + cols[None, :] * dx
        y = y0 + rows[:, None] * dy
        x, y = np.broadcast_arrays(x, y)
        side = _left(ax, ay, bx, by, x, y)
        length = np.hypot(bx - ax, by - ay)
        n_x, n_y = (by - ay) / length, (ax - bx) / length  # the segment's unit normal
        # X links: (r, c) to (r, c + 1)
        px, py, qx, qy = x[:, :-1], y[:, :-1], x[:, 1:], y[:, 1:]
        hit = (side[:, :-1] != side[:, 1:]) & (_left(px, py, qx, qy, ax, ay) != _left(px, py, qx, qy, bx, by))
        fx[r_lo:r_hi, c_lo:c_hi - 1] |= hit
        _add_crossings(hit, nx[:, r_lo:r_hi, c_lo:c_hi - 1], at_x[:, r_lo:r_hi, c_lo:c_hi - 1], (n_x, n_y),
                       (px, py), (ax, ay), (bx, by), dx)
        # Y links: (r, c) to (r + 1, c)
        px, py, qx, qy = x[:-1, :], y[:-1, :], x[1:, :], y[1:, :]
        hit = (side[:-1, :] != side[1:, :]) & (_left(px, py, qx, qy, ax, ay) != _left(px, py, qx, qy, bx, by))
        fy[r_lo:r_hi - 1, c_lo:c_hi] |= hit
        _add_crossings(hit, ny[:, r_lo:r_hi - 1, c_lo:c_hi], at_y[:, r_lo:r_hi - 1, c_lo:c_hi], (n_y, n_x),
                       (py, px), (ay, ax), (by, bx), dy)
    out = (fx, fy)
    if normals:
        out += (_unit(nx, fx), _unit(ny, fy))
    if crossings:
        at_x[:, ~fx] = 0.0
        at_y[:, ~fy] = 0.0
        out += (at_x, at_y)
    return out


def _add_crossings(hit, normal, at, n, p, a, b, spacing):
    """Add one segment's crossings of one family of links (X or Y) to that family's ``normal`` and ``at``.

    Every argument is given along the links first, then across them: ``n`` the segment's unit normal, ``p``
    the links' first nodes, ``a``, ``b`` the segment's ends (m); ``spacing`` the links' length (m).
    ``normal`` (2, ...) sums the normal turned to point along the links; ``at`` (2, ...) keeps the crossing
    nearest each end of a link, as its fraction from the first node.
    """
    flip = -1.0 if n[0] < 0.0 else 1.0
    normal[0][hit] += flip * n[0]
    normal[1][hit] += flip * n[1]
    if hit.any():  # the link across at p[1] meets the segment at a[0] + (p[1] - a[1]) (b[0] - a[0]) / (b[1] - a[1])
        here = np.clip((a[0] + (p[1][hit] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) - p[0][hit]) / spacing, 0.0, 1.0)
        at[0][hit] = np.minimum(at[0][hit], here)
        at[1][hit] = np.maximum(at[1][hit], here)


def _unit(n, hit):
    """The summed normals ``n`` (2, ...) of the faces ``hit`` made unit (a face the sum cancels on: its own normal)."""
    norm = np.hypot(n[0], n[1])
    flat = hit & (norm <= 1e-12)
    n[0][flat], n[1][flat] = 1.0, 0.0
    norm[flat] = 1.0
    n[:, hit] /= norm[hit]
    return n


def on_core_faces(fx, fy, core):
    """The faces of ``fx``, ``fy`` (X and Y faces, as :func:`faces_crossed` gives them) that lie between two core nodes.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_avalanche.numerics.dams import on_core_faces
    >>> core = np.array([[False, True, True], [False, True, True]])
    >>> fx, fy = on_core_faces(np.ones((2, 2), bool), np.ones((1, 3), bool), core)
    >>> fx.astype(int).tolist(), fy.astype(int).tolist()
    ([[0, 1], [0, 1]], [[0, 1, 1]])
    """
    return fx & core[:, :-1] & core[:, 1:], fy & core[:-1, :] & core[1:, :]


def barrier_arrays(dams, z, core):
    """The kernels' view of a set of dams: barrier bytes, sills and the list of dam faces.

    Parameters
    ----------
    dams : sequence of (fx, fy, crest_height, nx, ny, ax, ay)
        Each dam's crossed faces, its crest height above the ground (m), its normals at the faces
        and where it crosses their links (:func:`faces_crossed` with ``normals`` and ``crossings``).
    z : ndarray of shape (rows, cols)
        Bed elevation (m).
    core : ndarray of bool, shape (rows, cols)
        Core nodes: a barrier stands only on faces between two of them.

    Returns
    -------
    (ndarray of uint8, ndarray of float, ndarray of float, ndarray of float, ndarray of int64)
        ``barrier`` (rows, cols): ``DAM_BIT << side`` set on both cells of every dam face;
        ``sill`` (4, rows, cols): per side, the H a cell needs to reach that face's crest
        (where dams share a face, the higher crest; 0 where there is none);
        ``normal`` (4, rows, cols): at the west or south cell of each X face (planes 0, 1) and
        Y face (planes 2, 3), the dam's unit normal along the face's normal and along the face
        (the higher dam's where dams share a face; 0 where there is none);
        ``reach`` (4, rows, cols): per side, how far the dam's line lies from the cell's node along
        the link to that side's neighbour (its nearest crossing), as a fraction of the link (0 where
        there is no dam; the higher dam's where dams share a face);
        ``faces`` (n, 2): the dam faces, as (flat index of the west or south cell, 0 for an X face or
        1 for a Y face), in the order ``state.close_barriers`` visits them.

    Examples
    --------
    A 2 m dam on a flat bed between columns 1 and 2 of a 3 x 4 grid's middle row:

    >>> import numpy as np
    >>> from landlab_avalanche.numerics.dams import barrier_arrays, faces_crossed
    >>> core = np.zeros((3, 4), dtype=bool)
    >>> core[1, 1:3] = True
    >>> fx, fy, *geometry = faces_crossed([(1.3, 0.5), (1.3, 1.5)], (3, 4), (1.0, 1.0), normals=True, crossings=True)
    >>> barrier, sill, normal, reach, faces = barrier_arrays([(fx, fy, 2.0, *geometry)], np.zeros((3, 4)), core)
    >>> faces.tolist(), float(sill[0, 1, 1]), float(sill[2, 1, 2]), normal[:2, 1, 1].tolist()
    ([[5, 0]], 2.0, 2.0, [1.0, 0.0])
    >>> round(float(reach[0, 1, 1]), 2), round(float(reach[2, 1, 2]), 2)  # EAST of the west cell, WEST of the east one
    (0.3, 0.7)
    """
    n_rows, n_cols = z.shape
    crest_x = np.full((n_rows, n_cols - 1), -np.inf)
    crest_y = np.full((n_rows - 1, n_cols), -np.inf)
    mean_x = 0.5 * (z[:, :-1] + z[:, 1:])
    mean_y = 0.5 * (z[:-1, :] + z[1:, :])
    normal = np.zeros((4, n_rows, n_cols))
    at_x = np.zeros((2, n_rows, n_cols - 1))
    at_y = np.zeros((2, n_rows - 1, n_cols))
    for fx, fy, height, nx, ny, ax, ay in dams:
        fx, fy = on_core_faces(fx, fy, core)
        higher_x = fx & (mean_x + height > crest_x)
        higher_y = fy & (mean_y + height > crest_y)
        crest_x = np.where(higher_x, mean_x + height, crest_x)
        crest_y = np.where(higher_y, mean_y + height, crest_y)
        normal[0:2, :, :-1][:, higher_x] = nx[:, higher_x]
        normal[2:4, :-1, :][:, higher_y] = ny[:, higher_y]
        at_x[:, higher_x] = ax[:, higher_x]
        at_y[:, higher_y] = ay[:, higher_y]
    on_x, on_y = np.isfinite(crest_x), np.isfinite(crest_y)
    barrier = np.zeros((n_rows, n_cols), dtype=np.uint8)
    sill = np.zeros((4, n_rows, n_cols))
    barrier[:, :-1][on_x] |= DAM_BIT << EAST
    barrier[:, 1:][on_x] |= DAM_BIT << WEST
    barrier[:-1, :][on_y] |= DAM_BIT << NORTH
    barrier[1:, :][on_y] |= DAM_BIT << SOUTH
    sill[EAST, :, :-1][on_x] = (crest_x - z[:, :-1])[on_x]
    sill[WEST, :, 1:][on_x] = (crest_x - z[:, 1:])[on_x]
    sill[NORTH, :-1, :][on_y] = (crest_y - z[:-1, :])[on_y]
    sill[SOUTH, 1:, :][on_y] = (crest_y - z[1:, :])[on_y]
    reach = np.zeros((4, n_rows, n_cols))
    reach[EAST, :, :-1][on_x] = at_x[0][on_x]
    reach[WEST, :, 1:][on_x] = 1.0 - at_x[1][on_x]
    reach[NORTH, :-1, :][on_y] = at_y[0][on_y]
    reach[SOUTH, 1:, :][on_y] = 1.0 - at_y[1][on_y]
    rows_x, cols_x = np.nonzero(on_x)
    rows_y, cols_y = np.nonzero(on_y)
    faces = np.concatenate([
        np.stack([rows_x * n_cols + cols_x, np.zeros_like(rows_x)], axis=1),
        np.stack([rows_y * n_cols + cols_y, np.ones_like(rows_y)], axis=1),
    ]).astype(np.int64).reshape(-1, 2)
    return barrier, sill, normal, reach, np.ascontiguousarray(faces)
