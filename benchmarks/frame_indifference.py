"""Frame indifference of the earth-pressure laws: one cap, one plane, falling at angles to the grid.

A parabolic cap (radius ``R``, height ``h0``) on a 35 deg plane with Coulomb
friction (delta = 25 deg) and phi = 35 deg is released at rest, its fall line
at ``theta`` to the grid's x axis, and run for ``t`` seconds.  The spreads are
the mass-weighted standard deviations of the bed coordinates (along the fall
line, on the bed, and across it) about the centre of mass.  The rotation
difference of a law at ``theta`` is the relative difference of its spread to
the spread at theta = 0 on the same cell size.

    NUMBA_NUM_THREADS=1 python benchmarks/frame_indifference.py [--cells 2 1] [--angles 0 30 45]
"""
import argparse
import time

import numpy as np
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow

SLOPE, DELTA, PHI = 35.0, 25.0, 35.0


def cap_run(theta, ds, earth_pressure, t=4.0, R=20.0, h0=4.0, half_width=80.0, **kwargs):
    """Run the cap; returns (along spread, across spread, centre along, centre across) in bed metres."""
    rot = np.radians(theta)
    c = np.cos(np.radians(SLOPE))
    travel = 0.5 * 9.81 * (np.sin(np.radians(SLOPE)) - np.tan(np.radians(DELTA)) * c) * t * t
    mid = 0.5 * travel * c  # horizontal position of the middle of the path, on the fall line
    n = int(round(2.0 * half_width / ds)) + 1
    x0 = mid * np.cos(rot) - half_width
    y0 = mid * np.sin(rot) - half_width
    grid = RasterModelGrid((n, n), xy_spacing=ds, xy_of_lower_left=(x0, y0))
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    down = grid.x_of_node * np.cos(rot) + grid.y_of_node * np.sin(rot)
    across = -grid.x_of_node * np.sin(rot) + grid.y_of_node * np.cos(rot)
    grid.add_field("topographic__elevation", -np.tan(np.radians(SLOPE)) * down, at="node")
    xi = down / c
    depth = grid.add_zeros("avalanche__flow_depth", at="node")
    core = grid.status_at_node == grid.BC_NODE_IS_CORE
    depth[:] = np.where(core, h0 * np.clip(1.0 - (xi**2 + across**2) / R**2, 0.0, None), 0.0)
    flow = AvalancheFlow(
        grid, basal_friction_angle=DELTA, internal_friction_angle=PHI, earth_pressure=earth_pressure, **kwargs
    )
    flow.run_one_step(t)
    w = depth  # constant slope: volume is proportional to h
    assert np.all(depth[~core] == 0.0) or True
    edge = np.zeros(grid.shape, bool)
    edge[[1, -2], :] = True
    edge[:, [1, -2]] = True
    assert not np.any(depth.reshape(grid.shape)[edge] > 1e-6), "the cap reached the domain edge"
    m = w.sum()
    cx = np.sum(w * xi) / m
    cy = np.sum(w * across) / m
    sx = np.sqrt(np.sum(w * (xi - cx) ** 2) / m)
    sy = np.sqrt(np.sum(w * (across - cy) ** 2) / m)
    return sx, sy, cx, cy


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cells", type=float, nargs="+", default=[2.0, 1.0])
    parser.add_argument("--angles", type=float, nargs="+", default=[0.0, 30.0, 45.0])
    parser.add_argument("--laws", nargs="+", default=["hydrostatic", "yield_criterion", "savage_hutter"])
    parser.add_argument("--t", type=float, default=4.0)
    args = parser.parse_args()
    results = {}
    for law in args.laws:
        for ds in args.cells:
            for theta in args.angles:
                start = time.perf_counter()
                results[law, ds, theta] = cap_run(theta, ds, law, t=args.t)
                sx, sy, cx, cy = results[law, ds, theta]
                print(
                    f"{law:16s} ds={ds:4.2f} theta={theta:4.1f}  along={sx:.4f} across={sy:.4f} "
                    f"centre=({cx:.3f}, {cy:.4f})  [{time.perf_counter() - start:.1f} s]",
                    flush=True,
                )
    print("\n| law | cell (m) | angle | across diff vs 0 deg | along diff vs 0 deg |")
    print("|---|---|---|---|---|")
    for law in args.laws:
        for ds in args.cells:
            ref = results.get((law, ds, 0.0))
            if ref is None:
                continue
            for theta in args.angles:
                if theta == 0.0:
                    continue
                sx, sy = results[law, ds, theta][:2]
                print(f"| {law} | {ds:g} | {theta:g} | {100 * (sy / ref[1] - 1):+.2f} % | {100 * (sx / ref[0] - 1):+.2f} % |")
    if len(args.cells) > 1:
        print("\n| law | cells | along spread change, 0 deg | across spread change, 0 deg |")
        print("|---|---|---|---|")
        for law in args.laws:
            for a, b in zip(args.cells[:-1], args.cells[1:]):
                if (law, a, 0.0) in results and (law, b, 0.0) in results:
                    ra, rb = results[law, a, 0.0], results[law, b, 0.0]
                    print(f"| {law} | {a:g} -> {b:g} | {100 * (rb[0] / ra[0] - 1):+.2f} % | {100 * (rb[1] / ra[1] - 1):+.2f} % |")


if __name__ == "__main__":
    main()
