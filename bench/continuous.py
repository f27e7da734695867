"""The paper's closed loop in continuous time, as users of scipy and python-control write it.

The controller is evaluated inside the right-hand side (no zero-order hold), the reference in
closed form: the figure-eight x = a sin wt, y = (a/2) sin 2wt. `solve_ivp_run` uses
scipy.integrate.solve_ivp (RK45), `python_control_run` python-control's
input_output_response of the same system as an `nlsys`.
"""

from __future__ import annotations

import math

import numpy as np

from syntrack.robot import RobotParams

K_X, K_Y, K_THETA, T_V, T_W = 2.8, 0.1, 0.1, 0.1, 0.1


def figure_eight(t: float, a: float = 10.0, w: float = 0.2):
    """(x_r, y_r, theta_r, v_r, omega_r, v_r', omega_r') of eq. (27) at time t."""
    s1, c1, s2, c2 = math.sin(w * t), math.cos(w * t), math.sin(2 * w * t), math.cos(2 * w * t)
    x, y = a * s1, 0.5 * a * s2
    x1, y1 = a * w * c1, a * w * c2
    x2, y2 = -a * w * w * s1, -2 * a * w * w * s2
    x3, y3 = -a * w**3 * c1, -4 * a * w**3 * c2
    v2 = x1 * x1 + y1 * y1
    v = math.sqrt(v2)
    cross, dot = x1 * y2 - y1 * x2, x1 * x2 + y1 * y2
    return (x, y, math.atan2(y1, x1), v, cross / v2, dot / v,
            (x1 * y3 - y1 * x3) / v2 - 2 * cross * dot / (v2 * v2))


def closed_loop_rhs(t: float, s, robot: RobotParams):
    """d/dt of (x, y, theta, v, omega) with the cascade controller inside."""
    x, y, th, v, w = s
    mcd = robot.chassis_mass_kg * robot.com_offset_m
    r, l = robot.wheel_radius_m, robot.half_track_m
    M_v, M_w = robot.linear_inertia_kg, robot.angular_inertia_kgm2
    xr, yr, thr, vr, wr, dvr, dwr = figure_eight(t)
    c, sn = math.cos(th), math.sin(th)
    ex, ey = c * (xr - x) + sn * (yr - y), -sn * (xr - x) + c * (yr - y)
    eth = thr - th
    ce, se = math.cos(eth), math.sin(eth)
    vc = vr * ce + K_X * ex
    wc = wr + (ey * vr + K_Y * se) / K_THETA
    dex, dey, deth = -v + ey * w + vr * ce, -ex * w + vr * se, wr - w
    dvc = dvr * ce - vr * se * deth + K_X * dex
    dwc = dwr + (dvr * ey + vr * dey + K_Y * ce * deth) / K_THETA
    tau_v = r * M_v * (dvc - (v - vc) / T_V) - r * mcd * w * w
    tau_w = (r / l) * M_w * (dwc - (w - wc) / T_W) + (r / l) * mcd * v * w
    return [v * c, v * sn, w, (tau_v / r + mcd * w * w) / M_v,
            (l / r * tau_w - mcd * v * w) / M_w]


def solve_ivp_run(t_s: np.ndarray, x0, rtol=1e-8, atol=1e-10) -> np.ndarray:
    """Positions (x, y) [m] at the times t_s, shape (n, 2)."""
    from scipy.integrate import solve_ivp

    robot = RobotParams()
    sol = solve_ivp(closed_loop_rhs, (t_s[0], t_s[-1]), list(x0), method="RK45", t_eval=t_s,
                    args=(robot,), rtol=rtol, atol=atol)
    return sol.y[:2].T.copy()


def python_control_run(t_s: np.ndarray, x0, rtol=1e-8, atol=1e-10) -> np.ndarray:
    """Positions (x, y) [m] at the times t_s, shape (n, 2)."""
    import control as ct

    robot = RobotParams()
    sys = ct.nlsys(lambda t, x, u, params: closed_loop_rhs(t, x, robot), None, inputs=0,
                   outputs=5, states=5, name="cascade")
    resp = ct.input_output_response(sys, t_s, 0, list(x0), solve_ivp_method="RK45",
                                    solve_ivp_kwargs={"rtol": rtol, "atol": atol})
    return resp.states[:2].T.copy()
