"""Run every benchmark, print its tables, then the targets of issues 13 and 21 against the figures measured.

Usage: python benchmarks/run_all.py [--quick]   (--quick: smaller grids and shorter runs, for a smoke test;
its targets table is not comparable to the targets)

Each benchmark's ``main`` prints its tables and returns its headline figures;
a benchmark that fails is reported (traceback) and its targets read "error",
the others still run. The wet-paths benchmark also measures the commit
before the engine issue (``BASELINE``) in a temporary worktree; the
real-size profile also measures the commit issue 21 started from
(``SPEED_BASELINE``, built in a temporary directory: a few minutes of compiling).
"""
import argparse
import importlib
import time
import traceback

import throughput
from _common import machine, table

BASELINE = "974ae70"  # the commit before the engine issue (issue 13)
SPEED_BASELINE = "5b322e9"  # main when issue 21 (fast on the paths users bring) started

FULL = {
    "throughput": [],
    "reference_case": [],
    "scaling": [],
    "memory": [],
    "cold_start": [],
    "scheme_floor": [],
    "wet_paths": ["--baseline", BASELINE],
    "threads": [],
    "recorder_memory": [],
    "cli_memory": [],
    "ensemble": [],
    "plastic_cost": [],
    "real_size": ["--repeats", "1", "--baseline", SPEED_BASELINE],
}
QUICK = {
    "throughput": ["--sizes", "100", "200", "--steps", "2"],
    "reference_case": ["--cells", "10", "--duration", "5"],
    "scaling": ["--cell", "10", "--duration", "5"],
    "memory": ["--size", "100"],
    "cold_start": ["--imports", "3", "--processes", "2", "--cells", "10", "--duration", "5"],
    "scheme_floor": ["--sizes", "100", "200", "--steps", "2"],
    "wet_paths": ["--size", "200", "--duration", "10", "--baseline", BASELINE, "--baseline-repeats", "1"],
    "threads": ["--sizes", "50", "100", "--steps", "5"],
    "recorder_memory": ["--rows", "150", "--cols", "180", "--cell", "15", "--release-nodes", "2000", "--duration", "20"],
    "cli_memory": ["--max-time", "10", "--min-elevation", "1000"],
    "ensemble": ["--members", "2", "--cell", "10"],
    "plastic_cost": ["--repeats", "1", "--paths", "diagonal"],
    "real_size": ["--cell", "20", "--max-time", "20", "--repeats", "1", "--baseline", SPEED_BASELINE],
}


def _rate(value):
    return f"{value / 1e6:.2f} M cell-updates/s"


def _throughput_rows(figures):
    """The 1000^2, 2-thread row (or the largest size and thread count measured) and its comparison rows."""
    sizes = figures["sizes"]
    n = 1000 if 1000 in sizes else max(sizes)
    by_threads = sizes[n]["threads"]
    t = 2 if 2 in by_threads else max(by_threads)
    at = by_threads[t]
    where = f"{n}^2, {t} thread{'s' if t > 1 else ''}"
    floor = at["floor"]
    return [
        ("default physics at 1000^2 on 2 threads: >= 8 M cell-updates/s", f"{_rate(at['yield_criterion'])} ({where})",
         at["yield_criterion"] >= 8e6),
        ("beside the row above: Landlab's OverlandFlow, same grid (one thread)", f"{_rate(sizes[n]['overland'])} ({n}^2)", None),
        ("beside the row above: the bare scheme (scheme_floor), same grid and threads",
         throughput.NO_FLOOR if floor is None else f"{_rate(floor)} ({where})", None),
    ]


def _reference_rows(figures):
    rows = []
    for cell, limit in ((5.0, 0.3), (2.5, 2.0)):
        target = f"reference case simulation at {cell:g} m: <= {limit:g} s"
        if cell in figures["cells"]:
            f = figures["cells"][cell]
            rows.append((target, f"{f['simulation']:.3f} s ({f['substeps']} sub-steps)", f["simulation"] <= limit))
        else:  # a quick run: the size it measured instead
            other = min(figures["cells"])
            f = figures["cells"][other]
            rows.append((target, f"not measured ({other:g} m, {figures['duration']:g} s: {f['simulation']:.3f} s)",
                         None))
    return rows


def _cold_rows(figures):
    phases = figures["first_phases"]
    return [
        ("whole first process, 5 m reference case: < 4 s",
         f"{figures['first_process']:.2f} s at {figures['cells']:g} m (imports {phases['imports']:.2f}, construction "
         f"{phases['construction']:.2f}, simulation {phases['simulation']:.2f}); best {figures['best_process']:.2f} s",
         figures["first_process"] < 4.0 if figures["cells"] == 5.0 else None),
        ("import landlab_avalanche adds < 0.3 s to import landlab",
         f"{figures['import_added_median']:.3f} s median, {figures['import_added_best']:.3f} s best "
         f"(import landlab {figures['import_landlab_median']:.2f} s)", figures["import_added_median"] < 0.3),
    ]


def _wet_rows(figures):
    rows = [("wet_paths: largest / smallest cost per wet cell <= 1.3", f"{figures['worst_ratio']:.2f}",
             figures["worst_ratio"] <= 1.3)]
    base = figures.get("baseline")
    if base is None or isinstance(base, str):
        rows.append((f"wet_paths gully: >= 5x faster than {BASELINE}", base or "not measured", None))
        return rows
    for kind, speedup in base["speedup"].items():
        old, new = base["paths"][kind]["wall"], figures["paths"][kind]["wall"]
        rows.append((f"wet_paths gully, {kind}: >= 5x faster than {BASELINE}",
                     f"{speedup:.2f}x ({old:.2f} s -> {new:.2f} s)", speedup >= 5.0))
    return rows


def _memory_rows(figures):
    created = figures["bytes_per_node"]["yield_criterion"]["at_creation"]
    return [("memory: <= 240 bytes per node at creation (default physics)",
             f"{created:.1f} bytes/node ({figures['size']}^2)", created <= 240.0)]


def _plastic_rows(figures):
    return [(f"implicit yield-set solve: <= 2x the capped law per simulated second, {case}", f"{ratio:.2f}x",
             ratio <= 2.0) for case, ratio in figures.items()]


def _real_size_rows(figures):
    names = TARGET_NAMES["real_size"]
    base = figures.get("baseline")
    if base is None or isinstance(base, str):
        return [(name, base or "not measured", None) for name in names]
    rows = []
    for name, key, target in zip(names, ("wet_substeps_per_s", "simulated_per_wall_s"), (3.0, 2.5)):
        ratio = base["ratios"][key]
        if ratio is None:
            rows.append((name, "n/a (a figure is missing on one side)", None))
            continue
        rows.append((name, f"{ratio:.2f}x ({base[key]:.3g} -> {figures[key]:.3g})", ratio >= target))
    return rows


TARGETS = [("plastic_cost", _plastic_rows), ("cold_start", _cold_rows), ("throughput", _throughput_rows),
           ("reference_case", _reference_rows),
           ("wet_paths", _wet_rows), ("memory", _memory_rows), ("real_size", _real_size_rows)]
TARGET_NAMES = {  # the rows shown when a benchmark failed
    "plastic_cost": ["implicit yield-set solve: <= 2x the capped law per simulated second"],
    "cold_start": ["whole first process, 5 m reference case: < 4 s",
                   "import landlab_avalanche adds < 0.3 s to import landlab"],
    "throughput": ["default physics at 1000^2 on 2 threads: >= 8 M cell-updates/s"],
    "reference_case": ["reference case simulation at 5 m: <= 0.3 s", "reference case simulation at 2.5 m: <= 2 s"],
    "wet_paths": ["wet_paths: largest / smallest cost per wet cell <= 1.3",
                  f"wet_paths gully: >= 5x faster than {BASELINE}"],
    "memory": ["memory: <= 240 bytes per node at creation (default physics)"],
    "real_size": [f"real_size, wet-cell sub-steps per second: >= 3x {SPEED_BASELINE}",
                  f"real_size, simulated seconds per wall second: >= 2.5x {SPEED_BASELINE}"],
}


def targets_table(results, quick):
    rows = []
    for name, make in TARGETS:
        figures = results.get(name)
        if isinstance(figures, dict):
            try:
                made = make(figures)
            except Exception as error:  # noqa: BLE001 (a missing figure must not hide the other targets)
                made = [(target, f"error reading the figures: {error!r}", None) for target in TARGET_NAMES[name]]
        else:
            why = f"error: {name} failed (see above)" if name in results else f"not run ({name})"
            made = [(target, why, None) for target in TARGET_NAMES[name]]
        for target, measured, met in made:
            verdict = "-" if met is None else ("yes" if met else "no")
            if quick and met is not None:
                verdict += " (quick run)"
            rows.append((target, measured, verdict))
    title = "Targets (issues 13 and 21)"
    if quick:
        title += ": figures from the --quick run (smaller grids, shorter runs), NOT comparable to the targets"
    print(f"\nmachine: {machine()}")
    table(title, ["target", "figure measured", "met"], rows)
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller grids and shorter runs (smoke test)")
    args = parser.parse_args(argv)
    plan = QUICK if args.quick else FULL
    results, started = {}, time.perf_counter()
    for name, module_args in plan.items():
        print(f"\n## {name} {' '.join(module_args)}".rstrip(), flush=True)
        start = time.perf_counter()
        try:  # imported here: scheme_floor needs numba, which only the bench extra installs
            results[name] = importlib.import_module(name).main(module_args)
        except Exception:  # noqa: BLE001 (report it and run the other benchmarks)
            traceback.print_exc()
            results[name] = None
        print(f"\n({name}: {time.perf_counter() - start:.0f} s)", flush=True)
    targets_table(results, args.quick)
    print(f"\n(all benchmarks: {time.perf_counter() - started:.0f} s)")
    return results


if __name__ == "__main__":
    main()
