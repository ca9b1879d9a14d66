"""The finite-volume solver: its state arrays, and the sub-step, the stage and the stable step of the scheme.

The kernels live in the modules beside this one, by role: ``advection``
(reconstruction, face fluxes, outflow limiter, mass and momentum updates),
``exchange`` (the deviatoric stress of
the earth-pressure law across faces), ``rest`` (the rest rules), ``sources``
(gravity, friction, entrainment), ``state`` (stage bookkeeping, thin layers,
peaks), ``wet_region`` (the box the kernels work on, the CFL rate), ``cells``
(per-cell vector helpers) and ``codes`` (the named states).

Discrete form (horizontal projection with the bed metric)
---------------------------------------------------------
Each core node is a cell of horizontal size dX x dY; fluxes live on the faces
between cells (Landlab's links).  The conserved state of a cell is

    H   = h / cos(beta)          volume per unit horizontal area (m),
    Q^i = H u^i                  (m2/s), i = X, Y,

where h is the bed-normal thickness and u^i are the components of the
bed-parallel velocity vector along the grid's X and Y axes (its vertical
component is ``b_X u^X + b_Y u^Y`` and its magnitude, the speed, is
``|u| = sqrt(u^X^2 + u^Y^2 + (b_X u^X + b_Y u^Y)^2)``).  The equations of the
model in bed coordinates become, on the horizontal grid,

    dH/dt   + d_j (H u^j) = 0
    dQ^i/dt + d_j (Q^i u^j) = -d_j P^ij - H g b_i cos^2(beta) - F^i

with the depth-integrated pressure tensor

    P^ij = 0.5 * g * cos^2(beta) * g^ij * 0.5 (K_i + K_j) * H^2,

``g^ij = delta_ij - b_i b_j cos^2(beta)`` the inverse bed metric,
``g b_i cos^2(beta)`` the downslope pull of gravity and ``F^i`` the basal
friction, applied as a pure reduction of the speed
(:mod:`landlab_avalanche.physics.friction`).  On a plane the metric is
constant and this system *is* the bed-coordinate system of the model, for any
orientation of the plane to the grid: the scheme reproduces the
slope-parallel exact solutions.  On a curved bed the vertical momentum
component ``Q^z = b_X Q^X + b_Y Q^Y`` is advected as well, and each cell's 3D
momentum is turned back into its tangent plane with its magnitude kept: the
bed reaction redirects the mass without doing work, which is what keeps a
mass on a curved bed (the geodesic terms of the equations in (X, Y)).

One sub-step
------------
The state of motion of every cell is decided first, from the state at the
start of the step (``rest.classify_motion``, the rest rules below).  Sources and
friction are then split from the fluxes (Strang): half a step of gravity and
friction (``sources.apply_sources_and_friction``), the flux update over the whole
step by two-stage SSP Runge-Kutta (Heun), then the other half step of
sources and friction.  Applying the sources with the mass held fixed makes
the velocity change of every cell exactly that of the law, also where the
fluxes are filling or draining a cell.

With the yield criterion solved on its yield set (``yield_set``, the default
law) the sub-step is different: each of the two Heun stages is the explicit
stage at K = 1, then ``plastic.plastic_solve`` - the face stress tensors in
the yield set, with gravity and basal friction from the stage's input state
(``sources.stage_loads``) - and after the Heun average a cell slower than a
thousandth of one step's friction stops (``plastic.snap_to_rest``); there are
no half steps of sources (they would push a held cell after the solve, and a
deposit on a bed steeper than delta would creep, measured).

Rest and walls
--------------
A wall (closed node) takes up whatever a cell pushes or moves into it
(``_bed.wall_reaction``): after each stage, with gravity in the sources, and in
the rest test.  A cell at rest stays at rest, its momentum exactly zero and
skipped by the sources, while the largest force on it
(``rest._resting_drive``: gravity, the pressure from its surface slopes, one-sided
only at a crest, what the walls beside it do not take) is within what
friction holds; a law whose K varies may hold it with any K in
[1 / 1.5, 1.5].  A moving cell that friction could hold stops when its speed
is what friction less that force removes in one step, or when its velocity
has turned since the last step.  A film thinner than ``thin_layer`` is
deposited (no velocity, gives no mass).  Without these rules friction,
applied against gravity alone in the split half steps, cannot hold a cell
that only the pressure of the deposit below keeps from sliding: on a bed
steeper than delta a deposit against a wall would never reach zero speed.

The kernels are compiled with Cython at install; the heaviest (fluxes,
exchange, momentum, sources) run their rows in parallel on OpenMP threads
(``prange``; ``OMP_NUM_THREADS`` sets how many) where the compiler has
OpenMP; each row writes only its own cells, so the results do not depend
on the number of threads.

The kernels work on the wet region only (``wet_region.track_wet_region``): on each
row, the span of columns holding its wet cells and those of the rows near it, with a
halo of ``codes.WET_HALO`` dry cells, and the faces touching them.

One flux stage (forward Euler):

1. ``state.zero_thin_layers``: below the thin-layer depth the momentum is zero;
   velocities u = Q / H are not stored but divided out where needed.
2. (once per terrain) the pressure-tensor coefficients ``p_ij = P^ij / H^2``
   of every cell at K = 1 (0 without lateral pressure): p_XX and p_YY are
   stored, p_XY follows from them.
3. ``rest.classify_motion`` (once per sub-step, before the sources): a cell is
   MOVING if it has momentum or its driving force at rest exceeds friction,
   PUSHED if it rests next to a moving cell, and at rest otherwise.
4. ``advection.face_fluxes``: limited reconstruction and the central-upwind advective
   flux between moving cells; a resting cell gives no mass, so a mass at rest
   stays exactly at rest; walls reflect, open boundaries only let mass out.
5. ``advection.limit_outflow``: a cell's outgoing fluxes are scaled so that it can
   never empty below zero; then, for laws whose K varies,
   ``exchange.deviatoric_exchange`` adds the deviatoric stress ``0.5 (K - I) g_z h^2``,
   K the law's tensor in the bed's frame from each face's velocity gradient
   (``exchange._deviatoric_tensor``), its traction on the face as a face flux of
   momentum that acts as internal friction between the two cells (it can
   stop their relative motion, never drive it or reverse it across that face).
6. ``advection.advect_momentum``: flux divergence and pressure force
   (``advection._pressure_force``), the 3D momentum turned into the bed's tangent plane.
7. ``advection.update_mass``: conservative update of H; the volume leaving through open
   boundaries is returned.
"""
import math

import numpy as np

from . import exchange
from .advection import (
    advect_momentum, face_fluxes, flux_stage, limit_outflow, max_threads, pressure_forces, update_mass,
)
from .codes import FacePart, Part, Terrain
from .exchange import deviatoric_exchange_solved
from .plastic import N_CELL_PARTS, N_FACE_PARTS, face_frames, plastic_solve, snap_to_rest
from .rest import classify_motion, rest_state
from .sources import apply_sources_and_friction, entrain, stage_loads
from .sources import detrain
from .state import close_barriers, heun_average, save_state, zero_thin_layers
from .wet_region import cfl_rate, track_wet_region

#: Cells in the region (the rows' spans) below which the parallel kernels run on one thread: waking the
#: OpenMP threads costs more than they gain on a small flow.  Measured on 2 vCPUs with the package's 300 spins:
#: on fully wet planes (benchmarks/threads.py) the second thread gives 1.15x at 400 cells, 1.47x at 900 and
#: 1.7x from 2 500, but on the narrow paths of benchmarks/wet_paths.py (1 500-2 000 wet cells over 20-100
#: rows) a threshold of 1 000 made the diagonal and split paths 1.4x slower (3.26 s against 2.35 s, 2.95 s
#: against 2.10 s) and only the aligned one faster (1.09 s against 1.32 s), so the threshold stays.
PARALLEL_MIN_CELLS = 10_000

#: The plastic solve's iteration budget per stage (10 left a block the wall can hold slumping by 2.9 cm with the
#: K = 1 time step, 20 holds it within 1 cm; 5 left it sliding with the K_max step; measured), the velocity
#: change that ends it earlier (m/s), and the exact-rest threshold: a cell slower than this fraction of one
#: step's friction (mu g cos(beta) dt) after a solve or the Heun average stops.
PLASTIC_ITERATIONS = 20
PLASTIC_TOLERANCE = 1e-6
#: ... or, if larger, this fraction of the fastest trial speed (a flow at 10 m/s stops iterating below 1 cm/s of
#: change; a deposit, whose speeds are small, iterates to the budget)
PLASTIC_RELATIVE = 1e-3
PLASTIC_SNAP = 1e-3
#: Cells thinner than this (m; or than thin_layer if thicker) carry no stress in the solve: the face stress of a
#: thick neighbour would otherwise give a film a force of order S_f / dx on a tiny mass.
PLASTIC_LAYER = 0.01


class PlasticStats:
    """What the plastic solves did since the last ``reset``: solves, iterations (total, largest), energy ratio."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.solves = 0
        self.iterations = 0
        self.max_iterations = 0
        self.energy_start = 0.0
        self.energy_end = 0.0

    def add(self, iterations, e_start, e_end):
        self.solves += 1
        self.iterations += iterations
        self.max_iterations = max(self.max_iterations, iterations)
        self.energy_start += e_start
        self.energy_end += e_end

    @property
    def mean_iterations(self):
        return self.iterations / self.solves if self.solves else 0.0


class FlowSolver:
    """State arrays of the scheme on a raster of ``shape`` cells (dx by dy, m), and its steps.

    The state is packed: ``U[Part.MASS]`` is H = h / cos(beta) (m),
    ``U[Part.MOMENTUM_X]`` and ``U[Part.MOMENTUM_Y]`` the momenta H u^X, H u^Y
    (m2/s); ``H``, ``QX``, ``QY`` are views of them, ``U0`` (``H0``, ``QX0``,
    ``QY0``) the state saved at the start of a sub-step.  The owner
    (:class:`~landlab_avalanche.component.AvalancheFlow`) sets the terrain
    (:meth:`set_terrain`), the friction law (:meth:`set_friction`) and the
    physical parameters (attributes), loads a state (:meth:`load`) and
    advances it (:meth:`substep`); every array is allocated here, once.
    """

    def __init__(self, shape, dx, dy, g):
        n_rows, n_cols = shape
        self.shape = tuple(shape)
        self.dx = float(dx)
        self.dy = float(dy)
        self.g = float(g)
        self.U = np.zeros((3, n_rows, n_cols))
        self.H, self.QX, self.QY = self.U[Part.MASS], self.U[Part.MOMENTUM_X], self.U[Part.MOMENTUM_Y]
        self.U0 = np.zeros((3, n_rows, n_cols))
        self.H0, self.QX0, self.QY0 = self.U0[Part.MASS], self.U0[Part.MOMENTUM_X], self.U0[Part.MOMENTUM_Y]
        # the terrain, packed: bed gradient, cos(beta), pressure coefficients at K = 1 (p_XY follows, advection._pxy)
        self.T = np.zeros((len(Terrain), n_rows, n_cols))
        self.b_x, self.b_y, self.cos_beta = self.T[Terrain.B_X], self.T[Terrain.B_Y], self.T[Terrain.COS_BETA]
        self.PXX, self.PYY = self.T[Terrain.P_XX], self.T[Terrain.P_YY]
        self.C = np.zeros((3, 1, 1))  # the curvature terms b_XX, b_XY, b_YY (read only with curvature on)
        # face fluxes: mass, the two momentum components, the vertical momentum
        self.FX = np.zeros((4, n_rows, n_cols - 1))
        self.FY = np.zeros((4, n_rows - 1, n_cols))
        self.moving = np.zeros(shape, dtype=np.int8)  # codes.Motion of each cell for the stages
        self.rest = np.zeros(shape, dtype=np.int8)  # codes.Start of each cell
        self.factor = np.zeros(shape, dtype=np.float32)  # outflow factors (advection.limit_outflow)
        # the region the kernels work on (wet_region.track_wet_region): the rows [r0, r1) of ``box``
        # (and the columns [c0, c1) its spans reach), and the span of columns [c0, c1) of each row
        self.box = np.array([0, n_rows, 0, n_cols], dtype=np.int64)
        self.spans = np.zeros((n_rows, 2), dtype=np.int64)
        self.spans[:, 1] = n_cols
        self._row_wet = np.zeros((n_rows, 2), dtype=np.int64)  # scratch of track_wet_region
        self.unzeroed = True  # the thin-layer rule is still to be applied to a loaded state
        # OpenMP threads of the parallel kernels: ``max_threads`` (all there are, OMP_NUM_THREADS; set it
        # lower to use fewer) where the region has at least PARALLEL_MIN_CELLS cells, one below (``track``)
        self.max_threads = max_threads()
        self.threads = self.max_threads
        self._exchange_scratch = None
        # set by the owner
        self.status = None
        self.law, self.P, self.mu = 0, None, None
        self.cfl = 0.4
        self.thin_layer = 1e-6
        self.k_sup = 1.0
        self.k_rest = (1.0, 1.0)
        self.curvature = 0.0
        self.entrainment = np.zeros((1, 1))
        # forest detrainment (``sources.detrain``): the resistance coefficient c per cell, (rate, max speed,
        # max thickness), the deposit plane it fills (None: off) and the volume it took in the last sub-step (m3)
        self.resistance = np.zeros((1, 1))
        self.detrainment = (0.0, math.inf, math.inf)
        self.detrained_deposit = None
        self.detrained = 0.0
        self.exchange_model = 0
        self.upsilon = None
        # the earth-pressure law as the exchange kernels take it:
        # (model, gamma0, k_min, k_max, cohesion_length, upsilon_max, cos2_phi)
        self.exchange_law = (0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        # the implicit stress of a yield set (``plastic.plastic_solve``): its table (None: no solve), its
        # arrays (``plastic_work``), its iteration budget, the velocity change that ends it (m/s), the
        # exact-rest fraction of one step's friction; and what the last solves did (``plastic_stats``)
        self.yield_set = None
        self.plastic_work = None
        self.plastic_iterations = PLASTIC_ITERATIONS
        self.plastic_tolerance = PLASTIC_TOLERANCE
        self.plastic_snap = PLASTIC_SNAP
        self.plastic_relative = PLASTIC_RELATIVE
        self.plastic_layer = PLASTIC_LAYER
        self.plastic_stats = PlasticStats()
        # dams: barriers on faces (``numerics.dams``): None, or (barrier bytes, sills, normals), and the dam faces
        self.dams = None
        self.dam_faces = None

    # ------------------------------------------------------------ set-up
    def set_terrain(self, status, b_x, b_y, cos_beta, b_xx=None, b_xy=None, b_yy=None, pressure=1.0):
        """Node states (int8), bed gradient and cos(beta) (and its curvature terms), and the pressure K (1, or 0).

        ``p_XX = 0.5 g cos^2(beta) g^XX`` with ``g^XX = 1 - b_X^2 cos^2(beta)``
        (and likewise p_YY) at K = ``pressure``; p_XY follows from them
        (``advection._pxy``).  They depend on the terrain only: the
        earth-pressure law's deviatoric part acts on the faces
        (``exchange.deviatoric_exchange``).
        """
        self.status = status
        self.b_x[:], self.b_y[:], self.cos_beta[:] = b_x, b_y, cos_beta
        if b_xx is None:  # the kernels read them only with curvature on
            self.C = np.zeros((3, 1, 1))
        else:
            self.C = np.stack([b_xx, b_xy, b_yy])
        cos2 = cos_beta * cos_beta
        self.PXX[:] = pressure * 0.5 * self.g * cos2 * (1.0 - b_x * b_x * cos2)
        self.PYY[:] = pressure * 0.5 * self.g * cos2 * (1.0 - b_y * b_y * cos2)
        if self.plastic_work is not None:
            face_frames(self.b_x, self.b_y, self.plastic_work[2], self.plastic_work[3])

    def set_yield_set(self, table):
        """Solve the deviatoric stress in the yield set of ``table`` (``physics.yield_set``) in every stage; None: no solve.

        Its arrays (cell parts ``codes.CellPart``, face parts ``codes.FacePart``)
        are allocated here, once; the face stress they keep is the warm start
        of the next solve, zero at first.
        """
        if table is None:
            self.yield_set, self.plastic_work = None, None
            return
        self.yield_set = np.ascontiguousarray(table, dtype=float)
        if self.plastic_work is None:
            n_rows, n_cols = self.shape
            self.plastic_work = (
                np.zeros(self.shape, dtype=np.int8),
                np.zeros((N_CELL_PARTS, n_rows, n_cols)),
                np.zeros((N_FACE_PARTS, n_rows, n_cols - 1)),
                np.zeros((N_FACE_PARTS, n_rows - 1, n_cols)),
                np.zeros(n_rows),
                np.zeros((3, n_rows, n_cols)),  # the stage's gravity and friction (sources.stage_loads)
            )
            face_frames(self.b_x, self.b_y, self.plastic_work[2], self.plastic_work[3])

    def set_dams(self, barrier, sill, normal, reach, faces):
        """The barriers on faces of ``numerics.dams.barrier_arrays`` (bytes, sills, normals, reach, faces); None: no dams.

        The kernels then treat a closed dam face as a wall and let an open
        one pass what lies above its crest; ``state.close_barriers`` decides
        which at the start of every sub-step.
        """
        if barrier is None or len(faces) == 0:
            self.dams, self.dam_faces = None, None
            return
        self.dams = (np.ascontiguousarray(barrier, dtype=np.uint8), np.ascontiguousarray(sill, dtype=float),
                     np.ascontiguousarray(normal, dtype=float), np.ascontiguousarray(reach, dtype=float))
        self.dam_faces = np.ascontiguousarray(faces, dtype=np.int64)

    def set_friction(self, law, P, mu):
        """The friction law's code (``physics.friction.FRICTION_LAWS``), its coefficients P and tan(delta) per cell."""
        self.law, self.P, self.mu = law, P, mu

    def load(self, H, QX, QY):
        """Take a new state (arrays of ``shape``); the kernels then work on the whole grid until it is tracked."""
        self.H[:] = H
        self.QX[:] = QX
        self.QY[:] = QY
        self._widen_to_grid()
        self.unzeroed = True

    def _widen_to_grid(self):
        """Let the kernels work on the whole grid (a new state, or mass put where the region may not reach)."""
        self.box[:] = (0, self.shape[0], 0, self.shape[1])
        self.spans[:, 0] = 0
        self.spans[:, 1] = self.shape[1]

    def add_mass(self, nodes, H):
        """Add volume per horizontal area ``H`` (m) at rest at the cells ``nodes`` (flat indices); returns the volume (m3).

        The kernels then work on the whole grid until the next sub-step
        tracks the wet region again (the mass may lie outside it).
        """
        flat = self.H.reshape(-1)
        flat[nodes] += H
        self._widen_to_grid()
        return float(np.sum(H)) * self.dx * self.dy

    def state_arrays(self):
        """The solver's arrays that a restart needs, by name, as views (write into them to restore a state).

        ``H``, ``QX``, ``QY`` are the conserved state.  With a yield set
        (:meth:`set_yield_set`) the faces' stress tensors and where their
        yield-set searches start (``codes.FacePart`` S_XX .. HINT) are part
        of it too, ``stress_x`` and ``stress_y``: they are the warm start of
        the next solve, and a restart without them would not repeat the run
        bit for bit; otherwise both are (1, 1, 1) placeholders.

        Examples
        --------
        >>> from landlab_avalanche.numerics.solver import FlowSolver
        >>> solver = FlowSolver((3, 4), 1.0, 1.0, 9.81)
        >>> {name: array.shape for name, array in solver.state_arrays().items()}
        {'H': (3, 4), 'QX': (3, 4), 'QY': (3, 4), 'stress_x': (1, 1, 1), 'stress_y': (1, 1, 1)}
        """
        arrays = {"H": self.H, "QX": self.QX, "QY": self.QY}
        if self.plastic_work is not None:
            kept = FacePart.HINT + 1
            arrays["stress_x"], arrays["stress_y"] = self.plastic_work[2][:kept], self.plastic_work[3][:kept]
        else:
            arrays["stress_x"], arrays["stress_y"] = np.zeros((1, 1, 1)), np.zeros((1, 1, 1))
        return arrays

    # ------------------------------------------------------------ steps
    def zero_thin_layers(self):
        """The thin-layer rule; True if it zeroed any momentum."""
        return zero_thin_layers(self.U, self.T, self.status, self.thin_layer, self.box, self.spans)

    def track(self):
        """Refit the wet box; the CFL rate of the state (1/s), or None if nothing is wet."""
        wet, rate = track_wet_region(
            self.U, self.T, self.status, self.moving, self.rest, self.FX, self.FY, self.g, self.wave_k, self.cfl,
            self.dx, self.dy, self.box, self.spans, self._row_wet,
        )
        if wet:
            if self.max_threads > 1:
                rows = self.spans[self.box[0]:self.box[1]]
                cells = int(np.maximum(rows[:, 1] - rows[:, 0], 0).sum())
                self.threads = self.max_threads if cells >= PARALLEL_MIN_CELLS else 1
            else:
                self.threads = 1
        return rate if wet else None

    def stable_step(self, rate=None):
        """CFL step of the current state; it needs the velocities, not the pressure (K is bounded by ``wave_k``).

        ``rate`` is ``cfl_rate`` if known (:meth:`track` gives it), else it is computed.
        """
        if rate is None:
            rate = cfl_rate(
                self.U, self.T, self.status, self.g, self.wave_k, self.cfl, self.dx, self.dy, self.box, self.spans
            )
        return math.inf if rate <= 0.0 else self.cfl / rate

    @property
    def wave_k(self):
        """K of the pressure waves that bound the time step (-).

        With the stress solved implicitly on its yield set (``yield_set`` set)
        only the explicit K = 1 flux stage is bound by the CFL condition, so
        1; with an explicit law (the capped scheme, Savage-Hutter), the largest
        K the law can reach (``k_sup``).  The implicit case was measured: 17 %
        fewer sub-steps on examples.mountain_path at 10 m, the shock-at-stopping
        and wall-rest tests unchanged (with PLASTIC_ITERATIONS = 20).
        """
        return 1.0 if self.yield_set is not None else self.k_sup

    def calc_time_step(self):
        """Largest stable time step (s) of the current state, ``inf`` when nothing is wet or can move."""
        rate = self.track()
        if rate is None:
            return math.inf
        return self.stable_step(None if self.zero_thin_layers() else rate)

    def stage(self, dt):
        """One forward-Euler stage of the fluxes and pressure, in place; returns the outflow rate (m3/s)."""
        U, T, status, FX, FY, box, spans = self.U, self.T, self.status, self.FX, self.FY, self.box, self.spans
        if self.yield_set is not None:  # the explicit stage at K = 1, then the stress solved in the yield set
            out = flux_stage(
                U, T, status, self.moving, self.rest, FX, FY, self.factor, self.mu, self.upsilon, self.exchange_law,
                False, dt, self.dx, self.dy, box, spans, self.threads, dams=self.dams,
            )
            iterations, e_start, e_end = plastic_solve(
                U, T, status, self.moving, self.mu, self.yield_set, self.plastic_work,
                (self.g, self.dx, self.dy, max(self.thin_layer, self.plastic_layer), dt, self.plastic_iterations,
                 self.plastic_tolerance, self.plastic_relative, self.plastic_snap), box, spans, self.threads,
                dams=self.dams,
            )
            self.plastic_stats.add(iterations, e_start, e_end)
            return out
        if not (self.exchange_model in exchange.EXCHANGE_SOLVED_MODELS and exchange.EXCHANGE_SWEEPS > 0):
            return flux_stage(
                U, T, status, self.moving, self.rest, FX, FY, self.factor, self.mu, self.upsilon, self.exchange_law,
                self.exchange_model != 0, dt, self.dx, self.dy, box, spans, self.threads, dams=self.dams,
            )
        # the opt-in face solve of the exchange: kernel by kernel, the solve (serial) between them
        if self.dams is not None:
            raise ValueError("exchange.EXCHANGE_SWEEPS: the opt-in face solve of the exchange does not take dams "
                             f"(got {exchange.EXCHANGE_SWEEPS} sweeps and dams); set it to 0 to run with dams")
        face_fluxes(U, T, status, self.moving, FX, FY, self.dx, self.dy, box, spans, dams=self.dams)
        limit_outflow(U, status, FX, FY, self.factor, dt, self.dx, self.dy, box, spans)
        scratch = self._exchange_scratch
        if scratch is None:
            n_rows, n_cols = self.shape
            scratch = self._exchange_scratch = (
                *(np.zeros(self.shape) for _ in range(5)),
                *(np.zeros((2, n_rows, n_cols - 1)) if k % 2 == 0 else np.zeros((2, n_rows - 1, n_cols))
                  for k in range(8)),
                np.zeros((2, n_rows, n_cols)),  # the cells' pressure forces (advection.pressure_forces)
            )
        options = (exchange.EXCHANGE_TRIAL, exchange.EXCHANGE_SWEEPS, exchange.EXCHANGE_WARM,
                   exchange.EXCHANGE_SOLVE_SHEAR, exchange.EXCHANGE_DRIVE)
        forces = scratch[-1]
        pressure_forces(U, T, status, self.moving, self.rest, self.dx, self.dy, box, forces, dams=self.dams)
        deviatoric_exchange_solved(
            U, T, status, self.moving, self.rest, FX, FY, self.mu, self.upsilon, self.exchange_law, dt,
            self.dx, self.dy, box, options, scratch[:-1], forces,
        )
        advect_momentum(U, T, status, self.moving, self.rest, FX, FY, dt, self.dx, self.dy, box, spans, dams=self.dams)
        return update_mass(U, status, FX, FY, dt, self.dx, self.dy, box, spans)

    def _implicit_stage(self, dt):
        """A stage of the implicit solve: gravity and friction from the input state, the fluxes, the stress."""
        stage_loads(
            self.U, self.T, self.C, self.status, self.moving, self.law, self.P, self.g, self.curvature,
            self.thin_layer, dt, self.box, self.spans, self.plastic_work[5], self.threads,
        )
        return self.stage(dt)

    def sources(self, dt):
        """Gravity and friction over ``dt`` with the mass held fixed."""
        apply_sources_and_friction(
            self.U, self.T, self.C, self.status, self.moving, self.law, self.P, self.g, self.curvature,
            self.thin_layer, dt, self.box, self.spans, self.threads, dams=self.dams,
        )

    def substep(self, max_dt, erodible=None):
        """One sub-step of at most ``max_dt`` seconds (half sources, Heun fluxes, half sources).

        ``erodible`` (the erodible bed thickness, m, as a (rows, cols) view)
        is eroded where ``entrainment`` is set.  Returns ``(dt, out, taken)``:
        the step taken (s; ``max_dt`` and nothing else happens when nothing
        is wet), the volume that left through open boundaries and the volume
        entrained (m3), or ``(max_dt, None, None)`` when nothing is wet.
        """
        rate = self.track()
        if rate is None:  # nothing to move: time passes
            return max_dt, None, None
        if self.unzeroed:
            if self.zero_thin_layers():
                rate = None  # the zeroed momenta change it
            self.QX0.fill(0.0)  # no previous velocity known (see rest.classify_motion)
            self.QY0.fill(0.0)
            self.unzeroed = False
        if self.dams is not None:  # a dam face is closed for the sub-step while both sides are below its crest
            close_barriers(self.U, self.dams, self.dam_faces)
        # rest and motion at the start of the sub-step, before gravity acts (see advection._difference)
        rest_state(self.U, self.status, self.rest, self.box, self.spans)
        dt = min(self.stable_step(rate), max_dt)
        # the state of motion is fixed for the whole step, from the state at its
        # start: a cell at rest that gravity, pressure and the walls cannot move
        # keeps exactly zero momentum (the sources skip it), and a resting cell
        # that takes up momentum in the first stage must not start giving mass
        # in the second before friction (in the closing half step) has had its say
        classify_motion(
            self.U, self.U0, self.T, self.status, self.moving, self.law, self.P, self.g, self.k_rest[0],
            self.k_rest[1], self.thin_layer, dt, self.dx, self.dy, self.box, self.spans, self.threads, dams=self.dams,
        )
        if self.yield_set is not None:
            # gravity and friction inside each stage, with the stress: split half steps
            # would push a held cell after the solve, and a deposit on a bed steeper than delta would creep
            save_state(self.U, self.U0, self.box, self.spans)
            out1 = self._implicit_stage(dt)
            self.zero_thin_layers()
            out2 = self._implicit_stage(dt)
            heun_average(self.U, self.U0, self.status, self.box, self.spans)
            # a cell the second stage held keeps no half speed from the first
            snap_to_rest(self.U, self.T, self.status, self.mu, self.g, self.plastic_snap * dt, self.box)
            self.zero_thin_layers()
        else:
            self.sources(0.5 * dt)
            save_state(self.U, self.U0, self.box, self.spans)
            out1 = self.stage(dt)
            self.zero_thin_layers()
            out2 = self.stage(dt)
            heun_average(self.U, self.U0, self.status, self.box, self.spans)
            self.sources(0.5 * dt)  # applies the thin-layer rule
        taken = 0.0
        if erodible is not None:
            taken = self.dx * self.dy * entrain(
                self.U, self.T, self.status, erodible, self.entrainment, self.thin_layer, dt, self.box, self.spans
            )
        if self.detrained_deposit is not None:  # forest detrainment, its volume in ``detrained``
            self.detrained = detrain(self.U, self.T, self.status, self.detrained_deposit, self.resistance,
                                     *self.detrainment, dt, self.dx * self.dy, self.box, self.spans)
        return dt, 0.5 * dt * (out1 + out2), taken
