"""R and l from the rolling constraint, eqs. (5)-(6): v = R (w_R + w_L) / 2 and
omega = (R / l) (w_R - w_L) / 2, fitted by least squares on the filtered signals
(signals.Series.rolling); samples where the wheels skid are rejected and counted.

A skid is a sample whose rim-speed residual, |e_v +- l e_omega| [m/s] for either wheel (e_v,
e_omega: the residuals of the two equations), exceeds the threshold: the one given, or by default
max(SKID_FLOOR_M_S, SKID_SIGMAS x the residuals' robust standard deviation, 1.4826 x their
median absolute deviation). A robust first guess (medians of the ratios), then three
rounds of reject and fit: the fits see no skid. A rejected sample takes the filter's half
window either side with it (the smoothed terms there mix it in).

Without wheel speeds R and l cannot be separated (eq. 9 holds them only in R M_v, R m_c d,
(R / l) M_omega and (R / l) m_c d): they stay at the prior, and no sample is checked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from syntrack.identify.signals import Series, dilate

SKID_FLOOR_M_S = 0.02
SKID_SIGMAS = 6.0
ROBUST_SIGMA = 1.4826  # standard deviations per median absolute deviation, for a Gaussian
# the sufficient statistics of the two one-parameter fits, per sample: sum(v s), sum(s^2),
# sum(omega delta), sum(delta^2), with s, delta the wheels' half sum and half difference
N_ROLLING_STATS = 4


@dataclass(frozen=True)
class RollingFit:
    """wheel_radius_m, half_track_m: the estimates (the prior's without wheel speeds, then
    `identified` is False); skid_threshold_m_s: the rim-speed residual above which a sample
    counts as a skid (None when unchecked); sample_ok: per series (n,) bool, True where no
    skid; n_checked, n_rejected: samples checked and rejected as skids (before the filter's
    half windows); stats: per series (n, N_ROLLING_STATS), zero at rejected samples."""

    wheel_radius_m: float
    half_track_m: float
    identified: bool
    skid_threshold_m_s: float | None
    sample_ok: list
    n_checked: int
    n_rejected: int
    stats: list


def rolling_stats(series: Series) -> np.ndarray:
    """(n, N_ROLLING_STATS): v s, s^2, omega delta, delta^2 of each sample."""
    r = series.rolling
    s = 0.5 * (r["wheel_right_rad_s"] + r["wheel_left_rad_s"])
    delta = 0.5 * (r["wheel_right_rad_s"] - r["wheel_left_rad_s"])
    return np.column_stack([r["v_m_s"] * s, s * s, r["omega_rad_s"] * delta, delta * delta])


def geometry_of(stats_sum: np.ndarray) -> tuple[float, float]:
    """(R [m], l [m]) of summed rolling statistics (N_ROLLING_STATS,)."""
    radius = stats_sum[0] / stats_sum[1]
    r_over_l = stats_sum[2] / stats_sum[3]
    return float(radius), float(radius / r_over_l)


def rim_residuals(series: Series, radius_m: float, half_track_m: float) -> np.ndarray:
    """(n,) the larger |rim-speed residual| of the two wheels [m/s]."""
    r = series.rolling
    s = 0.5 * (r["wheel_right_rad_s"] + r["wheel_left_rad_s"])
    delta = 0.5 * (r["wheel_right_rad_s"] - r["wheel_left_rad_s"])
    e_v = r["v_m_s"] - radius_m * s
    e_w = r["omega_rad_s"] - radius_m / half_track_m * delta
    return np.maximum(np.abs(e_v + half_track_m * e_w), np.abs(e_v - half_track_m * e_w))


def robust_geometry(series_list: list[Series], unusable: list) -> tuple[float, float]:
    """(R, l) from the medians of v / s and omega / delta where the wheels turn fast (half the
    90th percentile of |s|, |delta| or more): the first guess, which skids (wheels spinning
    at many times the body's speed) cannot drag, as they drag least squares."""
    ratios = {"v": [], "w": []}
    for series, bad in zip(series_list, unusable, strict=True):
        r = series.rolling
        s = 0.5 * (r["wheel_right_rad_s"] + r["wheel_left_rad_s"])[~bad]
        delta = 0.5 * (r["wheel_right_rad_s"] - r["wheel_left_rad_s"])[~bad]
        for key, num, den in (("v", r["v_m_s"][~bad], s), ("w", r["omega_rad_s"][~bad], delta)):
            fast = np.abs(den) >= 0.5 * np.percentile(np.abs(den), 90)
            ratios[key].append(num[fast] / den[fast])
    radius = float(np.median(np.concatenate(ratios["v"])))
    return radius, radius / float(np.median(np.concatenate(ratios["w"])))


def fit_rolling(series_list: list[Series], prior_radius_m: float, prior_half_track_m: float,
                threshold_m_s: float | None = None) -> RollingFit:
    """The RollingFit of the logs (all with wheel speeds, or R and l stay at the prior)."""
    if not all(s.has_wheels for s in series_list):
        return RollingFit(prior_radius_m, prior_half_track_m, False, None,
                          [np.ones(s.t_s.shape[0], bool) for s in series_list], 0, 0,
                          [np.zeros((s.t_s.shape[0], N_ROLLING_STATS)) for s in series_list])
    stats = [rolling_stats(s) for s in series_list]
    # True at a gap and the log's ends
    unusable = [~np.r_[s.interval_ok, s.interval_ok[-1]] for s in series_list]
    ok = [~u for u in unusable]
    radius, half_track = robust_geometry(series_list, unusable)
    limit = threshold_m_s
    for _ in range(3):
        residuals = [rim_residuals(s, radius, half_track) for s in series_list]
        if threshold_m_s is None:
            pooled = np.concatenate([e[~u] for e, u in zip(residuals, unusable, strict=True)])
            limit = max(SKID_FLOOR_M_S, SKID_SIGMAS * ROBUST_SIGMA * float(np.median(pooled)))
        ok = [(e <= limit) & ~u for e, u in zip(residuals, unusable, strict=True)]
        total = sum((st[m].sum(axis=0) for st, m in zip(stats, ok, strict=True)),
                    np.zeros(N_ROLLING_STATS))
        radius, half_track = geometry_of(total)
    n_checked = int(sum((~u).sum() for u in unusable))
    n_rejected = int(sum(((~o) & ~u).sum() for o, u in zip(ok, unusable, strict=True)))
    sample_ok = [~dilate(~o & ~u, s.half_window)
                 for o, u, s in zip(ok, unusable, series_list, strict=True)]
    kept = [np.where(m[:, None], st, 0.0) for st, m in zip(stats, ok, strict=True)]
    return RollingFit(radius, half_track, True, float(limit), sample_ok, n_checked, n_rejected,
                      kept)
