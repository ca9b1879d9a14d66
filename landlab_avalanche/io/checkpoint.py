"""Checkpoints: the full state of an AvalancheFlow run in a netCDF file, read back to continue bit for bit."""
import json
import os

import numpy as np
import xarray as xr
from landlab import RasterModelGrid

from ..component import AvalancheFlow
from .dem import get_crs_wkt, set_crs_wkt

_FORMAT = "landlab_avalanche checkpoint 1"
#: What the file puts before the names of the state's arrays (``state:_H``) and numbers (``_elapsed``).
_FILE_PREFIX = "_"


def _json_value(name, value):
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, str) or value is None:
        return value
    raise TypeError(name)


def write_checkpoint(flow, path, run_state=None):
    """Write everything needed to continue ``flow`` later to the netCDF file ``path``.

    The file holds the grid (shape, spacing, lower-left corner, node status),
    every node field, the constructor's keywords, and the solver's own state
    (the conserved variables, the friction coefficients, the clock, the
    volume bookkeeping). :func:`read_checkpoint` rebuilds the grid and the
    component; continuing from it gives bit-identical results to a run that
    was never interrupted.

    The file is written beside ``path`` first, synced to disk, and then
    renamed to ``path``: a process killed while writing (SIGKILL, a full
    disk) leaves the previous checkpoint whole.

    Parameters
    ----------
    flow : AvalancheFlow
        The component to save.
    path : str or os.PathLike
        File to write (netCDF4); replaced if it exists.
    run_state : dict, optional
        Whatever else a caller needs to continue (JSON values: numbers,
        strings, lists, dicts), read back by :func:`read_run_state`; a
        :class:`~landlab_avalanche.io.Recorder` keeps its recording and
        its stop rule here.

    Returns
    -------
    str or os.PathLike
        ``path``.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche import AvalancheFlow
    >>> from landlab_avalanche.io import read_checkpoint, write_checkpoint
    >>> grid = RasterModelGrid((5, 8), xy_spacing=2.0)
    >>> _ = grid.add_field("topographic__elevation", -0.7 * grid.x_of_node, at="node")
    >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
    >>> h[grid.core_nodes[:3]] = 1.0
    >>> flow = AvalancheFlow(grid, basal_friction_angle=30.0)
    >>> flow.run_one_step(1.0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = write_checkpoint(flow, os.path.join(tmp, "run.nc"))
    ...     again = read_checkpoint(os.path.join(tmp, "run.nc"))
    >>> flow.run_one_step(1.0); again.run_one_step(1.0)
    >>> bool(np.array_equal(grid.at_node["avalanche__flow_depth"], again.grid.at_node["avalanche__flow_depth"]))
    True
    """
    if not isinstance(flow, AvalancheFlow):
        raise ValueError(f"flow: must be an AvalancheFlow (got {type(flow).__name__})")
    grid = flow.grid
    shape = grid.shape
    state = flow.save_state()
    parameters, in_sync = state["parameters"], state["fields_in_sync"]
    # the file names the state's arrays and numbers as format 1 always has: with a leading underscore
    arrays = {_FILE_PREFIX + name: values for name, values in state["arrays"].items()}
    scalars = {_FILE_PREFIX + name: value for name, value in state["scalars"].items()}
    data = {}
    for name in grid.at_node.keys():
        data[f"at_node:{name}"] = (
            ("y", "x"), np.asarray(grid.at_node[name]).reshape(shape), {"units": grid.field_units(name, at="node")}
        )
    data["status_at_node"] = (("y", "x"), np.asarray(grid.status_at_node).reshape(shape).astype(np.int8))
    for name, values in arrays.items():
        if values.shape == shape:
            dims = ("y", "x")
        elif values.shape[1:] == shape:
            dims = (f"{name}_layer", "y", "x")
        else:  # a placeholder of an unused option
            dims = tuple(f"{name}_{i}" for i in range(values.ndim))
        data[f"state:{name}"] = (dims, values)
    plain = {}
    for name, value in parameters.items():
        if isinstance(value, (np.ndarray, list, tuple)) and np.ndim(value) == 0:
            value = np.asarray(value).item()  # a 0-d array is a scalar
        if isinstance(value, (np.ndarray, list, tuple)):
            data[f"parameter:{name}"] = ((f"{name}_node",), np.asarray(value, dtype=float).ravel())
        else:
            try:
                plain[name] = _json_value(name, value)
            except TypeError:
                raise ValueError(f"{name}: a value of type {type(value).__name__} cannot be checkpointed") from None
    attrs = {
        "format": _FORMAT,
        "shape": json.dumps(list(shape)),
        "spacing": json.dumps([float(grid.dx), float(grid.dy)]),
        "xy_of_lower_left": json.dumps([float(v) for v in grid.xy_of_lower_left]),
        "parameters": json.dumps(plain),
        "scalars": json.dumps({k: _json_value(k, v) for k, v in scalars.items()}),
        "fields_in_sync": int(in_sync),
    }
    if get_crs_wkt(grid) is not None:
        attrs["crs__wkt"] = get_crs_wkt(grid)
    for name in grid.at_grid.keys():  # other grid-wide values: numbers as variables, text as attributes
        if name == "crs__wkt":
            continue
        value = np.asarray(grid.at_grid[name])
        if value.dtype.kind in "fiub":
            data[f"at_grid:{name}"] = (tuple(f"{name}_{i}" for i in range(value.ndim)), value)
        else:
            attrs[f"at_grid:{name}"] = str(value.reshape(-1)[0]) if value.size == 1 else json.dumps(value.tolist())
    if run_state is not None:
        try:
            attrs["run_state"] = json.dumps(run_state)
        except (TypeError, ValueError) as error:
            raise ValueError(f"run_state: must hold JSON values only ({error})") from None
    target = os.fspath(path)
    partial = target + ".partial"
    try:
        xr.Dataset(data, attrs=attrs).to_netcdf(partial, engine="netcdf4", format="NETCDF4")
        with open(partial, "rb") as f:
            os.fsync(f.fileno())
        os.replace(partial, target)
    except BaseException:
        if os.path.exists(partial):
            os.remove(partial)
        raise
    return path


def read_run_state(path):
    """The ``run_state`` that :func:`write_checkpoint` saved in the checkpoint ``path`` (None if it has none).

    Parameters
    ----------
    path : str or os.PathLike
        A checkpoint file.

    Returns
    -------
    dict or None
    """
    import netCDF4

    if not os.path.exists(path):
        raise FileNotFoundError(f"path: no checkpoint file at {str(path)!r}")
    try:
        with netCDF4.Dataset(path) as nc:
            attrs = {key: nc.getncattr(key) for key in nc.ncattrs()}
    except OSError as exc:
        raise ValueError(f"path: {str(path)!r} is not a netCDF checkpoint ({exc})") from None
    if attrs.get("format") != _FORMAT:
        raise ValueError(f"path: {str(path)!r} is not a landlab_avalanche checkpoint (format {attrs.get('format')!r})")
    return json.loads(attrs["run_state"]) if "run_state" in attrs else None


def read_checkpoint(path):
    """Rebuild the grid and the :class:`~landlab_avalanche.AvalancheFlow` saved by :func:`write_checkpoint`.

    Parameters
    ----------
    path : str or os.PathLike
        A checkpoint file.

    Returns
    -------
    AvalancheFlow
        The component, ready to continue; its grid is ``flow.grid``.
    """
    if not os.path.exists(path):
        raise FileNotFoundError(f"path: no checkpoint file at {path!r}")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            ds.load()
    except (OSError, ValueError) as exc:
        raise ValueError(f"path: {str(path)!r} is not a netCDF checkpoint ({exc})") from None
    if ds.attrs.get("format") != _FORMAT:
        raise ValueError(f"path: {path!r} is not a landlab_avalanche checkpoint (format {ds.attrs.get('format')!r})")
    shape = tuple(json.loads(ds.attrs["shape"]))
    grid = RasterModelGrid(
        shape, xy_spacing=tuple(json.loads(ds.attrs["spacing"])),
        xy_of_lower_left=tuple(json.loads(ds.attrs["xy_of_lower_left"])),
    )
    grid.status_at_node = ds["status_at_node"].values.ravel()
    fields = {}
    for name in ds.data_vars:
        if name.startswith("at_node:"):
            fields[name[len("at_node:"):]] = ds[name].values.ravel().copy()
    for name, values in fields.items():
        grid.add_field(name, values.copy(), at="node", units=ds[f"at_node:{name}"].attrs.get("units", "?"))
    if "crs__wkt" in ds.attrs:
        set_crs_wkt(grid, ds.attrs["crs__wkt"])
    for name in ds.data_vars:
        if name.startswith("at_grid:"):
            grid.at_grid[name[len("at_grid:"):]] = ds[name].values.copy()
    for key, value in ds.attrs.items():
        if key.startswith("at_grid:"):
            grid.at_grid[key[len("at_grid:"):]] = value
    parameters = json.loads(ds.attrs["parameters"])
    for name in ds.data_vars:
        if name.startswith("parameter:"):
            parameters[name[len("parameter:"):]] = ds[name].values.copy()
    flow = AvalancheFlow(grid, **parameters)
    prefix = "state:" + _FILE_PREFIX
    flow.load_state({
        # building the component re-derives outputs: the saved fields go back with the state
        "fields": fields,
        "arrays": {name[len(prefix):]: ds[name].values for name in ds.data_vars if name.startswith(prefix)},
        "scalars": {name[len(_FILE_PREFIX):]: value for name, value in json.loads(ds.attrs["scalars"]).items()},
        "fields_in_sync": bool(ds.attrs["fields_in_sync"]),
    })
    return flow
