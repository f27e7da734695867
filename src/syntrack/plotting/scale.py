"""A y-scale that shows the run, not its start: the start-up transient (the robot starting off
the reference asks for a moment for speeds and torques many times those of the rest of the
run, e.g. omega_c = -55 rad/s and 162 N m on paper-eight, where the rest stays within 14 rad/s
and 43 N m) would otherwise squash the whole run into a flat line.

`run_limits` fits the y-limits to the samples after the start-up (`startup_end_s`); a side is
clipped only where the start goes beyond it by more than CLIP_BEYOND of the range, else it
covers everything. `mark_off_scale` then marks each off-scale stretch with a triangle at the
edge of the axes, at the time of its peak, and the peak's value written beside it.
"""

from __future__ import annotations

import math

import numpy as np

STARTUP_S = 1.0  # the start-up lasts at least this (paper-eight, paper-square: < 0.9 s)
STARTUP_ERROR_FRACTION = 0.1  # and until the position error is down to this of its start
STARTUP_AT_MOST = 0.25  # but at most this fraction of the run
CLIP_BEYOND = 0.25  # a side is clipped when the start exceeds it by this fraction of the range
PAD = 0.06  # space above and below the data, as a fraction of the range
OFF_SCALE_COLOR = "0.2"
STARTUP_COLOR = "0.85"


def startup_end_s(t_s: np.ndarray, e_x_m: np.ndarray, e_y_m: np.ndarray) -> float:
    """When the start-up ends [s]: STARTUP_S, or later if the position error |(e_x, e_y)|
    [m] takes longer to come down to STARTUP_ERROR_FRACTION of its start (a torque or wheel-
    speed limit stretches the transient), but no later than STARTUP_AT_MOST of the run."""
    if t_s.shape[0] == 0:
        return STARTUP_S
    error = np.hypot(e_x_m, e_y_m)
    down = np.flatnonzero(error <= STARTUP_ERROR_FRACTION * error[0])
    settled = float(t_s[down[0]]) if down.size else math.inf
    return max(STARTUP_S, min(settled, STARTUP_AT_MOST * float(t_s[-1])))


def run_limits(t_s: np.ndarray, series: list[np.ndarray], startup_s: float = STARTUP_S
               ) -> tuple[float, float, bool]:
    """(low, high, clipped): y-limits for `series` (each of shape t_s.shape) against t_s [s],
    fitted to the samples at t >= startup_s; clipped is True where a sample lies outside.
    Without samples after startup_s (or none at all), the limits cover everything."""
    values = np.concatenate([np.asarray(s, float) for s in series]) if series else np.zeros(0)
    if values.size == 0:
        return -1.0, 1.0, False
    lo, hi = float(values.min()), float(values.max())
    late = np.concatenate([np.asarray(s, float)[t_s >= startup_s] for s in series])
    if late.size:
        late_lo, late_hi = float(late.min()), float(late.max())
        span = max(late_hi - late_lo, 1e-12 * max(1.0, abs(late_hi)))
        if lo < late_lo - CLIP_BEYOND * span:
            lo = late_lo
        if hi > late_hi + CLIP_BEYOND * span:
            hi = late_hi
    span = hi - lo if hi > lo else max(1.0, abs(hi))
    low, high = lo - PAD * span, hi + PAD * span
    return low, high, bool((values < low).any() or (values > high).any())


def mark_off_scale(ax, t_s: np.ndarray, named: list[tuple[str, np.ndarray, str]],
                   low: float, high: float, unit: str) -> int:
    """Mark each stretch of each (label, values, colour) of `named` beyond (low, high) with a
    triangle at the axes' edge at its peak's time; per side, the farthest peak's label and
    value [unit] are written beside its mark. Returns the number of triangles."""
    from matplotlib.transforms import blended_transform_factory

    edge = blended_transform_factory(ax.transData, ax.transAxes)
    marks = 0
    for above in (True, False):
        y, va, marker = (0.985, "top", "^") if above else (0.015, "bottom", "v")
        farthest = None
        for label, values, color in named:
            off = values > high if above else values < low
            if not off.any():
                continue
            change = np.diff(np.r_[0, off.astype(np.int8), 0])  # stretches [start, stop)
            starts, stops = np.flatnonzero(change == 1), np.flatnonzero(change == -1)
            for a, b in zip(starts, stops, strict=True):
                k = a + int(np.argmax(values[a:b]) if above else np.argmin(values[a:b]))
                ax.plot([t_s[k]], [y], marker=marker, color=color, markersize=7, ls="none",
                        transform=edge, clip_on=False, zorder=6)
                marks += 1
                if farthest is None or abs(values[k]) > abs(farthest[1]):
                    farthest = (label, float(values[k]), float(t_s[k]))
        if farthest is not None:
            label, value, t = farthest
            ax.text(t, y, f"   {label} = {value:.3g} {unit} at t = {t:.2g} s: off scale",
                    transform=edge, va=va, ha="left", fontsize=8, color=OFF_SCALE_COLOR,
                    zorder=6, bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8,
                                    "pad": 0.5})
    return marks


def shade_startup(ax, startup_s: float) -> None:
    """A faint band over [0, startup_s], the span the y-limits were not fitted to."""
    ax.axvspan(0.0, startup_s, color=STARTUP_COLOR, zorder=0, lw=0)
