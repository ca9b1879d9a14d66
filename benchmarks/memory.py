"""Benchmark 4: bytes the component allocates per grid node, and growth with the number of steps.

Counts every numpy allocation made while building AvalancheFlow (its fields
and its own arrays; the inputs are made beforehand) with tracemalloc, then
the memory still held after 10 and after 40 steps. Usage:
    python benchmarks/memory.py [--size 400]
"""
import argparse
import tracemalloc

from _common import machine, table, wet_plane

from landlab_avalanche import AvalancheFlow


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=400)
    args = parser.parse_args(argv)
    print(f"machine: {machine()}")
    for ep in ("yield_criterion", "savage_hutter", "hydrostatic"):  # first calls outside the measurement
        AvalancheFlow(wet_plane(20), earth_pressure=ep).run_one_step(0.1)
    rows, figures = [], {}
    for ep in ("yield_criterion", "savage_hutter", "hydrostatic"):
        grid = wet_plane(args.size)
        nodes = grid.number_of_nodes
        tracemalloc.start()
        base = tracemalloc.get_traced_memory()[0]
        flow = AvalancheFlow(grid, earth_pressure=ep)
        built = tracemalloc.get_traced_memory()[0] - base
        for _ in range(10):
            flow.run_one_step(flow.calc_time_step())
        after10 = tracemalloc.get_traced_memory()[0] - base
        for _ in range(30):
            flow.run_one_step(flow.calc_time_step())
        after40 = tracemalloc.get_traced_memory()[0] - base
        tracemalloc.stop()
        rows.append((ep, nodes, built / nodes, built / nodes / 8.0, after10 / nodes, after40 / nodes))
        figures[ep] = {"at_creation": built / nodes, "after_10": after10 / nodes, "after_40": after40 / nodes}
    table(f"Memory per node ({args.size}^2 grid)",
          ["earth pressure", "nodes", "bytes/node at creation", "float64 arrays", "bytes/node after 10 steps",
           "bytes/node after 40 steps"], rows)
    return {"size": args.size, "bytes_per_node": figures}


if __name__ == "__main__":
    main()
