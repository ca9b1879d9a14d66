"""Runout analysis: runout length and travel angle of the centre of mass and of the farthest point, reached area."""
import math
import warnings
from dataclasses import asdict, dataclass

import numpy as np

from ._validation import positive
from .fields import FLOW_DEPTH, MAX_FLOW_DEPTH, MAX_PRESSURE, TOPOGRAPHY


@dataclass(frozen=True)
class RunoutSummary:
    """Runout figures of one avalanche (lengths in m, angles in degrees, areas in m2).

    Attributes
    ----------
    com_path_length : float
        Horizontal length of the centre-of-mass path, summed over the
        recorded positions (m).
    com_drop : float
        Fall of the centre of mass, z at the start minus z at the end (m).
    com_travel_angle : float
        atan(com_drop / com_path_length) (deg): the energy-line angle; for
        Coulomb friction with no internal pressure it equals the basal
        friction angle.
    runout_length : float
        Horizontal distance from the top of the release to the farthest
        node reached (m).
    drop_to_farthest : float
        Elevation of the top of the release minus that of the farthest node (m).
    travel_angle : float
        atan(drop_to_farthest / runout_length) (deg), the alpha angle of
        avalanche practice.
    top_of_release : tuple of float
        (x, y, z) of the highest released node (m).
    farthest_point : tuple of float
        (x, y, z) of the farthest reached node (m).
    reached_area : float
        Horizontal area where the peak thickness reached ``thickness_threshold`` (m2).
    pressure_area : float
        Horizontal area where the peak pressure reached ``pressure_threshold``
        within the reached area (m2), so never larger than ``reached_area``; NaN if not asked.
    released_volume, deposited_volume : float
        Volume in the domain at the start and at the end of the record (m3).
    volume_out : float
        Volume that left through open boundaries during the record (m3).
    reached_open_boundary : bool
        Whether the flow reached a node next to an open boundary: then the
        farthest point is the domain's edge and the lengths are lower bounds,
        and the centre of mass is that of the mass left in the domain.
    """

    com_path_length: float
    com_drop: float
    com_travel_angle: float
    runout_length: float
    drop_to_farthest: float
    travel_angle: float
    top_of_release: tuple
    farthest_point: tuple
    reached_area: float
    pressure_area: float
    released_volume: float
    deposited_volume: float
    volume_out: float
    reached_open_boundary: bool

    def as_dict(self):
        """The figures as a plain dict."""
        return asdict(self)


def _angle(drop, length):
    return math.degrees(math.atan2(drop, length)) if length > 0.0 else float("nan")


def reach(x, y, z, released, reached):
    """Where a flow started and how far it went: the one definition of runout in the package.

    The top of the release is the highest released node; the farthest
    point is the reached node farthest from it in the horizontal; the runout
    length is that distance and the fall the drop between them (the alpha
    angle is atan(fall / length)).

    Parameters
    ----------
    x, y, z : ndarray
        Node coordinates and bed elevation (m), all of one shape.
    released, reached : ndarray of bool
        Released nodes, and nodes the flow reached, of the same shape.

    Returns
    -------
    top, far : tuple of int
        Indices of the top of the release and of the farthest point.
    length, fall : float
        Runout length and fall (m).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.arange(5.0); y = np.zeros(5); z = np.array([4.0, 3.0, 2.0, 1.0, 1.0])
    >>> reach(x, y, z, x < 1.5, x < 3.5)
    ((0,), (3,), 3.0, 3.0)
    """
    top = np.unravel_index(np.argmax(np.where(released, z, -np.inf)), z.shape)
    distance = np.where(reached, np.hypot(x - x[top], y - y[top]), -1.0)
    far = np.unravel_index(np.argmax(distance), z.shape)
    top = tuple(int(i) for i in top)
    far = tuple(int(i) for i in far)
    return top, far, float(distance[far]), float(z[top] - z[far])


def runout(dataset, thickness_threshold=0.1, pressure_threshold=None):
    """Runout length, travel angles and reached area of a recorded run.

    Parameters
    ----------
    dataset : xarray.Dataset
        A recording from :meth:`landlab_avalanche.io.Recorder.to_dataset`
        (or the netCDF file it wrote, opened with xarray): it needs the
        mass log's centre of mass, the first snapshot of
        ``avalanche__flow_depth``, ``topographic__elevation`` and the peak fields.
    thickness_threshold : float, optional
        Peak bed-normal thickness (m) above which a node counts as reached
        and a release node as released (default 0.1 m).
    pressure_threshold : float, optional
        Peak dynamic pressure (kPa) for the pressure area; None skips it.

    Returns
    -------
    RunoutSummary

    Notes
    -----
    The centre of mass is weighted by the volume per horizontal area,
    h / cos(beta). Its path length is the sum of the horizontal distances
    between its recorded positions, so record often enough on curved paths.
    The travel angle of the farthest point is measured from the highest
    released node, as the alpha angle of avalanche practice.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche import AvalancheFlow
    >>> from landlab_avalanche.io import Recorder
    >>> from landlab_avalanche.runout import runout
    >>> grid = RasterModelGrid((3, 60), xy_spacing=1.0)
    >>> grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    >>> z = grid.add_field("topographic__elevation", np.maximum(30.0 - grid.x_of_node, 0.0) * 0.7, at="node")
    >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
    >>> h[(grid.x_of_node > 4) & (grid.x_of_node < 8) & (grid.y_of_node == 1)] = 0.5
    >>> flow = AvalancheFlow(grid, basal_friction_angle=20.0, earth_pressure="none")
    >>> recorder = Recorder(flow, interval=0.25)
    >>> _ = recorder.run(60.0, until_stopped=True)
    >>> summary = runout(recorder.to_dataset(), thickness_threshold=0.01)
    >>> round(summary.com_travel_angle, 1), summary.runout_length  # the sharp break of slope costs energy
    (20.7, 47.0)
    """
    thickness_threshold = positive("thickness_threshold", thickness_threshold, "m")
    for name in ("centre_of_mass_x", "centre_of_mass_y", "centre_of_mass_z", FLOW_DEPTH,
                 TOPOGRAPHY, MAX_FLOW_DEPTH, "volume"):
        if name not in dataset:
            raise ValueError(f"dataset: has no variable {name!r}; pass a Recorder's to_dataset()")
    cx = dataset["centre_of_mass_x"].values
    cy = dataset["centre_of_mass_y"].values
    cz = dataset["centre_of_mass_z"].values
    keep = np.isfinite(cx)
    if not np.any(keep):
        raise ValueError("dataset: the record holds no mass (the centre of mass is undefined at every time)")
    cx, cy, cz = cx[keep], cy[keep], cz[keep]
    path = float(np.sum(np.hypot(np.diff(cx), np.diff(cy))))
    drop = float(cz[0] - cz[-1])

    x = dataset["x"].values
    y = dataset["y"].values
    X, Y = np.meshgrid(x, y)
    z = dataset[TOPOGRAPHY].values
    released = dataset[FLOW_DEPTH].isel(time=0).values >= thickness_threshold  # one record read, not all
    if not np.any(released):
        raise ValueError(
            f"thickness_threshold: no node of the first record is {thickness_threshold} m thick; lower it"
        )
    reached = dataset[MAX_FLOW_DEPTH].values >= thickness_threshold
    top, far, length, fall = reach(X, Y, z, released, reached)
    cell = float(dataset.attrs.get("dx", abs(x[1] - x[0]))) * float(dataset.attrs.get("dy", abs(y[1] - y[0])))
    pressure_area = float("nan")
    if pressure_threshold is not None:
        pressure_threshold = positive("pressure_threshold", pressure_threshold, "kPa")
        if MAX_PRESSURE not in dataset:
            raise ValueError("dataset: has no variable 'avalanche__max_pressure' for pressure_threshold")
        # only where the flow was reached (peak thickness above thickness_threshold): a film's pressure is not the flow's
        above = (dataset[MAX_PRESSURE].values >= 1e3 * pressure_threshold) & reached
        pressure_area = float(np.count_nonzero(above)) * cell
    volume = dataset["volume"].values
    volume_out = 0.0
    if "volume_out" in dataset:
        out = dataset["volume_out"].values
        volume_out = float(out[-1] - out[0])
    at_edge = False
    if "node_status" in dataset:
        status = dataset["node_status"].values
        open_edge = (status == 1) | (status == 2)  # fixed value or fixed gradient
        near = np.zeros_like(open_edge)
        near[1:, :] |= open_edge[:-1, :]
        near[:-1, :] |= open_edge[1:, :]
        near[:, 1:] |= open_edge[:, :-1]
        near[:, :-1] |= open_edge[:, 1:]
        at_edge = bool(np.any(reached & near))
    if volume_out > 0.01 * float(volume[0]):
        warnings.warn(
            f"runout: {volume_out:.6g} m3 ({100.0 * volume_out / float(volume[0]):.1f} % of the release) left the "
            "domain; the runout lengths are lower bounds and the centre of mass is that of the mass left",
            stacklevel=2,
        )
    return RunoutSummary(
        com_path_length=path,
        com_drop=drop,
        com_travel_angle=_angle(drop, path),
        runout_length=length,
        drop_to_farthest=fall,
        travel_angle=_angle(fall, length),
        top_of_release=(float(X[top]), float(Y[top]), float(z[top])),
        farthest_point=(float(X[far]), float(Y[far]), float(z[far])),
        reached_area=float(np.count_nonzero(reached)) * cell,
        pressure_area=pressure_area,
        released_volume=float(volume[0]),
        deposited_volume=float(volume[-1]),
        volume_out=volume_out,
        reached_open_boundary=at_edge,
    )
