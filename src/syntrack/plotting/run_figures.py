"""The figures of one run (a `syntrack.results.RunResult`), written as PNG files.

- ``trajectory.png``: the reference path (dashed) and the robot's path (solid) in the plane,
  equal aspect, with both start points and the robot's position at each slip marked (the
  paper's Figs. 4 and 6); the legend below the plane, so it covers no path.
- ``pose.png``: x, y and theta against the reference's over time (`motion.pose`).
- ``errors.png``: the pose error of eq. (12), e_x [m], e_y [m] and e_theta [rad], against time
  in three stacked panels, slips as faint vertical lines (the paper's Figs. 5 and 7).
- ``velocities_torques.png``: velocities, wheel speeds and wheel torques
  (`motion.velocities_torques`).
- ``lyapunov.png``: V(t) of eq. (17) on a log axis, clipped below at `LYAPUNOV_FLOOR`.

A diverged run is plotted up to its last finite sample and says so in every title. A signal that
is not finite is refused (ValueError naming it) before any file is written.
"""

from __future__ import annotations

import pathlib

import numpy as np

from syntrack.plotting.motion import Wheels, pose, velocities_torques
from syntrack.plotting.signals import checked_signals, heading, slip_indices
from syntrack.plotting.style import (
    LYAPUNOV_FLOOR,
    MARGINS,
    PNG,
    REF_STYLE,
    ROBOT_COLOR,
    SLIP_COLOR,
    SLIP_ENTRY,
    figure_legend,
    new_figure,
    plain_log_ticks,
    slip_lines,
    suptitle,
)
from syntrack.results import RunResult

FIGURE_NAMES = ("trajectory.png", "pose.png", "errors.png", "velocities_torques.png",
                "lyapunov.png")


def save_figures(result: RunResult, out_dir: pathlib.Path, title: str = "",
                 wheels: Wheels | None = None) -> list[pathlib.Path]:
    """Write the figures of `result` (FIGURE_NAMES) into `out_dir` (created if missing).

    Parameters
    ----------
    result : RunResult
        One recorded run; every signal has shape (n_valid,).
    out_dir : pathlib.Path
        Folder for the files of FIGURE_NAMES.
    title : str
        Heading put above each figure's own title (e.g. the scenario name).
    wheels : Wheels or None
        The robot's wheel radius, half track and limits (`motion.wheels_of(scenario)`), for
        the wheel-speed panel of velocities_torques.png; None leaves that panel out.

    Returns
    -------
    list[pathlib.Path]
        The written files, in the order of FIGURE_NAMES.

    Raises
    ------
    ValueError
        If a plotted signal (or a slip time) is not finite, or the signals differ in length;
        nothing is written then.
    """
    signals = checked_signals(result)
    slip_times = np.asarray(result.slip_times_s, dtype=float)
    if not np.isfinite(slip_times).all():
        raise ValueError("slip_times_s: contains non-finite values; refusing to plot")
    slip_idx = slip_indices(slip_times, signals["t_s"], result.dt_s)
    head = heading(result, title, signals["t_s"].shape[0])

    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    makers = (_trajectory, pose, _errors,
              lambda *a: velocities_torques(*a, wheels=wheels), _lyapunov)
    paths = []
    for name, make in zip(FIGURE_NAMES, makers, strict=True):
        fig = new_figure(6.4, 4.8)
        make(fig, signals, slip_idx, head)
        path = out_dir / name
        fig.savefig(path, **PNG)
        # a Figure and its canvas refer to each other: freed by the garbage collector whenever
        # it runs, so the figures' line data would pile up; cleared here, the peak is one figure's
        fig.clear()
        paths.append(path)
    return paths


def _trajectory(fig, s, slip_idx, head) -> None:
    fig.set_size_inches(8.0, 6.4)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.17, top=0.89)
    ax = fig.add_subplot()
    ax.plot(s["x_m"], s["y_m"], color=ROBOT_COLOR, linewidth=1.6, label="robot", zorder=2)
    ax.plot(s["x_ref_m"], s["y_ref_m"], label="reference", zorder=3, **REF_STYLE)
    if s["t_s"].shape[0]:
        ax.plot(s["x_m"][0], s["y_m"][0], "o", color=ROBOT_COLOR, markersize=8, zorder=4,
                label=f"robot start ({s['x_m'][0]:.3g}, {s['y_m'][0]:.3g}) m")
        ax.plot(s["x_ref_m"][0], s["y_ref_m"][0], "s", color="black", markersize=8,
                fillstyle="none", markeredgewidth=1.5, zorder=4,
                label=f"reference start ({s['x_ref_m'][0]:.3g}, {s['y_ref_m'][0]:.3g}) m")
    if slip_idx.shape[0]:
        ax.plot(s["x_m"][slip_idx], s["y_m"][slip_idx], "x", color=SLIP_COLOR, markersize=9,
                markeredgewidth=2.0, zorder=5,
                label=f"robot just after a slip ({slip_idx.shape[0]})")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), borderaxespad=0.0, fontsize=9,
              frameon=False, ncols=3)
    suptitle(fig, head, "Trajectory in the plane")


def _errors(fig, s, slip_idx, head) -> None:
    fig.set_size_inches(8.0, 7.0)
    fig.subplots_adjust(**MARGINS)
    t = s["t_s"]
    axes = fig.subplots(3, 1, sharex=True)
    rows = (
        ("e_x_m", "along-track $e_x$ [m]"),
        ("e_y_m", "cross-track $e_y$ [m]"),
        ("e_theta_rad", r"heading $e_\theta$ [rad]"),
    )
    for ax, (name, ylabel) in zip(axes, rows, strict=True):
        slip_lines(ax, t, slip_idx)
        ax.axhline(0.0, color="0.5", linewidth=0.8)
        ax.plot(t, s[name], color=ROBOT_COLOR, linewidth=1.2)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.4)
    axes[-1].set_xlabel("t [s]")
    if slip_idx.shape[0]:
        figure_legend(fig, [SLIP_ENTRY])
    suptitle(fig, head, "Pose error in the robot frame, eq. (12)")


def _lyapunov(fig, s, slip_idx, head) -> None:
    fig.set_size_inches(8.0, 4.5)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.13, top=0.83)
    t = s["t_s"]
    ax = fig.add_subplot()
    slip_lines(ax, t, slip_idx)
    ax.plot(t, np.maximum(s["lyapunov"], LYAPUNOV_FLOOR), color=ROBOT_COLOR, linewidth=1.2)
    ax.set_yscale("log")
    plain_log_ticks(ax.yaxis)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("V [m²]")
    ax.grid(True, which="major", alpha=0.4)
    entries = [(r"$V = \frac{1}{2}(e_x^2 + e_y^2) + k_\theta (1 - \cos e_\theta)$",
                {"color": ROBOT_COLOR, "linewidth": 1.2})]
    if slip_idx.shape[0]:
        entries.append(SLIP_ENTRY)
    figure_legend(fig, entries)
    suptitle(fig, head, f"Lyapunov function, eq. (17) (drawn as max(V, {LYAPUNOV_FLOOR:g}))")
