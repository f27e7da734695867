"""The paper's closed loop as a user would write it without syntrack: a plain-Python RK4 loop.

Same model (eq. 9 corrected), same laws (19) and (25) with the analytic derivatives, same
zero-order hold; the reference comes from syntrack's table so only the loop differs. Used by
bench/run.py as the baseline that syntrack's compiled loop is compared against.
"""

from __future__ import annotations

import math

import numpy as np

from syntrack.robot import RobotParams


def simulate_plain(ref_table: np.ndarray, robot: RobotParams, x0, dt_s: float,
                   k_x=2.8, k_y=0.1, k_theta=0.1, T_v=0.1, T_w=0.1) -> np.ndarray:
    """Positions (x, y) [m] per sample, shape (n, 2), of a clean run (no disturbance)."""
    mcd = robot.chassis_mass_kg * robot.com_offset_m
    r, l = robot.wheel_radius_m, robot.half_track_m
    M_v, M_w = robot.linear_inertia_kg, robot.angular_inertia_kgm2
    x, y, th, v, w = (float(c) for c in x0)
    n = ref_table.shape[0]
    xy = np.empty((n, 2))

    def rates(th, v, w, tau_v, tau_w):
        return (v * math.cos(th), v * math.sin(th), w,
                (tau_v / r + mcd * w * w) / M_v, (l / r * tau_w - mcd * v * w) / M_w)

    for k in range(n):
        xr, yr, thr, vr, wr, dvr, dwr = ref_table[k]
        c, s = math.cos(th), math.sin(th)
        ex, ey = c * (xr - x) + s * (yr - y), -s * (xr - x) + c * (yr - y)
        eth = math.atan2(math.sin(thr - th), math.cos(thr - th))
        xy[k] = x, y
        if k == n - 1:
            break
        ce, se = math.cos(eth), math.sin(eth)
        vc = vr * ce + k_x * ex
        wc = wr + (ey * vr + k_y * se) / k_theta
        dex, dey, deth = -v + ey * w + vr * ce, -ex * w + vr * se, wr - w
        dvc = dvr * ce - vr * se * deth + k_x * dex
        dwc = dwr + (dvr * ey + vr * dey + k_y * ce * deth) / k_theta
        tau_v = r * M_v * (dvc - (v - vc) / T_v) - r * mcd * w * w
        tau_w = (r / l) * M_w * (dwc - (w - wc) / T_w) + (r / l) * mcd * v * w
        s0 = (x, y, th, v, w)
        k1 = rates(th, v, w, tau_v, tau_w)
        h = 0.5 * dt_s
        s1 = [a + h * b for a, b in zip(s0, k1, strict=True)]
        k2 = rates(s1[2], s1[3], s1[4], tau_v, tau_w)
        s2 = [a + h * b for a, b in zip(s0, k2, strict=True)]
        k3 = rates(s2[2], s2[3], s2[4], tau_v, tau_w)
        s3 = [a + dt_s * b for a, b in zip(s0, k3, strict=True)]
        k4 = rates(s3[2], s3[3], s3[4], tau_v, tau_w)
        x, y, th, v, w = (a + dt_s / 6.0 * (b + 2 * c2 + 2 * d + e)
                          for a, b, c2, d, e in zip(s0, k1, k2, k3, k4, strict=True))
    return xy
