"""Benchmark 12: a real-size run profiled kernel by kernel: where the wall time of a run on a user's path goes.

Usage: python benchmarks/real_size.py [--cell M | --dem PATH] [--min-angle DEG] [--max-angle DEG]
       [--min-elevation M] [--thickness M] [--max-time S] [--stop-fraction F] [--repeats N] [--baseline REV]

The case is a run as the command line makes it: the DEM written to a file
and read back with ``io.load_dem``, the release by the slope rule
(``io.release_from_slope``), the physics of the ``landlab-avalanche init``
template (``config.EXAMPLE``: snow, Voellmy mu 0.155, xi 4000, the yield
criterion solved on its yield set, thin layers of 1 cm), the flow built by
``config.build_flow`` (what ``runs.run_config`` does) and run by the
component's stop rule (``AvalancheFlow.run_until_stopped``: until the
kinetic energy falls below ``--stop-fraction`` of its peak, the template's
1 %, or ``--max-time``, its 300 s). Nothing is recorded: the profile is of
the simulation, not of writing run.nc.

The terrain is ``examples.mountain_path`` (the built-in stand-in for a real
path: 2580 m x 2190 m, 900 m of relief, a gully oblique to the grid, nodata
margins) at ``--cell`` m (default 10 m, which keeps the default run under
about 3 minutes on 2 cores; its own size is 5 m, about 5 minutes a run), the
release 1 m on every slope of 30-50 deg above 800 m. ``--dem PATH`` runs the
same profile on any DEM the package reads (ESRI ASCII, netCDF, GeoTIFF), its
edges and nodata open as in the template; the release is then above 70 % of
the DEM's range of elevations unless ``--min-elevation`` says otherwise.

Each of ``--repeats`` rounds runs the case twice from a fresh component:
once as it is, once with timers (the best wall of each is kept). The timers
replace, for that run only, every kernel the solver module
(``numerics.solver``), the component module and its diagnostics module call (the module-level names
they import from ``numerics``), and the solver's ``track`` and ``substep``,
by wrappers that add their ``time.perf_counter`` time to an accumulator; a
nested call's time is its own, not its caller's (``substep``'s row is the
Python between the kernels). After every sub-step the wet cells (mass > 0),
the cells of the rows' spans and of the box the kernels swept
(``solver.spans``, ``solver.box``) and the threads used
(``solver.threads``) are counted, outside the timers. The run without timers
gives the wall time; the wet cells come from the timed run (the same
sub-steps: the runs are deterministic).

``--baseline REV``: the same case for the package of commit REV (of the
repository this script is in): checked out in a temporary worktree
(``git worktree add --detach``, removed afterwards), built and installed
into a temporary directory (``pip install --no-deps --target``: the Cython
kernels are compiled, a few minutes) and measured by this script in child
processes that import it (``PYTHONPATH``), on the same DEM file, release,
physics keywords and stop rule; its timers wrap the names its solver has
(names missing there are listed). Its rounds alternate with this checkout's
(ABBA), so that a change in the machine's load falls on both sides. The
ratios of issue 21 (this checkout over the baseline) are printed with their
targets; on a machine shared with other work, a ratio of identical code can
be 0.7 or 1.4: read it with the walls of each run beside it.
"""
import argparse
import contextlib
import inspect
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib

import numpy as np
from _common import machine, table

HERE = os.path.dirname(os.path.abspath(__file__))

#: The release of the built-in terrain: slopes (deg) and the lowest elevation (m) of the slope rule.
RELEASE = {"min_angle": 30.0, "max_angle": 50.0, "min_elevation": 800.0}
#: With --dem and no --min-elevation: released above this fraction of the DEM's range of elevations.
DEM_RELEASE_ABOVE = 0.7
DEFAULT_CELL = 10.0
#: Where the built-in terrain is put (m, lower-left node): UTM-like, as the tests' real-size run puts it.
LOWER_LEFT = (652000.0, 5201000.0)
#: The kernels issue 21 names (the solver module's names); any other numerics callable there is timed too.
EXPECTED = ("flux_stage", "plastic_solve", "stage_loads", "classify_motion", "rest_state", "heun_average",
            "snap_to_rest", "zero_thin_layers", "save_state", "apply_sources_and_friction", "entrain",
            "track_wet_region", "cfl_rate")
#: Methods of the solver timed on the instance (their own Python; the kernels they call are timed apart).
METHODS = ("track", "substep")
#: Targets of issue 21 against the baseline (this checkout / baseline).
TARGET_WET_RATE = 3.0
TARGET_SIM_RATE = 2.5
BOOKKEEPING = "(this profile's count of wet and swept cells)"
REST = "(the rest: component, stop rule, Python around the sub-steps)"


# ------------------------------------------------------------------ the case
def builtin_dem(directory, cell):
    """Write ``examples.mountain_path`` at ``cell`` m (its own extent) as ESRI ASCII; (path, description)."""
    from landlab import RasterModelGrid

    from landlab_avalanche.examples import mountain_path
    from landlab_avalanche.io import write_raster

    defaults = inspect.signature(mountain_path).parameters
    shape0, cell0 = defaults["shape"].default, defaults["cell_size"].default
    shape = tuple(int(round((n - 1) * cell0 / cell)) + 1 for n in shape0)
    z = mountain_path(shape=shape, cell_size=cell)
    grid = RasterModelGrid(z.shape, xy_spacing=cell, xy_of_lower_left=LOWER_LEFT)
    path = os.path.join(directory, "mountain_path.asc")
    write_raster(grid, z.ravel(), path)
    extent = f"{(shape[1] - 1) * cell:g} m x {(shape[0] - 1) * cell:g} m"
    return path, f"examples.mountain_path, {shape[0]} x {shape[1]} nodes of {cell:g} m ({extent})"


def template():
    """The tables of the ``landlab-avalanche init`` template (config.EXAMPLE)."""
    from landlab_avalanche.config import EXAMPLE

    return tomllib.loads(EXAMPLE)


def make_case(args, directory):
    """The case as plain data (the child of --baseline gets the same): DEM file, release, physics, stop rule."""
    tables = template()
    dem = dict(tables["dem"])
    if args.dem is None:
        dem["path"], terrain = builtin_dem(directory, args.cell)
        min_elevation = RELEASE["min_elevation"] if args.min_elevation is None else args.min_elevation
    else:
        from landlab_avalanche.io import load_dem

        dem["path"] = os.path.abspath(args.dem)
        grid = load_dem(dem["path"], boundaries=dem["boundaries"], nodata_boundaries=dem["nodata_boundaries"])
        z = grid.at_node["topographic__elevation"][grid.status_at_node == grid.BC_NODE_IS_CORE]
        lo, hi = float(np.min(z)), float(np.max(z))
        min_elevation = lo + DEM_RELEASE_ABOVE * (hi - lo) if args.min_elevation is None else args.min_elevation
        terrain = f"{args.dem}, {grid.shape[0]} x {grid.shape[1]} nodes of {grid.dx:g} m x {grid.dy:g} m"
    release = {k: v for k, v in tables["release"].items() if k not in ("polygons", "raster", "mask")}
    release["slope"] = {"min_angle": args.min_angle, "max_angle": args.max_angle, "min_elevation": min_elevation}
    if args.thickness is not None:
        release["thickness"] = args.thickness
    run = tables["run"]
    return {
        "terrain": terrain, "dem": dem, "release": release, "physics": tables["physics"],
        "max_time": run["max_time"] if args.max_time is None else args.max_time,
        "stop_fraction": run["stop_fraction"] if args.stop_fraction is None else args.stop_fraction,
    }


def _config(case, directory):
    """The checked run configuration of ``case`` (config.check_config fills in every default)."""
    from landlab_avalanche.config import check_config

    raw = {"dem": case["dem"], "release": case["release"], "physics": case["physics"],
           "run": {"max_time": case["max_time"], "stop_fraction": case["stop_fraction"]},
           "output": {"directory": directory}}
    return check_config(raw, base=directory)


# ------------------------------------------------------------------ timers
class Timers:
    """perf_counter accumulators of wrapped functions; a nested call's time counts for it, not for its caller."""

    def __init__(self):
        self.total, self.calls, self._stack = {}, {}, []

    def wrap(self, name, fn):
        total, calls, stack, clock = self.total, self.calls, self._stack, time.perf_counter
        total.setdefault(name, 0.0)
        calls.setdefault(name, 0)

        def timed(*args, **kwargs):
            stack.append(0.0)
            start = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = clock() - start
                total[name] += elapsed - stack.pop()
                calls[name] += 1
                if stack:
                    stack[-1] += elapsed

        return timed


def _numerics_callables(module):
    """{name: function} of the module's globals that are functions of landlab_avalanche.numerics."""
    return {
        name: value for name, value in vars(module).items()
        if callable(value) and not isinstance(value, type) and not name.startswith("_")
        and str(getattr(value, "__module__", "")).startswith("landlab_avalanche.numerics")
    }


def wrapper_cost(n=200_000):
    """Seconds one timed call adds to a call (a wrapped no-op against the bare no-op)."""
    def noop():
        return None

    timed = Timers().wrap("noop", noop)
    best = math.inf
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(n):
            noop()
        bare = time.perf_counter() - start
        start = time.perf_counter()
        for _ in range(n):
            timed()
        best = min(best, (time.perf_counter() - start - bare) / n)
    return max(best, 0.0)


class Profile:
    """For one run of ``flow``: the kernels timed and every sub-step's wet and swept cells and threads counted.

    Installed by ``with Profile(flow):`` and removed on leaving (the module
    globals and the instance's methods as they were).
    """

    def __init__(self, flow):
        self.flow = flow
        self.timers = Timers()
        self.missing = []
        self.substeps = 0
        self.wet = 0
        self.wet_max = 0
        self.span_ratio = 0.0
        self.box_ratio = 0.0
        self.span_cells = 0
        self.box_cells = 0
        self.multi = 0
        self.bookkeeping = 0.0
        self._undo = []

    def __enter__(self):
        try:
            from landlab_avalanche.numerics import solver as module
        except ImportError as error:
            self.missing = [f"numerics.solver ({error})"]
            module = None
        from landlab_avalanche import component

        try:  # the component's diagnostics (volumes, energy) moved to their own module
            from landlab_avalanche import diagnostics
        except ImportError:
            diagnostics = None
        for mod, label in ((module, ""), (component, "component: "), (diagnostics, "diagnostics: ")):
            if mod is None:
                continue
            for name, fn in _numerics_callables(mod).items():
                self._undo.append((mod, name, fn))
                setattr(mod, name, self.timers.wrap(label + name, fn))
        if module is not None:
            self.missing = [name for name in EXPECTED if name not in vars(module)]
        solver = getattr(self.flow, "_solver", None)
        for name in METHODS:
            if solver is None or not hasattr(solver, name):
                self.missing.append(f"FlowSolver.{name}")
                continue
            fn = getattr(solver, name)
            wrapped = self.timers.wrap(f"FlowSolver.{name} (its own Python)", fn)
            if name == "substep":
                wrapped = self._counting(solver, wrapped)
            setattr(solver, name, wrapped)  # an instance attribute: it hides the method
            self._undo.append((solver, name, None))
        return self

    def __exit__(self, *exc):
        for owner, name, fn in reversed(self._undo):
            if fn is None:
                delattr(owner, name)
            else:
                setattr(owner, name, fn)
        self._undo.clear()
        return False

    def _counting(self, solver, substep):
        """``substep`` followed by the count of the sub-step's cells (timed apart, as bookkeeping)."""
        clock = time.perf_counter
        counts = all(hasattr(solver, name) for name in ("box", "spans", "H"))

        def counted(*args, **kwargs):
            out = substep(*args, **kwargs)
            if counts and out[1] is not None:  # (dt, None, None): nothing was wet, no sub-step was taken
                start = clock()
                r0, r1, c0, c1 = (int(v) for v in solver.box)
                wet = int(np.count_nonzero(solver.H[r0:r1, c0:c1]))  # within a step no mass leaves the region
                rows = solver.spans[r0:r1]
                span = int(np.maximum(rows[:, 1] - rows[:, 0], 0).sum())
                box = (r1 - r0) * (c1 - c0)
                self.substeps += 1
                self.wet += wet
                self.wet_max = max(self.wet_max, wet)
                self.span_cells += span
                self.box_cells += box
                self.span_ratio += span / max(wet, 1)
                self.box_ratio += box / max(wet, 1)
                self.multi += getattr(solver, "threads", 1) > 1
                self.bookkeeping += clock() - start
            return out

        return counted


# ------------------------------------------------------------------ one measurement
def run_once(case, directory, timed):
    """One run of the case from a fresh component: its figures (and the profile's with ``timed``)."""
    from landlab_avalanche.config import build_flow

    config = _config(case, directory)
    start = time.perf_counter()
    flow = build_flow(config)
    setup = time.perf_counter() - start
    solver = getattr(flow, "_solver", None)
    stats = getattr(solver, "plastic_stats", None)
    if stats is not None:
        stats.reset()
    status = flow.grid.status_at_node
    released = flow.grid.at_node["avalanche__flow_depth"] > 0.0
    out = {"setup": setup, "nodes": int(flow.grid.number_of_nodes),
           "core": int(np.count_nonzero(status == flow.grid.BC_NODE_IS_CORE)),
           "released_cells": int(np.count_nonzero(released)), "released_volume": float(flow.initial_volume),
           "max_threads": int(getattr(solver, "max_threads", 1)),
           "physics": {k: v for k, v in config["physics"].items() if isinstance(v, (bool, int, float, str))}}
    profile = Profile(flow) if timed else None
    steps0 = flow.number_of_substeps
    with profile if timed else contextlib.nullcontext():
        start = time.perf_counter()
        simulated = flow.run_until_stopped(case["max_time"], kinetic_energy_fraction=case["stop_fraction"])
        wall = time.perf_counter() - start
    out.update(wall=wall, simulated=float(simulated), substeps=int(flow.number_of_substeps - steps0),
               stop_reason=flow.stop_reason, volume_out=float(flow.volume_out))
    if stats is not None:
        out["plastic"] = {"solves": stats.solves, "mean": stats.mean_iterations, "max": stats.max_iterations}
    if timed:
        p = profile
        n = max(p.substeps, 1)
        out["profile"] = {
            "substeps": p.substeps, "wet_sum": p.wet, "wet_max": p.wet_max, "mean_wet": p.wet / n,
            "span_per_wet": p.span_ratio / n, "box_per_wet": p.box_ratio / n,
            "mean_span": p.span_cells / n, "mean_box": p.box_cells / n,
            "multi_thread": p.multi / n, "bookkeeping": p.bookkeeping, "missing": p.missing,
            "kernels": {name: {"total": p.timers.total[name], "calls": p.timers.calls[name]}
                        for name in p.timers.total},
        }
    return out


def one_round(case, directory):
    """A run of the case without timers, then one with them."""
    return run_once(case, directory, timed=False), run_once(case, directory, timed=True)


def summarize(rounds):
    """The best run without timers and the best with them (by wall time) of ``rounds``, and the figures derived."""
    plain, timed = [p for p, _ in rounds], [t for _, t in rounds]
    best_plain = min(plain, key=lambda r: r["wall"])
    best_timed = min(timed, key=lambda r: r["wall"])
    prof = best_timed["profile"]
    wet_sum = prof["wet_sum"] if prof["substeps"] == best_plain["substeps"] else None
    result = dict(best_plain)
    result.update(
        walls=[r["wall"] for r in plain], walls_timed=[r["wall"] for r in timed], wall_timed=best_timed["wall"],
        substeps_timed=best_timed["substeps"], profile=prof, plastic=best_timed.get("plastic"),
        substeps_per_simulated_s=best_plain["substeps"] / best_plain["simulated"],
        simulated_per_wall_s=best_plain["simulated"] / best_plain["wall"],
        wet_substeps_per_s=None if wet_sum is None else wet_sum / best_plain["wall"],
        wet_substeps_per_s_timed=prof["wet_sum"] / best_timed["wall"],
    )
    return result


# ------------------------------------------------------------------ the baseline
def _child(case_json):
    """One round of the case with the package on the path, printed as JSON (--baseline's child)."""
    import landlab_avalanche

    case = json.loads(case_json)
    with tempfile.TemporaryDirectory() as directory:
        out = {"round": one_round(case, directory)}
    out["package"] = os.path.dirname(landlab_avalanche.__file__)
    print(json.dumps(out))


def _git(*args, cwd):
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout.strip()


class Baseline:
    """Commit ``rev`` checked out and built in a temporary directory (``with``), its rounds run in child processes.

    ``why`` says why there are no figures (no such commit, the build or a
    run failed), else None; ``rounds`` holds the rounds measured.
    """

    def __init__(self, rev):
        self.rev, self.sha, self.build, self.why, self.rounds = rev, None, None, None, []
        self._root = self._parent = None

    def __enter__(self):
        try:
            self._root = _git("rev-parse", "--show-toplevel", cwd=HERE)
            self.sha = _git("rev-parse", "--verify", f"{self.rev}^{{commit}}", cwd=self._root)
        except subprocess.CalledProcessError as error:
            self.why = f"n/a: no commit {self.rev} here ({error.stderr.strip()})"
            return self
        self._parent = tempfile.mkdtemp(prefix="real_size_baseline_")
        tree, self._site = os.path.join(self._parent, "tree"), os.path.join(self._parent, "site")
        try:
            _git("worktree", "add", "--detach", tree, self.sha, cwd=self._root)
        except subprocess.CalledProcessError as error:
            self.why = f"n/a: no worktree of {self.rev} ({error.stderr.strip()})"
            return self
        start = time.perf_counter()
        built = subprocess.run(
            [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", self._site, tree],
            capture_output=True, text=True, cwd=self._parent,
        )
        self.build = time.perf_counter() - start
        if built.returncode != 0:
            self.why = f"n/a: building {self.rev} failed: {built.stderr.strip().splitlines()[-1:]}"
        return self

    def __exit__(self, *exc):
        if self._parent is not None:
            tree = os.path.join(self._parent, "tree")
            if os.path.isdir(tree):
                _git("worktree", "remove", "--force", tree, cwd=self._root)
            shutil.rmtree(self._parent, ignore_errors=True)
        return False

    def round(self, case):
        """Measure one round of ``case`` in a child process importing the built package (nothing once ``why``)."""
        if self.why is not None:
            return
        path = os.pathsep.join(filter(None, (self._site, os.environ.get("PYTHONPATH"))))
        done = subprocess.run(
            [sys.executable, os.path.join(HERE, "real_size.py"), "--child", json.dumps(case)],
            env=dict(os.environ, PYTHONPATH=path), capture_output=True, text=True, cwd=self._parent,
        )
        if done.returncode != 0:
            self.why = f"n/a: the baseline run failed: {done.stderr.strip().splitlines()[-1:]}"
            return
        out = json.loads(done.stdout.strip().splitlines()[-1])
        if os.path.realpath(out["package"]) != os.path.realpath(os.path.join(self._site, "landlab_avalanche")):
            self.why = f"n/a: the baseline child imported {out['package']}, not the package built from {self.rev}"
            return
        self.rounds.append(out["round"])


# ------------------------------------------------------------------ printing
def _walls(walls):
    return ", ".join(f"{w:.2f}" for w in walls)


def _ratio(new, old):
    """new / old, or "-" where there is none (a figure missing, or zero on both sides)."""
    if new is None or old is None or (new == 0 and old == 0):
        return "-"
    return new / old if old else math.nan


def _ns(total, wet_sum):
    return 1e9 * total / wet_sum if wet_sum else math.nan


def print_run(case, r, overhead_per_call):
    prof = r["profile"]
    wet_sum = prof["wet_sum"]
    calls = sum(k["calls"] for k in prof["kernels"].values())
    timed_sum = sum(k["total"] for k in prof["kernels"].values())
    overhead = r["wall_timed"] - r["wall"]
    rel = case["release"]
    slope = rel["slope"]
    print(f"\ncase: {case['terrain']}; {r['core']} core nodes; released {rel['thickness']:g} m ({rel['measured']}) "
          f"on slopes of {slope['min_angle']:g}-{slope['max_angle']:g} deg above {slope['min_elevation']:.0f} m: "
          f"{r['released_cells']} cells, {r['released_volume']:.0f} m3")
    physics = ", ".join(f"{k} {v}" for k, v in case["physics"].items())
    print(f"physics of the init template: {physics}")
    print(f"run until {100 * case['stop_fraction']:g} % of the peak kinetic energy or {case['max_time']:g} s")
    threads = f"{100 * prof['multi_thread']:.1f} % of the sub-steps on > 1 of {r['max_threads']}"
    plastic = r.get("plastic")
    rows = [
        ("set-up: DEM read, release, component (s)", r["setup"]),
        ("wall time without timers (s): best (each run)", f"{r['wall']:.2f} ({_walls(r['walls'])})"),
        ("wall time with timers (s): best (each run)", f"{r['wall_timed']:.2f} ({_walls(r['walls_timed'])})"),
        ("simulated time (s)", r["simulated"]),
        ("ended by", r["stop_reason"]),
        ("sub-steps", r["substeps"]),
        ("sub-steps per simulated second", r["substeps_per_simulated_s"]),
        ("simulated seconds per wall second", r["simulated_per_wall_s"]),
        ("wet-cell sub-steps per second", "n/a (the timed run took other sub-steps)"
         if r["wet_substeps_per_s"] is None else r["wet_substeps_per_s"]),
        ("mean wet cells (largest)", f"{prof['mean_wet']:.0f} ({prof['wet_max']})"),
        ("swept cells per wet cell: the rows' spans", prof["span_per_wet"]),
        ("swept cells per wet cell: the box", prof["box_per_wet"]),
        ("mean cells swept: spans, box", f"{prof['mean_span']:.0f}, {prof['mean_box']:.0f}"),
        ("threads", threads),
        ("plastic solve: iterations per stage, mean (max)",
         "n/a" if not plastic else f"{plastic['mean']:.2f} ({plastic['max']}) over {plastic['solves']} stages"),
        ("volume out through the open edges (m3)", r["volume_out"]),
    ]
    table("Real-size run", ("figure", "value"), rows)
    print(f"\ntimer overhead: {overhead:+.2f} s ({100 * overhead / r['wall']:+.1f} % of the wall without timers); "
          f"the wrappers' own cost {1e9 * overhead_per_call:.0f} ns per call x {calls} calls = "
          f"{overhead_per_call * calls:.2f} s")
    wall = r["wall_timed"]
    kernels = sorted(((name, k) for name, k in prof["kernels"].items() if k["calls"]), key=lambda x: -x[1]["total"])
    rows = [(name, k["total"], f"{100 * k['total'] / wall:.1f} %", k["calls"], _ns(k["total"], wet_sum))
            for name, k in kernels]
    rest = wall - timed_sum - prof["bookkeeping"]
    rows.append((BOOKKEEPING, prof["bookkeeping"], f"{100 * prof['bookkeeping'] / wall:.1f} %", prof["substeps"],
                 _ns(prof["bookkeeping"], wet_sum)))
    rows.append((REST, rest, f"{100 * rest / wall:.1f} %", "", _ns(rest, wet_sum)))
    rows.append(("sum of the timed rows", timed_sum, f"{100 * timed_sum / wall:.1f} %", calls, _ns(timed_sum, wet_sum)))
    rows.append(("wall time of the timed run", wall, "100.0 %", "", _ns(wall, wet_sum)))
    table(f"Per kernel, the timed run ({prof['substeps']} sub-steps, {wet_sum} wet-cell sub-steps)",
          ("kernel", "total (s)", "share of wall", "calls", "ns per wet cell per sub-step"), rows)
    idle = sorted(name for name, k in prof["kernels"].items() if not k["calls"])
    if idle:
        print(f"\nwrapped, not called in this run: {', '.join(idle)}")
    if prof["missing"]:
        print(f"not in this solver (not timed): {', '.join(prof['missing'])}")


def print_baseline(rev, here, base):
    rows = []
    for label, key in (("wall time, without timers (s)", "wall"), ("simulated time (s)", "simulated"),
                       ("sub-steps", "substeps"), ("sub-steps per simulated second", "substeps_per_simulated_s"),
                       ("wet-cell sub-steps per second", "wet_substeps_per_s"),
                       ("simulated seconds per wall second", "simulated_per_wall_s")):
        new, old = here[key], base[key]
        rows.append((label, "n/a" if new is None else new, "n/a" if old is None else old, _ratio(new, old)))
    for label, key in (("mean wet cells", "mean_wet"), ("swept cells per wet cell (spans)", "span_per_wet"),
                       ("threads: share of sub-steps on > 1", "multi_thread")):
        new, old = here["profile"][key], base["profile"][key]
        rows.append((label, new, old, _ratio(new, old)))
    table(f"Against {rev} ({base['sha'][:10]}; built in {base['build']:.0f} s), best of {len(base['walls'])}",
          ("figure", "here", f"at {rev}", "here / baseline"), rows)
    # the kernels both sides timed, per wet cell per sub-step
    mine, theirs = here["profile"]["kernels"], base["profile"]["kernels"]
    rows = []
    for name in sorted(set(mine) | set(theirs), key=lambda n: -mine.get(n, theirs.get(n))["total"]):
        a, b = mine.get(name), theirs.get(name)
        if not (a and a["calls"]) and not (b and b["calls"]):
            continue
        ns_a = _ns(a["total"], here["profile"]["wet_sum"]) if a else math.nan
        ns_b = _ns(b["total"], base["profile"]["wet_sum"]) if b else math.nan
        rows.append((name, "-" if a is None else ns_a, "-" if b is None else ns_b,
                     _ratio(ns_b, ns_a) if a and b else "-"))
    table("Per kernel, ns per wet cell per sub-step (timed runs)",
          ("kernel", "here", f"at {rev}", "speed-up (baseline / here)"), rows)
    if base["profile"]["missing"]:
        print(f"\nnot in {rev}'s solver (not timed there): {', '.join(base['profile']['missing'])}")
    differ = {k: (here["physics"].get(k), v) for k, v in base["physics"].items() if here["physics"].get(k) != v}
    if differ:
        print(f"\nphysics defaults that differ (here, at {rev}): "
              + ", ".join(f"{k} {a!r} / {b!r}" for k, (a, b) in differ.items()))
    ratios = {}
    for key, label, target in (("wet_substeps_per_s", "wet-cell sub-steps per second", TARGET_WET_RATE),
                               ("simulated_per_wall_s", "simulated seconds per wall second", TARGET_SIM_RATE)):
        new, old = here[key], base[key]
        ratio = new / old if new is not None and old else None
        ratios[key] = ratio
        shown = "n/a" if ratio is None else f"{ratio:.2f}x"
        met = "n/a" if ratio is None else ("yes" if ratio >= target else "no")
        print(f"\n{label}, here / {rev}: {shown} (target >= {target:g}x, issue 21): {met}")
    return ratios


def main(argv=None):
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--child":
        _child(sys.argv[2])
        return None
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cell", type=float, default=None,
                   help=f"cell size of the built-in terrain (m, default {DEFAULT_CELL:g}; its own is 5)")
    p.add_argument("--dem", metavar="PATH", help="a DEM file (.asc, .nc, .tif) instead of the built-in terrain")
    p.add_argument("--min-angle", type=float, default=RELEASE["min_angle"], help="slope rule: smallest slope (deg)")
    p.add_argument("--max-angle", type=float, default=RELEASE["max_angle"], help="slope rule: largest slope (deg)")
    p.add_argument("--min-elevation", type=float, default=None,
                   help=f"slope rule: lowest elevation (m; default {RELEASE['min_elevation']:g} on the built-in "
                        f"terrain, {DEM_RELEASE_ABOVE:g} of a DEM's range of elevations)")
    p.add_argument("--thickness", type=float, default=None, help="release thickness (m; default the template's)")
    p.add_argument("--max-time", type=float, default=None, help="longest time simulated (s; default the template's)")
    p.add_argument("--stop-fraction", type=float, default=None,
                   help="stop below this fraction of the peak kinetic energy (default the template's)")
    p.add_argument("--repeats", type=int, default=2,
                   help="rounds of a run without and one with timers, of each side with --baseline (best kept)")
    p.add_argument("--baseline", metavar="REV", help="also measure commit REV and give the ratios of issue 21")
    a = p.parse_args(argv)
    if a.dem is not None and a.cell is not None:
        p.error("--cell: only for the built-in terrain (a DEM has its own cells)")
    if a.cell is None:
        a.cell = DEFAULT_CELL
    if a.repeats < 1:
        p.error("--repeats: must be >= 1")
    print(f"machine: {machine()}; OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}")
    with tempfile.TemporaryDirectory(prefix="real_size_") as directory:
        case = make_case(a, directory)
        with Baseline(a.baseline) if a.baseline else contextlib.nullcontext() as base:
            rounds = []
            for i in range(a.repeats):  # here and the baseline in turn (ABBA): a change of load falls on both
                if base is not None and i % 2 == 1:
                    base.round(case)
                rounds.append(one_round(case, directory))
                if base is not None and i % 2 == 0:
                    base.round(case)
    here = summarize(rounds)
    print_run(case, here, wrapper_cost())
    result = {"case": case, **here}
    if base is not None:
        if base.why is not None:
            print(f"\nbaseline {a.baseline}: {base.why}")
            result["baseline"] = base.why
        else:
            figures = dict(summarize(base.rounds), sha=base.sha, build=base.build)
            ratios = print_baseline(a.baseline, here, figures)
            result["baseline"] = {"rev": a.baseline, **figures, "ratios": ratios}
    return result


if __name__ == "__main__":
    main()
