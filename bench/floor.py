"""What bounds the loop's throughput: the transcendental functions it must evaluate.

One robot-step of the paper loop calls sin/cos 12 times (pose error 2, kinematic law 2, RK4
4 stages x 2) plus one hypot; `trig_floor` runs just those calls, in the same parallel layout
(robots across cores, steps in sequence), so its robot-steps/s is an upper bound for a loop
that computes exactly these functions with libm. `poly_lanes_floor` is the same bound for the
SIMD lane loop with poly_trig's polynomials (transcendentals = "poly", what "auto" picks for
the paper's loop): the same 12 sines and cosines (6 sincos_poly, each one reduction for both)
and one hypot_poly, in blocks of LANES robots with the inner loop over the block, as lanes.py
runs them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from syntrack.lanes import LANES
from syntrack.poly_trig import hypot_poly, sincos_poly


@njit(cache=True, parallel=True, error_model="numpy")
def trig_floor(n_robots, n_steps, out):
    for i in prange(n_robots):
        th = 0.001 * i
        acc = 0.0
        for _ in range(n_steps):
            for _stage in range(6):  # 6 x (sin, cos) = 12 calls
                s = math.sin(th)
                c = math.cos(th)
                acc += s * c
                th += 1e-3 + 1e-9 * acc
            acc += math.hypot(th, acc)
        out[i] = acc


@njit(cache=True, parallel=True, error_model="numpy")
def poly_lanes_floor(n_blocks, n_steps, out):
    for b in prange(n_blocks):
        th = np.empty(LANES)
        acc = np.zeros(LANES)
        for j in range(LANES):
            th[j] = 0.001 * (b * LANES + j)
        for _ in range(n_steps):
            for _stage in range(6):  # 6 x sincos = 12 values
                for j in range(LANES):
                    s, c = sincos_poly(th[j])
                    acc[j] += s * c
                    th[j] += 1e-3 + 1e-9 * acc[j]
            for j in range(LANES):
                acc[j] += hypot_poly(th[j], acc[j])
        out[b * LANES:(b + 1) * LANES] = acc


def floor_rate(n_robots: int, n_steps: int, poly: bool = False) -> float:
    """Robot-steps per second of the transcendental calls alone: libm's, or (poly) poly_trig's
    in SIMD lanes (n_robots rounded up to whole blocks)."""
    import time

    if poly:
        blocks = -(-n_robots // LANES)
        out = np.zeros(blocks * LANES)
        poly_lanes_floor(1, 10, out[:LANES])
        t = time.perf_counter()
        poly_lanes_floor(blocks, n_steps, out)
        return blocks * LANES * n_steps / (time.perf_counter() - t)
    out = np.zeros(n_robots)
    trig_floor(2, 10, out[:2])
    t = time.perf_counter()
    trig_floor(n_robots, n_steps, out)
    return n_robots * n_steps / (time.perf_counter() - t)
