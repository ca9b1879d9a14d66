"""Measurements for the face-stress treatment of the earth-pressure laws (branch exchange-solve).

    OMP_NUM_THREADS=1 python benchmarks/exchange_solve.py --v3 4 2 1
    OMP_NUM_THREADS=1 python benchmarks/exchange_solve.py --rotation 2
    ... --sweeps 0   (the face-by-face cap of before)    ... --drive 0 / 3   (other drive settings)

V3: the one-dimensional parabolic cap under the yield criterion, a(5 s)
against its exact K_a solution.  Rotation: the cap of
benchmarks/frame_indifference.py at 30/45/60 deg against 0 deg.
"""
import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from frame_indifference import PHI, SLOPE, cap_1d_half_length, cap_run  # noqa: E402

from landlab_avalanche import analytic  # noqa: E402


def v3(cells):
    upsilon = 2.0 * math.sin(math.radians(PHI)) / math.sqrt(3.0 + math.sin(math.radians(PHI)) ** 2)
    k_a = (1.0 - upsilon) / (1.0 + upsilon)
    exact = analytic.parabolic_cap_1d_half_length(5.0, 80.0, 4.0, SLOPE, K=k_a)
    print(f"V3 under the yield criterion, exact a(5 s) = {exact:.3f} m")
    for ds in cells:
        start = time.perf_counter()
        a = cap_1d_half_length(ds)
        print(f"  {ds:g} m: a = {a:.3f} m  ({100 * (a / exact - 1):+.2f} %)  [{time.perf_counter() - start:.1f} s]", flush=True)


def rotation(ds, laws):
    for law in laws:
        ref = np.array(cap_run(0.0, ds, law)[:2])
        worst = [0.0, 0.0]
        for theta in (30.0, 45.0, 60.0):
            s = np.array(cap_run(theta, ds, law)[:2])
            d = s / ref - 1.0
            print(f"  {law} {ds:g} m {theta:g} deg: along {100 * d[0]:+.2f} %, across {100 * d[1]:+.2f} %", flush=True)
            worst = [max(worst[0], abs(d[0])), max(worst[1], abs(d[1]))]
        print(f"{law} {ds:g} m worst across / along: {100 * worst[1]:.2f} % / {100 * worst[0]:.2f} %  (aligned {ref[0]:.4f}, {ref[1]:.4f})", flush=True)


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--v3", type=float, nargs="*")
    p.add_argument("--rotation", type=float, nargs="*")
    p.add_argument("--laws", nargs="+", default=["yield_criterion", "savage_hutter", "hydrostatic"])
    p.add_argument("--sweeps", type=int, help="exchange.EXCHANGE_SWEEPS (0: the face-by-face cap, as before)")
    p.add_argument("--drive", type=int, help="exchange.EXCHANGE_DRIVE (0: no part drives, 2: shear, 3: both)")
    p.add_argument("--solve-sh", action="store_true", help="solve Savage-Hutter's faces too")
    a = p.parse_args()
    from landlab_avalanche.numerics import exchange

    if a.sweeps is not None:
        exchange.EXCHANGE_SWEEPS = a.sweeps
    if a.drive is not None:
        exchange.EXCHANGE_DRIVE = a.drive
    if getattr(a, "solve_sh", False):
        exchange.EXCHANGE_SOLVED_MODELS = (1, 2)
    if a.v3:
        v3(a.v3)
    if a.rotation:
        for ds in a.rotation:
            rotation(ds, a.laws)
