"""Run every benchmark and print its tables (the figures quoted in the README's performance section).

Usage: python benchmarks/run_all.py [--quick]   (--quick: smaller grids, for a smoke test)
"""
import sys


import cold_start
import memory
import reference_case
import scaling
import scheme_floor
import throughput
import wet_paths


def main():
    quick = "--quick" in sys.argv[1:]
    throughput.main(["--sizes", "100", "200", "--steps", "2"] if quick else [])
    reference_case.main(["--cells", "10", "--duration", "5"] if quick else [])
    scaling.main(["--cell", "10", "--duration", "5"] if quick else [])
    memory.main(["--size", "100"] if quick else [])
    cold_start.main(["--cells", "10", "--duration", "5"] if quick else [])
    scheme_floor.main(["--sizes", "100", "200", "--steps", "2"] if quick else [])
    wet_paths.main(["--size", "200", "--duration", "10"] if quick else [])


if __name__ == "__main__":
    main()
