"""Benchmark: the cost of the implicit yield-set solve against the capped law it replaces, in one run.

The capped law (``stress_solve="capped"``) is the default of the commit before
the implicit solve, unchanged (bit-identical on the fingerprinted runs), so the
two columns compare the pre-issue default with the new one on the same
machine at the same moment.  Cases: the reference avalanche at 5 m cells (20 s
of flow, Coulomb mu = 0.4) and the three paths of ``wet_paths.py`` (400 x 400
nodes of 5 m, Voellmy, 30 s).  Printed per case and law: wall time (best of
``--repeats``), sub-steps, wall time per simulated second, the ratio of the two,
and the solve's iterations per stage (mean, max).

    python benchmarks/plastic_cost.py [--repeats 2] [--paths aligned diagonal split]
"""
import argparse
import time

from _common import REFERENCE_FRICTION, machine, reference_case, table
from wet_paths import terrain

from landlab_avalanche import AvalancheFlow

LAWS = ("capped", "implicit")


def _run(make, duration, law, repeats):
    best = None
    for _ in range(repeats):
        grid, kwargs = make()
        flow = AvalancheFlow(grid, stress_solve=law, **kwargs)
        flow.run_one_step(0.05)  # first calls outside the timing
        flow._solver.plastic_stats.reset()
        steps0 = flow.number_of_substeps
        start = time.perf_counter()
        flow.run_one_step(duration)
        wall = time.perf_counter() - start
        stats = flow._solver.plastic_stats
        run = (wall, flow.number_of_substeps - steps0, stats.mean_iterations, stats.max_iterations)
        if best is None or run[0] < best[0]:
            best = run
    return best


def _reference():
    return reference_case(5.0), {"basal_friction_angle": REFERENCE_FRICTION}


def _path(kind):
    def make():
        grid, release = terrain(kind, 400, 5.0)
        grid.at_node["avalanche__flow_depth"][release] = 1.0
        return grid, {"basal_friction": "voellmy", "voellmy_mu": 0.2, "voellmy_xi": 2000.0, "thin_layer": 0.01}
    return make


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--paths", nargs="*", default=["aligned", "diagonal", "split"])
    args = parser.parse_args(argv)
    cases = [("reference case, 5 m, 20 s", _reference, 20.0)]
    cases += [(f"wet path {kind}, 400 x 400 x 5 m, 30 s", _path(kind), 30.0) for kind in args.paths]
    rows, ratios = [], {}
    for name, make, duration in cases:
        runs = {law: _run(make, duration, law, args.repeats) for law in LAWS}
        capped, implicit = runs["capped"], runs["implicit"]
        ratio = implicit[0] / capped[0]
        ratios[name] = ratio
        rows.append([name, capped[0], capped[1], implicit[0], implicit[1], ratio,
                     f"{implicit[2]:.1f} / {implicit[3]}"])
        print(f"{name}: capped {capped[0]:.2f} s, implicit {implicit[0]:.2f} s ({ratio:.2f}x)", flush=True)
    table(
        f"Cost of the implicit yield-set solve per simulated second ({machine()})",
        ["case", "capped: wall (s)", "sub-steps", "implicit: wall (s)", "sub-steps", "ratio (target <= 2)",
         "iterations per stage, mean / max"],
        rows,
    )
    return ratios


if __name__ == "__main__":
    main()
