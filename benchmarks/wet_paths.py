"""Benchmark 7: cost per wet cell on paths of any direction: a gully along the grid, diagonal to it, split.

Usage: python benchmarks/wet_paths.py [--cell M] [--duration S] [--size N] [--baseline REV]

Each terrain is a 30 deg slope into flat ground, N x N nodes of M m,
carrying a parabolic gully 60 m wide and 6 m deep; the same 1 m release
sits at its head. ``aligned``: the gully runs along the grid's x axis;
``diagonal``: the same gully at 45 deg to the grid; ``split``: a gully
that runs obliquely (30 deg to the grid), bends, and splits into two
branches 250 m apart. The figure that matters is the wall time per
sub-step per wet cell (the mean number of wet core cells over the run):
it should not depend on the path's direction or shape, since the kernels
work on the wet cells plus a halo only. Only the public API is used, so
the script also measures an older checkout (``PYTHONPATH=<worktree>``).

``--baseline REV``: also measure the same three runs with the package of
commit REV (of the repository this script is in), checked out in a
temporary worktree (``git worktree add --detach``, removed afterwards) and
imported from it in a child process (``PYTHONPATH``; the commit must run
from its tree, as the numba versions before the compiled kernels do, and
numba must be installed: the ``bench`` extra). The child takes the best of
``--baseline-repeats`` runs of each path, so that numba compiling a kernel
late is not counted; the speed-up is the baseline's wall time over this
checkout's.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np
from _common import machine, table
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow

HERE = os.path.dirname(os.path.abspath(__file__))
KINDS = ("aligned", "diagonal", "split")


def _gully_depth(distance, width=60.0, depth=6.0):
    """Depth (m) of a parabolic gully at ``distance`` (m) from its axis."""
    return depth * np.clip(1.0 - (distance / (0.5 * width)) ** 2, 0.0, None)


def terrain(kind, size, cell):
    """(grid, release mask) of one of the three paths."""
    grid = RasterModelGrid((size, size), xy_spacing=cell)
    x, y = grid.x_of_node, grid.y_of_node
    extent = (size - 1) * cell
    theta = {"aligned": 0.0, "diagonal": 45.0, "split": 30.0}[kind]
    t = np.radians(theta)
    # along (s) and across (n) the fall line, from a point near the west/south corner
    x0, y0 = (0.1 * extent, 0.5 * extent) if kind == "aligned" else (0.1 * extent, 0.1 * extent)
    s = (x - x0) * np.cos(t) + (y - y0) * np.sin(t)
    n = -(x - x0) * np.sin(t) + (y - y0) * np.cos(t)
    slope_length = 0.55 * extent
    z = np.tan(np.radians(30.0)) * np.clip(slope_length - s, 0.0, None)
    if kind == "split":
        # the axis bends by 20 m per 100 m, then forks at s = 0.25 extent into two branches
        bend = 0.2 * np.clip(s - 0.15 * extent, 0.0, None)
        fork = 0.7 * np.clip(s - 0.25 * extent, 0.0, None)
        d = np.minimum(np.abs(n - bend - fork), np.abs(n - bend + fork))
    else:
        d = np.abs(n)
    z -= _gully_depth(d)
    grid.add_field("topographic__elevation", z, at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    release = (s > 0.0) & (s < 80.0) & (np.abs(n) < 30.0) & (grid.status_at_node == 0)
    return grid, release


def measure(kind, size, cell, duration, chunk=1.0):
    grid, release = terrain(kind, size, cell)
    grid.at_node["avalanche__flow_depth"][release] = 1.0
    flow = AvalancheFlow(grid, basal_friction="voellmy", voellmy_mu=0.2, voellmy_xi=2000.0, thin_layer=0.01)
    flow.run_one_step(0.1)  # compile and warm up outside the timing
    wet_steps = 0.0
    steps0 = flow.number_of_substeps
    wall = 0.0
    t = 0.0
    while t < duration:
        before = flow.number_of_substeps
        start = time.perf_counter()
        flow.run_one_step(chunk)
        wall += time.perf_counter() - start
        wet = np.count_nonzero(grid.at_node["avalanche__flow_depth"] > 0.0)
        wet_steps += wet * (flow.number_of_substeps - before)
        t += chunk
    steps = flow.number_of_substeps - steps0
    mean_wet = wet_steps / max(steps, 1)
    return wall, steps, mean_wet, 1e9 * wall / max(wet_steps, 1.0)


def _child(size, cell, duration, repeats):
    """Measure the three paths (best wall of ``repeats`` runs each) and print them as JSON."""
    import landlab_avalanche

    out = {"package": os.path.dirname(landlab_avalanche.__file__), "paths": {}}
    for kind in KINDS:
        runs = [measure(kind, size, cell, duration) for _ in range(repeats)]
        out["paths"][kind] = dict(zip(("wall", "substeps", "mean_wet", "ns"), min(runs)), walls=[r[0] for r in runs])
    print(json.dumps(out))


def _git(*args, cwd):
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout.strip()


def measure_baseline(rev, size, cell, duration, repeats=2):
    """{path: figures} of commit ``rev`` in a child process, or a string saying why there are none."""
    try:
        import numba  # noqa: F401  (the child needs it; this process only checks it is there)
    except ImportError:
        return "n/a: the baseline needs numba (pip install .[bench])"
    root = _git("rev-parse", "--show-toplevel", cwd=HERE)
    sha = _git("rev-parse", "--verify", f"{rev}^{{commit}}", cwd=root)
    parent = tempfile.mkdtemp(prefix="wet_paths_baseline_")
    tree = os.path.join(parent, "tree")
    _git("worktree", "add", "--detach", tree, sha, cwd=root)
    try:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, (tree, os.environ.get("PYTHONPATH")))))
        env.pop("NUMBA_CACHE_DIR", None)  # the baseline's numba cache goes to its own tree, removed with it
        done = subprocess.run(
            [sys.executable, os.path.join(HERE, "wet_paths.py"), "--child", str(size), str(cell), str(duration),
             str(repeats)],
            env=env, capture_output=True, text=True, cwd=parent,
        )
        if done.returncode != 0:
            return f"n/a: the baseline run failed: {done.stderr.strip().splitlines()[-1:]}"
        out = json.loads(done.stdout.strip().splitlines()[-1])
        if os.path.realpath(out["package"]) != os.path.realpath(os.path.join(tree, "landlab_avalanche")):
            return f"n/a: the baseline child imported {out['package']}, not the worktree's package"
        return {"sha": sha, "paths": out["paths"]}
    finally:
        _git("worktree", "remove", "--force", tree, cwd=root)
        shutil.rmtree(parent, ignore_errors=True)


def main(argv=None):
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--child":
        _child(int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5]))
        return None
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cell", type=float, default=5.0)
    p.add_argument("--size", type=int, default=400)
    p.add_argument("--duration", type=float, default=60.0)
    p.add_argument("--baseline", metavar="REV", help="also measure commit REV and give the speed-up")
    p.add_argument("--baseline-repeats", type=int, default=2, help="runs per path of the baseline (best is kept)")
    a = p.parse_args(argv)
    print(f"machine: {machine()}")
    rows = []
    figures = {}
    for kind in KINDS:
        wall, steps, mean_wet, ns = measure(kind, a.size, a.cell, a.duration)
        figures[kind] = {"wall": wall, "substeps": steps, "mean_wet": mean_wet, "ns": ns}
        rows.append((kind, wall, steps, mean_wet, ns))
    worst = max(f["ns"] for f in figures.values()) / min(f["ns"] for f in figures.values())
    title = f"{a.size} x {a.size} nodes of {a.cell:g} m, {a.duration:g} s of flow (Voellmy)"
    table(f"Cost per wet cell, {title}",
          ("path", "wall (s)", "sub-steps", "mean wet cells", "ns per sub-step per wet cell"), rows)
    print(f"\nlargest / smallest cost per wet cell: {worst:.2f} (target <= 1.3)")
    result = {"paths": figures, "worst_ratio": worst}
    if a.baseline:
        base = measure_baseline(a.baseline, a.size, a.cell, a.duration, a.baseline_repeats)
        if isinstance(base, str):
            print(f"\nbaseline {a.baseline}: {base}")
            result["baseline"] = base
        else:
            rows, speedup = [], {}
            for kind in KINDS:
                old, new = base["paths"][kind], figures[kind]
                speedup[kind] = old["wall"] / new["wall"]
                rows.append((kind, old["wall"], new["wall"], speedup[kind], old["substeps"], new["substeps"],
                             old["mean_wet"], new["mean_wet"]))
            table(f"Against {a.baseline} ({base['sha'][:10]}), {title}; baseline best of {a.baseline_repeats}",
                  ("path", f"wall at {a.baseline} (s)", "wall here (s)", "speed-up (old / new)",
                   f"sub-steps at {a.baseline}", "sub-steps here", f"mean wet cells at {a.baseline}",
                   "mean wet cells here"), rows)
            result["baseline"] = {"rev": a.baseline, "sha": base["sha"], "paths": base["paths"], "speedup": speedup}
    return result


if __name__ == "__main__":
    main()
