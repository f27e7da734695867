"""A Monte Carlo fan: the envelope, median and worst of the sampled runs, and fan.png.

At each sample time t the sampled robots' positions p_k(t) have a median m(t) (of x and of
y, over the runs still running) and an envelope: the disc about m(t) of radius
r(t) = max_k |p_k(t) - m(t)|, which holds every sampled position at t; over the run these
discs make a tube that holds every sampled path. The position error has its own envelope,
min_k .. max_k e_k(t), and median.
"""

from __future__ import annotations

import pathlib
import warnings
from dataclasses import dataclass

import numpy as np

from syntrack.animation.sources import Fan, Track

DPI = 110


@dataclass(frozen=True)
class FanEnvelope:
    """Per sample time (shape (n,)): median position [m], envelope radius [m], and the
    position error's low, median and high [m] over the sampled runs."""

    t_s: np.ndarray
    median_x_m: np.ndarray
    median_y_m: np.ndarray
    radius_m: np.ndarray
    error_low_m: np.ndarray
    error_median_m: np.ndarray
    error_high_m: np.ndarray


def fan_envelope(fan: Fan) -> FanEnvelope:
    """The envelope of `fan` (see the module docstring); NaN (a run that stopped) is left out."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a time where no run is left
        mx = np.nanmedian(fan.x_m, axis=0)
        my = np.nanmedian(fan.y_m, axis=0)
        radius = np.nanmax(np.hypot(fan.x_m - mx, fan.y_m - my), axis=0)
        e = fan.position_error_m
        return FanEnvelope(fan.t_s, mx, my, radius, np.nanmin(e, axis=0),
                           np.nanmedian(e, axis=0), np.nanmax(e, axis=0))


def save_fan_figure(fan: Fan, worst: Track | None, path: pathlib.Path,
                    title: str = "") -> pathlib.Path:
    """fan.png: in the plane, the reference, the envelope tube, every sampled path (faint),
    the median path and the worst run; against time, the position error's envelope, median
    and worst."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    env = fan_envelope(fan)
    fig = Figure(figsize=(12.0, 5.0), dpi=DPI)
    FigureCanvasAgg(fig)
    plane, errors = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.2, 1.0]})
    ok = np.isfinite(env.radius_m)
    discs = [Circle((x, y), r) for x, y, r in
             zip(env.median_x_m[ok], env.median_y_m[ok], env.radius_m[ok], strict=True)]
    plane.add_collection(PatchCollection(discs, facecolor="#dbe7f3", edgecolor="none",
                                         zorder=0))
    plane.plot(fan.x_ref_m, fan.y_ref_m, color="0.35", ls="--", lw=1.0, label="reference")
    paths = [np.column_stack([x[np.isfinite(x)], y[np.isfinite(x)]])
             for x, y in zip(fan.x_m, fan.y_m, strict=True)]
    plane.add_collection(LineCollection(paths, colors="0.55", linewidths=0.5, alpha=0.6))
    plane.plot([], [], color="0.55", lw=0.5, label=f"{len(fan.runs)} sampled runs")
    plane.fill([], [], color="#dbe7f3", label="envelope")
    plane.plot(env.median_x_m, env.median_y_m, color="tab:blue", lw=1.2, label="median")
    if worst is not None:
        plane.plot(worst.x_m, worst.y_m, color="tab:red", lw=1.0, label="worst run")
    plane.set_aspect("equal", adjustable="datalim")
    plane.autoscale_view()
    plane.set_xlabel("x [m]")
    plane.set_ylabel("y [m]")
    plane.legend(fontsize=8, loc="upper right")
    errors.fill_between(env.t_s, env.error_low_m, env.error_high_m, color="#dbe7f3",
                        label="envelope (min..max)")
    errors.plot(env.t_s, env.error_median_m, color="tab:blue", lw=1.0, label="median")
    if worst is not None:
        errors.plot(worst.t_s, worst.position_error_m, color="tab:red", lw=0.8,
                    label="worst run")
    errors.set_xlabel("t [s]")
    errors.set_ylabel("position error [m]")
    errors.legend(fontsize=8, loc="upper right")
    fig.suptitle(title or "Monte Carlo fan")
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.11, top=0.9, wspace=0.18)
    path = pathlib.Path(path)
    fig.savefig(path, dpi=DPI)
    return path
