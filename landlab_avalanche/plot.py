"""Maps of an avalanche run: deposit and peak fields over the terrain, and the mass log over time."""
import numpy as np

#: field -> (title, colour-bar label, scale applied to the field)
MAP_FIELDS = {
    "avalanche__flow_depth": ("Deposit (bed-normal thickness)", "h (m)", 1.0),
    "avalanche__max_flow_depth": ("Peak flow thickness", "h_max (m)", 1.0),
    "avalanche__max_speed": ("Peak speed", "|u|_max (m/s)", 1.0),
    "avalanche__max_pressure": ("Peak pressure", "p_max (kPa)", 1e-3),
    "avalanche__arrival_time": ("First arrival", "t (s)", 1.0),
}


def _show_or_save(fig, path):
    """Lay out ``fig``; save it to ``path`` and close it (returns None), or return it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    if path is None:
        return fig
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return None


def plot_maps(grid, fields=("avalanche__flow_depth", "avalanche__max_speed", "avalanche__max_pressure"),
              path=None, threshold=0.01, contour_interval=None):
    """Maps of node fields over contour lines of the terrain, one panel per field.

    Parameters
    ----------
    grid : RasterModelGrid
        A grid AvalancheFlow has run on.
    fields : sequence of str
        Node fields to map (see :data:`MAP_FIELDS` for titles and units;
        peak pressure is shown in kPa).
    path : str or path-like, optional
        Save the figure there (PNG, PDF, ... by extension) and close it;
        otherwise return the figure.
    threshold : float
        Thickness (m) below which ``avalanche__flow_depth`` and
        ``avalanche__max_flow_depth`` are left blank, so the terrain shows
        through where there is (next to) nothing.
    contour_interval : float, optional
        Elevation step of the terrain contours (m); default about 15 lines.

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
    >>> fig = plot_maps(grid)
    >>> len(fig.axes)  # three maps and their colour bars
    6
    """
    import matplotlib.pyplot as plt

    for name in fields:
        if name not in grid.at_node:
            raise ValueError(f"fields: the grid has no node field {name!r}")
    threshold = float(threshold)
    shape = grid.shape
    x = grid.x_of_node.reshape(shape)
    y = grid.y_of_node.reshape(shape)
    z = grid.at_node["topographic__elevation"].reshape(shape)
    closed = (grid.status_at_node == grid.BC_NODE_IS_CLOSED).reshape(shape)
    z_open = np.where(closed, np.nan, z)
    finite = z_open[np.isfinite(z_open)]
    span = float(finite.max() - finite.min()) if finite.size else 0.0
    step = contour_interval or (span / 15.0 if span > 0.0 else 1.0)
    levels = np.arange(np.floor(finite.min() / step) * step, finite.max() + step, step) if finite.size else None
    width = x.max() - x.min() + grid.dx
    height = y.max() - y.min() + grid.dy
    aspect = height / width if width > 0 else 1.0
    fig, axes = plt.subplots(len(fields), 1, figsize=(9.0, max(2.0, 9.0 * aspect) * len(fields) + 0.5),
                             squeeze=False)
    extent = (x.min() - grid.dx / 2, x.max() + grid.dx / 2, y.min() - grid.dy / 2, y.max() + grid.dy / 2)
    for ax, name in zip(axes[:, 0], fields):
        title, label, scale = MAP_FIELDS.get(name, (name, name, 1.0))
        values = grid.at_node[name].reshape(shape) * scale
        blank = closed.copy()
        if name in ("avalanche__flow_depth", "avalanche__max_flow_depth"):
            blank |= values < threshold
        elif "avalanche__max_flow_depth" in grid.at_node:
            blank |= grid.at_node["avalanche__max_flow_depth"].reshape(shape) < threshold
        shown = np.ma.masked_array(values, mask=blank | ~np.isfinite(values))
        if levels is not None and levels.size > 1:
            ax.contour(x, y, z_open, levels=levels, colors="0.6", linewidths=0.5)
        image = ax.imshow(shown, origin="lower", extent=extent, cmap="viridis" if "depth" in name else "magma")
        fig.colorbar(image, ax=ax, label=label)
        ax.set_title(title)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal")
    return _show_or_save(fig, path)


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

    for name in ("log_time", "volume", "flowing_volume", "volume_out", "kinetic_energy"):
        if name not in dataset:
            raise ValueError(f"dataset: has no variable {name!r}; pass a Recorder's to_dataset()")
    t = dataset["log_time"].values
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8.0, 6.0))
    top.plot(t, dataset["volume"].values, label="in the domain")
    top.plot(t, dataset["flowing_volume"].values, label="moving")
    top.plot(t, dataset["volume_out"].values, label="left through open edges")
    top.set_ylabel("volume (m3)")
    top.legend()
    bottom.plot(t, dataset["kinetic_energy"].values / 1e6)
    bottom.set_ylabel("kinetic energy (MJ)")
    bottom.set_xlabel("time (s)")
    return _show_or_save(fig, path)
