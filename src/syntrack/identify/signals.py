"""A RobotLog turned into what the estimators fit: per-interval averages of eq. 9's terms,
smoothed by one Savitzky-Golay filter, and the samples' wheel speeds.

Interval k is [t_k, t_k+1), over which the logged torques are held (RobotLog). Its
acceleration is the exact average (v_k+1 - v_k) / dt_k, and its other terms are averaged over
it the same way (the torques exactly, omega^2 and v omega by the trapezoid rule). Every
interval column is then smoothed by the same Savitzky-Golay filter (scipy.signal.savgol_filter,
polynomial order 2, a window of `window_s`): a linear filter applied to every term of a
linear-in-parameters equation keeps it exact, while it takes out most of a noisy encoder's
differentiated noise (high frequency) from the accelerations. The smoothed acceleration is
the Savitzky-Golay-filtered derivative of v (and of omega).

Intervals longer than GAP_FACTOR times the median step (a dropped stretch) break the log:
they, and the filter's half window around them and at the log's ends, are left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_filter

from syntrack.robot_log import RobotLog

GAP_FACTOR = 3.0
POLY_ORDER = 2


@dataclass(frozen=True)
class Series:
    """One log prepared for fitting. n: the log's samples; intervals: n - 1.

    t_s (n,); dt_s: the median step [s]; half_window: the filter's half width [samples];
    v_m_s, omega_rad_s (n,): as logged; wheel_right_rad_s, wheel_left_rad_s (n,) or None:
    wheel speeds (logged, or the filtered derivatives of logged wheel angles); smoothed
    (n,) versions of v, omega and the wheel speeds for the rolling constraint: `rolling`;
    `terms`: {name: (n - 1,)} of smoothed interval averages (dv_m_s2, domega_rad_s2, tau_v_Nm,
    tau_omega_Nm, omega_sq_rad2_s2, v_omega_m_rad_s2, and where the wheels are known
    wheel_sum_rad_s, wheel_diff_rad_s, sign_sum, sign_diff); interval_ok (n - 1,): usable.
    """

    source: str
    t_s: np.ndarray
    dt_s: float
    half_window: int
    v_m_s: np.ndarray
    omega_rad_s: np.ndarray
    wheel_right_rad_s: np.ndarray | None
    wheel_left_rad_s: np.ndarray | None
    rolling: dict
    terms: dict
    interval_ok: np.ndarray
    tau_v_Nm: np.ndarray  # (n - 1,) as held (not smoothed): what an open-loop prediction takes
    tau_omega_Nm: np.ndarray

    @property
    def has_wheels(self) -> bool:
        return self.wheel_right_rad_s is not None


def window_samples(dt_s: float, window_s: float) -> int:
    """The filter's odd window length in samples for `window_s` (at least POLY_ORDER + 3)."""
    n = max(POLY_ORDER + 3, int(round(window_s / dt_s)))
    return n if n % 2 else n + 1


def smooth(x: np.ndarray, window: int, deriv: int = 0, delta: float = 1.0) -> np.ndarray:
    """The Savitzky-Golay filter of a column (shorter columns than the window: unchanged)."""
    if x.shape[0] < window:
        return x.copy()
    return savgol_filter(x, window, POLY_ORDER, deriv=deriv, delta=delta, mode="interp")


def _wheel_speeds(log: RobotLog, window: int, dt_s: float):
    if log.omega_wheel_right_rad_s is not None and log.omega_wheel_left_rad_s is not None:
        return np.array(log.omega_wheel_right_rad_s), np.array(log.omega_wheel_left_rad_s)
    if log.phi_right_rad is not None and log.phi_left_rad is not None:
        return (smooth(np.asarray(log.phi_right_rad), window, 1, dt_s),
                smooth(np.asarray(log.phi_left_rad), window, 1, dt_s))
    return None, None


def dilate(bad: np.ndarray, half: int) -> np.ndarray:
    """`bad` (bool) spread by `half` samples either way."""
    if half <= 0 or not bad.any():
        return bad.copy()
    kernel = np.ones(2 * half + 1)
    return np.convolve(bad.astype(float), kernel, mode="same") > 0.5


def prepare(log: RobotLog, window_s: float) -> Series:
    """The Series of one log (the module docstring says how)."""
    t = np.asarray(log.t_s)
    dt = np.diff(t)
    dt_s = float(np.median(dt))
    window = window_samples(dt_s, window_s)
    half = window // 2
    v, w = np.asarray(log.v_m_s), np.asarray(log.omega_rad_s)
    tau_r, tau_l = np.asarray(log.tau_right_Nm), np.asarray(log.tau_left_Nm)
    wr, wl = _wheel_speeds(log, window, dt_s)
    raw = {
        "dv_m_s2": np.diff(v) / dt,
        "domega_rad_s2": np.diff(w) / dt,
        "tau_v_Nm": (tau_r + tau_l)[:-1],
        "tau_omega_Nm": (tau_r - tau_l)[:-1],
        "omega_sq_rad2_s2": 0.5 * (w[:-1] ** 2 + w[1:] ** 2),
        "v_omega_m_rad_s2": 0.5 * (v[:-1] * w[:-1] + v[1:] * w[1:]),
    }
    if wr is not None:
        raw["wheel_sum_rad_s"] = 0.5 * ((wr + wl)[:-1] + (wr + wl)[1:])
        raw["wheel_diff_rad_s"] = 0.5 * ((wr - wl)[:-1] + (wr - wl)[1:])
        sr, sl = np.sign(wr), np.sign(wl)
        raw["sign_sum"] = 0.5 * ((sr + sl)[:-1] + (sr + sl)[1:])
        raw["sign_diff"] = 0.5 * ((sr - sl)[:-1] + (sr - sl)[1:])
    terms = {name: smooth(x, window) for name, x in raw.items()}
    gap = dt > GAP_FACTOR * dt_s
    bad = dilate(gap, half)
    bad[:half] = True
    bad[-half:] = True
    rolling = {"v_m_s": smooth(v, window), "omega_rad_s": smooth(w, window)}
    if wr is not None:
        rolling["wheel_right_rad_s"] = smooth(wr, window)
        rolling["wheel_left_rad_s"] = smooth(wl, window)
    return Series(log.source, t, dt_s, half, v, w, wr, wl, rolling, terms, ~bad,
                  raw["tau_v_Nm"], raw["tau_omega_Nm"])
