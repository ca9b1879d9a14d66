"""What :class:`~landlab_avalanche.AvalancheFlow` is given, checked: its parameters, per node, and its input fields.

The functions here check a value and return what the solver steps with (a
number, or an array of one value per node); they keep no state, change no
field and do not touch the component, so the component calls them in the
order it is built and again whenever a parameter changes.  A value that is
not allowed is a ``ValueError`` naming the parameter (or the field) and the
value; one that is legal but probably a mistake (an angle in radians) runs,
with a ``UserWarning`` (:mod:`landlab_avalanche._validation`).
"""
import numpy as np

from ._validation import as_number, real_array, show, warn_if_radians
from .fields import ERODIBLE_DEPTH, FLOW_DEPTH, TOPOGRAPHY, X_VELOCITY, Y_VELOCITY
from .parameters import PARAMETERS, short_units
from .physics.earth_pressure import EARTH_PRESSURE_LAWS, largest_savage_hutter_k, largest_yield_criterion_k
from .physics.friction import DRAG, FRICTION_LAWS
from .physics.yield_set import yield_set_table

#: Widest factor K_r by which a law whose K varies may depart from K = 1 to hold a cell at rest
#: (``numerics.rest.classify_motion``).  At rest a Coulomb material can take any lateral stress between its
#: active and passive values; the full range (K_p about 4.6 at phi = 35 deg) lets the deposit that a
#: stopping shock leaves freeze in steps (10 % of its height in the bend case of the tests), 1.5 keeps it
#: smooth (0.8 %) and still lets a wedge against a wall come to rest.
REST_K_RANGE = 1.5


def core_mask(grid):
    """Boolean node array: True at the grid's core nodes (the cells that carry mass).

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche._inputs import core_mask
    >>> core_mask(RasterModelGrid((3, 4))).reshape(3, 4).astype(int)
    array([[0, 0, 0, 0],
           [0, 1, 1, 0],
           [0, 0, 0, 0]])
    """
    return grid.status_at_node == grid.BC_NODE_IS_CORE


def node_values(grid, name, value):
    """One value per node of a per-node parameter given as a number, a node array or a field name.

    A string is the name of a node field, never a number; an array must
    hold numbers (not strings or bools).  Values at core nodes must be
    finite and lie in the parameter's range (:mod:`landlab_avalanche.parameters`);
    other nodes take a harmless in-range value.  Angles below a few degrees
    are taken, with a warning (:func:`~landlab_avalanche._validation.warn_if_radians`).

    Parameters
    ----------
    grid : RasterModelGrid
        The grid whose nodes the values are for.
    name : str
        A keyword of :data:`~landlab_avalanche.parameters.PARAMETERS` (its units and range).
    value : float, array_like or str
        A number, one number per node, or the name of a node field.

    Returns
    -------
    ndarray of float
        One value per node (a new array).

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche._inputs import node_values
    >>> grid = RasterModelGrid((3, 4))
    >>> node_values(grid, "voellmy_mu", 0.2)[:4]
    array([0.2, 0.2, 0.2, 0.2])
    >>> _ = grid.add_zeros("mu", at="node")
    >>> node_values(grid, "voellmy_mu", "mu")
    Traceback (most recent call last):
    ...
    ValueError: voellmy_mu: must lie in (0.0, inf) (-) at core nodes (got values from 0.0 to 0.0)
    """
    p = PARAMETERS[name]
    units, lower, upper, closed_lower = short_units(p.units), p.lower, p.upper, p.bounds[0] == "["
    allowed = f"a number in {units}, an array of one number per node or the name of a node field"
    scalar = False
    if isinstance(value, str):
        if value not in grid.at_node:
            try:
                float(value)
                hint = f"; give a number as a number ({value}), not as a string: a string names a node field"
            except ValueError:
                hint = f"; the grid's node fields are {', '.join(sorted(grid.at_node))}"
            raise ValueError(f"{name}: no node field named {value!r}{hint}")
        values = np.asarray(grid.at_node[value])
        if values.dtype.kind not in "iuf":
            raise ValueError(f"{name}: node field {value!r} must hold numbers in {units} (dtype {values.dtype})")
        values = values.astype(float)
    else:
        try:
            scalar = np.ndim(value) == 0
        except ValueError:  # a ragged list: real_array names it
            scalar = False
        if scalar:
            values = np.full(grid.number_of_nodes, as_number(name, value, units))
        else:
            values = real_array(name, value, units, allowed=allowed)
    if values.shape != (grid.number_of_nodes,):
        raise ValueError(
            f"{name}: expected a scalar or one value per node "
            f"({grid.number_of_nodes}), got shape {np.shape(value)}"
        )
    core = core_mask(grid)
    v = values[core]
    low_ok = (v >= lower) if closed_lower else (v > lower)
    if v.size and not (np.all(np.isfinite(v)) and np.all(low_ok) and np.all(v < upper)):
        bound = "[" if closed_lower else "("
        raise ValueError(
            f"{name}: must lie in {bound}{lower}, {upper}) {units} at core nodes "
            f"(got values from {v.min()} to {v.max()})"
        )
    if p.units == "degree":
        warn_if_radians(name, v[0] if scalar and v.size else v)
    fill = v.min() if v.size else (lower + 1.0 if np.isinf(upper) else 0.5 * (lower + upper))
    return np.where(core, values, fill)


def node_array(grid, name, value, units):
    """A node array given as one number per node or the name of a node field, as a new float array.

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche._inputs import node_array
    >>> grid = RasterModelGrid((3, 3))
    >>> node_array(grid, "thickness", [0.0] * 9, "m").shape
    (9,)
    >>> node_array(grid, "thickness", [1.0, 2.0], "m")
    Traceback (most recent call last):
    ...
    ValueError: thickness: expected one value per node (9), got shape (2,)
    """
    if isinstance(value, str):
        if value not in grid.at_node:
            raise ValueError(f"{name}: no node field named {value!r}; the grid's node fields are "
                             f"{', '.join(sorted(grid.at_node))}")
        value = grid.at_node[value]
    values = real_array(name, value, units, allowed=f"one number per node in {units} or the name of a node field")
    if values.shape != (grid.number_of_nodes,):
        raise ValueError(f"{name}: expected one value per node ({grid.number_of_nodes}), got shape {values.shape}")
    return values.copy()


def basal_friction_tangent(grid, value, earth_pressure, internal_friction_angle):
    """tan(delta) at nodes, as (rows, cols), of ``basal_friction_angle`` (deg; a number, node array or field name).

    Savage-Hutter's law needs delta <= phi (its K are not real beyond).

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche._inputs import basal_friction_tangent
    >>> grid = RasterModelGrid((3, 3))
    >>> basal_friction_tangent(grid, 45.0, "yield_criterion", 35.0).round(12)
    array([[1., 1., 1.],
           [1., 1., 1.],
           [1., 1., 1.]])
    >>> basal_friction_tangent(grid, 40.0, "savage_hutter", 35.0)
    Traceback (most recent call last):
    ...
    ValueError: basal_friction_angle: earth_pressure='savage_hutter' needs delta <= phi (delta up to 40.0 deg > internal_friction_angle 35.0 deg)
    """
    delta = node_values(grid, "basal_friction_angle", value)
    if earth_pressure == "savage_hutter" and delta.max() > internal_friction_angle:
        raise ValueError(
            "basal_friction_angle: earth_pressure='savage_hutter' needs delta <= phi "
            f"(delta up to {delta.max()} deg > internal_friction_angle {internal_friction_angle} deg)"
        )
    return np.tan(np.radians(delta)).reshape(grid.shape)


def friction_coefficients(grid, law, mu, values, density, resistance=None):
    """The friction law's code and the stack ``P[k, row, col]`` of its coefficients (:mod:`~landlab_avalanche.physics.friction`).

    Parameters
    ----------
    grid : RasterModelGrid
        The grid.
    law : str
        A key of :data:`~landlab_avalanche.physics.friction.FRICTION_LAWS`.
    mu : ndarray
        tan(delta) at nodes, (rows, cols).  Coulomb's one coefficient is
        this array itself: its P is a view of it, so that a new delta
        written into ``mu`` is the law's.
    values : dict
        The constructor's value of every coefficient, by keyword.
    density : float
        Bulk density (kg/m3), which divides the stresses.
    resistance : ndarray, optional
        The drag coefficient of resistance areas at nodes, (rows, cols); with
        any value > 0 the code has ``DRAG`` added and P one more plane, this.

    Returns
    -------
    code : int
        The law's code in the compiled kernels.
    P : ndarray
        Its coefficients, (k, rows, cols).

    Examples
    --------
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche._inputs import friction_coefficients
    >>> grid = RasterModelGrid((3, 3))
    >>> mu = np.full((3, 3), 0.5)
    >>> code, P = friction_coefficients(grid, "coulomb", mu, {}, 2000.0)
    >>> code, P.shape, bool(np.shares_memory(P, mu))
    (0, (1, 3, 3), True)
    >>> values = {"voellmy_mu": 0.2, "voellmy_xi": 500.0, "yield_stress": 1000.0}
    >>> code, P = friction_coefficients(grid, "voellmy", mu, values, 2000.0)
    >>> code, [float(layer[1, 1]) for layer in P]
    (1, [0.2, 500.0, 0.5])
    """
    code, coefficients = FRICTION_LAWS[law]
    drag = resistance is not None and bool(np.any(resistance > 0.0))
    if law == "coulomb" and not drag:  # its one coefficient is tan(delta) itself: share the array
        return code, mu[np.newaxis]
    P = np.zeros((len(coefficients) + drag,) + tuple(grid.shape))
    if drag:
        code, P[-1] = code + DRAG, resistance
    for k, (name, transform) in enumerate(coefficients):
        if name == "basal_friction_angle":
            P[k] = mu
            continue
        v = node_values(grid, name, values[name])
        if transform == "tan":
            v = np.tan(np.radians(v))
        elif transform == "per_density":
            v = v / density
        P[k] = v.reshape(grid.shape)
    if law == "pouliquen_forterre" and np.any(P[1] < P[0]):
        raise ValueError("pouliquen_delta2: must not be smaller than pouliquen_delta1")
    return code, P


def entrainment_at_nodes(grid, value):
    """k_e at nodes, as (rows, cols), and whether it is on anywhere; a (1, 1) placeholder of zeros when off.

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche._inputs import entrainment_at_nodes
    >>> grid = RasterModelGrid((3, 4))
    >>> k, on = entrainment_at_nodes(grid, 0.0)
    >>> k.shape, on
    ((1, 1), False)
    >>> k, on = entrainment_at_nodes(grid, 0.01)
    >>> k.shape, on
    ((3, 4), True)
    """
    k = node_values(grid, "entrainment_coefficient", value)
    k = k.reshape(grid.shape)
    if not np.any(k > 0.0):
        return np.zeros((1, 1)), False  # not used: keep no array of it
    return k, True


def yield_set(earth_pressure, stress_solve, criterion, phi, k_min, k_max, cohesion):
    """The table of the yield set that the stress is solved on (:mod:`~landlab_avalanche.physics.yield_set`), or None.

    Only the yield-criterion law solved implicitly has one; that solve is
    cohesionless, so a cohesion > 0 (Pa) there is refused.

    Examples
    --------
    >>> from landlab_avalanche._inputs import yield_set
    >>> yield_set("yield_criterion", "capped", "matsuoka_nakai", 35.0, 0.05, 20.0, 0.0) is None
    True
    >>> yield_set("yield_criterion", "implicit", "matsuoka_nakai", 35.0, 0.05, 20.0, 0.0).ndim
    2
    >>> yield_set("yield_criterion", "implicit", "matsuoka_nakai", 35.0, 0.05, 20.0, 500.0)
    Traceback (most recent call last):
    ...
    ValueError: cohesion: the implicit yield-set solve is cohesionless (got 500.0 Pa); use stress_solve='capped' for a cohesive yield criterion
    """
    if earth_pressure != "yield_criterion" or stress_solve != "implicit":
        return None
    if cohesion > 0.0:
        raise ValueError(
            f"cohesion: the implicit yield-set solve is cohesionless (got {show(cohesion)} Pa); "
            "use stress_solve='capped' for a cohesive yield criterion"
        )
    return yield_set_table(criterion, phi, k_min, k_max)


def largest_k(earth_pressure, upsilon, k_min, k_max, upsilon_max, cos2_phi, mu):
    """Largest K the earth-pressure law can reach (-): it sets the pressure wave speed of the time step.

    ``upsilon_max`` is the cap of a cohesive yield criterion (None without
    cohesion); ``mu`` is tan(delta) at nodes, which Savage-Hutter's K depend on.

    Examples
    --------
    >>> from landlab_avalanche._inputs import largest_k
    >>> largest_k("hydrostatic", None, 0.05, 20.0, None, 0.5, 0.4), largest_k("none", None, 0.05, 20.0, None, 0.5, 0.4)
    (1.0, 0.0)
    """
    if earth_pressure == "yield_criterion":
        return largest_yield_criterion_k(upsilon, k_min, k_max, upsilon_max)
    if earth_pressure == "savage_hutter":
        return largest_savage_hutter_k(cos2_phi, mu)
    return EARTH_PRESSURE_LAWS[earth_pressure].k  # a law of constant K


def rest_k_range(k_sup, varies):
    """The range (K_lo, K_hi) of K with which a cell may be held at rest (``numerics.rest.classify_motion``).

    A law whose K ``varies`` may hold the mass with K in [1 / K_r, K_r],
    K_r the smaller of ``k_sup`` (the largest K of the law) and
    :data:`REST_K_RANGE`; a constant K holds it with K = 1; no lateral
    pressure (``k_sup`` 0) with none.

    Examples
    --------
    >>> from landlab_avalanche._inputs import rest_k_range
    >>> rest_k_range(4.6, True), rest_k_range(1.0, False), rest_k_range(0.0, False)
    ((0.6666666666666666, 1.5), (1.0, 1.0), (0.0, 0.0))
    """
    k_rest = min(k_sup, REST_K_RANGE) if varies else 1.0
    return (1.0 / k_rest, k_rest) if k_sup > 0.0 else (0.0, 0.0)


def checked_status(grid):
    """The grid's node status, which must hold no looped boundary node (walls and open boundaries only).

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche._inputs import checked_status
    >>> grid = RasterModelGrid((3, 4))
    >>> checked_status(grid).reshape(3, 4)[1]
    array([1, 0, 0, 1], dtype=uint8)
    >>> grid.set_looped_boundaries(True, False)
    >>> checked_status(grid)
    Traceback (most recent call last):
    ...
    ValueError: grid: looped boundary nodes are not supported by AvalancheFlow; use closed (walls) or fixed-value/fixed-gradient (open) boundaries
    """
    status = np.asarray(grid.status_at_node)
    if np.any(status == grid.BC_NODE_IS_LOOPED):
        raise ValueError(
            "grid: looped boundary nodes are not supported by AvalancheFlow; "
            "use closed (walls) or fixed-value/fixed-gradient (open) boundaries"
        )
    return status


def checked_topography(grid):
    """The grid's ``topographic__elevation``, which must be float64 (the cheap check of every call).

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche._inputs import checked_topography
    >>> grid = RasterModelGrid((3, 3))
    >>> _ = grid.add_zeros("topographic__elevation", at="node", dtype=int)
    >>> checked_topography(grid)
    Traceback (most recent call last):
    ...
    ValueError: topographic__elevation: must be float64 (got int64); convert it with .astype(float)
    """
    z = grid.at_node[TOPOGRAPHY]
    if z.dtype != np.float64:
        raise ValueError(
            f"{TOPOGRAPHY}: must be float64 (got {z.dtype}); convert it with .astype(float)"
        )
    return z


def check_topography_finite(grid, z):
    """Require the elevations ``z`` to be finite at every node that is not closed (nodata must be closed).

    Examples
    --------
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche._inputs import check_topography_finite
    >>> grid = RasterModelGrid((3, 3))
    >>> z = np.zeros(9)
    >>> z[0] = np.nan
    >>> check_topography_finite(grid, z)
    Traceback (most recent call last):
    ...
    ValueError: topographic__elevation: must be finite at every node that is not closed (found nan at node 0; close nodata nodes first)
    >>> grid.status_at_node[0] = grid.BC_NODE_IS_CLOSED
    >>> check_topography_finite(grid, z)
    """
    active = grid.status_at_node != grid.BC_NODE_IS_CLOSED
    if not np.all(np.isfinite(z[active])):
        bad = np.flatnonzero(~np.isfinite(z) & active)
        raise ValueError(
            f"{TOPOGRAPHY}: must be finite at every node that is not closed "
            f"(found {z[bad[0]]} at node {bad[0]}; close nodata nodes first)"
        )


def check_erodible_depth(grid):
    """Require ``avalanche__erodible_depth`` to be float64, finite and >= 0 everywhere.

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche._inputs import check_erodible_depth
    >>> grid = RasterModelGrid((3, 3))
    >>> erodible = grid.add_zeros("avalanche__erodible_depth", at="node")
    >>> check_erodible_depth(grid)
    >>> erodible[4] = -1.0
    >>> check_erodible_depth(grid)
    Traceback (most recent call last):
    ...
    ValueError: avalanche__erodible_depth: must be float64, finite and >= 0 m everywhere
    """
    erodible = grid.at_node[ERODIBLE_DEPTH]
    if erodible.dtype != np.float64 or not np.all(np.isfinite(erodible)) or np.any(erodible < 0.0):
        raise ValueError(f"{ERODIBLE_DEPTH}: must be float64, finite and >= 0 m everywhere")


def check_flow_fields(grid):
    """Require the thickness and velocity fields to be a state the component can take.

    Each is float64 and finite; the thickness is >= 0 and 0 off the core
    nodes (boundary nodes are not part of the flow domain), and no velocity
    is given where there is no mass.

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche._inputs import check_flow_fields
    >>> grid = RasterModelGrid((3, 3))
    >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
    >>> u = grid.add_zeros("avalanche__x_velocity", at="node")
    >>> _ = grid.add_zeros("avalanche__y_velocity", at="node")
    >>> h[4], u[4] = 1.0, 2.0
    >>> check_flow_fields(grid)
    >>> h[4] = 0.0
    >>> check_flow_fields(grid)
    Traceback (most recent call last):
    ...
    ValueError: avalanche__x_velocity, avalanche__y_velocity: velocity given where there is no mass (node 4 has u=2.0, v=0.0 m/s but avalanche__flow_depth = 0)
    """
    h, u, v = (grid.at_node[name] for name in (FLOW_DEPTH, X_VELOCITY, Y_VELOCITY))
    for name, values in ((FLOW_DEPTH, h), (X_VELOCITY, u), (Y_VELOCITY, v)):
        if values.dtype != np.float64:
            raise ValueError(f"{name}: must be float64 (got {values.dtype})")
        if not np.all(np.isfinite(values)):
            bad = np.flatnonzero(~np.isfinite(values))[0]
            raise ValueError(f"{name}: must be finite everywhere (found {values[bad]} at node {bad})")
    if np.any(h < 0.0):
        bad = np.flatnonzero(h < 0.0)[0]
        raise ValueError(f"{FLOW_DEPTH}: must be >= 0 m (found {h[bad]} at node {bad})")
    core = core_mask(grid)
    if np.any(h[~core] > 0.0):
        bad = np.flatnonzero((h > 0.0) & ~core)[0]
        raise ValueError(
            f"{FLOW_DEPTH}: must be 0 at boundary nodes, which are not part of the flow domain "
            f"(found {h[bad]} m at node {bad}); put the release on core nodes"
        )
    moving_dry = (h == 0.0) & ((u != 0.0) | (v != 0.0))
    if np.any(moving_dry):
        bad = np.flatnonzero(moving_dry)[0]
        raise ValueError(
            f"{X_VELOCITY}, {Y_VELOCITY}: velocity given where there is no mass "
            f"(node {bad} has u={u[bad]}, v={v[bad]} m/s but {FLOW_DEPTH} = 0)"
        )
