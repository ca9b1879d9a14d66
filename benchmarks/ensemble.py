"""Benchmark 11: members per minute of an ensemble of the reference avalanche, serial versus a local dask cluster.

The reference case (``_common.reference_case(5.0)``: 150 m x 150 m x 1 m on a
35 deg plane into flat ground, 121 x 501 nodes) is written as a DEM and a
release mask (ESRI ASCII, walls on all four edges: the flow stops 700 m short
of the east edge) and run as ``landlab-avalanche ensemble`` runs it: every
member to rest (kinetic energy below 1 % of its peak) from its own grid, with
the basal friction angle spread evenly over REFERENCE_FRICTION +- 1 deg.
The serial path runs the members one after the other in this process (the
kernels on their default OpenMP threads); the local cluster runs them on
``--workers`` processes of one thread each (OMP_NUM_THREADS=1). Members per
minute of the cluster count from submission to the last result, with the
cluster already started; its start-up is shown beside. Usage:
    python benchmarks/ensemble.py [--members 6] [--workers 2] [--cell 5]
"""
import argparse
import os
import tempfile
import time

import numpy as np

from _common import REFERENCE_FRICTION, machine, reference_case, table


def write_case(directory, cell_size):
    """The reference case as dem.asc and release.asc in ``directory``; returns the checked run configuration."""
    from landlab_avalanche.config import check_config
    from landlab_avalanche.io import write_raster

    grid = reference_case(cell_size)
    released = grid.add_field("release_mask", (grid.at_node["avalanche__flow_depth"] > 0.0).astype(float),
                              at="node")
    assert released.sum() > 0
    write_raster(grid, "topographic__elevation", os.path.join(directory, "dem.asc"))
    write_raster(grid, "release_mask", os.path.join(directory, "release.asc"))
    raw = {
        "dem": {"path": "dem.asc", "boundaries": "closed"},
        "release": {"mask": "release.asc", "thickness": 1.0},
        "physics": {"basal_friction_angle": REFERENCE_FRICTION},
        "run": {"max_time": 300.0, "stop_fraction": 0.01},
    }
    return check_config(raw, base=directory)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--members", type=int, default=6, help="members of the ensemble (default 6)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="workers of the local cluster (default: the number of CPUs)")
    parser.add_argument("--cell", type=float, default=5.0, help="cell size of the reference case (m, default 5)")
    args = parser.parse_args(argv)
    import distributed

    from landlab_avalanche import ensemble

    print(f"machine: {machine()}")
    with tempfile.TemporaryDirectory() as directory:
        config = write_case(directory, args.cell)
        spread = [REFERENCE_FRICTION - 1.0, REFERENCE_FRICTION + 1.0]
        members = ensemble.members_of(
            {"basal_friction_angle": {"range": spread, "count": args.members}}, config)
        start = time.perf_counter()
        serial = ensemble.run_ensemble(config, members, scheduler="serial")
        serial_wall = time.perf_counter() - start

        start = time.perf_counter()
        # on the loopback only, as the command's own cluster (no dashboard)
        cluster = distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                           host="127.0.0.1", dashboard_address=None, env={"OMP_NUM_THREADS": "1"})
        client = distributed.Client(cluster)
        startup = time.perf_counter() - start
        try:
            start = time.perf_counter()
            parallel = ensemble.run_ensemble(config, members, scheduler=client)
            parallel_wall = time.perf_counter() - start
        finally:
            client.close()
            cluster.close()
    same = bool(np.array_equal(serial["reach_probability"].values, parallel["reach_probability"].values))
    member_wall = serial["wall_time"].values
    rows = [
        ("serial (this process)", args.members, serial_wall, 60.0 * args.members / serial_wall, "-"),
        (f"local cluster ({args.workers} x 1 thread)", args.members, parallel_wall,
         60.0 * args.members / parallel_wall, startup),
    ]
    table(f"Ensemble of the reference case ({args.cell:g} m cells, {serial.sizes['x']} x {serial.sizes['y']} nodes), "
          f"basal friction {spread[0]:.2f}-{spread[1]:.2f} deg, each member to rest",
          ["scheduler", "members", "wall (s)", "members / min", "cluster start-up (s)"], rows)
    cluster_wall = parallel["wall_time"].values
    print(f"\nserial member: {member_wall.min():.2f}-{member_wall.max():.2f} s; cluster member (one thread): "
          f"{cluster_wall.min():.2f}-{cluster_wall.max():.2f} s; simulated "
          f"{serial['simulated_time'].values.min():.1f}-{serial['simulated_time'].values.max():.1f} s; runout "
          f"{serial['runout_length'].values.min():.0f}-{serial['runout_length'].values.max():.0f} m; "
          f"cluster maps identical to serial: {same}")
    return {
        "members": args.members,
        "workers": args.workers,
        "serial_members_per_minute": 60.0 * args.members / serial_wall,
        "cluster_members_per_minute": 60.0 * args.members / parallel_wall,
        "cluster_startup": startup,
        "serial_member_seconds": float(np.median(member_wall)),
        "cluster_member_seconds": float(np.median(cluster_wall)),
        "identical": same,
    }


if __name__ == "__main__":
    main()
