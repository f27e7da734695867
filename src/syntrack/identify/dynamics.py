"""Eq. 9's four identifiable combinations by equation-error least squares on the smoothed
interval terms (signals.Series.terms), written forward (the acceleration explained by the
torques, so that the torque noise d1, d2 is the equation's error, not the regressors'):

    v channel:      v'     = tau_v / (R M_v) + (R m_c d / (R M_v)) omega^2 + c_v  [+ friction]
    omega channel:  omega' = tau_w / ((R/l) M_w) - ((R/l) m_c d / ((R/l) M_w)) v omega + c_w

c_v = -E[d1] / M_v and c_w = -E[d2] / M_w are the environment's mean disturbance (eq. 9's d1,
d2), fitted per channel so that it does not bias the robot, and reported apart from it.
Optional wheel friction, a torque b phi' + c sign(phi') on each wheel against its motion,
adds the wheels' summed (v channel) or differenced (omega channel) speeds and signs as
regressors: b and c are estimated from each channel.

The fit is per channel a linear least squares problem, solved from summed per-interval
sufficient statistics (X^T X, X^T y), so that the block bootstrap resamples blocks by adding
their statistics.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from syntrack.identify.signals import Series

FRICTIONS = ("none", "viscous", "coulomb", "both")
COMBINATIONS = ("R_M_v_kgm", "R_mcd_v_kgm2", "R_over_l_M_omega_kgm", "R_over_l_mcd_kg")
ENVIRONMENT = ("d1_mean_N", "d2_mean_Nm")


@dataclass(frozen=True)
class Channel:
    """One channel's regression: the output term and its regressors (signals' term names)."""

    output: str
    regressors: tuple[str, ...]


def channels(friction: str) -> tuple[Channel, Channel]:
    """The v and omega channels' regressions for a friction model (one of FRICTIONS); the
    constant is the regressor "one"."""
    extra_v, extra_w = [], []
    if friction in ("viscous", "both"):
        extra_v.append("wheel_sum_rad_s")
        extra_w.append("wheel_diff_rad_s")
    if friction in ("coulomb", "both"):
        extra_v.append("sign_sum")
        extra_w.append("sign_diff")
    return (Channel("dv_m_s2", ("tau_v_Nm", "omega_sq_rad2_s2", "one", *extra_v)),
            Channel("domega_rad_s2", ("tau_omega_Nm", "v_omega_m_rad_s2", "one", *extra_w)))


def channel_stats(series: Series, channel: Channel, ok: np.ndarray,
                  lag: int = 0) -> np.ndarray:
    """Per-interval sufficient statistics, shape (n - 1, p, p + 1): the outer product of the
    instruments [regressors lagged by `lag` intervals...] with [regressors..., output], zero
    where `ok` (n - 1,) is False at the interval or at its lagged one (lag 0: least squares).

    Why a lag: the closed loop answers the torque noise, so a smoothed torque holds the
    controller's answer to the noise that the same smoothing puts into the equation's error,
    and least squares on smoothed terms is biased by it (0.3 % of (R/l) M_omega on the
    paper's robot, several bootstrap deviations). Regressors older than the filter's whole
    window (lag = window) cannot hold that noise yet, and still move with the regressors:
    instrumental variables with them are unbiased.
    """
    n = series.interval_ok.shape[0]
    columns = np.column_stack([np.ones(n) if name == "one" else series.terms[name]
                               for name in (*channel.regressors, channel.output)])
    instruments = columns[:, :-1]
    keep = ok.copy()
    if lag:
        instruments = np.roll(instruments, lag, axis=0)
        keep[lag:] &= ok[:-lag]
        keep[:lag] = False
    z, x = instruments * keep[:, None], columns * keep[:, None]
    return z[:, :, None] * x[:, None, :]


def solve(stats_sum: np.ndarray) -> np.ndarray:
    """The coefficients (p,) from summed statistics (p, p + 1): Z^T X theta = Z^T y, the
    columns scaled first (torques and accelerations differ by orders of magnitude)."""
    ztx, zty = stats_sum[:, :-1], stats_sum[:, -1]
    scale = np.sqrt(np.maximum(np.abs(np.diag(ztx)), 1e-300))
    coef = np.linalg.solve(ztx / np.outer(scale, scale), zty / scale)
    return coef / scale


def condition(stats_sum: np.ndarray) -> float:
    """The condition number of the scaled Z^T X (how well the data separates the regressors;
    1 for orthogonal ones)."""
    ztx = stats_sum[:, :-1]
    scale = np.sqrt(np.maximum(np.abs(np.diag(ztx)), 1e-300))
    return float(np.linalg.cond(ztx / np.outer(scale, scale)))


@dataclass(frozen=True)
class DynamicsEstimate:
    """The combinations (COMBINATIONS, in eq. 9's torque form as inverse_dynamics uses them),
    the channels' constants, and the friction per channel (None where not fitted).

    R_M_v_kgm = R M_v, R_mcd_v_kgm2 = R m_c d (v channel), R_over_l_M_omega_kgm = (R/l) M_w,
    R_over_l_mcd_kg = (R/l) m_c d (omega channel); c_v_m_s2, c_omega_rad_s2: the constants;
    viscous_*_Nm_s_rad, coulomb_*_Nm: per wheel, from the v and the omega channel.
    """

    R_M_v_kgm: float
    R_mcd_v_kgm2: float
    R_over_l_M_omega_kgm: float
    R_over_l_mcd_kg: float
    c_v_m_s2: float
    c_omega_rad_s2: float
    viscous_v_Nm_s_rad: float | None = None
    viscous_omega_Nm_s_rad: float | None = None
    coulomb_v_Nm: float | None = None
    coulomb_omega_Nm: float | None = None

    def combinations(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in COMBINATIONS}

    def environment(self, radius_m: float, half_track_m: float) -> dict[str, float]:
        """E[d1] [N] and E[d2] [N m], eq. 9's mean disturbances, from the constants."""
        return {"d1_mean_N": -self.c_v_m_s2 * self.R_M_v_kgm / radius_m,
                "d2_mean_Nm": -self.c_omega_rad_s2 * self.R_over_l_M_omega_kgm
                * half_track_m / radius_m}


def estimate_of(coef_v: np.ndarray, coef_w: np.ndarray, friction: str) -> DynamicsEstimate:
    """The DynamicsEstimate of the two channels' coefficients (channels(friction) order)."""
    a, b, c_v = coef_v[:3]
    p, q, c_w = coef_w[:3]
    friction_terms = {}
    at = 3
    if friction in ("viscous", "both"):
        friction_terms["viscous_v_Nm_s_rad"] = float(-coef_v[at] / a)
        friction_terms["viscous_omega_Nm_s_rad"] = float(-coef_w[at] / p)
        at += 1
    if friction in ("coulomb", "both"):
        friction_terms["coulomb_v_Nm"] = float(-coef_v[at] / a)
        friction_terms["coulomb_omega_Nm"] = float(-coef_w[at] / p)
    return DynamicsEstimate(float(1.0 / a), float(b / a), float(1.0 / p), float(-q / p),
                            float(c_v), float(c_w), **friction_terms)


def forward_coefficients(estimate: DynamicsEstimate) -> tuple[float, ...]:
    """(a, b, c_v, p, q, c_w) of the forward equations (the module docstring), for the
    open-loop simulator."""
    e = estimate
    return (1.0 / e.R_M_v_kgm, e.R_mcd_v_kgm2 / e.R_M_v_kgm, e.c_v_m_s2,
            1.0 / e.R_over_l_M_omega_kgm, -e.R_over_l_mcd_kg / e.R_over_l_M_omega_kgm,
            e.c_omega_rad_s2)


def with_environment(estimate: DynamicsEstimate, radius_m: float, half_track_m: float,
                     environment: dict[str, float]) -> DynamicsEstimate:
    """The estimate with its constants those of the environment's mean disturbances
    (ENVIRONMENT: E[d1] [N], E[d2] [N m]) acting on its robot (R, l given)."""
    return dataclasses.replace(
        estimate, c_v_m_s2=-environment["d1_mean_N"] * radius_m / estimate.R_M_v_kgm,
        c_omega_rad_s2=-environment["d2_mean_Nm"] * radius_m / half_track_m
        / estimate.R_over_l_M_omega_kgm)


def estimate_of_robot(robot) -> DynamicsEstimate:
    """The DynamicsEstimate a RobotParams implies (no constants, no friction)."""
    r, l_ = robot.wheel_radius_m, robot.half_track_m
    mcd = robot.chassis_mass_kg * robot.com_offset_m
    return DynamicsEstimate(r * robot.linear_inertia_kg, r * mcd,
                            r / l_ * robot.angular_inertia_kgm2, r / l_ * mcd, 0.0, 0.0)
