"""Open-loop prediction of (v, omega) by eq. 9 from the logged torques, over windows: the
model's test on data it was not fitted to, and the simulator of the output-error fit.

A window starts at the measured (v, omega) and integrates the forward equations
(dynamics.forward_coefficients) by RK4 over the log's steps, each step's torques held
(RobotLog), every window of a batch at once (numpy over windows). Its error is the RMS, over
every sample of every window, of predicted minus measured.

A model with wheel friction (WheelFriction: a RobotParams' b, c, R, l) loses the dynamic
plant's friction torques (models.wheel_friction_of: b phi' + c sign(phi') per wheel at the
predicted speeds) from tau_v and tau_omega, so that a prediction is that of the robot
identified.toml describes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from syntrack.identify.signals import Series
from syntrack.models import wheel_friction_of


@dataclass(frozen=True)
class WheelFriction:
    """A model's wheel friction: b [N m s/rad] and c [N m] per wheel, on wheels of radius R
    [m] at +-l [m]."""

    viscous_Nm_s_rad: float
    coulomb_Nm: float
    wheel_radius_m: float
    half_track_m: float

    @classmethod
    def of_robot(cls, robot) -> WheelFriction | None:
        """A RobotParams' friction; None where it has none (b = c = 0)."""
        if robot.viscous_Nm_s_rad == 0.0 and robot.coulomb_Nm == 0.0:
            return None
        return cls(robot.viscous_Nm_s_rad, robot.coulomb_Nm, robot.wheel_radius_m,
                   robot.half_track_m)


@njit(cache=True, error_model="numpy")
def _friction_torques(b, c, r, l_over_r, v, omega):
    """models.wheel_friction_of at each of the windows' (v, omega) (k,): (f_v, f_omega)."""
    f_v, f_w = np.empty_like(v), np.empty_like(v)
    for i in range(v.shape[0]):
        f_v[i], f_w[i] = wheel_friction_of(b, c, r, l_over_r, v[i], omega[i])
    return f_v, f_w


def window_starts(series: Series, ok: np.ndarray, horizon_steps: int,
                  spacing_steps: int) -> np.ndarray:
    """First samples of the windows of `horizon_steps` steps, `spacing_steps` apart, that lie
    wholly where `ok` (n - 1,) holds (no gap, no skid)."""
    n = ok.shape[0]
    if n < horizon_steps:
        return np.zeros(0, dtype=int)
    bad = np.concatenate([[0], np.cumsum(~ok)])
    starts = np.arange(0, n - horizon_steps + 1, spacing_steps)
    return starts[bad[starts + horizon_steps] == bad[starts]]


def _rates(coef, friction, v, w, tau_v, tau_w):
    a, b, c_v, p, q, c_w = coef
    if friction is not None:
        r = friction.wheel_radius_m
        f_v, f_w = _friction_torques(friction.viscous_Nm_s_rad, friction.coulomb_Nm, r,
                                     friction.half_track_m / r, v, w)
        tau_v, tau_w = tau_v - f_v, tau_w - f_w
    return a * tau_v + b * w * w + c_v, p * tau_w + q * v * w + c_w


def simulate_windows(coef, series: Series, starts: np.ndarray, horizon_steps: int,
                     friction: WheelFriction | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(v, omega), each (len(starts), horizon_steps + 1): the open-loop predictions from
    each start, by the forward coefficients (a, b, c_v, p, q, c_w) and the wheel friction
    (None: none)."""
    v = np.array(series.v_m_s[starts], dtype=float)
    w = np.array(series.omega_rad_s[starts], dtype=float)
    out_v = np.empty((starts.shape[0], horizon_steps + 1))
    out_w = np.empty_like(out_v)
    out_v[:, 0], out_w[:, 0] = v, w
    dt = np.diff(series.t_s)
    for j in range(horizon_steps):
        k = starts + j
        h, tv, tw = dt[k], series.tau_v_Nm[k], series.tau_omega_Nm[k]
        k1v, k1w = _rates(coef, friction, v, w, tv, tw)
        k2v, k2w = _rates(coef, friction, v + 0.5 * h * k1v, w + 0.5 * h * k1w, tv, tw)
        k3v, k3w = _rates(coef, friction, v + 0.5 * h * k2v, w + 0.5 * h * k2w, tv, tw)
        k4v, k4w = _rates(coef, friction, v + h * k3v, w + h * k3w, tv, tw)
        v = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        w = w + h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
        out_v[:, j + 1], out_w[:, j + 1] = v, w
    return out_v, out_w


def measured_windows(series: Series, starts: np.ndarray, horizon_steps: int):
    """(v, omega) as measured over the same windows, each (len(starts), horizon_steps + 1)."""
    at = starts[:, None] + np.arange(horizon_steps + 1)[None, :]
    return series.v_m_s[at], series.omega_rad_s[at]


def prediction_errors(coef, series_list: list[Series], oks: list[np.ndarray],
                      horizon_s: float,
                      friction: WheelFriction | None = None) -> dict[str, float | int]:
    """{"v_rms_m_s", "omega_rms_rad_s", "windows"}: open-loop errors over windows of
    `horizon_s`, started every `horizon_s` (non-overlapping), pooled over the series."""
    sq_v = sq_w = 0.0
    count = windows = 0
    for series, ok in zip(series_list, oks, strict=True):
        steps = max(1, int(round(horizon_s / series.dt_s)))
        starts = window_starts(series, ok, steps, steps)
        if starts.size == 0:
            continue
        pv, pw = simulate_windows(coef, series, starts, steps, friction)
        mv, mw = measured_windows(series, starts, steps)
        sq_v += float(np.sum((pv - mv) ** 2))
        sq_w += float(np.sum((pw - mw) ** 2))
        count += pv.size
        windows += starts.size
    if count == 0:
        return {"v_rms_m_s": None, "omega_rms_rad_s": None, "windows": 0}
    return {"v_rms_m_s": (sq_v / count) ** 0.5, "omega_rms_rad_s": (sq_w / count) ** 0.5,
            "windows": windows}
