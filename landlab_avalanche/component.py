"""AvalancheFlow: the Landlab component that advances a rapid granular mass flow over a DEM."""
import math

import numpy as np
from landlab import Component, RasterModelGrid

from ._validation import acute_angle as _angle
from .parameters import docstring_entries
from ._validation import as_number, positive as _positive, real_array, show, warn_if_radians, warn_if_small_cells
from .numerics.codes import FacePart
from .numerics.exchange import EXCHANGE_MODELS
from .numerics.solver import FlowSolver
from .numerics.state import any_momentum, checksum, fields_in_sync, momentum_energy, update_peaks, write_fields
from .numerics.terrain import bed_geometry
from .physics.earth_pressure import (
    STRESS_SOLVES,
    EARTH_PRESSURE_MODELS,
    check_k_bounds,
    largest_savage_hutter_k,
    largest_yield_criterion_k,
)
from .physics.friction import FRICTION_LAWS
from .physics.yield_criteria import YIELD_CRITERIA, upsilon_table
from .physics.yield_set import yield_set_table
from .progress import progress_bar
from .fields import (
    ARRIVAL_TIME, ERODIBLE_DEPTH, FLOW_DEPTH, MAX_FLOW_DEPTH, MAX_PRESSURE, MAX_SPEED, SLOPE_ANGLE,
    SPEED, TOPOGRAPHY, X_VELOCITY, Y_VELOCITY,
)

_CITE_AS = """@article{fei2016yield,
  author = {Fei, Jianbo and Chen, Jie and Jie, Yuxin and Zhang, Yangbo and Fu, Xudong},
  title = {A three-dimensional yield-criterion-based flow model for avalanches},
  journal = {Mechanics Research Communications},
  volume = {73},
  pages = {25--30},
  year = {2016},
  doi = {10.1016/j.mechrescom.2016.02.004}
}"""

_DEPTH = FLOW_DEPTH
_U = X_VELOCITY
_V = Y_VELOCITY
_ERODIBLE = ERODIBLE_DEPTH


#: Widest factor K_r by which a law whose K varies may depart from K = 1 to hold a cell at rest
#: (``numerics.rest.classify_motion``).  At rest a Coulomb material can take any lateral stress between its
#: active and passive values; the full range (K_p about 4.6 at phi = 35 deg) lets the deposit that a
#: stopping shock leaves freeze in steps (10 % of its height in the bend case of the tests), 1.5 keeps it
#: smooth (0.8 %) and still lets a wedge against a wall come to rest.
REST_K_RANGE = 1.5


def core_mask(grid):
    """Boolean node array: True at the grid's core nodes (the cells that carry mass)."""
    return grid.status_at_node == grid.BC_NODE_IS_CORE


class AvalancheFlow(Component):
    r"""Rapid granular mass flow (avalanche) over a DEM, after Fei et al. (2016).

    Advances the bed-normal flow thickness *h* and the depth-averaged,
    bed-parallel velocity of a dense granular flow over the terrain of a
    :class:`~landlab.RasterModelGrid`, with lateral earth pressure from a
    three-dimensional yield criterion and Coulomb basal friction.  The slope
    of the bed is drawn from ``topographic__elevation`` node by node, and
    recomputed whenever that field changes (for example by an erosion
    component run between calls).

    Every core node is a finite-volume cell.  Closed nodes are walls; open
    boundary nodes (fixed value or fixed gradient) let mass leave, and the
    volume that leaves is counted in :attr:`volume_out`.

    Besides the state, the component keeps peak fields (thickness, speed,
    dynamic pressure rho |u|^2) and the first-arrival time
    ``avalanche__arrival_time`` (s, NaN where the flow never came), all
    counted where the flow is at least ``peak_threshold`` thick.  The
    kernels work on the wet region plus a halo of three cells, so the cost
    follows the area the flow covers; they are compiled at install and
    run on OpenMP threads (``OMP_NUM_THREADS``), with results independent
    of the thread count.
    :mod:`landlab_avalanche.io` records runs and writes netCDF and GIS
    rasters; :mod:`landlab_avalanche.coupling` puts avalanches into
    landscape-evolution loops.

    Parameters
    ----------
    grid : RasterModelGrid
        The grid; its node spacing is horizontal (m).
    <keywords: landlab_avalanche.parameters.docstring_entries>

    Examples
    --------
    A 2 m thick block released on a 35 degree plane with delta = 25 degrees
    slides down at a = g (sin 35 - tan 25 cos 35) = 1.88 m/s2:

    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> from landlab_avalanche import AvalancheFlow
    >>> grid = RasterModelGrid((5, 40), xy_spacing=2.0)
    >>> grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    >>> z = grid.add_field("topographic__elevation", -np.tan(np.radians(35.0)) * grid.x_of_node, at="node")
    >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
    >>> h[grid.core_nodes] = 2.0
    >>> flow = AvalancheFlow(grid, basal_friction_angle=25.0, earth_pressure="hydrostatic")
    >>> flow.run_one_step(0.5)
    >>> flow.elapsed_time
    0.5
    >>> round(float(np.degrees(grid.at_node["topographic__slope_angle"][grid.core_nodes].mean())), 3)
    35.0

    The block is held between walls, so no mass is lost:

    >>> round(flow.volume / flow.initial_volume, 12)
    1.0

    Notes
    -----
    Numbers are numbers: every numeric parameter (and ``dt`` of
    :meth:`run_one_step`, ``max_time`` and ``kinetic_energy_fraction`` of
    :meth:`run_until_stopped`) takes an ``int``, a ``float`` or a NumPy
    number, and refuses a string (``density="2000"`` is a ValueError, not
    2000 kg/m3) and a bool.  A string is read only where a node field is
    accepted, as the field's name: ``basal_friction_angle``, the Voellmy and
    Pouliquen-Forterre coefficients and ``entrainment_coefficient``; a
    missing field is a ValueError naming the parameter and the field.

    Values that are legal but probably a mistake run, with a
    ``UserWarning`` naming the parameter and the value: an angle parameter
    (``internal_friction_angle``, ``basal_friction_angle``,
    ``pouliquen_delta1``, ``pouliquen_delta2``) below 2 deg, which looks like
    radians (every angle of (0, 90) deg written in radians lies below
    pi / 2 = 1.571; a field warns once, with how many core nodes are below
    and the smallest value), and a node spacing below 1 cm, which looks like
    a DEM in degrees (:func:`~landlab_avalanche.io.load_dem` warns too).

    Unknowns: h (bed-normal, m) and the bed-parallel velocity (m/s).  In
    bed-parallel coordinates x, y (z normal to the bed, g_z = g cos beta)::

        dh/dt  + d(hu)/dx + d(hv)/dy = 0
        d(hu)/dt + d(hu^2 + K_x g_z h^2 / 2)/dx + d(huv)/dy = g_x h - (tau_b / rho) u / |u|
        d(hv)/dt + d(huv)/dx + d(hv^2 + K_y g_z h^2 / 2)/dy = g_y h - (tau_b / rho) v / |u|

    with Coulomb friction tau_b = tan(delta) rho g_z h, applied so that it can
    stop the mass but never push it.  The earth-pressure laws are in
    :mod:`landlab_avalanche.physics.earth_pressure`, the yield criteria in
    :mod:`landlab_avalanche.physics.yield_criteria`, and the discretisation
    (horizontal-projection finite volumes carrying the bed metric, limited
    MUSCL reconstruction, central-upwind fluxes, SSP-RK2 with adaptive CFL
    sub-steps) in :mod:`landlab_avalanche.numerics.solver` and the kernels beside it.

    The velocity fields hold the components of the bed-parallel velocity
    vector along the grid's x and y axes; its vertical component follows from
    the bed slope, and ``avalanche__speed`` is the full magnitude.

    References
    ----------
    **Required Software Citation(s) Specific to this Component**

    Fei, J., Chen, J., Jie, Y., Zhang, Y., Fu, X. (2016). A three-dimensional
    yield-criterion-based flow model for avalanches. Mechanics Research
    Communications 73, 25-30. https://doi.org/10.1016/j.mechrescom.2016.02.004

    **Additional References**

    Savage, S. B., Hutter, K. (1989). The motion of a finite mass of granular
    material down a rough incline. J. Fluid Mech. 199, 177-215.

    Hutter, K., Siegel, M., Savage, S. B., Nohguchi, Y. (1993). Two-dimensional
    spreading of a granular avalanche down an inclined plane. Acta Mech. 100, 37-68.

    Gray, J. M. N. T., Wieland, M., Hutter, K. (1999). Gravity-driven free
    surface flow of granular avalanches over complex basal topography.
    Proc. R. Soc. A 455, 1841-1874.

    Jop, P., Forterre, Y., Pouliquen, O. (2006). A constitutive law for dense
    granular flows. Nature 441, 727-730.

    Mangeney, A., Heinrich, P., Roche, R. (2000). Analytical solution for
    testing debris avalanche numerical models. Pure Appl. Geophys. 157, 1081-1096.

    Kurganov, A., Petrova, G. (2007). A second-order well-balanced positivity
    preserving central-upwind scheme for the Saint-Venant system.
    Commun. Math. Sci. 5, 133-160.

    Matsuoka, H., Nakai, T. (1974). Stress-deformation and strength
    characteristics of soil under three different principal stresses.
    Proc. JSCE 232, 59-70.

    Lade, P. V., Duncan, J. M. (1975). Elastoplastic stress-strain theory for
    cohesionless soil. J. Geotech. Eng. Div. ASCE 101, 1037-1053.
    """

    # the keywords' entries come from the parameter table, written once there
    __doc__ = __doc__.replace("    <keywords: landlab_avalanche.parameters.docstring_entries>", docstring_entries())

    _name = "AvalancheFlow"

    _unit_agnostic = False

    _cite_as = _CITE_AS

    _info = {
        TOPOGRAPHY: {
            "dtype": float,
            "intent": "in",
            "optional": False,
            "units": "m",
            "mapping": "node",
            "doc": "Land surface topographic elevation",
        },
        _DEPTH: {
            "dtype": float,
            "intent": "inout",
            "optional": False,
            "units": "m",
            "mapping": "node",
            "doc": "Bed-normal thickness of the flowing mass (holds the release)",
        },
        _U: {
            "dtype": float,
            "intent": "inout",
            "optional": True,
            "units": "m/s",
            "mapping": "node",
            "doc": "Depth-averaged bed-parallel velocity, component along the grid's x axis",
        },
        _V: {
            "dtype": float,
            "intent": "inout",
            "optional": True,
            "units": "m/s",
            "mapping": "node",
            "doc": "Depth-averaged bed-parallel velocity, component along the grid's y axis",
        },
        _ERODIBLE: {
            "dtype": float,
            "intent": "inout",
            "optional": True,
            "units": "m",
            "mapping": "node",
            "doc": "Bed-normal thickness of erodible bed material that the flow can entrain",
        },
        SPEED: {
            "dtype": float,
            "intent": "out",
            "optional": False,
            "units": "m/s",
            "mapping": "node",
            "doc": "Magnitude of the depth-averaged bed-parallel velocity",
        },
        MAX_FLOW_DEPTH: {
            "dtype": float,
            "intent": "out",
            "optional": False,
            "units": "m",
            "mapping": "node",
            "doc": "Peak bed-normal flow thickness since the component was created or reset",
        },
        MAX_SPEED: {
            "dtype": float,
            "intent": "out",
            "optional": False,
            "units": "m/s",
            "mapping": "node",
            "doc": "Peak flow speed where the flow is at least peak_threshold thick, since creation or reset",
        },
        MAX_PRESSURE: {
            "dtype": float,
            "intent": "out",
            "optional": False,
            "units": "Pa",
            "mapping": "node",
            "doc": "Peak dynamic pressure rho |u|^2 where the flow is at least peak_threshold thick, since creation or reset",
        },
        ARRIVAL_TIME: {
            "dtype": float,
            "intent": "out",
            "optional": False,
            "units": "s",
            "mapping": "node",
            "doc": "Time of first arrival of flow at least peak_threshold thick, since creation or reset (NaN where never reached)",
        },
        SLOPE_ANGLE: {
            "dtype": float,
            "intent": "out",
            "optional": False,
            "units": "rad",
            "mapping": "node",
            "doc": "Inclination beta of the bed to the horizontal, drawn from the DEM",
        },
    }

    def __init__(
        self,
        grid,
        internal_friction_angle=35.0,
        basal_friction_angle=25.0,
        earth_pressure="yield_criterion",
        yield_criterion="matsuoka_nakai",
        density=2000.0,
        g=9.81,
        cfl=0.4,
        thin_layer=1e-6,
        strain_rate_regularization=1e-3,
        k_min=0.05,
        k_max=20.0,
        peak_threshold=0.01,
        basal_friction="coulomb",
        voellmy_mu=0.155,
        voellmy_xi=1000.0,
        yield_stress=0.0,
        pouliquen_delta1=20.9,
        pouliquen_delta2=32.76,
        pouliquen_beta=0.136,
        pouliquen_length=6.5e-4,
        curvature=False,
        entrainment_coefficient=0.0,
        cohesion=0.0,
        upsilon_max=0.95,
        stress_solve="implicit",
    ):
        # the constructor's keywords, kept for checkpoints (see landlab_avalanche.io.checkpoint)
        self._parameters = {k: v for k, v in locals().items() if k not in ("self", "grid", "__class__")}
        if not isinstance(grid, RasterModelGrid):
            raise ValueError(
                f"grid: AvalancheFlow works on a RasterModelGrid only (got {type(grid).__name__})"
            )
        super().__init__(grid)
        for name in (_U, _V, _ERODIBLE):
            if name not in grid.at_node:
                grid.add_zeros(name, at="node", units=self._info[name]["units"])
        self.initialize_output_fields()
        if ARRIVAL_TIME in grid.at_node:
            grid.at_node[ARRIVAL_TIME].fill(np.nan)

        self._shape = grid.shape
        self._dx = float(grid.dx)
        self._dy = float(grid.dy)
        warn_if_small_cells(self._dx, self._dy)
        self._phi = _angle("internal_friction_angle", internal_friction_angle)
        warn_if_radians("internal_friction_angle", self._phi)
        self._earth_pressure = self._choice("earth_pressure", earth_pressure, EARTH_PRESSURE_MODELS)
        self._cos2_phi = math.cos(math.radians(self._phi)) ** 2
        # laws whose K varies act through numerics.exchange.deviatoric_exchange (0: constant K, no exchange)
        self._exchange_model = EXCHANGE_MODELS.get(self._earth_pressure, 0)
        self._criterion = self._choice("yield_criterion", yield_criterion, YIELD_CRITERIA)
        self._density = _positive("density", density, "kg/m3")
        self._g = _positive("g", g, "m/s2")
        self.cfl = cfl
        self._thin_layer = _positive("thin_layer", thin_layer, "m")
        self._gamma0 = _positive("strain_rate_regularization", strain_rate_regularization, "1/s")
        self._k_min = _positive("k_min", k_min, "(-)")
        self._k_max = _positive("k_max", k_max, "(-)")
        check_k_bounds(self._k_min, self._k_max)
        self._peak_threshold = _positive("peak_threshold", peak_threshold, "m", allow_zero=True)
        self._upsilon = upsilon_table(self._phi, self._criterion)
        cohesion = _positive("cohesion", cohesion, "Pa", allow_zero=True)
        self._upsilon_max = as_number("upsilon_max", upsilon_max, "(-)")
        if not 0.0 < self._upsilon_max <= 1.0:
            raise ValueError(f"upsilon_max: must lie in (0, 1] (got {upsilon_max})")
        self._cohesion_length = 2.0 * cohesion / math.tan(math.radians(self._phi)) / (self._density * self._g)
        self._stress_solve = self._choice("stress_solve", stress_solve, STRESS_SOLVES)
        self._yield_table = None
        if self._earth_pressure == "yield_criterion" and self._stress_solve == "implicit":
            if cohesion > 0.0:
                raise ValueError(
                    f"cohesion: the implicit yield-set solve is cohesionless (got {show(cohesion)} Pa); "
                    "use stress_solve='capped' for a cohesive yield criterion"
                )
            self._yield_table = yield_set_table(self._criterion, self._phi, self._k_min, self._k_max)
            self._exchange_model = 0  # no capped exchange: the stress is solved

        self._elapsed = 0.0
        self._clock = 0.0  # time within the current call, sub-step by sub-step (s)
        self._n_substeps = 0
        self._volume_out = 0.0
        self._allocate()
        self._bc_code = None
        self._z_sum = None  # checksum of the DEM the geometry was derived from
        self.basal_friction_angle = basal_friction_angle
        self._friction_name = self._choice("basal_friction", basal_friction, tuple(FRICTION_LAWS))
        if not isinstance(curvature, (bool, np.bool_)):
            raise ValueError(f"curvature: must be True or False (got {show(curvature)})")
        self._curvature = 1.0 if curvature else 0.0
        self._set_friction_law(
            {
                "basal_friction_angle": basal_friction_angle,
                "voellmy_mu": voellmy_mu,
                "voellmy_xi": voellmy_xi,
                "yield_stress": yield_stress,
                "pouliquen_delta1": pouliquen_delta1,
                "pouliquen_delta2": pouliquen_delta2,
                "pouliquen_beta": pouliquen_beta,
                "pouliquen_length": pouliquen_length,
            }
        )
        self._entrainment = self._node_values(
            "entrainment_coefficient", entrainment_coefficient, "(-)", 0.0, np.inf, closed_lower=True
        ).reshape(self._shape)
        self._entrains = bool(np.any(self._entrainment > 0.0))
        if not self._entrains:
            self._entrainment = np.zeros((1, 1))  # not used: keep no array of it
        self._volume_entrained = 0.0
        self._configure_solver()
        self._read_fields(check=True)
        self._initial_volume = self.volume
        self._update_outputs()

    # ------------------------------------------------------------------ setup
    @staticmethod
    def _choice(name, value, allowed):
        if not isinstance(value, str) or value not in allowed:
            raise ValueError(f"{name}: unknown value {show(value)}; valid values are {', '.join(allowed)}")
        return value

    def _allocate(self):
        self._solver = FlowSolver(self._shape, self._dx, self._dy, self._g)
        self._mu = np.zeros(self._shape)
        self._stale = True  # the fields may differ from the state: read them at the next call

    def _configure_solver(self):
        """Hand the solver the parameters it steps with (at creation, and whenever one of them changes)."""
        s = self._solver
        s.cfl, s.thin_layer, s.curvature = self._cfl, self._thin_layer, self._curvature
        s.k_sup, s.k_rest = self._k_sup, (self._k_rest_lo, self._k_rest_hi)
        s.entrainment = self._entrainment if self._entrains else np.zeros((1, 1))
        s.exchange_model, s.upsilon = self._exchange_model, self._upsilon
        s.set_yield_set(self._yield_table)
        s.exchange_law = (
            self._exchange_model, self._gamma0, self._k_min, self._k_max, self._cohesion_length,
            self._upsilon_max, self._cos2_phi,
        )
        s.set_friction(self._law, self._P, self._mu)

    def _node2d(self, name):
        return self._grid.at_node[name].reshape(self._shape)

    def _refresh_boundaries(self):
        """Rebuild the node-status array when the grid's boundary conditions change."""
        code = self._grid.bc_set_code
        if code == self._bc_code:
            return False
        status = np.asarray(self._grid.status_at_node)
        if np.any(status == self._grid.BC_NODE_IS_LOOPED):
            raise ValueError(
                "grid: looped boundary nodes are not supported by AvalancheFlow; "
                "use closed (walls) or fixed-value/fixed-gradient (open) boundaries"
            )
        self._status = np.ascontiguousarray(status.reshape(self._shape), dtype=np.int8)
        self._solver.status = self._status
        self._bc_code = code
        return True

    def _refresh_terrain(self, force=False):
        """Recompute slope angles and metric when the DEM (or the boundaries) changed."""
        z = self._grid.at_node[TOPOGRAPHY]
        if z.dtype != np.float64:
            raise ValueError(
                f"topographic__elevation: must be float64 (got {z.dtype}); convert it with .astype(float)"
            )
        z_sum = checksum(z)
        if not force and self._z_sum is not None and z_sum == self._z_sum:
            return
        active = self._grid.status_at_node != self._grid.BC_NODE_IS_CLOSED
        if not np.all(np.isfinite(z[active])):
            bad = np.flatnonzero(~np.isfinite(z) & active)
            raise ValueError(
                f"topographic__elevation: must be finite at every node that is not closed "
                f"(found {z[bad[0]]} at node {bad[0]}; close nodata nodes first)"
            )
        geo = bed_geometry(z.reshape(self._shape), self._status, self._dx, self._dy)
        self._z_sum = z_sum
        c = np.ascontiguousarray
        curved = (c(geo["b_xx"]), c(geo["b_xy"]), c(geo["b_yy"])) if self._curvature else (None, None, None)
        # K = 1 in the pressure force (K = 0 without lateral pressure); a law whose K varies adds its
        # deviatoric part on the faces (numerics.exchange)
        self._solver.set_terrain(
            self._status, c(geo["b_x"]), c(geo["b_y"]), c(geo["cos_beta"]), *curved,
            pressure=0.0 if self._earth_pressure == "none" else 1.0,
        )
        self._grid.at_node[SLOPE_ANGLE][:] = geo["beta"].ravel()
        # the state is kept as volume per horizontal area: re-derive it from h
        self._stale = True

    # ------------------------------------------------------------- parameters
    @property
    def internal_friction_angle(self):
        """Internal friction angle phi (deg)."""
        return self._phi

    @property
    def earth_pressure(self):
        """Name of the earth-pressure law."""
        return self._earth_pressure

    @property
    def yield_criterion(self):
        """Name of the yield criterion giving upsilon."""
        return self._criterion

    @property
    def density(self):
        """Bulk density rho (kg/m3)."""
        return self._density

    @property
    def g(self):
        """Gravitational acceleration (m/s2)."""
        return self._g

    @property
    def thin_layer(self):
        """Thin-layer thickness h_min (m) below which the velocity is zero."""
        return self._thin_layer

    @property
    def cfl(self):
        """Courant number of the adaptive sub-steps (-), in (0, 0.5]."""
        return self._cfl

    @cfl.setter
    def cfl(self, value):
        value = as_number("cfl", value, "(-)")
        if not (math.isfinite(value) and 0.0 < value <= 0.5):
            raise ValueError(f"cfl: must lie in (0, 0.5] (got {value})")
        self._cfl = value
        if hasattr(self, "_solver"):
            self._solver.cfl = value

    @property
    def basal_friction_angle(self):
        """Basal friction angle delta at nodes (deg), a read-only copy."""
        out = np.degrees(np.arctan(self._mu.ravel()))
        out.flags.writeable = False
        return out

    @basal_friction_angle.setter
    def basal_friction_angle(self, value):
        delta = self._node_values("basal_friction_angle", value, "deg", 0.0, 90.0)
        if self._earth_pressure == "savage_hutter" and delta.max() > self._phi:
            raise ValueError(
                "basal_friction_angle: earth_pressure='savage_hutter' needs delta <= phi "
                f"(delta up to {delta.max()} deg > internal_friction_angle {self._phi} deg)"
            )
        self._mu[:] = np.tan(np.radians(delta)).reshape(self._shape)
        if getattr(self, "_friction_name", None) == "coulomb":
            self._P[0] = self._mu
        if self._earth_pressure == "savage_hutter" or not hasattr(self, "_k_sup"):  # only S-H's depends on delta
            self._k_sup = self._largest_k()
            # at rest a law whose K varies may hold the mass with K in [1 / K_r, K_r] (numerics.rest.classify_motion)
            varies = self._exchange_model or self._yield_table is not None
            k_rest = min(self._k_sup, REST_K_RANGE) if varies else 1.0
            self._k_rest_lo, self._k_rest_hi = (1.0 / k_rest, k_rest) if self._k_sup > 0.0 else (0.0, 0.0)
        if hasattr(self, "_law"):
            self._configure_solver()

    def _largest_k(self):
        """Largest K the earth-pressure law can reach (-): it sets the pressure wave speed of the time step."""
        if self._earth_pressure == "yield_criterion":
            cohesive = self._cohesion_length > 0.0
            return largest_yield_criterion_k(
                self._upsilon, self._k_min, self._k_max, self._upsilon_max if cohesive else None
            )
        if self._earth_pressure == "savage_hutter":
            return largest_savage_hutter_k(self._cos2_phi, self._mu)
        return 1.0 if self._earth_pressure == "hydrostatic" else 0.0

    def _node_values(self, name, value, units, lower, upper, closed_lower=False):
        """One value per node of a parameter given as a number, a node array or a field name.

        A string is the name of a node field, never a number; an array must
        hold numbers (not strings or bools).  Values at core nodes must be
        finite and lie in (lower, upper) ([lower, upper) with
        ``closed_lower``); other nodes take a harmless in-range value.  Angles
        (``units`` "deg") below a few degrees are taken, with a warning
        (:func:`~landlab_avalanche._validation.warn_if_radians`).
        """
        allowed = f"a number in {units}, an array of one number per node or the name of a node field"
        scalar = False
        if isinstance(value, str):
            if value not in self._grid.at_node:
                try:
                    float(value)
                    hint = f"; give a number as a number ({value}), not as a string: a string names a node field"
                except ValueError:
                    hint = f"; the grid's node fields are {', '.join(sorted(self._grid.at_node))}"
                raise ValueError(f"{name}: no node field named {value!r}{hint}")
            values = np.asarray(self._grid.at_node[value])
            if values.dtype.kind not in "iuf":
                raise ValueError(f"{name}: node field {value!r} must hold numbers in {units} (dtype {values.dtype})")
            values = values.astype(float)
        else:
            try:
                scalar = np.ndim(value) == 0
            except ValueError:  # a ragged list: real_array names it
                scalar = False
            if scalar:
                values = np.full(self._grid.number_of_nodes, as_number(name, value, units))
            else:
                values = real_array(name, value, units, allowed=allowed)
        if values.shape != (self._grid.number_of_nodes,):
            raise ValueError(
                f"{name}: expected a scalar or one value per node "
                f"({self._grid.number_of_nodes}), got shape {np.shape(value)}"
            )
        self._refresh_boundaries()
        core = core_mask(self._grid)
        v = values[core]
        low_ok = (v >= lower) if closed_lower else (v > lower)
        if v.size and not (np.all(np.isfinite(v)) and np.all(low_ok) and np.all(v < upper)):
            bound = "[" if closed_lower else "("
            raise ValueError(
                f"{name}: must lie in {bound}{lower}, {upper}) {units} at core nodes "
                f"(got values from {v.min()} to {v.max()})"
            )
        if units == "deg":
            warn_if_radians(name, v[0] if scalar and v.size else v)
        fill = v.min() if v.size else (lower + 1.0 if np.isinf(upper) else 0.5 * (lower + upper))
        return np.where(core, values, fill)

    def _set_friction_law(self, values):
        """Compile-time law and the stack of its coefficients at nodes (see physics.friction)."""
        self._law, coefficients = FRICTION_LAWS[self._friction_name]
        if self._friction_name == "coulomb":  # its one coefficient is tan(delta) itself: share the array
            self._P = self._mu[np.newaxis]
            return
        self._P = np.zeros((max(len(coefficients), 1),) + self._shape)
        for k, (name, units, lower, upper, transform) in enumerate(coefficients):
            if name == "basal_friction_angle":
                self._P[k] = self._mu
                continue
            closed = name == "yield_stress"
            v = self._node_values(name, values[name], units, 0.0 if closed else lower, upper, closed_lower=closed)
            if transform == "tan":
                v = np.tan(np.radians(v))
            elif transform == "per_density":
                v = v / self._density
            self._P[k] = v.reshape(self._shape)
        if self._friction_name == "pouliquen_forterre" and np.any(self._P[1] < self._P[0]):
            raise ValueError("pouliquen_delta2: must not be smaller than pouliquen_delta1")

    @property
    def basal_friction(self):
        """Name of the basal friction law."""
        return self._friction_name

    @property
    def curvature(self):
        """Whether the centrifugal load of bed curvature enters the friction."""
        return bool(self._curvature)

    # ------------------------------------------------------------- state sync
    def _read_fields(self, check=False):
        """Load the state from the fields if a user (or another component) changed them."""
        changed_bc = self._refresh_boundaries()
        self._refresh_terrain(force=changed_bc)
        self._take_outputs()
        h = self._grid.at_node[_DEPTH]
        u = self._grid.at_node[_U]
        v = self._grid.at_node[_V]
        erodible = self._grid.at_node[_ERODIBLE]
        if erodible.dtype != np.float64 or not np.all(np.isfinite(erodible)) or np.any(erodible < 0.0):
            raise ValueError(f"{_ERODIBLE}: must be float64, finite and >= 0 m everywhere")
        if (
            not check
            and not self._stale
            and fields_in_sync(
                h.reshape(self._shape), u.reshape(self._shape), v.reshape(self._shape),
                self._solver.U, self._solver.T,
            )
        ):
            return
        for name, values in ((_DEPTH, h), (_U, u), (_V, v)):
            if values.dtype != np.float64:
                raise ValueError(f"{name}: must be float64 (got {values.dtype})")
            if not np.all(np.isfinite(values)):
                bad = np.flatnonzero(~np.isfinite(values))[0]
                raise ValueError(f"{name}: must be finite everywhere (found {values[bad]} at node {bad})")
        if np.any(h < 0.0):
            bad = np.flatnonzero(h < 0.0)[0]
            raise ValueError(f"{_DEPTH}: must be >= 0 m (found {h[bad]} at node {bad})")
        core = core_mask(self._grid)
        if np.any(h[~core] > 0.0):
            bad = np.flatnonzero((h > 0.0) & ~core)[0]
            raise ValueError(
                f"{_DEPTH}: must be 0 at boundary nodes, which are not part of the flow domain "
                f"(found {h[bad]} m at node {bad}); put the release on core nodes"
            )
        moving_dry = (h == 0.0) & ((u != 0.0) | (v != 0.0))
        if np.any(moving_dry):
            bad = np.flatnonzero(moving_dry)[0]
            raise ValueError(
                f"{_U}, {_V}: velocity given where there is no mass "
                f"(node {bad} has u={u[bad]}, v={v[bad]} m/s but {_DEPTH} = 0)"
            )
        H = h.reshape(self._shape) / self._solver.cos_beta
        before = self._held_volume()
        self._solver.load(H, H * u.reshape(self._shape), H * v.reshape(self._shape))
        self._credit_volume(before)

    def _held_volume(self):
        """Volume of the state (m3): sum of H x cell area (H is 0 off the core nodes)."""
        return float(np.sum(self._solver.H)) * self._dx * self._dy

    def _credit_volume(self, before):
        """Book the volume the fields brought in (or took out) since the last state, ``before`` (m3)."""
        self._initial_volume = getattr(self, "_initial_volume", 0.0) + (self._held_volume() - before)

    def _write_fields(self, state=True):
        """Write h, u, v from the state (unless ``state`` is False) and the speed derived from them."""
        write_fields(
            self._solver.U, self._solver.T, self._node2d(_DEPTH), self._node2d(_U), self._node2d(_V),
            self._node2d(SPEED), state,
        )
        self._stale = False

    def _take_outputs(self):
        """The peak fields and the erodible depth as (rows, cols) views, for the sub-steps of one call.

        Taken at the start of every call (a user may have replaced a field
        since), so that a sub-step does not look the fields up on the grid.
        """
        self._peak_views = tuple(self._node2d(name) for name in (MAX_FLOW_DEPTH, MAX_SPEED, MAX_PRESSURE, ARRIVAL_TIME))
        self._erodible_view = self._node2d(_ERODIBLE) if self._entrains else None

    def _update_outputs(self):
        """Outputs at creation: the inputs are left exactly as given, only derived fields are written."""
        self._write_fields(state=False)
        self._take_outputs()
        self._update_peaks()

    def _update_peaks(self):
        update_peaks(
            self._solver.U, self._solver.T, self._status, self._density, self._peak_threshold, self._clock,
            *self._peak_views, self._solver.box, self._solver.spans,
        )

    def reset_peaks(self):
        """Set the peak fields (max depth, speed, pressure) back to zero and the arrival times to NaN."""
        for name in (MAX_FLOW_DEPTH, MAX_SPEED, MAX_PRESSURE):
            self._grid.at_node[name].fill(0.0)
        self._grid.at_node[ARRIVAL_TIME].fill(np.nan)

    # ------------------------------------------------------------- numerics
    def calc_time_step(self):
        """Largest stable time step (s) of the current state from the CFL condition.

        Returns ``inf`` when nothing is wet or nothing can move.

        Examples
        --------
        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((3, 3), xy_spacing=1.0)
        >>> _ = grid.add_zeros("topographic__elevation", at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[4] = 1.0
        >>> flow = AvalancheFlow(grid, earth_pressure="hydrostatic", cfl=0.5)
        >>> round(flow.calc_time_step(), 6)  # 0.5 / (2 sqrt(g h) / dx)
        0.079819
        """
        self._read_fields()
        return self._solver.calc_time_step()

    def _substep(self, max_dt):
        """One sub-step of the solver, at most ``max_dt`` seconds, and its bookkeeping; returns the step taken (s)."""
        dt, out, taken = self._solver.substep(max_dt, self._erodible_view)
        if out is None:  # nothing to move: time passes
            self._clock += max_dt
            return max_dt
        self._volume_entrained += taken
        self._volume_out += out
        self._n_substeps += 1
        self._clock += dt
        self._update_peaks()
        return dt

    def run_one_step(self, dt):
        """Advance the flow by exactly ``dt`` seconds in adaptive CFL sub-steps.

        Parameters
        ----------
        dt : float
            Duration (s), finite and > 0.
        """
        dt = _positive("dt", dt, "s")
        self._read_fields()
        remaining = dt
        while remaining > 0.0:
            taken = self._substep(remaining)
            remaining = remaining - taken if taken < remaining else 0.0
        self._elapsed += dt
        self._clock = self._elapsed
        self._write_fields()

    def run_until_stopped(self, max_time, kinetic_energy_fraction=0.0, progress=False):
        """Run until the flow has stopped, or for at most ``max_time`` seconds.

        The flow has stopped when every velocity is exactly zero, or when the
        kinetic energy has fallen below ``kinetic_energy_fraction`` times its
        peak during this call (checked after every sub-step;
        :class:`~landlab_avalanche.stop_rule.StopRule`). Which of them ended
        the run, or that ``max_time`` did, is kept in :attr:`stop_reason`.

        Parameters
        ----------
        max_time : float
            Longest duration to run (s), finite and > 0.
        kinetic_energy_fraction : float, optional
            Fraction (-) in [0, 1) of the peak kinetic energy below which the
            flow counts as stopped; 0 (default) waits for a true stop.
            AvaFrame's default is 0.01.
        progress : bool or text stream, optional
            Show the progress (:class:`~landlab_avalanche.progress.Progress`:
            model time, wall time, volume and kinetic energy) on standard
            error (True) or on the text stream given: a rich progress bar
            in a terminal, a plain line every 10 % of ``max_time`` or 30 s
            of wall time elsewhere. False (default) prints nothing.

        Returns
        -------
        float
            The duration run in this call (s).

        Examples
        --------
        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((5, 5), xy_spacing=1.0)
        >>> _ = grid.add_zeros("topographic__elevation", at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[12] = 0.5  # a column on flat ground collapses and stops
        >>> flow = AvalancheFlow(grid, basal_friction_angle=30.0)
        >>> t = flow.run_until_stopped(60.0)
        >>> 0.0 < t < 60.0, float(np.abs(grid.at_node["avalanche__speed"]).max()), flow.stop_reason
        (True, 0.0, 'stopped')
        """
        from .stop_rule import StopRule

        max_time = _positive("max_time", max_time, "s")
        rule = StopRule(kinetic_energy_fraction)
        return self._run_until(max_time, rule, progress)

    def _run_until(self, max_time, rule, progress=False):
        """Run for at most ``max_time`` s until ``rule`` (a StopRule) ends the run; sets :attr:`stop_reason`.

        The rule's peak kinetic energy lasts across calls: a recording runs
        one rule through several calls.
        """
        self._read_fields()
        if not rule.begun:
            rule.begin(self._kinetic_energy)
        run = 0.0
        reason = "max_time"
        # progress: False, True, a stream, or the Progress of a caller (a Recorder), which closes it
        bar = progress_bar(progress, max_time, lambda: (self.volume, self._kinetic_energy()), self._elapsed)
        finished = False
        try:
            while run < max_time:
                taken = self._substep(max_time - run)
                run = run + taken if taken < max_time - run else max_time
                if bar is not None:
                    bar.update(self._elapsed + run)
                # the energy test costs a pass over the wet region: the rule asks for it only when needed
                ended = rule.reason(any_momentum(self._solver.U, self._solver.box, self._solver.spans),
                                    self._kinetic_energy)
                if ended is not None:
                    reason = ended
                    break
            finished = True
        finally:
            if bar is not None and bar is not progress:
                bar.close(f"ended: {reason}" if finished else None)
        self._elapsed += run
        self._clock = self._elapsed
        self._stop_reason = reason
        self._write_fields()
        return run

    _stop_reason = None

    @property
    def stop_reason(self):
        """Why the last :meth:`run_until_stopped` ended (None before the first).

        ``"stopped"``: every velocity was exactly zero; ``"kinetic_energy"``:
        the kinetic energy fell below ``kinetic_energy_fraction`` times its
        peak; ``"max_time"``: ``max_time`` was reached first; ``"interrupted"``:
        the stop rule's ``interrupt`` asked to stop (a recording's run, on a signal).
        """
        return self._stop_reason

    # ------------------------------------------------------------- diagnostics
    @property
    def elapsed_time(self):
        """Time simulated since the component was created (s)."""
        return self._elapsed

    @property
    def number_of_substeps(self):
        """Number of adaptive sub-steps taken so far."""
        return self._n_substeps

    @property
    def volume(self):
        """Volume of flowing and deposited mass in the domain, sum of h x bed area (m3)."""
        return float(np.sum(self._solver.H[self._status == 0])) * self._dx * self._dy

    @property
    def initial_volume(self):
        """Volume put into the domain (m3): at creation, and by every change made to the fields since.

        When the component finds that ``avalanche__flow_depth`` (or the
        velocities, or the terrain under standing mass) changed between two
        calls, it takes the new state and adds the volume that came with it
        (negative if mass was taken away): a second release, mass put in by
        :class:`~landlab_avalanche.coupling.AvalancheRelease`, a deposit
        turned into terrain by :class:`~landlab_avalanche.coupling.AvalancheDeposition`.
        A terrain change keeps the bed-normal thickness, so the volume
        ``h x bed area`` of standing mass follows its new slope, and that
        change is booked here too. Hence at every moment

            ``volume + volume_out == initial_volume + volume_entrained``

        to round-off, across releases.

        Examples
        --------
        A block at rest on flat ground between walls, then a second one put
        next to it:

        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((6, 6), xy_spacing=2.0)
        >>> grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
        >>> _ = grid.add_zeros("topographic__elevation", at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[14] = 0.5
        >>> flow = AvalancheFlow(grid, basal_friction_angle=30.0)
        >>> flow.initial_volume  # 0.5 m on 4 m2
        2.0
        >>> _ = flow.run_until_stopped(30.0)
        >>> h[21] += 1.0  # the second release
        >>> flow.run_one_step(1.0)
        >>> flow.initial_volume, round(flow.volume, 12)
        (6.0, 6.0)
        """
        return self._initial_volume

    @property
    def volume_entrained(self):
        """Volume taken up from the erodible bed layer since creation (m3).

        ``volume + volume_out == initial_volume + volume_entrained`` to round-off.
        """
        return self._volume_entrained

    @property
    def volume_out(self):
        """Volume that has left the domain through open boundary nodes (m3)."""
        return self._volume_out

    @property
    def centre_of_mass(self):
        """(x, y, z) of the mass in the domain (m): x, y and the bed elevation z weighted by volume.

        Each cell weighs its volume, h / cos(beta) x dx dy (the volume per
        horizontal area H times the cell's map area); NaN when the domain
        holds no mass. The :class:`~landlab_avalanche.io.Recorder`'s mass log,
        :func:`~landlab_avalanche.runout.runout` and the built-in example all
        take this one. Like :attr:`volume`, it is the state of the last call.
        """
        H = self._solver.H.ravel()
        wet = H > 0.0  # closed nodata nodes may hold NaN elevations: only wet (core) cells count
        total = float(H[wet].sum())
        if total <= 0.0:
            return (math.nan, math.nan, math.nan)
        z = self._grid.at_node[TOPOGRAPHY]
        return tuple(float(np.dot(H[wet], q[wet]) / total) for q in (self._grid.x_of_node, self._grid.y_of_node, z))

    @property
    def flowing_volume(self):
        """Volume of the mass that is moving, in cells with a nonzero velocity (m3)."""
        moving = (self._status == 0) & ((self._solver.QX != 0.0) | (self._solver.QY != 0.0))
        return float(np.sum(self._solver.H[moving])) * self._dx * self._dy

    # ------------------------------------------------------------- checkpoints
    _STATE_ARRAYS = ("_H", "_QX", "_QY", "_P", "_mu", "_entrainment", "_stress_x", "_stress_y")

    def _state_arrays(self):
        """The arrays of :attr:`_STATE_ARRAYS` (the state is the solver's), by name.

        With the implicit stress solve the faces' stress tensors are part of
        the state (the warm start of the next solve: a restart without them
        would not repeat the run bit for bit); otherwise they are placeholders.
        """
        s = self._solver
        own = {"_H": s.H, "_QX": s.QX, "_QY": s.QY}
        if s.plastic_work is not None:
            # the stress and where the face's yield-set searches start (codes.FacePart S_XX .. HINT)
            kept = FacePart.HINT + 1
            own["_stress_x"], own["_stress_y"] = s.plastic_work[2][:kept], s.plastic_work[3][:kept]
        else:
            own["_stress_x"], own["_stress_y"] = np.zeros((1, 1, 1)), np.zeros((1, 1, 1))
        return {name: own[name] if name in own else getattr(self, name) for name in self._STATE_ARRAYS}
    _STATE_SCALARS = (
        "_elapsed", "_clock", "_n_substeps", "_volume_out", "_volume_entrained", "_initial_volume", "_cfl",
    )

    def _state(self):
        """Everything a restart needs beyond the grid's fields: (keywords, arrays, scalars, fields in sync)."""
        fields = self._grid.at_node
        in_sync = not self._stale and fields_in_sync(
            *(fields[name].reshape(self._shape) for name in (_DEPTH, _U, _V)), self._solver.U, self._solver.T
        )
        arrays = {name: array.copy() for name, array in self._state_arrays().items()}
        scalars = {name: getattr(self, name) for name in self._STATE_SCALARS}
        return dict(self._parameters), arrays, scalars, in_sync

    def _restore_state(self, arrays, scalars, in_sync):
        """Put back what :meth:`_state` returned, on a component built with the same keywords and fields."""
        targets = self._state_arrays()
        for name, values in arrays.items():
            target = targets[name]
            if target.shape != values.shape:
                raise ValueError(f"checkpoint: {name.lstrip('_')} has shape {values.shape}, expected {target.shape}")
            target[...] = values
        for name, value in scalars.items():
            setattr(self, name, type(getattr(self, name))(value))
        self._entrains = bool(np.any(self._entrainment > 0.0))
        self._configure_solver()
        self._solver.load(self._solver.H.copy(), self._solver.QX.copy(), self._solver.QY.copy())
        self._stale = not in_sync

    def _kinetic_energy(self):
        energy = momentum_energy(self._solver.U, self._solver.T, self._status, self._solver.box, self._solver.spans)
        return 0.5 * self._density * energy * self._dx * self._dy

    @property
    def kinetic_energy(self):
        """Kinetic energy of the flow, sum of rho h |u|^2 / 2 x bed area (J)."""
        return self._kinetic_energy()

    @property
    def slope_angle_x(self):
        """Angle zeta of the bed-parallel x axis to the horizontal at nodes (rad), positive downhill."""
        return np.arcsin(-self._solver.b_x / np.sqrt(1.0 + self._solver.b_x**2)).ravel()

    @property
    def slope_angle_y(self):
        """Angle theta of the bed-parallel y axis to the horizontal at nodes (rad), positive downhill."""
        return np.arcsin(-self._solver.b_y * self._solver.cos_beta / np.sqrt(1.0 + self._solver.b_x**2)).ravel()
