"""Benchmark 6: a bare implementation of the numerical scheme the model asks for, beside Landlab's OverlandFlow.

The model's numerical requirements (limited MUSCL reconstruction, an HLL
flux, two-stage SSP Runge-Kutta) written bare: shallow water, every cell
wet, no earth-pressure law, boundaries, rest test, CFL reduction or
wet-region tracking; numba, parallel rows, ``fastmath`` (which the package
does not use), each limited slope computed once (carried along a row in x,
a pass of its own in y). Then the same with the two sources every avalanche
model has, gravity along a 30 deg bed and Coulomb friction, folded into the
update. It is one implementation, not a proven lower bound; neither the
package nor its tests use it. It shows what the scheme alone costs in this
language on this machine, so that the figures of ``throughput.py`` can be
read against it.

It prints cell-updates per second (one full two-stage step of one updated
cell) on fully wet grids, for a smooth and a noisy state and with the
sources, beside OverlandFlow on the same grid in the same process, and the
whole time of a cold process (empty numba cache) that imports numba and
Landlab, compiles the floor kernels and takes one step. Usage:
    python benchmarks/scheme_floor.py [--sizes 250 1000 2000] [--steps 10] [--threads 1 2]
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np
from numba import njit, prange

HERE = os.path.dirname(os.path.abspath(__file__))
G = 9.81


@njit(fastmath=True)
def _minmod(a, b, c):
    """Minmod-limited slope of b between a and c."""
    left = b - a
    right = c - b
    if left * right <= 0.0:
        return 0.0
    return left if abs(left) < abs(right) else right


@njit(fastmath=True)
def _hll(h_l, u_l, v_l, h_r, u_r, v_r):
    """HLL flux of (h, h u, h v) across a face with normal velocity u and tangential v."""
    c_l = np.sqrt(G * h_l)
    c_r = np.sqrt(G * h_r)
    s_l = min(u_l - c_l, u_r - c_r, 0.0)
    s_r = max(u_l + c_l, u_r + c_r, 0.0)
    inv = 1.0 / (s_r - s_l)
    f_l = (h_l * u_l, h_l * u_l * u_l + 0.5 * G * h_l * h_l, h_l * u_l * v_l)
    f_r = (h_r * u_r, h_r * u_r * u_r + 0.5 * G * h_r * h_r, h_r * u_r * v_r)
    jump = (h_r - h_l, h_r * u_r - h_l * u_l, h_r * v_r - h_l * v_l)
    return (
        (s_r * f_l[0] - s_l * f_r[0] + s_l * s_r * jump[0]) * inv,
        (s_r * f_l[1] - s_l * f_r[1] + s_l * s_r * jump[1]) * inv,
        (s_r * f_l[2] - s_l * f_r[2] + s_l * s_r * jump[2]) * inv,
    )


@njit(parallel=True, fastmath=True)
def floor_slopes_y(H, U, V, S):
    """Minmod-limited slopes of H, U, V along y of every interior cell, once (each serves two y faces)."""
    n_rows, n_cols = H.shape
    for r in prange(2, n_rows - 1):
        for c in range(2, n_cols - 2):
            S[0, r, c] = _minmod(H[r - 1, c], H[r, c], H[r + 1, c])
            S[1, r, c] = _minmod(U[r - 1, c], U[r, c], U[r + 1, c])
            S[2, r, c] = _minmod(V[r - 1, c], V[r, c], V[r + 1, c])


@njit(parallel=True, fastmath=True)
def floor_fluxes(H, U, V, S, FX, FY):
    """HLL fluxes on the x and y faces of the interior, from minmod-limited face values (y slopes in S)."""
    n_rows, n_cols = H.shape
    for r in prange(2, n_rows - 2):
        s_h = _minmod(H[r, 0], H[r, 1], H[r, 2])
        s_u = _minmod(U[r, 0], U[r, 1], U[r, 2])
        s_v = _minmod(V[r, 0], V[r, 1], V[r, 2])
        for c in range(1, n_cols - 2):  # the face between columns c and c + 1; slopes carried along the row
            t_h = _minmod(H[r, c], H[r, c + 1], H[r, c + 2])
            t_u = _minmod(U[r, c], U[r, c + 1], U[r, c + 2])
            t_v = _minmod(V[r, c], V[r, c + 1], V[r, c + 2])
            FX[0, r, c], FX[1, r, c], FX[2, r, c] = _hll(
                H[r, c] + 0.5 * s_h, U[r, c] + 0.5 * s_u, V[r, c] + 0.5 * s_v,
                H[r, c + 1] - 0.5 * t_h, U[r, c + 1] - 0.5 * t_u, V[r, c + 1] - 0.5 * t_v,
            )
            s_h, s_u, s_v = t_h, t_u, t_v
        for c in range(2, n_cols - 2):  # the face between rows r and r + 1
            f_h, f_v, f_u = _hll(
                H[r, c] + 0.5 * S[0, r, c], V[r, c] + 0.5 * S[2, r, c], U[r, c] + 0.5 * S[1, r, c],
                H[r + 1, c] - 0.5 * S[0, r + 1, c], V[r + 1, c] - 0.5 * S[2, r + 1, c],
                U[r + 1, c] - 0.5 * S[1, r + 1, c],
            )
            FY[0, r, c], FY[1, r, c], FY[2, r, c] = f_h, f_u, f_v


@njit(parallel=True, fastmath=True)
def floor_update(H, U, V, H0, U0, V0, FX, FY, dt_dx, weight, BX, BY, COS, g_dt, tan_delta, sources):
    """Forward-Euler update of the interior, blended with the step's start state by ``weight`` (Heun).

    With ``sources``, also gravity along a bed of gradient (BX, BY) and
    Coulomb friction ``tan_delta`` (the speed reduced, never reversed), ``g_dt``
    being g times the step (m/s).
    """
    n_rows, n_cols = H.shape
    keep = 1.0 - weight
    for r in prange(3, n_rows - 3):
        for c in range(3, n_cols - 3):
            h = H[r, c] - dt_dx * (FX[0, r, c] - FX[0, r, c - 1] + FY[0, r, c] - FY[0, r - 1, c])
            qx = H[r, c] * U[r, c] - dt_dx * (FX[1, r, c] - FX[1, r, c - 1] + FY[1, r, c] - FY[1, r - 1, c])
            qy = H[r, c] * V[r, c] - dt_dx * (FX[2, r, c] - FX[2, r, c - 1] + FY[2, r, c] - FY[2, r - 1, c])
            h_new = weight * H0[r, c] + keep * h
            u = (weight * H0[r, c] * U0[r, c] + keep * qx) / h_new
            v = (weight * H0[r, c] * V0[r, c] + keep * qy) / h_new
            if sources:  # the stage's share (keep) of the step's gravity and friction
                cos_b = COS[r, c]
                u -= keep * g_dt * cos_b * cos_b * BX[r, c]
                v -= keep * g_dt * cos_b * cos_b * BY[r, c]
                speed = np.sqrt(u * u + v * v)
                factor = max(speed - keep * g_dt * tan_delta * cos_b, 0.0) / speed if speed > 0.0 else 0.0
                u *= factor
                v *= factor
            U[r, c] = u
            V[r, c] = v
            H[r, c] = h_new


def floor_state(n, noisy=False, seed=0):
    """A fully wet n x n state and its work arrays.

    Smooth: a 1 m layer with a 0.3 m mound and velocities of up to 0.5 m/s
    varying over the grid, like the fully wet planes of ``throughput.py``.
    Noisy: 1 m to 1.1 m deep and up to 0.1 m/s at random, so that the limiter's
    branches cannot be predicted (the worst case for the processor).
    """
    if noisy:
        rng = np.random.default_rng(seed)
        h = 1.0 + 0.1 * rng.random((n, n))
        u = 0.1 * rng.random((n, n))
        v = 0.1 * rng.random((n, n))
    else:
        y, x = np.mgrid[0:n, 0:n] / n
        h = 1.0 + 0.3 * np.exp(-((x - 0.5) ** 2 + (y - 0.5) ** 2) / 0.05)
        u = 0.5 * np.sin(3.0 * x)
        v = 0.2 * np.cos(2.0 * y)
    slope = np.full((n, n), -np.tan(np.radians(30.0)))  # a 30 deg plane descending toward +x
    terrain = (slope, np.zeros((n, n)), 1.0 / np.sqrt(1.0 + slope * slope))
    work = (np.zeros((3, n, n)), np.zeros((3, n, n)), np.zeros((3, n, n)))  # y slopes, x and y face fluxes
    return (h, u, v, h.copy(), u.copy(), v.copy(), *work, *terrain)


def floor_step(state, sources=False, dt_dx=0.02):
    """One two-stage SSP Runge-Kutta step (1 m cells), with gravity and Coulomb friction (delta = 25 deg) if asked."""
    h, u, v, h0, u0, v0, sy, fx, fy, bx, by, cos_b = state
    h0[:], u0[:], v0[:] = h, u, v
    extra = (bx, by, cos_b, G * dt_dx, np.tan(np.radians(25.0)), sources)
    for weight in (0.0, 0.5):
        floor_slopes_y(h, u, v, sy)
        floor_fluxes(h, u, v, sy, fx, fy)
        floor_update(h, u, v, h0, u0, v0, fx, fy, dt_dx, weight, *extra)


def floor_rate(n, steps, noisy=False, sources=False):
    """(cell-updates per second, seconds per step) of the floor scheme on an n x n grid."""
    state = floor_state(n, noisy)
    floor_step(state, sources)  # compile and warm up
    start = time.perf_counter()
    for _ in range(steps):
        floor_step(state, sources)
    wall = time.perf_counter() - start
    if not np.isfinite(state[0]).all():
        raise RuntimeError("the floor scheme blew up: its figures would mean nothing")
    return (n - 6) ** 2 * steps / wall, wall / steps  # the cells floor_update updates


def cold_process():
    """Seconds of a process with an empty numba cache: imports, compiling the floor kernels, one step on 200^2."""
    code = (
        f"import sys; sys.path.insert(0, {HERE!r})\n"
        "import landlab, scheme_floor\n"
        "scheme_floor.floor_step(scheme_floor.floor_state(200))\n"
    )
    with tempfile.TemporaryDirectory() as cache:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], env=dict(os.environ, NUMBA_CACHE_DIR=cache), check=True)
        return time.perf_counter() - start


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[250, 1000, 2000])
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args(argv)
    from _common import machine, table
    from throughput import overland_rate

    print(f"machine: {machine()}")
    rows, figures = [], {}
    for n in args.sizes:
        of_rate, _ = overland_rate(n, min(args.steps, 5))
        figures[n] = {"overland": of_rate, "threads": {}}
        for threads in args.threads:
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
            rate, step = floor_rate(n, args.steps)
            noisy, _ = floor_rate(n, args.steps, noisy=True)
            sourced, _ = floor_rate(n, args.steps, sources=True)
            rows.append((f"{n}^2", threads, rate, step, noisy, sourced, of_rate, rate / of_rate, sourced / of_rate))
            figures[n]["threads"][threads] = {"smooth": rate, "noisy": noisy, "sources": sourced}
    table("Bare scheme (MUSCL + HLL + SSP-RK2, all wet), cell-updates per second",
          ["grid", "threads", "smooth state", "s per step", "noisy state", "+ gravity and Coulomb friction",
           "OverlandFlow", "ratio (smooth)", "ratio (+ sources)"], rows)
    cold = cold_process()
    print(f"\ncold process (empty cache), imports + compiling the floor kernels + one step: {cold:.2f} s")
    return {"sizes": figures, "cold_process": cold}


if __name__ == "__main__":
    main()
