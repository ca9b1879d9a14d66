"""AvalancheFlow: the Landlab component that advances a rapid granular mass flow over a DEM.

The component is the Landlab glue: its fields (``_info``), its constructor,
its properties, :meth:`~AvalancheFlow.run_one_step` and the keeping of the
fields and the solver in step.  The parameters are described and checked
by :mod:`landlab_avalanche.parameters`, what it is given is turned into
values at nodes by :mod:`landlab_avalanche._inputs`, the scheme is
:mod:`landlab_avalanche.numerics.solver`; three mixins hold the rest of its
public methods beside the code they use: the runs a stop rule may end
(:class:`~landlab_avalanche.stop_rule.RunMethods`), what the state holds
(:class:`~landlab_avalanche.diagnostics.Diagnostics`: volumes, energy) and
the saved state (:class:`~landlab_avalanche.saved_state.SavedState`).
"""
import math

import numpy as np
from landlab import Component, RasterModelGrid

from . import diagnostics
from .diagnostics import Diagnostics
from .barriers import DamMethods
from .secondary import SecondaryReleaseMethods, SecondaryReleases
from .saved_state import STATE_ARRAYS, STATE_SCALARS, SavedState  # noqa: F401 (STATE_*: also offered here)
from ._inputs import (  # noqa: F401 (REST_K_RANGE and core_mask: the names this module has always offered)
    REST_K_RANGE, basal_friction_tangent, check_erodible_depth, check_flow_fields, check_topography_finite,
    checked_status, checked_topography, core_mask, entrainment_at_nodes, friction_coefficients, largest_k,
    node_values, rest_k_range, yield_set,
)
from .parameters import check, docstring_entries, given
from ._validation import positive as _positive, warn_if_radians, warn_if_small_cells
from .numerics.exchange import EXCHANGE_MODELS
from .numerics.solver import FlowSolver
from .numerics.state import checksum, fields_in_sync, update_peaks, write_fields
from .numerics.terrain import bed_geometry
from .physics.earth_pressure import check_k_bounds
from .physics.yield_criteria import upsilon_table
from .stop_rule import RunMethods
from .fields import (
    ARRIVAL_TIME, DETRAINED_DEPTH, ERODIBLE_DEPTH, FLOW_DEPTH, MAX_FLOW_DEPTH, MAX_PRESSURE, MAX_SPEED, SLOPE_ANGLE,
    SPEED, TOPOGRAPHY, X_VELOCITY, Y_VELOCITY, node_field,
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

class AvalancheFlow(RunMethods, SecondaryReleaseMethods, DamMethods, Diagnostics, SavedState, Component):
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
    dynamic pressure ``rho |u|^2``) and the first-arrival time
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
        TOPOGRAPHY: node_field("in", "m", "Land surface topographic elevation"),
        _DEPTH: node_field("inout", "m", "Bed-normal thickness of the flowing mass (holds the release)"),
        _U: node_field(
            "inout", "m/s", "Depth-averaged bed-parallel velocity, component along the grid's x axis", optional=True
        ),
        _V: node_field(
            "inout", "m/s", "Depth-averaged bed-parallel velocity, component along the grid's y axis", optional=True
        ),
        _ERODIBLE: node_field(
            "inout", "m", "Bed-normal thickness of erodible bed material that the flow can entrain", optional=True
        ),
        SPEED: node_field("out", "m/s", "Magnitude of the depth-averaged bed-parallel velocity"),
        MAX_FLOW_DEPTH: node_field(
            "out", "m", "Peak bed-normal flow thickness since the component was created or reset"
        ),
        MAX_SPEED: node_field(
            "out", "m/s", "Peak flow speed where the flow is at least peak_threshold thick, since creation or reset"
        ),
        MAX_PRESSURE: node_field(
            "out", "Pa", "Peak dynamic pressure rho |u|^2 where the flow is at least peak_threshold thick, since creation or reset"
        ),
        ARRIVAL_TIME: node_field(
            "out", "s", "Time of first arrival of flow at least peak_threshold thick, since creation or reset (NaN where never reached)"
        ),
        SLOPE_ANGLE: node_field("out", "rad", "Inclination beta of the bed to the horizontal, drawn from the DEM"),
        DETRAINED_DEPTH: node_field(
            "out", "m", "Bed-normal thickness of the snow that resistance areas detrained from the flow (deposit)"
        ),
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
        resistance_coefficient=0.0,
        detrainment_rate=0.0,
        detrainment_max_speed=6.0,
        detrainment_max_thickness=0.6,
    ):
        # the constructor's keywords, kept for checkpoints (see save_state)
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

        # the material and the scheme, one number each
        self._shape = grid.shape
        self._dx = float(grid.dx)
        self._dy = float(grid.dy)
        warn_if_small_cells(self._dx, self._dy)
        self._phi = check("internal_friction_angle", internal_friction_angle)
        warn_if_radians("internal_friction_angle", self._phi)
        self._earth_pressure = check("earth_pressure", earth_pressure)
        self._cos2_phi = math.cos(math.radians(self._phi)) ** 2
        self._criterion = check("yield_criterion", yield_criterion)
        self._density = check("density", density)
        self._g = check("g", g)
        self._solver = FlowSolver(self._shape, self._dx, self._dy, self._g)
        self.cfl = cfl
        self._thin_layer = check("thin_layer", thin_layer)
        self._gamma0 = check("strain_rate_regularization", strain_rate_regularization)
        self._k_min, self._k_max = check("k_min", k_min), check("k_max", k_max)
        check_k_bounds(self._k_min, self._k_max)
        self._peak_threshold = check("peak_threshold", peak_threshold)
        self._upsilon = upsilon_table(self._phi, self._criterion)
        cohesion = check("cohesion", cohesion)
        self._upsilon_max = check("upsilon_max", upsilon_max)
        self._cohesion_length = 2.0 * cohesion / math.tan(math.radians(self._phi)) / (self._density * self._g)
        self._stress_solve = check("stress_solve", stress_solve)
        self._yield_table = yield_set(
            self._earth_pressure, self._stress_solve, self._criterion, self._phi, self._k_min, self._k_max, cohesion
        )
        # laws whose K varies act through numerics.exchange.deviatoric_exchange (0: constant K, or the stress solved)
        self._exchange_model = 0 if self._yield_table is not None else EXCHANGE_MODELS.get(self._earth_pressure, 0)

        # the grid's boundaries (looped ones are refused here), then the parameters at nodes
        self._bc_code = None
        self._refresh_boundaries()
        self._mu = basal_friction_tangent(grid, basal_friction_angle, self._earth_pressure, self._phi)
        self._set_largest_k()
        self._friction_name = check("basal_friction", basal_friction)
        self._curvature = 1.0 if check("curvature", curvature) else 0.0
        coefficients = {
            "voellmy_mu": voellmy_mu, "voellmy_xi": voellmy_xi, "yield_stress": yield_stress,
            "pouliquen_delta1": pouliquen_delta1, "pouliquen_delta2": pouliquen_delta2,
            "pouliquen_beta": pouliquen_beta, "pouliquen_length": pouliquen_length,
        }
        resistance = node_values(grid, "resistance_coefficient", resistance_coefficient).reshape(self._shape)
        self._law, self._P = friction_coefficients(
            grid, self._friction_name, self._mu, coefficients, self._density, resistance
        )
        self._entrainment, self._entrains = entrainment_at_nodes(grid, entrainment_coefficient)
        self._resistance = np.ascontiguousarray(resistance)
        self._detrainment = tuple(check(name, value) for name, value in (
            ("detrainment_rate", detrainment_rate), ("detrainment_max_speed", detrainment_max_speed),
            ("detrainment_max_thickness", detrainment_max_thickness)))
        self._detrains = self._detrainment[0] > 0.0 and bool(np.any(resistance > 0.0))

        # the state: the solver takes the parameters, then the fields
        self._elapsed = 0.0
        self._clock = 0.0  # time within the current call, sub-step by sub-step (s)
        self._n_substeps = 0
        self._volume_out = 0.0
        self._volume_entrained = 0.0
        self._volume_detrained = 0.0
        self._initial_volume = 0.0
        self._stop_reason = None
        self._secondary = SecondaryReleases()
        self._dams, self._dam_faces = [], []  # the dams (barriers.Dam) and their crossed faces (DamMethods.add_dam)
        self._z_sum = None  # checksum of the DEM the geometry was derived from
        self._stale = True  # the fields may differ from the state: read them at the next call
        self._configure_solver()
        self._read_fields(check=True)
        self._initial_volume = self.volume
        self._update_outputs()

    # ------------------------------------------------------------------ setup
    def _set_largest_k(self):
        """K_sup, the largest K of the law (it bounds the time step), and the range of K that holds a cell at rest."""
        cohesive = self._cohesion_length > 0.0
        self._k_sup = largest_k(
            self._earth_pressure, self._upsilon, self._k_min, self._k_max,
            self._upsilon_max if cohesive else None, self._cos2_phi, self._mu,
        )
        varies = self._exchange_model or self._yield_table is not None
        self._k_rest_lo, self._k_rest_hi = rest_k_range(self._k_sup, varies)

    def _configure_solver(self):
        """Hand the solver the parameters it steps with (at creation, and whenever one of them changes)."""
        s = self._solver
        s.cfl, s.thin_layer, s.curvature = self._cfl, self._thin_layer, self._curvature
        s.k_sup, s.k_rest = self._k_sup, (self._k_rest_lo, self._k_rest_hi)
        s.entrainment = self._entrainment if self._entrains else np.zeros((1, 1))
        s.resistance, s.detrainment = self._resistance, self._detrainment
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
        status = checked_status(self._grid)
        self._status = np.ascontiguousarray(status.reshape(self._shape), dtype=np.int8)
        self._solver.status = self._status
        self._bc_code = code
        return True

    def _refresh_terrain(self, force=False):
        """Recompute slope angles and metric when the DEM (or the boundaries) changed."""
        z = checked_topography(self._grid)
        z_sum = checksum(z)
        if not force and self._z_sum is not None and z_sum == self._z_sum:
            return
        check_topography_finite(self._grid, z)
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
        self._place_dams()  # their crests stand on the bed
        # the state is kept as volume per horizontal area: re-derive it from h
        self._stale = True

    # ------------------------------------------------------------- parameters
    # the parameters as given (their units and meaning: landlab_avalanche.parameters)
    internal_friction_angle = given("internal_friction_angle", "_phi")
    earth_pressure = given("earth_pressure", "_earth_pressure")
    yield_criterion = given("yield_criterion", "_criterion")
    density = given("density", "_density")
    g = given("g", "_g")
    thin_layer = given("thin_layer", "_thin_layer")
    basal_friction = given("basal_friction", "_friction_name")
    curvature = given("curvature", "_curvature", bool)

    @property
    def cfl(self):
        """Courant number of the adaptive sub-steps (-), in (0, 0.5]."""
        return self._cfl

    @cfl.setter
    def cfl(self, value):
        self._cfl = self._solver.cfl = check("cfl", value)

    @property
    def basal_friction_angle(self):
        """Basal friction angle delta at nodes (deg), a read-only copy."""
        out = np.degrees(np.arctan(self._mu.ravel()))
        out.flags.writeable = False
        return out

    @basal_friction_angle.setter
    def basal_friction_angle(self, value):
        self._mu[:] = basal_friction_tangent(self._grid, value, self._earth_pressure, self._phi)
        if self._friction_name == "coulomb":  # P holds a copy of tan(delta) where a drag plane follows it
            self._P[0] = self._mu
        if self._earth_pressure == "savage_hutter":  # only Savage-Hutter's largest K depends on delta
            self._set_largest_k()
        self._configure_solver()

    @property
    def entrains(self):
        """Whether the flow entrains bed material: True if ``entrainment_coefficient`` is > 0 at some node.

        Only then does it erode ``avalanche__erodible_depth`` (and a
        :class:`~landlab_avalanche.io.Recorder` write that field).

        Examples
        --------
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((4, 4))
        >>> _ = grid.add_zeros("topographic__elevation", at="node")
        >>> _ = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> AvalancheFlow(grid).entrains, AvalancheFlow(grid, entrainment_coefficient=0.01).entrains
        (False, True)
        """
        return self._entrains

    @property
    def detrains(self):
        """Whether resistance areas detrain slow, thin flow: ``detrainment_rate`` > 0 and ``resistance_coefficient`` > 0 somewhere.

        Only then does the flow leave snow in ``avalanche__detrained_depth``
        (bed-normal thickness, m; a deposit, counted in
        :attr:`volume_detrained`), where it moves no faster than
        ``detrainment_max_speed`` and is no thicker than
        ``detrainment_max_thickness``, at ``detrainment_rate`` times the
        resistance coefficient (m/s); a :class:`~landlab_avalanche.io.Recorder`
        then writes that field and adds it to the deposit.

        Examples
        --------
        A 0.2 m layer sliding at 1 m/s across a forest on flat ground, c = 2:
        at 0.01 m/s per unit c it leaves 2 cm of snow per second behind.

        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((7, 15))
        >>> _ = grid.add_zeros("topographic__elevation", at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[grid.core_nodes] = 0.2
        >>> grid.add_zeros("avalanche__x_velocity", at="node")[grid.core_nodes] = 1.0
        >>> AvalancheFlow(grid, resistance_coefficient=2.0).detrains
        False
        >>> flow = AvalancheFlow(grid, resistance_coefficient=2.0, detrainment_rate=0.01, basal_friction_angle=5.0,
        ...                      earth_pressure="none")
        >>> flow.detrains
        True
        >>> flow.run_one_step(0.5)
        >>> float(grid.at_node["avalanche__detrained_depth"][52].round(12)), float(h[52].round(12))
        (0.01, 0.19)
        >>> bool(np.isclose(flow.volume + flow.volume_out + flow.volume_detrained, flow.initial_volume, rtol=1e-12))
        True
        """
        return self._detrains

    # ------------------------------------------------------------- state sync
    def _read_fields(self, check=False):
        """Load the state from the fields if a user (or another component) changed them."""
        changed_bc = self._refresh_boundaries()
        self._refresh_terrain(force=changed_bc)
        self._take_outputs()
        check_erodible_depth(self._grid)
        h, u, v = (self._node2d(name) for name in (_DEPTH, _U, _V))
        if not check and not self._stale and fields_in_sync(h, u, v, self._solver.U, self._solver.T):
            return
        check_flow_fields(self._grid)
        H = h / self._solver.cos_beta
        before = diagnostics.held_volume(self._solver)
        self._solver.load(H, H * u, H * v)
        # the volume the fields brought in (or took out) since the last state
        self._initial_volume += diagnostics.held_volume(self._solver) - before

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
        self._solver.detrained_deposit = self._node2d(DETRAINED_DEPTH) if self._detrains else None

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
        if self._detrains:
            self._volume_detrained += self._solver.detrained
        self._volume_out += out
        self._n_substeps += 1
        self._clock += dt
        self._update_peaks()
        if self._secondary.pending:
            self._release_reached()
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

    # ------------------------------------------------------------- diagnostics
    @property
    def elapsed_time(self):
        """Time simulated since the component was created (s)."""
        return self._elapsed

    @property
    def number_of_substeps(self):
        """Number of adaptive sub-steps taken so far."""
        return self._n_substeps
