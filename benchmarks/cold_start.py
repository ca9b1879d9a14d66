"""Benchmark 5: cold start: what importing the package adds to importing Landlab, and a whole first process.

(a) In fresh processes, ``import landlab`` and then ``import landlab_avalanche``
are timed one after the other; the second figure is what the package adds
(its compiled kernels are loaded, nothing is compiled).  (b) The whole
process that a first run of the 5 m reference case costs: interpreter
start-up, imports, building the grid and the component, and 20 s of flow;
the child reports its phases, the parent the wall time of the process.  The
first process of a series is the one a user sees after installing (or after
the file cache has been dropped); the best shows the steady cost.  The child
also checks that numba was not imported.  Usage:
    python benchmarks/cold_start.py [--imports 5] [--processes 3] [--cells 5] [--duration 20]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def _child_imports():
    start = time.perf_counter()
    import landlab  # noqa: F401

    middle = time.perf_counter()
    import landlab_avalanche  # noqa: F401

    end = time.perf_counter()
    print(json.dumps({"landlab": middle - start, "landlab_avalanche": end - middle,
                      "numba_imported": "numba" in sys.modules}))


def _child_run(cell_size, duration):
    start = time.perf_counter()
    from _common import REFERENCE_FRICTION, reference_case

    from landlab_avalanche import AvalancheFlow

    imported = time.perf_counter()
    grid = reference_case(cell_size)
    flow = AvalancheFlow(grid, basal_friction_angle=REFERENCE_FRICTION)
    built = time.perf_counter()
    flow.run_one_step(duration)
    done = time.perf_counter()
    print(json.dumps({"imports": imported - start, "construction": built - imported, "simulation": done - built,
                      "substeps": flow.number_of_substeps, "nodes": grid.number_of_nodes,
                      "numba_imported": "numba" in sys.modules}))


def _run_child(*args):
    """(wall seconds of a fresh process running this script with ``args``, the JSON it printed)."""
    start = time.perf_counter()
    out = subprocess.run([sys.executable, os.path.join(HERE, "cold_start.py"), *args],
                         check=True, capture_output=True, text=True).stdout
    wall = time.perf_counter() - start
    return wall, json.loads(out.strip().splitlines()[-1])


def main(argv=None):
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--child-imports":
        _child_imports()
        return None
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--child-run":
        _child_run(float(sys.argv[2]), float(sys.argv[3]))
        return None
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--imports", type=int, default=5, help="processes timing the imports")
    parser.add_argument("--processes", type=int, default=3, help="whole processes of the reference case")
    parser.add_argument("--cells", type=float, default=5.0)
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args(argv)
    from _common import machine, table  # here, not at the top: only the children time imports

    print(f"machine: {machine()}")

    imports = [_run_child("--child-imports")[1] for _ in range(args.imports)]
    landlab_s = [f["landlab"] for f in imports]
    added = [f["landlab_avalanche"] for f in imports]
    numba_seen = any(f["numba_imported"] for f in imports)
    table(f"Imports in fresh processes ({args.imports} processes)",
          ["", "median (s)", "best (s)", "first process (s)"],
          [("import landlab", statistics.median(landlab_s), min(landlab_s), landlab_s[0]),
           ("import landlab_avalanche after it", statistics.median(added), min(added), added[0])])

    runs = [_run_child("--child-run", str(args.cells), str(args.duration)) for _ in range(args.processes)]
    rows = []
    for i, (wall, f) in enumerate(runs):
        numba_seen = numba_seen or f["numba_imported"]
        start_up = wall - f["imports"] - f["construction"] - f["simulation"]
        rows.append((i + 1, start_up, f["imports"], f["construction"], f["simulation"], f["substeps"], wall))
    walls = [wall for wall, _ in runs]
    table(f"Whole process, reference case at {args.cells:g} m, run_one_step({args.duration:g} s) "
          f"({runs[0][1]['nodes']} nodes)",
          ["process", "interpreter start-up and exit (s)", "imports (s)", "construction (s)", "simulation (s)",
           "sub-steps", "whole process (s)"], rows)
    print(f"\nfirst process {walls[0]:.2f} s, best of {len(walls)} {min(walls):.2f} s; "
          f"numba imported: {'yes' if numba_seen else 'no'}")
    first = runs[0][1]
    return {
        "import_landlab_median": statistics.median(landlab_s),
        "import_added_median": statistics.median(added),
        "import_added_best": min(added),
        "first_process": walls[0],
        "best_process": min(walls),
        "first_phases": {k: first[k] for k in ("imports", "construction", "simulation")},
        "cells": args.cells,
        "numba_imported": numba_seen,
    }


if __name__ == "__main__":
    main()
