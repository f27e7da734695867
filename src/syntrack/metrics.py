"""Tracking and effort metrics, accumulated step by step inside the compiled loop.

Two windows: the whole run and the steady window t >= steady_from_s. Per window, over the
samples t_k in it: RMSE and max of the position error |p_r - p|, RMSE of e_theta; and, as sums
over the held steps (each sample k < n_steps stands for [t_k, t_k + dt)): IAE = sum |e| dt,
ISE = sum e^2 dt, ITAE = sum t |e| dt, control effort = sum (tau_R^2 + tau_L^2) dt (exact for
the held torques), max |tau| over both wheels (applied and commanded), and the time during
which an actuator limit acted on either wheel (torque, voltage or speed). The same kernel
serves the simulator and `accumulate_series` (for time series made elsewhere).
"""

from __future__ import annotations

import numpy as np
from numba import njit

ACC_COUNT, ACC_SUM_E2, ACC_MAX_E, ACC_SUM_ETH2, ACC_IAE, ACC_ISE, ACC_ITAE = 0, 1, 2, 3, 4, 5, 6
ACC_MAX_TAU, ACC_EFFORT, ACC_MAX_TAU_CMD, ACC_SAT_TIME = 7, 8, 9, 10
N_ACC = 11
WINDOWS = ("whole", "steady")

METRIC_NAMES = (
    "rmse_position_m",
    "max_position_error_m",
    "rmse_heading_rad",
    "iae_position_m_s",
    "ise_position_m2_s",
    "itae_position_m_s2",
    "max_abs_wheel_torque_Nm",
    "max_abs_commanded_wheel_torque_Nm",
    "control_effort_N2m2s",
    "saturated_time_s",
)


@njit(cache=True, error_model="numpy")
def accumulate(acc, window, t_s, step_s, e_pos, e_theta, tau_r, tau_l, tau_r_cmd, tau_l_cmd,
               saturated):
    """Add one sample to window `window` (0 whole, 1 steady) of the accumulators acc (shape
    (2, N_ACC)); indexed in place, not through a row view (a view a step would cost a
    reference count on an array every robot of a batch shares).

    step_s: the time the sample stands for (dt, or 0 for the final sample, whose torques are
    never applied).
    """
    w = window
    (acc[w, ACC_COUNT], acc[w, ACC_SUM_E2], acc[w, ACC_MAX_E], acc[w, ACC_SUM_ETH2],
     acc[w, ACC_IAE], acc[w, ACC_ISE], acc[w, ACC_ITAE], acc[w, ACC_MAX_TAU], acc[w, ACC_EFFORT],
     acc[w, ACC_MAX_TAU_CMD], acc[w, ACC_SAT_TIME]) = accumulate_of(
        acc[w, ACC_COUNT], acc[w, ACC_SUM_E2], acc[w, ACC_MAX_E], acc[w, ACC_SUM_ETH2],
        acc[w, ACC_IAE], acc[w, ACC_ISE], acc[w, ACC_ITAE], acc[w, ACC_MAX_TAU],
        acc[w, ACC_EFFORT], acc[w, ACC_MAX_TAU_CMD], acc[w, ACC_SAT_TIME], t_s, step_s, e_pos,
        e_theta, tau_r, tau_l, tau_r_cmd, tau_l_cmd, saturated)


@njit(cache=True, error_model="numpy", inline="always")
def accumulate_windows(acc, steady, t_s, step_s, e_pos, e_theta, tau_r, tau_l, tau_r_cmd,
                       tau_l_cmd, saturated):
    """Add one sample to the whole run's window and, where `steady` (the sample is in the
    steady window), to the steady window's: acc (2, N_ACC)."""
    accumulate(acc, 0, t_s, step_s, e_pos, e_theta, tau_r, tau_l, tau_r_cmd, tau_l_cmd,
               saturated)
    if steady:
        accumulate(acc, 1, t_s, step_s, e_pos, e_theta, tau_r, tau_l, tau_r_cmd, tau_l_cmd,
                   saturated)


@njit(cache=True, error_model="numpy")
def accumulate_of(count, sum_e2, max_e, sum_eth2, iae, ise, itae, max_tau, effort, max_tau_cmd,
                  sat_time, t_s, step_s, e_pos, e_theta, tau_r, tau_l, tau_r_cmd, tau_l_cmd,
                  saturated):
    """accumulate on the N_ACC values (in ACC_* order), returned updated: scalars, for the
    SIMD lanes (lanes.py)."""
    count += 1.0
    sum_e2 += e_pos * e_pos
    if e_pos > max_e:
        max_e = e_pos
    sum_eth2 += e_theta * e_theta
    if step_s > 0.0:
        ae = abs(e_pos)
        iae += ae * step_s
        ise += e_pos * e_pos * step_s
        itae += t_s * ae * step_s
        effort += (tau_r * tau_r + tau_l * tau_l) * step_s
        m = max(abs(tau_r), abs(tau_l))
        if m > max_tau:
            max_tau = m
        mc = max(abs(tau_r_cmd), abs(tau_l_cmd))
        if mc > max_tau_cmd:
            max_tau_cmd = mc
        if saturated:
            sat_time += step_s
    return (count, sum_e2, max_e, sum_eth2, iae, ise, itae, max_tau, effort, max_tau_cmd,
            sat_time)


@njit(cache=True, error_model="numpy")
def track_recovery(recovery_s, pending, k, slip_steps, dt_s, e_pos, threshold_m):
    """Record the recovery time of the pending slip once e_pos < threshold; returns new pending."""
    if pending >= 0 and e_pos < threshold_m:
        recovery_s[pending] = (k - slip_steps[pending]) * dt_s
        return -1
    return pending


@njit(cache=True, error_model="numpy")
def accumulate_series(t_s, dt_s, e_pos, e_theta, tau_r, tau_l, tau_r_cmd, tau_l_cmd,
                      saturated, steady_from_step, last_applied_step, acc):
    """Accumulate recorded series (shape (n,)) into acc (shape (2, N_ACC)), as the loop does.

    saturated: (n,) non-zero where an actuator limit acted on either wheel.
    """
    for k in range(t_s.shape[0]):
        step = dt_s if k <= last_applied_step else 0.0
        accumulate_windows(acc, k >= steady_from_step, t_s[k], step, e_pos[k], e_theta[k],
                           tau_r[k], tau_l[k], tau_r_cmd[k], tau_l_cmd[k], saturated[k] != 0)


# the accumulator each metric is read from, in METRIC_NAMES order (the RMSEs divide by the count)
_METRIC_SOURCES = np.array([ACC_SUM_E2, ACC_MAX_E, ACC_SUM_ETH2, ACC_IAE, ACC_ISE, ACC_ITAE,
                            ACC_MAX_TAU, ACC_MAX_TAU_CMD, ACC_EFFORT, ACC_SAT_TIME])
_RMSE_METRICS = [METRIC_NAMES.index("rmse_position_m"), METRIC_NAMES.index("rmse_heading_rad")]


def window_metric_table(acc: np.ndarray) -> np.ndarray:
    """Metric values of windows from their accumulators, shape (..., N_ACC) -> (...,
    len(METRIC_NAMES)) in METRIC_NAMES order; NaN for an empty window."""
    acc = np.asarray(acc, dtype=float)
    table = acc[..., _METRIC_SOURCES]
    n = acc[..., ACC_COUNT]
    empty = n == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        table[..., _RMSE_METRICS] = np.sqrt(table[..., _RMSE_METRICS] / n[..., None])
    table[empty] = np.nan
    return table


def window_metrics(acc: np.ndarray) -> dict[str, float]:
    """Metric values of one window from its accumulator (shape (N_ACC,)); NaN if empty."""
    return dict(zip(METRIC_NAMES, window_metric_table(acc).tolist(), strict=True))
