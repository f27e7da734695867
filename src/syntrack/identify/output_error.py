"""The output-error cross-check: the forward coefficients refitted so that open-loop
predictions over short windows (prediction.simulate_windows) match the measured v and
omega, by scipy.optimize.least_squares from the equation-error estimate.

Equation error fits accelerations, which a filter has to estimate; output error fits the
speeds themselves, and weighs the model where it matters for tracking. The two agree when
eq. 9 describes the robot; a difference well beyond the bootstrap's uncertainty says that it
does not (unmodelled drag or contact), and by how much the equation-error values may be off.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from syntrack.identify.dynamics import DynamicsEstimate, forward_coefficients
from syntrack.identify.prediction import (
    WheelFriction,
    measured_windows,
    simulate_windows,
    window_starts,
)
from syntrack.identify.signals import Series

WINDOW_S = 1.0
MAX_WINDOWS = 32  # spread over the logs: enough to fit six coefficients, cheap to simulate


def _windows(series_list: list[Series], oks: list[np.ndarray]):
    picked = []
    for series, ok in zip(series_list, oks, strict=True):
        steps = max(2, int(round(WINDOW_S / series.dt_s)))
        starts = window_starts(series, ok, steps, steps)
        picked.append((series, starts, steps))
    total = sum(s.size for _, s, _ in picked)
    if total > MAX_WINDOWS:
        picked = [(series, starts[:: int(np.ceil(total / MAX_WINDOWS))], steps)
                  for series, starts, steps in picked]
    return [(series, starts, steps) for series, starts, steps in picked if starts.size]


def output_error_fit(start: DynamicsEstimate, series_list: list[Series],
                     oks: list[np.ndarray],
                     friction: WheelFriction | None = None) -> DynamicsEstimate | None:
    """The DynamicsEstimate that output error gives, or None when the logs hold no usable
    window; the windows are simulated with the wheel friction identified (None: none), which
    is not refitted, and the estimate carries no friction of its own."""
    windows = _windows(series_list, oks)
    if not windows:
        return None
    measured = [measured_windows(s, starts, steps) for s, starts, steps in windows]
    scale_v = max(float(np.std(np.concatenate([m[0].ravel() for m in measured]))), 1e-6)
    scale_w = max(float(np.std(np.concatenate([m[1].ravel() for m in measured]))), 1e-6)
    x0 = np.array(forward_coefficients(start))
    typical = np.where(np.abs(x0) > 0, np.abs(x0), 1e-3)

    def residuals(x):
        parts = []
        for (series, starts, steps), (mv, mw) in zip(windows, measured, strict=True):
            pv, pw = simulate_windows(x, series, starts, steps, friction)
            parts += [((pv - mv) / scale_v)[:, 1:].ravel(), ((pw - mw) / scale_w)[:, 1:].ravel()]
        return np.concatenate(parts)

    fit = least_squares(residuals, x0, x_scale=typical, method="trf", max_nfev=60)
    a, b, c_v, p, q, c_w = fit.x
    return DynamicsEstimate(1.0 / a, b / a, 1.0 / p, -q / p, c_v, c_w)
