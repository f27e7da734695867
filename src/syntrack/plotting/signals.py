"""The signals a run's figures draw, checked before anything is drawn, and the run's heading.

A signal that is not finite, or not of shape (n,) like t_s, is refused (ValueError naming it),
so nothing is written for a run that cannot be drawn whole.
"""

from __future__ import annotations

import numpy as np

from syntrack.plotting.style import plain
from syntrack.results import RunResult

PLOTTED_SIGNALS = (
    "t_s",
    "x_m",
    "y_m",
    "theta_rad",
    "x_ref_m",
    "y_ref_m",
    "theta_ref_rad",
    "e_x_m",
    "e_y_m",
    "e_theta_rad",
    "v_m_s",
    "v_cmd_m_s",
    "omega_rad_s",
    "omega_cmd_rad_s",
    "tau_right_Nm",
    "tau_left_Nm",
    "tau_right_cmd_Nm",
    "tau_left_cmd_Nm",
    "lyapunov",
)


def checked_signals(result: RunResult) -> dict[str, np.ndarray]:
    """{name: float array of shape (n,)} of PLOTTED_SIGNALS; ValueError if one is not finite
    or its length differs from t_s's."""
    signals = {}
    n = None
    for name in PLOTTED_SIGNALS:
        values = np.asarray(result[name], dtype=float)
        if values.ndim != 1:
            raise ValueError(f"{name}: expected shape (n,), got {values.shape}")
        if n is None:
            n = values.shape[0]
        elif values.shape[0] != n:
            raise ValueError(f"{name}: {values.shape[0]} samples, but t_s has {n}")
        bad = ~np.isfinite(values)
        if bad.any():
            k = int(np.argmax(bad))
            raise ValueError(
                f"{name}: non-finite value {float(values[k])!r} at sample {k} "
                f"({int(bad.sum())} in all); refusing to plot"
            )
        signals[name] = values
    return signals


def slip_indices(slip_times: np.ndarray, t_s: np.ndarray, dt_s: float) -> np.ndarray:
    """Sample index of each slip that lies within the recorded (possibly trimmed) samples."""
    idx = np.rint(slip_times / dt_s).astype(np.int64)
    return idx[(idx >= 0) & (idx < t_s.shape[0])]


def heading(result: RunResult, title: str, n_samples: int) -> str:
    """The first title line of every figure: `title`, and DIVERGED (when, why) or 'no samples
    recorded' where that applies, joined by ' | '."""
    parts = [plain(title)] if title else []
    m = result.metrics
    if m.diverged:
        at = "" if m.diverged_at_s is None else f" at t = {m.diverged_at_s:.4g} s"
        cause = f": {m.divergence_cause}" if m.divergence_cause else ""
        parts.append(f"DIVERGED{at}{cause}")
    if n_samples == 0:
        parts.append("no samples recorded")
    return " | ".join(parts)
