"""Overlaid figures of one run per controller (`syntrack compare`).

- ``comparison_trajectory.png``: the reference and every controller's path in the plane (equal
  aspect), and beside it a zoom on the few seconds of the steady part (t >= steady_from_s)
  where the paths differ most, its window drawn on the whole plane;
- ``comparison_errors.png``: position error |p_r - p| [m] (log scale) and e_theta [rad] in time.

Each controller has its own colour and line style (`style.series_style`), and the legend lies
outside the data, so that eight nearly equal paths can be told apart.
"""

from __future__ import annotations

import pathlib

import numpy as np

from syntrack.plotting.signals import checked_signals
from syntrack.plotting.style import (
    LYAPUNOV_FLOOR,
    MARGINS,
    PNG,
    REF_STYLE,
    new_figure,
    plain,
    plain_log_ticks,
    series_style,
)

ZOOM_MIN_HALF_M = 0.25  # the zoom window is at least 0.5 m wide
ZOOM_SPREADS = 4.0  # and this many times the widest spread of the paths around their mean
ZOOM_BEFORE_S, ZOOM_AFTER_S = 1.0, 2.0  # the zoom draws this span around it: one pass


def zoom_window(checked: dict, steady_from_s: float) -> tuple[float, float, float, float,
                                                              float] | None:
    """(x, y, half width [m], from, to [s]): a square around the mean position at the time
    at t >= steady_from_s where the controllers' paths are farthest apart (the largest
    distance of one from the mean of all), ZOOM_SPREADS times that distance, and the span
    of time around it to draw; None with fewer than two paths or no such samples."""
    if len(checked) < 2:
        return None
    n = min(sig["t_s"].shape[0] for sig in checked.values())
    if n == 0:
        return None
    t = next(iter(checked.values()))["t_s"][:n]
    xs = np.stack([sig["x_m"][:n] for sig in checked.values()])
    ys = np.stack([sig["y_m"][:n] for sig in checked.values()])
    steady = t >= steady_from_s
    if not steady.any():
        return None
    spread = np.hypot(xs - xs.mean(axis=0), ys - ys.mean(axis=0)).max(axis=0)
    k = int(np.flatnonzero(steady)[np.argmax(spread[steady])])
    span = (t >= t[k] - ZOOM_BEFORE_S) & (t <= t[k] + ZOOM_AFTER_S)
    half = max(ZOOM_MIN_HALF_M, ZOOM_SPREADS * float(spread[k]))
    return (float(xs[:, k].mean()), float(ys[:, k].mean()), half, float(t[span][0]),
            float(t[span][-1]))


def _paths(ax, checked: dict, first: dict, span: slice = slice(None)) -> list:
    """The reference and each controller's path (samples `span`) on ax; the handles for the
    legend."""
    handles = ax.plot(first["x_ref_m"][span], first["y_ref_m"][span], label="reference",
                      zorder=1, **REF_STYLE)
    for k, (name, sig) in enumerate(checked.items()):
        handles += ax.plot(sig["x_m"][span], sig["y_m"][span], linewidth=1.3,
                           label=plain(name), zorder=2 + k, **series_style(k))
    return handles


def save_comparison_figures(results: dict, out_dir: pathlib.Path, title: str = "",
                            steady_from_s: float | None = None) -> list[pathlib.Path]:
    """Overlaid figures of one run per controller (`results`: name -> RunResult), written into
    out_dir: comparison_trajectory.png and comparison_errors.png (see the module docstring).
    steady_from_s [s]: where the zoom looks from (default: a fifth of the longest run)."""
    checked = {name: checked_signals(r) for name, r in results.items()}
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / "comparison_trajectory.png", out_dir / "comparison_errors.png"]
    trajectory_figure(checked, title, steady_from_s).savefig(paths[0], **PNG)
    errors_figure(results, checked, title).savefig(paths[1], **PNG)
    return paths


def trajectory_figure(checked: dict, title: str = "", steady_from_s: float | None = None):
    """The Figure of comparison_trajectory.png (checked: name -> `checked_signals`)."""
    from matplotlib.patches import Rectangle

    heading = f"{plain(title)}\n" if title else ""
    if steady_from_s is None:
        ends = [float(sig["t_s"][-1]) for sig in checked.values() if sig["t_s"].shape[0]]
        steady_from_s = 0.2 * max(ends, default=0.0)

    fig = new_figure(13, 6.8)
    ax = fig.add_axes([0.06, 0.08, 0.5, 0.8])
    first = next(iter(checked.values()))
    handles = _paths(ax, checked, first)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{heading}Trajectories, one run per controller", loc="left", fontsize=11)
    window = zoom_window(checked, steady_from_s)
    if window is not None:
        cx, cy, half, t0, t1 = window
        zoom = fig.add_axes([0.62, 0.4, 0.35, 0.48])
        dt = float(first["t_s"][1] - first["t_s"][0]) if first["t_s"].shape[0] > 1 else 1.0
        _paths(zoom, checked, first, slice(max(0, round(t0 / dt)), round(t1 / dt) + 1))
        zoom.set_xlim(cx - half, cx + half)
        zoom.set_ylim(cy - half, cy + half)
        zoom.set_aspect("equal", adjustable="box")
        zoom.grid(True, alpha=0.3)
        zoom.tick_params(labelsize=8)
        zoom.set_xlabel("x [m]", fontsize=9, labelpad=1)
        zoom.set_ylabel("y [m]", fontsize=9, labelpad=1)
        zoom.set_title(f"zoom: t = {t0:.4g}–{t1:.4g} s, where the paths differ most",
                       loc="left", fontsize=9)
        ax.add_patch(Rectangle((cx - half, cy - half), 2 * half, 2 * half, fill=False,
                               edgecolor="black", linewidth=1.2, zorder=20))
        ax.annotate("zoom", (cx + half, cy + half), xytext=(3, 3), textcoords="offset points",
                    fontsize=8, zorder=20)
    fig.legend(handles, [h.get_label() for h in handles], loc="upper left",
               bbox_to_anchor=(0.62, 0.3 if window is not None else 0.88), ncols=2,
               fontsize=8.5, frameon=False, handlelength=3.0)
    return fig


def errors_figure(results: dict, checked: dict, title: str = ""):
    """The Figure of comparison_errors.png."""
    heading = f"{plain(title)}\n" if title else ""
    fig = new_figure(11, 7)
    fig.subplots_adjust(**{**MARGINS, "right": 0.74})
    ax_pos, ax_th = fig.subplots(2, 1, sharex=True)
    handles = []
    for k, (name, r) in enumerate(results.items()):
        err = np.maximum(np.asarray(r.position_error_m, float), LYAPUNOV_FLOOR)
        handles += ax_pos.semilogy(r.t_s, err, linewidth=1.0, label=plain(name),
                                   **series_style(k))
        ax_th.plot(r.t_s, checked[name]["e_theta_rad"], linewidth=1.0, **series_style(k))
    plain_log_ticks(ax_pos.yaxis)
    ax_pos.set_ylabel("position error [m]")
    ax_th.set_ylabel(r"$e_\theta$ [rad]")
    ax_th.set_xlabel("t [s]")
    for a in (ax_pos, ax_th):
        a.grid(True, alpha=0.3)
    fig.legend(handles, [h.get_label() for h in handles], loc="upper left",
               bbox_to_anchor=(0.755, 0.9), fontsize=8.5, frameon=False, handlelength=3.0)
    ax_pos.set_title(f"{heading}Tracking errors, one run per controller", loc="left",
                     fontsize=11)
    return fig
