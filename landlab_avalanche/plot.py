"""Pictures of an avalanche run: maps over a hillshade, a profile along the path, the energy line, an animation."""
import shutil

import numpy as np

from ._validation import as_number, show
from .fields import (
    ARRIVAL_TIME, DEPOSIT_DEPTH, DETRAINED_DEPTH, FLOW_DEPTH, MAX_FLOW_DEPTH, MAX_PRESSURE, MAX_SPEED, SPEED,
    TOPOGRAPHY, X_VELOCITY, Y_VELOCITY,
)

#: field -> (title, colour-bar label, scale applied to the field)
MAP_FIELDS = {
    FLOW_DEPTH: ("Deposit (bed-normal thickness)", "h (m)", 1.0),
    DEPOSIT_DEPTH: ("Deposit (bed-normal thickness)", "h (m)", 1.0),
    DETRAINED_DEPTH: ("Detrained in the forest (bed-normal thickness)", "h (m)", 1.0),
    MAX_FLOW_DEPTH: ("Peak flow thickness", "h_max (m)", 1.0),
    MAX_SPEED: ("Peak speed", "|u|_max (m/s)", 1.0),
    MAX_PRESSURE: ("Peak pressure", "p_max (kPa)", 1e-3),
    ARRIVAL_TIME: ("First arrival", "t (s)", 1.0),
    SPEED: ("Speed", "|u| (m/s)", 1.0),
}

#: colour of nodes without data (closed nodes, nodata margins) on every map
NODATA_COLOUR = "#9db4cc"
#: colour of the outline of the release
RELEASE_COLOUR = "#00d5ff"
#: The colour the maps draw dams and walls in.
DAM_COLOUR = "#ff2d95"


def show_or_save(fig, path, dpi=120):
    """Save ``fig`` to ``path`` and close it (returns None), or return it (``path`` None): the end of every map here.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str, os.PathLike or None
        File to save it to (its format from the suffix); None: keep the figure open.
    dpi : int, optional
        Resolution of the saved picture.

    Returns
    -------
    Figure or None

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> from landlab_avalanche.plot import show_or_save
    >>> fig = plt.figure()
    >>> show_or_save(fig, None) is fig
    True
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    if path is None:
        return fig
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return None


def _grid_arrays(grid):
    """(x, y, z, closed) of a raster grid as 2-D arrays, rows from south to north."""
    shape = grid.shape
    closed = (np.asarray(grid.status_at_node) == grid.BC_NODE_IS_CLOSED).reshape(shape)
    z = np.asarray(grid.at_node[TOPOGRAPHY], dtype=float).reshape(shape)
    return grid.x_of_node.reshape(shape), grid.y_of_node.reshape(shape), z, closed


def hillshade(z, dx, dy, closed=None, azimuth=315.0, altitude=45.0):
    """Shaded relief (0 dark ... 1 lit) of a raster, rows from south to north, through matplotlib's ``LightSource``.

    Parameters
    ----------
    z : (n_rows, n_cols) array
        Elevation (m); NaN or ``closed`` nodes are left out (NaN in the result).
    dx, dy : float
        Node spacing (m).
    closed : (n_rows, n_cols) bool array, optional
        Nodes without data.
    azimuth, altitude : float
        Direction the light comes from (deg clockwise from north) and its
        elevation above the horizon (deg).

    Returns
    -------
    (n_rows, n_cols) array

    Examples
    --------
    >>> import numpy as np
    >>> z = np.add.outer(np.arange(4.0), np.zeros(5))  # rising to the north
    >>> shade = hillshade(z, 1.0, 1.0)
    >>> shade.shape, bool(np.all((shade >= 0) & (shade <= 1)))
    ((4, 5), True)
    """
    from matplotlib.colors import LightSource

    z = np.array(z, dtype=float)
    missing = ~np.isfinite(z) if closed is None else (np.asarray(closed) | ~np.isfinite(z))
    if missing.all():
        return np.full(z.shape, np.nan)
    if missing.any():  # continue the terrain into the gaps (nearest node with data), so their edge casts no shadow
        from scipy.ndimage import distance_transform_edt

        rows, cols = distance_transform_edt(missing, return_distances=False, return_indices=True)
        z = z[rows, cols]
    # LightSource takes row 0 as the north edge: flip, shade, flip back
    shade = LightSource(azdeg=azimuth, altdeg=altitude).hillshade(z[::-1], dx=dx, dy=dy)[::-1]
    shade[missing] = np.nan
    return shade


def _release_mask(grid, release):
    """Boolean (rows, cols) of the released nodes: given, or where the flow arrived at t = 0."""
    if release is None:
        if ARRIVAL_TIME not in grid.at_node:
            return None
        release = grid.at_node[ARRIVAL_TIME] == 0.0
    release = np.asarray(release, dtype=bool)
    if release.size != grid.number_of_nodes:
        raise ValueError(f"release: expected one value per node ({grid.number_of_nodes}), got {release.size}")
    return release.reshape(grid.shape)


def draw_hillshade(ax, z, closed, dx, dy, extent):
    """Draw the hillshade of ``z`` and the nodes without data (``closed``, or None) in :data:`NODATA_COLOUR`.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    z : ndarray
        Elevations (m), (rows, cols).
    closed : ndarray of bool or None
        The nodes without data, (rows, cols).
    dx, dy : float
        Node spacing (m).
    extent : tuple
        (left, right, bottom, top) of the picture (m), as ``imshow`` takes it.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from landlab_avalanche.plot import draw_hillshade
    >>> fig, ax = plt.subplots()
    >>> z = np.add.outer(np.arange(4.0), np.arange(5.0))
    >>> closed = np.zeros((4, 5), dtype=bool)
    >>> closed[0, 0] = True
    >>> draw_hillshade(ax, z, closed, 1.0, 1.0, (0.0, 5.0, 0.0, 4.0))
    >>> len(ax.images)  # the hillshade and the nodata layer
    2
    >>> plt.close(fig)
    """
    from matplotlib.colors import ListedColormap

    shade = hillshade(z, dx, dy, closed)
    ax.imshow(np.ma.masked_invalid(shade), origin="lower", extent=extent, cmap="gray", vmin=-0.6, vmax=1.2,
              interpolation="nearest")
    if closed is not None and closed.any():
        ax.imshow(np.ma.masked_array(np.ones(closed.shape), mask=~closed), origin="lower", extent=extent,
                  cmap=ListedColormap([NODATA_COLOUR]), vmin=0, vmax=1, interpolation="nearest")


def _terrain_background(ax, grid, extent, contour_interval=None):
    """Hillshade of the terrain, nodata in :data:`NODATA_COLOUR` and contour lines; returns the closed mask."""
    x, y, z, closed = _grid_arrays(grid)
    draw_hillshade(ax, z, closed, grid.dx, grid.dy, extent)
    z_open = np.where(closed, np.nan, z)
    finite = z_open[np.isfinite(z_open)]
    if finite.size and finite.max() > finite.min():
        step = contour_interval or _nice_step((finite.max() - finite.min()) / 12.0)
        levels = np.arange(np.floor(finite.min() / step) * step, finite.max() + step, step)
        if levels.size > 1:
            ax.contour(x, y, z_open, levels=levels, colors="k", linewidths=0.3, alpha=0.35)
    return closed


def _columns(n, aspect):
    """Panels per row so that ``n`` maps of height/width ``aspect`` fill a landscape page (height/width ~0.65)."""
    def misfit(c):  # a panel: 4.5 in wide, its map 3.1 in, titles and labels 0.9 in high
        rows = -(-n // c)
        page = rows * (3.1 * min(max(aspect, 0.2), 3.0) + 0.9) / (c * 4.5)
        return abs(np.log(page / 0.65)) + 1.2 * (rows * c - n)  # empty slots count against

    return min(range(1, n + 1), key=misfit)


def _nice_step(raw):
    """1, 2 or 5 times a power of ten, the first at least ``raw``."""
    power = 10.0 ** np.floor(np.log10(raw))
    for factor in (1.0, 2.0, 5.0, 10.0):
        if factor * power >= raw:
            return factor * power
    return 10.0 * power


def plot_maps(grid, fields=(MAX_FLOW_DEPTH, MAX_SPEED, MAX_PRESSURE,
                            FLOW_DEPTH),
              path=None, threshold=0.01, contour_interval=None, release=None, ncols=None, panel_width=4.5,
              dams=()):
    """Maps of node fields over a hillshade of the terrain, side by side, each with a colour bar and units.

    Nodes where the flow never reached ``threshold`` show the terrain; nodes
    without data (closed nodes, a DEM's nodata margin) are drawn in
    :data:`NODATA_COLOUR`, and the release is outlined in
    :data:`RELEASE_COLOUR`.

    Parameters
    ----------
    grid : RasterModelGrid
        A grid AvalancheFlow has run on (``topographic__elevation`` and the fields to map).
    fields : sequence of str
        Node fields to map (see :data:`MAP_FIELDS` for titles and units;
        peak pressure is shown in kPa). The deposit ``avalanche__flow_depth``
        is the flow's thickness plus ``avalanche__detrained_depth``, the snow
        that resistance areas detrained (:attr:`AvalancheFlow.detrains
        <landlab_avalanche.AvalancheFlow.detrains>`), where the grid has it.
    path : str or path-like, optional
        Save the figure there (PNG, PDF, ... by extension) and close it;
        otherwise return the figure.
    threshold : float
        Thickness (m) below which a node counts as not reached: the peak
        fields are left out where ``avalanche__max_flow_depth`` is below it,
        a thickness field where it is itself below it.
    contour_interval : float, optional
        Elevation step of the terrain contours (m); default about 12 lines.
    release : array_like of bool, optional
        Released nodes to outline; default: where ``avalanche__arrival_time``
        is 0 (the flow was there from the start). ``False`` for no outline.
    ncols : int, optional
        Panels per row (default: all in one row, at most 4).
    panel_width : float
        Width of one panel (inches).
    dams : sequence, optional
        Dams and walls to draw as lines in :data:`DAM_COLOUR`: each the
        line's (n, 2) vertices in map coordinates (m), or an
        :class:`~landlab_avalanche.barriers.Dam` (``AvalancheFlow.dams``).

    Returns
    -------
    matplotlib.figure.Figure or None
        The figure, or None when it was saved to ``path``.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from landlab_avalanche import AvalancheFlow
    >>> from landlab_avalanche.examples import inclined_plane_to_flat
    >>> from landlab_avalanche.plot import plot_maps
    >>> grid = inclined_plane_to_flat(cell_size=20.0)
    >>> _ = AvalancheFlow(grid, basal_friction_angle=30.0).run_until_stopped(60.0)
    >>> fig = plot_maps(grid, fields=("avalanche__flow_depth", "avalanche__max_speed"))
    >>> [ax.get_title() for ax in fig.axes if ax.get_title()]
    ['Deposit (bed-normal thickness)', 'Peak speed']
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.ticker import MaxNLocator

    fields = list(fields)
    if not fields:
        raise ValueError("fields: give at least one node field to map")
    for name in fields:
        if name not in grid.at_node:
            raise ValueError(f"fields: the grid has no node field {show(name)}")
    threshold = as_number("threshold", threshold, "m")
    if not threshold >= 0.0:
        raise ValueError(f"threshold: must be a thickness >= 0 (m), got {threshold}")
    shape = grid.shape
    x, y, _, _ = _grid_arrays(grid)
    extent = (x.min() - grid.dx / 2, x.max() + grid.dx / 2, y.min() - grid.dy / 2, y.max() + grid.dy / 2)
    aspect = (extent[3] - extent[2]) / (extent[1] - extent[0])
    ncols = int(ncols or _columns(len(fields), aspect))
    nrows = -(-len(fields) // ncols)
    map_width = panel_width - 1.4  # the rest of a panel's width: colour bar and labels (inches)
    fig, axes = plt.subplots(nrows, ncols, squeeze=False, constrained_layout=True,
                             figsize=(panel_width * ncols, (map_width * min(max(aspect, 0.2), 3.0) + 0.9) * nrows + 0.5))
    outline = None if release is False else _release_mask(grid, release)
    lines = [np.asarray(getattr(dam, "xy", dam), dtype=float) for dam in dams]
    for line in lines:
        if line.ndim != 2 or line.shape[1] != 2 or len(line) < 2:
            raise ValueError(f"dams: each must be a line's (n, 2) vertices with n >= 2 (got shape {line.shape})")
    reached = None
    if MAX_FLOW_DEPTH in grid.at_node:
        reached = grid.at_node[MAX_FLOW_DEPTH].reshape(shape) >= threshold
    for ax, name in zip(axes.flat, fields):
        title, label, scale = MAP_FIELDS.get(name, (name, name, 1.0))
        closed = _terrain_background(ax, grid, extent, contour_interval)
        values = np.asarray(grid.at_node[name], dtype=float).reshape(shape) * scale
        if name == FLOW_DEPTH and DETRAINED_DEPTH in grid.at_node:  # the deposit: flow and detrained snow
            values = values + grid.at_node[DETRAINED_DEPTH].reshape(shape)
        blank = closed | ~np.isfinite(values)
        if name in (FLOW_DEPTH, MAX_FLOW_DEPTH, DEPOSIT_DEPTH, DETRAINED_DEPTH):
            blank |= values < threshold
        elif reached is not None:
            blank |= ~reached
        shown = np.ma.masked_array(values, mask=blank)
        cmap = "viridis" if "depth" in name else ("cividis" if "time" in name else "inferno")
        # the colour scale of a peak ends at its 99.5th percentile (an arrow marks the few larger values)
        top = float(np.percentile(shown.compressed(), 99.5 if "time" not in name else 100.0)) if shown.count() else 1.0
        largest = float(shown.max()) if shown.count() else 1.0
        image = ax.imshow(shown, origin="lower", extent=extent, cmap=cmap, alpha=0.9, interpolation="nearest",
                          vmax=top if top > 0.0 else None)
        fig.colorbar(image, ax=ax, label=label, shrink=0.9, extend="max" if largest > top > 0.0 else "neither")
        if outline is not None and outline.any():
            ax.contour(x, y, outline.astype(float), levels=[0.5], colors=RELEASE_COLOUR, linewidths=0.9)
        for line in lines:
            ax.plot(line[:, 0], line[:, 1], color=DAM_COLOUR, lw=1.6, solid_capstyle="round")
        ax.set_title(title)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.xaxis.set_major_locator(MaxNLocator(4))
        ax.yaxis.set_major_locator(MaxNLocator(5))
        ax.ticklabel_format(useOffset=False, style="plain")  # map coordinates in full
        ax.set_aspect("equal")
        ax.set_xlim(extent[:2])
        ax.set_ylim(extent[2:])
    for ax in axes.flat[len(fields):]:
        ax.set_axis_off()
    handles = [Patch(facecolor="0.6", edgecolor="0.3", label=f"not reached (< {threshold:g} m): terrain"),
               Patch(facecolor=NODATA_COLOUR, edgecolor="0.3", label="no data / closed")]
    if outline is not None and outline.any():
        handles.append(Line2D([], [], color=RELEASE_COLOUR, lw=1.5, label="release"))
    if lines:
        handles.append(Line2D([], [], color=DAM_COLOUR, lw=1.6, label="dam / wall"))
    legend_rows = 1 if ncols > 1 else len(handles)
    fig.legend(handles=handles, loc="lower center", ncol=len(handles) if ncols > 1 else 1, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    bottom = (0.25 * legend_rows + 0.15) / fig.get_figheight()  # room for the legend (inches to a fraction)
    fig.get_layout_engine().set(rect=(0, bottom, 1, 1 - bottom))
    return show_or_save(fig, path)


def plot_mass_log(dataset, path=None):
    """Volumes and kinetic energy against time, from a :class:`~landlab_avalanche.io.Recorder` dataset.

    Parameters
    ----------
    dataset : xarray.Dataset
        ``Recorder.to_dataset()`` or the netCDF file it wrote, opened with xarray.
    path : str or path-like, optional
        Save the figure there and close it; otherwise return the figure.

    Returns
    -------
    matplotlib.figure.Figure or None
    """
    import matplotlib.pyplot as plt

    _require(dataset, ("log_time", "volume", "flowing_volume", "volume_out", "kinetic_energy"))
    t = dataset["log_time"].values
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8.0, 6.0), constrained_layout=True)
    top.plot(t, dataset["volume"].values, label="in the domain")
    top.plot(t, dataset["flowing_volume"].values, label="moving")
    top.plot(t, dataset["volume_out"].values, label="left through open edges")
    top.set_ylabel("volume (m³)")
    top.legend()
    bottom.plot(t, dataset["kinetic_energy"].values / 1e6)
    bottom.set_ylabel("kinetic energy (MJ)")
    bottom.set_xlabel("time (s)")
    return show_or_save(fig, path)


def _require(dataset, names):
    for name in names:
        if name not in dataset:
            raise ValueError(f"dataset: has no variable {name!r}; pass a Recorder's to_dataset() or its netCDF file")


def _sample(dataset, name, px, py):
    """Bilinear interpolation of a (y, x) variable at the points (px, py) (NaN outside the raster)."""
    xs = dataset["x"].values
    ys = dataset["y"].values
    values = np.asarray(dataset[name].values, dtype=float)
    fx = (np.asarray(px) - xs[0]) / (xs[1] - xs[0])
    fy = (np.asarray(py) - ys[0]) / (ys[1] - ys[0])
    inside = (fx >= 0) & (fx <= xs.size - 1) & (fy >= 0) & (fy <= ys.size - 1)
    i = np.clip(np.floor(fy).astype(int), 0, ys.size - 2)
    j = np.clip(np.floor(fx).astype(int), 0, xs.size - 2)
    a = np.clip(fy - i, 0.0, 1.0)
    b = np.clip(fx - j, 0.0, 1.0)
    out = ((1 - a) * (1 - b) * values[i, j] + (1 - a) * b * values[i, j + 1]
           + a * (1 - b) * values[i + 1, j] + a * b * values[i + 1, j + 1])
    return np.where(inside, out, np.nan)


def flow_path(dataset, threshold=0.01):
    """Vertices (x, y) of the fall line of a run through the area it reached, from the middle of the release.

    From the released node nearest the release's centre of mass, the path steps to the
    lowest of the eight neighbours that are farther from that node and were
    reached by the flow (peak thickness at least ``threshold``), until no
    such neighbour is left: it runs down the fall line inside the flow and
    on across its runout zone. Where a flow splits, it follows one branch;
    give the profile's ``line`` for another.

    Parameters
    ----------
    dataset : xarray.Dataset
        A :class:`~landlab_avalanche.io.Recorder` dataset.
    threshold : float
        Thickness (m) a node's peak must reach to count as reached.

    Returns
    -------
    (n, 2) array of float
        Horizontal coordinates (m) of the path's vertices, from the top.
    """
    _require(dataset, (FLOW_DEPTH, MAX_FLOW_DEPTH, TOPOGRAPHY))
    xs, ys = dataset["x"].values, dataset["y"].values
    z = dataset[TOPOGRAPHY].values
    start = dataset[FLOW_DEPTH].isel(time=0).values > 0.0
    if not start.any():
        raise ValueError("dataset: the first snapshot holds no mass, so the run has no release to start the path from")
    threshold = as_number("threshold", threshold, "m")
    peak = dataset[MAX_FLOW_DEPTH].values
    reached = peak >= threshold
    xx, yy = np.meshgrid(xs, ys)
    weight = dataset[FLOW_DEPTH].isel(time=0).values
    cx, cy = (weight * xx).sum() / weight.sum(), (weight * yy).sum() / weight.sum()
    r, c = np.unravel_index(np.argmin(np.where(start, np.hypot(xx - cx, yy - cy), np.inf)), z.shape)
    x0, y0 = xs[c], ys[r]
    steps = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]
    path = [(r, c)]
    while True:
        here = np.hypot(xs[c] - x0, ys[r] - y0)
        best, lowest = None, -np.inf
        for dr, dc in steps:
            rn, cn = r + dr, c + dc
            if (0 <= rn < z.shape[0] and 0 <= cn < z.shape[1] and reached[rn, cn]
                    and np.hypot(xs[cn] - x0, ys[rn] - y0) > here and -z[rn, cn] > lowest):
                best, lowest = (rn, cn), -z[rn, cn]
        if best is None:
            break
        r, c = best
        path.append(best)
    vertices = np.array([(xs[c], ys[r]) for r, c in path], dtype=float)
    if len(vertices) > 6:  # smooth the eight-neighbour staircase (a running mean over five nodes, ends kept)
        kernel = np.ones(5) / 5.0
        inner = np.column_stack([np.convolve(vertices[:, k], kernel, mode="valid") for k in range(2)])
        vertices = np.vstack([vertices[:1], inner, vertices[-1:]])
    return vertices


def _along(vertices, spacing):
    """Points every ``spacing`` m along a polyline, and their distance from its start (m)."""
    seg = np.hypot(*np.diff(vertices, axis=0).T)
    s_vertex = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(0.0, s_vertex[-1] + 0.5 * spacing, spacing)
    return np.interp(s, s_vertex, vertices[:, 0]), np.interp(s, s_vertex, vertices[:, 1]), s


def plot_profile(dataset, line=None, path=None, spacing=None, exaggeration=None, threshold=0.01):
    """Longitudinal profile along the path: terrain and deposit, peak thickness, and peak speed.

    Parameters
    ----------
    dataset : xarray.Dataset
        A :class:`~landlab_avalanche.io.Recorder` dataset (or its netCDF file, opened).
    line : (n, 2) array_like, optional
        Horizontal vertices (x, y) of the profile line (m), from the top;
        default :func:`flow_path`.
    path : str or path-like, optional
        Save the figure there and close it; otherwise return the figure.
    spacing : float, optional
        Distance between sampled points (m); default half a cell.
    exaggeration : float, optional
        Vertical exaggeration of the deposit drawn on the terrain (-);
        default: so that the thickest deposit shows as 8 % of the relief.
    threshold : float
        Thickness (m) a node's peak must reach to count as reached (:func:`flow_path`).

    Returns
    -------
    matplotlib.figure.Figure or None
    """
    import matplotlib.pyplot as plt

    _require(dataset, (TOPOGRAPHY, DEPOSIT_DEPTH, MAX_FLOW_DEPTH,
                       MAX_SPEED))
    vertices = flow_path(dataset, threshold) if line is None else np.asarray(line, dtype=float)
    if vertices.ndim != 2 or vertices.shape[1] != 2 or vertices.shape[0] < 2:
        raise ValueError(f"line: expected at least two (x, y) vertices, got an array of shape {vertices.shape}")
    cell = float(dataset["x"].values[1] - dataset["x"].values[0])
    px, py, s = _along(vertices, spacing or 0.5 * cell)
    z = _sample(dataset, TOPOGRAPHY, px, py)
    deposit = _sample(dataset, DEPOSIT_DEPTH, px, py)
    hmax = _sample(dataset, MAX_FLOW_DEPTH, px, py)
    umax = _sample(dataset, MAX_SPEED, px, py)
    relief = np.nanmax(z) - np.nanmin(z) if np.isfinite(z).any() else 1.0
    if exaggeration is None:
        deepest = np.nanmax(dataset[DEPOSIT_DEPTH].values)
        exaggeration = max(1.0, 0.08 * relief / max(deepest, 1e-9))
    fig, (top, middle, bottom) = plt.subplots(3, 1, sharex=True, figsize=(9.0, 7.5), constrained_layout=True,
                                              gridspec_kw={"height_ratios": [2.2, 1, 1]})
    top.plot(s, z, color="0.25", lw=1.2, label="terrain")
    top.fill_between(s, z, z + exaggeration * deposit, color="tab:brown", alpha=0.8,
                     label=f"deposit (× {exaggeration:.0f})")
    top.set_ylabel("elevation (m)")
    top.legend(loc="upper right")
    top.set_title("Profile along the path")
    middle.fill_between(s, 0.0, deposit, color="tab:brown", alpha=0.8, label="deposit")
    middle.plot(s, hmax, color="tab:blue", label="peak")
    middle.set_ylabel("thickness (m)")
    middle.legend(loc="upper right")
    bottom.plot(s, umax, color="tab:red")
    bottom.set_ylabel("peak speed (m/s)")
    bottom.set_xlabel("distance along the path (m, horizontal)")
    for ax in (middle, bottom):
        ax.set_ylim(bottom=0.0)
    return show_or_save(fig, path)


def plot_energy_line(dataset, friction_angle=None, path=None):
    """The centre of mass's elevation and energy head along its path, against the energy line.

    The energy head is ``z_c + U^2 / (2 g)`` with ``U^2 = 2 E_k / (rho V)``
    (E_k the kinetic energy, V the volume): under Coulomb friction without
    lateral pressure it falls along a straight line at the friction angle
    δ, the energy line, and the travel angle of the centre of mass is δ.

    Parameters
    ----------
    dataset : xarray.Dataset
        A :class:`~landlab_avalanche.io.Recorder` dataset.
    friction_angle : float, optional
        Slope of the energy line drawn from the start (deg); default: the
        travel angle of the centre of mass from start to end.
    path : str or path-like, optional
        Save the figure there and close it; otherwise return the figure.

    Returns
    -------
    matplotlib.figure.Figure or None
    """
    import matplotlib.pyplot as plt

    _require(dataset, ("centre_of_mass_x", "centre_of_mass_y", "centre_of_mass_z", "kinetic_energy", "volume"))
    cx = dataset["centre_of_mass_x"].values
    cy = dataset["centre_of_mass_y"].values
    cz = dataset["centre_of_mass_z"].values
    keep = np.isfinite(cx) & np.isfinite(cz)
    cx, cy, cz = cx[keep], cy[keep], cz[keep]
    if cx.size < 2:
        raise ValueError("dataset: needs at least two mass-log rows with mass in the domain")
    density = float(dataset.attrs.get("density", np.nan))
    g = float(dataset.attrs.get("g", 9.81))
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(cx), np.diff(cy)))])
    which = "given"
    if friction_angle is None:
        friction_angle = np.degrees(np.arctan2(cz[0] - cz[-1], s[-1])) if s[-1] > 0 else 0.0
        which = "travel angle of the centre of mass"
    fig, ax = plt.subplots(figsize=(8.0, 4.8), constrained_layout=True)
    ax.plot(s, cz, color="0.2", lw=1.5, label="centre of mass (mass-weighted bed elevation)")
    if np.isfinite(density):
        volume = dataset["volume"].values[keep]
        energy = dataset["kinetic_energy"].values[keep]
        head = cz + np.where(volume > 0, energy / (density * volume * g), 0.0)
        ax.plot(s, head, color="tab:red", lw=1.2, label="energy head z + U²/2g")
    ax.plot(s, cz[0] - s * np.tan(np.radians(friction_angle)), color="tab:blue", ls="--",
            label=f"energy line at {friction_angle:.1f}° ({which})")
    ax.set_xlabel("horizontal distance travelled by the centre of mass (m)")
    ax.set_ylabel("elevation (m)")
    ax.set_title("Centre of mass and the energy line")
    ax.legend()
    return show_or_save(fig, path)


def animate(dataset, path, field=FLOW_DEPTH, fps=8, threshold=0.01, vmax=None, dpi=90):
    """Animation of a recorded field over the hillshade: a GIF (matplotlib's pillow writer) or an MP4 (ffmpeg).

    Parameters
    ----------
    dataset : xarray.Dataset
        A :class:`~landlab_avalanche.io.Recorder` dataset with a (time, y, x) ``field``.
    path : str or path-like
        Output file; ``.gif`` uses Pillow, ``.mp4`` needs the ``ffmpeg`` program.
    field : str
        A (time, y, x) variable of the dataset; ``"avalanche__speed"`` is
        computed from the velocity components.
    fps : int
        Frames (snapshots) per second.
    threshold : float
        Thickness (m) below which a node shows the terrain.
    vmax : float, optional
        Top of the colour scale; default the 99.5th percentile of the field
        where the flow is at least ``threshold`` thick.
    dpi : int
        Resolution of the frames.

    Returns
    -------
    path
    """
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.ticker import MaxNLocator

    suffix = str(path).lower().rsplit(".", 1)[-1]
    if suffix == "gif":
        writer = animation.PillowWriter(fps=fps)
    elif suffix == "mp4":
        if shutil.which("ffmpeg") is None:
            raise RuntimeError(f"path: writing {path} needs the ffmpeg program, which is not on PATH; write a .gif")
        writer = animation.FFMpegWriter(fps=fps)
    else:
        raise ValueError(f"path: {path!r} should end in .gif or .mp4")
    threshold = as_number("threshold", threshold, "m")
    if vmax is not None:
        vmax = as_number("vmax", vmax, "the field's units")
    _require(dataset, (TOPOGRAPHY, FLOW_DEPTH))
    if field == SPEED:
        _require(dataset, (X_VELOCITY, Y_VELOCITY))
        frames = np.hypot(dataset[X_VELOCITY].values, dataset[Y_VELOCITY].values)
    else:
        _require(dataset, (field,))
        frames = np.asarray(dataset[field].values, dtype=float)
    if frames.ndim != 3:
        raise ValueError(f"field: {show(field)} is not a (time, y, x) variable of the dataset")
    depth = dataset[FLOW_DEPTH].values
    title, label, scale = MAP_FIELDS.get(field, (field, field, 1.0))
    if field == FLOW_DEPTH:
        title = "Flow thickness"
    frames = frames * scale
    xs, ys = dataset["x"].values, dataset["y"].values
    dx, dy = float(xs[1] - xs[0]), float(ys[1] - ys[0])
    extent = (xs[0] - dx / 2, xs[-1] + dx / 2, ys[0] - dy / 2, ys[-1] + dy / 2)
    closed = dataset["node_status"].values == 4 if "node_status" in dataset else None
    aspect = (extent[3] - extent[2]) / (extent[1] - extent[0])
    fig, ax = plt.subplots(figsize=(7.0, 7.0 * min(max(aspect, 0.3), 2.5) * 0.85 + 0.6), constrained_layout=True)
    draw_hillshade(ax, dataset[TOPOGRAPHY].values, closed, dx, dy, extent)
    flowing = frames[depth >= threshold]
    top = float(vmax if vmax is not None else (np.percentile(flowing, 99.5) if flowing.size else 1.0))
    image = ax.imshow(np.ma.masked_array(frames[0], mask=depth[0] < threshold), origin="lower", extent=extent,
                      cmap="viridis" if "depth" in field else "inferno", vmin=0.0, vmax=top if top > 0 else 1.0,
                      alpha=0.9)
    fig.colorbar(image, ax=ax, label=label, shrink=0.85,
                 extend="max" if flowing.size and flowing.max() > top else "neither")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.xaxis.set_major_locator(MaxNLocator(4))
    ax.ticklabel_format(useOffset=False, style="plain")
    times = dataset["time"].values
    heading = ax.set_title(f"{title}, t = {times[0]:.1f} s")

    def draw(k):
        image.set_data(np.ma.masked_array(frames[k], mask=depth[k] < threshold))
        heading.set_text(f"{title}, t = {times[k]:.1f} s")
        return image, heading

    movie = animation.FuncAnimation(fig, draw, frames=len(times), blit=False)
    movie.save(path, writer=writer, dpi=dpi)
    plt.close(fig)
    return path

