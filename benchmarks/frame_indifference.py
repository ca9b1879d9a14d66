"""Frame indifference of the earth-pressure laws: one cap, one plane, falling at angles to the grid.

A parabolic cap (radius ``R``, height ``h0``) on a 35 deg plane with Coulomb
friction (delta = 25 deg) and phi = 35 deg is released at rest, its fall line
at ``theta`` to the grid's x axis, and run for ``t`` seconds.  The spreads are
the mass-weighted standard deviations of the bed coordinates (along the fall
line, on the bed, and across it) about the centre of mass.  The rotation
difference of a law at ``theta`` is the relative difference of its spread to
the spread at theta = 0 on the same cell size.

    OMP_NUM_THREADS=1 python benchmarks/frame_indifference.py [--cells 2 1] [--angles 0 30 45]
    OMP_NUM_THREADS=1 python benchmarks/frame_indifference.py --convergence
    OMP_NUM_THREADS=1 python benchmarks/frame_indifference.py --case channel --t 5

``--convergence``: the self-convergence of the aligned cap at 4, 2, 1 and
0.5 m cells (spreads, their changes per halving and the observed order
``log2(change / next change)``), and the one-dimensional parabolic cap of V3
under the yield-criterion law, whose exact solution is V3's with the
law's active K_a = (1 - upsilon) / (1 + upsilon) (plane-strain extension,
Matsuoka-Nakai, phi = 35 deg) once the strain rate is well above gd_0.
"""
import argparse
import time

import numpy as np
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow

SLOPE, DELTA, PHI = 35.0, 25.0, 35.0


def _released_cap(theta, ds, earth_pressure, t, R, h0, half_width, channel_width, **kwargs):
    """Release a cap on the 35 deg plane (or in its channel), fall line at ``theta``, and run it; the spreads.

    ``channel_width`` None: the plane; else the channel's sides rise at 30 deg
    that far from its axis (``z = ... + rise (across / width)^2``).  Returns
    (along spread, across spread, centre along, centre across): the
    volume-weighted standard deviations and means of the bed coordinate
    along the fall line and of the horizontal one across it (m).
    """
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
    z = -np.tan(np.radians(SLOPE)) * down
    cross_slope = 0.0
    if channel_width is not None:
        rise = 0.5 * channel_width * np.tan(np.radians(30.0))  # slope tan 30 deg at channel_width
        z = z + rise * (across / channel_width) ** 2
        cross_slope = 2.0 * rise * across / channel_width**2
    grid.add_field("topographic__elevation", z, at="node")
    xi = down / c
    depth = grid.add_zeros("avalanche__flow_depth", at="node")
    core = grid.status_at_node == grid.BC_NODE_IS_CORE
    depth[:] = np.where(core, h0 * np.clip(1.0 - (xi**2 + across**2) / R**2, 0.0, None), 0.0)
    flow = AvalancheFlow(
        grid, basal_friction_angle=DELTA, internal_friction_angle=PHI, earth_pressure=earth_pressure, **kwargs
    )
    flow.run_one_step(t)
    edge = np.zeros(grid.shape, bool)
    edge[[1, -2], :] = True
    edge[:, [1, -2]] = True
    assert not np.any(depth.reshape(grid.shape)[edge] > 1e-6), "the flow reached the domain edge"
    # volume per node: the bed-normal thickness over cos(beta) (constant on the plane)
    w = depth * np.sqrt(1.0 + np.tan(np.radians(SLOPE)) ** 2 + cross_slope**2)
    m = w.sum()
    cx = np.sum(w * xi) / m
    cy = np.sum(w * across) / m
    sx = np.sqrt(np.sum(w * (xi - cx) ** 2) / m)
    sy = np.sqrt(np.sum(w * (across - cy) ** 2) / m)
    return sx, sy, cx, cy


def cap_run(theta, ds, earth_pressure, t=4.0, R=20.0, h0=4.0, half_width=80.0, **kwargs):
    """Run the cap on the plane; returns (along spread, across spread, centre along, centre across) in bed metres."""
    return _released_cap(theta, ds, earth_pressure, t, R, h0, half_width, None, **kwargs)


def channel_run(theta, ds, earth_pressure, t=5.0, R=12.0, h0=3.0, width=18.0, half_width=70.0, **kwargs):
    """A cap released in a parabolic channel falling at ``theta`` to the grid; the spreads as ``cap_run``'s.

    The shear-dominated case: the channel (its sides rise at 30 deg
    ``width`` metres from its axis) turns the spreading cap back on itself,
    so the flow is compressed across while it stretches along and shears at
    the sides.
    """
    return _released_cap(theta, ds, earth_pressure, t, R, h0, half_width, width, **kwargs)


def cap_1d_half_length(ds, earth_pressure="yield_criterion", t=5.0, a0=80.0, h0=4.0, **kwargs):
    """Half-length (m) at ``t`` of V3's cap (35 deg, delta = 25 deg) on a strip of ``ds`` cells."""
    import sys
    import os

    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
    from builders import inclined_strip, set_release

    from landlab_avalanche import analytic

    grid, s = inclined_strip(ds, SLOPE, -110.0, 140.0, rows=3)
    h = set_release(grid, analytic.parabolic_cap_1d(s, 0.0, a0, h0, SLOPE, DELTA)[0])
    flow = AvalancheFlow(
        grid, basal_friction_angle=DELTA, internal_friction_angle=PHI, earth_pressure=earth_pressure, **kwargs
    )
    flow.run_one_step(t)
    centre = np.sum(h * s) / h.sum()
    return float(np.sqrt(5.0 * np.sum(h * (s - centre) ** 2) / h.sum()))


def convergence(cells=(4.0, 2.0, 1.0, 0.5)):
    from landlab_avalanche import analytic

    print("\n### Self-convergence of the aligned cap (R = 20 m, h0 = 4 m, 35 deg, t = 4 s)\n")
    for law in ("hydrostatic", "yield_criterion"):
        runs = [cap_run(0.0, ds, law)[:2] for ds in cells]
        print(f"| {law} | " + " | ".join(f"{ds:g} m" for ds in cells) + " | changes per halving | observed order |")
        for i, name in enumerate(("along", "across")):
            values = [r[i] for r in runs]
            changes = np.diff(values)
            orders = [np.log2(abs(a / b)) for a, b in zip(changes[:-1], changes[1:])]
            print(
                f"| {name} spread (m) | " + " | ".join(f"{v:.4f}" for v in values) + " | "
                + ", ".join(f"{c:+.4f}" for c in changes) + " | " + ", ".join(f"{p:.2f}" for p in orders) + " |"
            )
    upsilon = 2.0 * np.sin(np.radians(PHI)) / np.sqrt(3.0 + np.sin(np.radians(PHI)) ** 2)
    k_a = (1.0 - upsilon) / (1.0 + upsilon)
    exact = analytic.parabolic_cap_1d_half_length(5.0, 80.0, 4.0, SLOPE, K=k_a)
    at_one = analytic.parabolic_cap_1d_half_length(5.0, 80.0, 4.0, SLOPE)
    print(f"\n### V3 cap under the yield criterion: a(5 s), exact {exact:.3f} m (K_a = {k_a:.4f}); K = 1: {at_one:.3f} m\n")
    print("| cell (m) | a(5 s) (m) | error vs K_a solution |")
    print("|---|---|---|")
    for ds in cells:
        a = cap_1d_half_length(ds)
        print(f"| {ds:g} | {a:.3f} | {100 * (a / exact - 1):+.2f} % |")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cells", type=float, nargs="+", default=[2.0, 1.0])
    parser.add_argument("--angles", type=float, nargs="+", default=[0.0, 30.0, 45.0])
    parser.add_argument("--laws", nargs="+", default=["hydrostatic", "yield_criterion", "savage_hutter"])
    parser.add_argument("--t", type=float, default=4.0)
    parser.add_argument("--convergence", action="store_true")
    parser.add_argument("--case", choices=("cap", "channel"), default="cap",
                        help="the cap on a plane, or a cap released in a parabolic channel (channel_run)")
    args = parser.parse_args()
    if args.convergence:
        convergence()
        return
    results = {}
    for law in args.laws:
        for ds in args.cells:
            for theta in args.angles:
                start = time.perf_counter()
                run = channel_run if args.case == "channel" else cap_run
                results[law, ds, theta] = run(theta, ds, law, t=args.t)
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
