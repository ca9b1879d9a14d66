"""Benchmark 5: where a first (cold-cache) process spends its time: imports, numba compilation per kernel, run.

Runs the 5 m reference case in a child process with an empty numba cache and
numba's compile-event recorder on. Each function's time is exclusive (the
functions it compiled on the way are counted as theirs); the recorder's
stamps are numba's (wall clock). Usage:
    python benchmarks/compile_cost.py [--cells 5] [--duration 20] [--top 12]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def _exclusive_times(buffer):
    """{function name: exclusive compile seconds} and the total of the outermost compilations."""
    stack, exclusive, total = [], {}, 0.0
    for stamp, event in buffer:
        if event.is_start:
            stack.append([stamp, 0.0])
            continue
        start, children = stack.pop()
        spent = stamp - start
        func = event.data["dispatcher"].py_func
        name = f"{func.__module__.rsplit('.', 1)[-1]}.{func.__name__}"
        if not func.__module__.startswith("landlab_avalanche"):
            name = f"(numba's own) {name}"  # an overload numba compiles for our code, e.g. builtins.impl
        exclusive[name] = exclusive.get(name, 0.0) + spent - children
        if stack:
            stack[-1][1] += spent
        else:
            total += spent
    return exclusive, total


def _child(cell_size, duration):
    t0 = time.perf_counter()
    from landlab_avalanche import AvalancheFlow
    from numba.core.event import install_recorder

    from reference_case import REFERENCE_FRICTION, reference_case

    imported = time.perf_counter() - t0
    with install_recorder("numba:compile") as recorder:
        start = time.perf_counter()
        grid = reference_case(cell_size)
        flow = AvalancheFlow(grid, basal_friction_angle=REFERENCE_FRICTION)
        built = time.perf_counter() - start
        start = time.perf_counter()
        flow.run_one_step(duration)
        wall = time.perf_counter() - start
    exclusive, compiling = _exclusive_times(recorder.buffer)
    print(json.dumps({"imports": imported, "compile": compiling, "construction": built, "simulation": wall,
                      "steps": flow.number_of_substeps, "functions": exclusive}))


def main(argv=None):
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--child":
        _child(float(sys.argv[2]), float(sys.argv[3]))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=float, default=5.0)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--top", type=int, default=12)
    args = parser.parse_args(argv)
    from _common import (  # here, not at the top: the child times its own imports
        machine,
        table,
    )

    print(f"machine: {machine()}")
    with tempfile.TemporaryDirectory() as cache:
        start = time.perf_counter()
        out = subprocess.run(
            [sys.executable, os.path.join(HERE, "compile_cost.py"), "--child", str(args.cells), str(args.duration)],
            env=dict(os.environ, NUMBA_CACHE_DIR=cache), check=True, capture_output=True, text=True,
        ).stdout
        whole = time.perf_counter() - start
    figures = json.loads(out.strip().splitlines()[-1])
    functions = sorted(figures["functions"].items(), key=lambda kv: -kv[1])
    rest = sum(t for _, t in functions[args.top:])
    rows = [(name, t, 100.0 * t / figures["compile"]) for name, t in functions[: args.top]]
    rows.append((f"{len(functions) - args.top} others", rest, 100.0 * rest / figures["compile"]))
    table(f"Compilation in a cold process, reference case at {args.cells:g} m (exclusive seconds per function)",
          ["function", "compile (s)", "share (%)"], rows)
    table("Cold process",
          ["imports (s)", "grid and component, compiling (s)", f"run_one_step({args.duration:g} s), compiling (s)",
           "compilation in those two (s)", "sub-steps", "whole process (s)"],
          [(figures["imports"], figures["construction"], figures["simulation"], figures["compile"], figures["steps"],
            whole)])


if __name__ == "__main__":
    main()
