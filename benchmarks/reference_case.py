"""Benchmark 2: the reference avalanche (150 m x 150 m x 1 m on a 35 deg plane into flat ground, 20 s).

Simulation wall time at 5 m and 2.5 m cells (after the kernels are loaded by a
one-second run on 50 m cells), sub-steps, peak memory, and the whole process
(imports, compilation or cache loading included) with a cold and a warm numba
cache. Usage:
    python benchmarks/reference_case.py [--cells 5 2.5] [--duration 20]
"""
import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

from _common import REFERENCE_FRICTION, machine, reference_case, table

HERE = os.path.dirname(os.path.abspath(__file__))


def simulate(cell_size, duration):
    """Build the case and run it; returns (simulation seconds, sub-steps, wet core nodes at the end, volume out)."""
    from landlab_avalanche import AvalancheFlow

    grid = reference_case(cell_size)
    flow = AvalancheFlow(grid, basal_friction_angle=REFERENCE_FRICTION)
    start = time.perf_counter()
    flow.run_one_step(duration)
    wall = time.perf_counter() - start
    wet = int((grid.at_node["avalanche__flow_depth"] > 0.0).sum())
    return wall, flow.number_of_substeps, wet, grid.number_of_nodes


def _peak_rss_mib():
    """Peak resident memory of this process (MiB): VmHWM, which (unlike ru_maxrss) starts afresh at exec."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _child(cell_size, duration):
    t0 = time.perf_counter()
    import landlab_avalanche  # noqa: F401  (imports count in the whole-process time)

    simulate(50.0, 1.0)  # load (or compile) the kernels: the whole-process time counts it, the simulation not
    wall, steps, wet, nodes = simulate(cell_size, duration)
    peak = _peak_rss_mib()
    print(f"{wall} {steps} {wet} {nodes} {peak} {time.perf_counter() - t0}")


def whole_process(cell_size, duration, cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    start = time.perf_counter()
    out = subprocess.run(
        [sys.executable, os.path.join(HERE, "reference_case.py"), "--child", str(cell_size), str(duration)],
        env=env, check=True, capture_output=True, text=True,
    ).stdout.split()
    total = time.perf_counter() - start
    wall, steps, wet, nodes, peak, _ = (float(v) for v in out)
    return total, wall, int(steps), int(wet), int(nodes), peak


def main(argv=None):
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--child":
        _child(float(sys.argv[2]), float(sys.argv[3]))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=float, nargs="+", default=[5.0, 2.5])
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args(argv)
    print(f"machine: {machine()}")
    rows = []
    for cell in args.cells:
        with tempfile.TemporaryDirectory() as cache:
            cold = whole_process(cell, args.duration, cache)  # empty numba cache: compiles
            warm = whole_process(cell, args.duration, cache)  # second process reads the cache
            rows.append((f"{cell:g} m", warm[4], warm[1], warm[2], warm[3], cold[0], warm[0], warm[5]))
    table(f"Reference case, {args.duration:g} s of flow, Coulomb mu = 0.4",
          ["cells", "nodes", "simulation (s)", "sub-steps", "wet nodes at end", "whole process, cold cache (s)",
           "whole process, warm cache (s)", "peak memory (MiB)"], rows)


if __name__ == "__main__":
    main()
