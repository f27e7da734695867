"""Figures of one run (a `syntrack.results.RunResult`), written as PNG files.

- ``trajectory.png``: the reference path (dashed) and the robot's path (solid) in the plane,
  equal aspect, with both start points and the robot's position at each slip marked (the
  paper's Figs. 4 and 6).
- ``errors.png``: the pose error of eq. (12), e_x [m], e_y [m] and e_theta [rad], against time
  in three stacked panels, slips as faint vertical lines (the paper's Figs. 5 and 7).
- ``velocities_torques.png``: v against v_c [m/s], omega against omega_c [rad/s], and the wheel
  torques [N m]: applied solid, commanded dashed where it differs from the applied (saturation).
- ``lyapunov.png``: V(t) of eq. (17) on a log axis, clipped below at `LYAPUNOV_FLOOR`.

A diverged run is plotted up to its last finite sample and says so in every title. A signal that
is not finite is refused (ValueError naming it) before any file is written.

matplotlib is imported only when figures are made, and only its object-oriented API is used
(`matplotlib.figure.Figure` on an Agg canvas): no pyplot, no global state, no backend switch.
"""

from __future__ import annotations

import pathlib

import numpy as np

from syntrack.censoring import censored_percentile
from syntrack.counts import counted
from syntrack.results import RunResult

DPI = 110
LYAPUNOV_FLOOR = 1e-12  # V is drawn as max(V, floor) so exact zeros stay on the log axis

FIGURE_NAMES = ("trajectory.png", "errors.png", "velocities_torques.png", "lyapunov.png")

_PLOTTED_SIGNALS = (
    "t_s",
    "x_m",
    "y_m",
    "x_ref_m",
    "y_ref_m",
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

_REF_STYLE = {"color": "0.35", "linestyle": "--", "linewidth": 1.2}
_ROBOT_COLOR = "tab:blue"
_CMD_COLOR = "tab:orange"
_SLIP_COLOR = "tab:red"
# zlib level 1 instead of Pillow's default 6: paper-eight's four figures written 13-30 % faster
# (side by side, loaded machine), files 13 % larger
PNG = {"dpi": DPI, "pil_kwargs": {"compress_level": 1}}
# Fixed margins (fractions of the figure) instead of tight/constrained layout: much faster.
_MARGINS = {"left": 0.1, "right": 0.97, "bottom": 0.08, "top": 0.9, "hspace": 0.15}


def save_figures(result: RunResult, out_dir: pathlib.Path, title: str = "") -> list[pathlib.Path]:
    """Write the four figures of `result` into `out_dir` (created if missing).

    Parameters
    ----------
    result : RunResult
        One recorded run; every signal has shape (n_valid,).
    out_dir : pathlib.Path
        Folder for trajectory.png, errors.png, velocities_torques.png and lyapunov.png.
    title : str
        Heading put above each figure's own title (e.g. the scenario name).

    Returns
    -------
    list[pathlib.Path]
        The written files, in the order above.

    Raises
    ------
    ValueError
        If a plotted signal (or a slip time) is not finite, or the signals differ in length;
        nothing is written then.
    """
    signals = _checked_signals(result)
    slip_times = np.asarray(result.slip_times_s, dtype=float)
    if not np.isfinite(slip_times).all():
        raise ValueError("slip_times_s: contains non-finite values; refusing to plot")
    slip_idx = _slip_indices(slip_times, signals["t_s"], result.dt_s)
    heading = _heading(result, title, signals["t_s"].shape[0])

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    makers = (_trajectory, _errors, _velocities_torques, _lyapunov)
    paths = []
    for name, make in zip(FIGURE_NAMES, makers, strict=True):
        fig = Figure(dpi=DPI)
        FigureCanvasAgg(fig)
        make(fig, signals, slip_idx, heading)
        path = out_dir / name
        fig.savefig(path, **PNG)
        paths.append(path)
    return paths


def _checked_signals(result: RunResult) -> dict[str, np.ndarray]:
    signals = {}
    n = None
    for name in _PLOTTED_SIGNALS:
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


def _slip_indices(slip_times: np.ndarray, t_s: np.ndarray, dt_s: float) -> np.ndarray:
    """Sample index of each slip that lies within the recorded (possibly trimmed) samples."""
    idx = np.rint(slip_times / dt_s).astype(np.int64)
    return idx[(idx >= 0) & (idx < t_s.shape[0])]


def _heading(result: RunResult, title: str, n_samples: int) -> str:
    parts = [title.replace("$", r"\$")] if title else []  # a name is text, never mathtext
    m = result.metrics
    if m.diverged:
        at = "" if m.diverged_at_s is None else f" at t = {m.diverged_at_s:.4g} s"
        cause = f": {m.divergence_cause}" if m.divergence_cause else ""
        parts.append(f"DIVERGED{at}{cause}")
    if n_samples == 0:
        parts.append("no samples recorded")
    return " | ".join(parts)


def _suptitle(fig, heading: str, what: str) -> None:
    fig.suptitle(f"{heading}\n{what}" if heading else what, fontsize=11, x=0.02,
                 horizontalalignment="left")


def _slip_lines(ax, t_s, slip_idx) -> None:
    """Faint full-height vertical lines at the slips, as one collection (cheap to draw)."""
    if slip_idx.shape[0]:
        from matplotlib.collections import LineCollection

        segments = [((t, 0.0), (t, 1.0)) for t in t_s[slip_idx]]
        ax.add_collection(
            LineCollection(segments, colors=_SLIP_COLOR, alpha=0.3, linewidths=1.0,
                           transform=ax.get_xaxis_transform(), zorder=1),
            autolim=False,
        )


def _figure_legend(fig, entries) -> None:
    """One row of legend entries (label, line style) just above the top axes, right-aligned."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], **kw) for _, kw in entries]
    fig.legend(handles, [label for label, _ in entries], loc="lower right",
               bbox_to_anchor=(fig.subplotpars.right, fig.subplotpars.top), ncols=len(entries),
               fontsize=9, frameon=False, borderaxespad=0.2, handlelength=1.8)


_SLIP_ENTRY = ("slip", {"color": _SLIP_COLOR, "alpha": 0.5, "linewidth": 1.5})


def _trajectory(fig, s, slip_idx, heading) -> None:
    fig.set_size_inches(7.0, 6.4)
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.09, top=0.89)
    ax = fig.add_subplot()
    ax.plot(s["x_m"], s["y_m"], color=_ROBOT_COLOR, linewidth=1.6, label="robot", zorder=2)
    ax.plot(s["x_ref_m"], s["y_ref_m"], label="reference", zorder=3, **_REF_STYLE)
    if s["t_s"].shape[0]:
        ax.plot(s["x_m"][0], s["y_m"][0], "o", color=_ROBOT_COLOR, markersize=8, zorder=4,
                label=f"robot start ({s['x_m'][0]:.3g}, {s['y_m'][0]:.3g})")
        ax.plot(s["x_ref_m"][0], s["y_ref_m"][0], "s", color="black", markersize=8,
                fillstyle="none", markeredgewidth=1.5, zorder=4,
                label=f"reference start ({s['x_ref_m'][0]:.3g}, {s['y_ref_m'][0]:.3g})")
    if slip_idx.shape[0]:
        ax.plot(s["x_m"][slip_idx], s["y_m"][slip_idx], "x", color=_SLIP_COLOR, markersize=9,
                markeredgewidth=2.0, zorder=5,
                label=f"robot just after a slip ({slip_idx.shape[0]})")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="best", fontsize=9, framealpha=0.85)
    _suptitle(fig, heading, "Trajectory in the plane")


def _errors(fig, s, slip_idx, heading) -> None:
    fig.set_size_inches(8.0, 7.0)
    fig.subplots_adjust(**_MARGINS)
    t = s["t_s"]
    axes = fig.subplots(3, 1, sharex=True)
    rows = (
        ("e_x_m", "along-track $e_x$ [m]"),
        ("e_y_m", "cross-track $e_y$ [m]"),
        ("e_theta_rad", r"heading $e_\theta$ [rad]"),
    )
    for ax, (name, ylabel) in zip(axes, rows, strict=True):
        _slip_lines(ax, t, slip_idx)
        ax.axhline(0.0, color="0.5", linewidth=0.8)
        ax.plot(t, s[name], color=_ROBOT_COLOR, linewidth=1.2)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.4)
    axes[-1].set_xlabel("t [s]")
    if slip_idx.shape[0]:
        _figure_legend(fig, [_SLIP_ENTRY])
    _suptitle(fig, heading, "Pose error in the robot frame, eq. (12)")


def _differs_mask(applied: np.ndarray, commanded: np.ndarray) -> np.ndarray:
    """True where commanded != applied, widened by one sample so dashed pieces join the solid."""
    differ = np.abs(commanded - applied) > 1e-9 * (1.0 + np.abs(applied))
    if differ.any():
        widened = differ.copy()
        widened[1:] |= differ[:-1]
        widened[:-1] |= differ[1:]
        return widened
    return differ


def _velocities_torques(fig, s, slip_idx, heading) -> None:
    fig.set_size_inches(8.0, 8.0)
    fig.subplots_adjust(**_MARGINS)
    t = s["t_s"]
    ax_v, ax_w, ax_tau = fig.subplots(3, 1, sharex=True)
    cmd_style = {"color": _CMD_COLOR, "linestyle": "--", "linewidth": 1.1}
    robot_style = {"color": _ROBOT_COLOR, "linewidth": 1.2}
    for ax, name, cmd, ylabel in (
        (ax_v, "v_m_s", "v_cmd_m_s", "v [m/s]"),
        (ax_w, "omega_rad_s", "omega_cmd_rad_s", r"$\omega$ [rad/s]"),
    ):
        _slip_lines(ax, t, slip_idx)
        ax.plot(t, s[cmd], **cmd_style)
        ax.plot(t, s[name], **robot_style)
        ax.set_ylabel(ylabel)
    _slip_lines(ax_tau, t, slip_idx)
    for wheel, color in (("right", "tab:green"), ("left", "tab:purple")):
        applied = s[f"tau_{wheel}_Nm"]
        commanded = s[f"tau_{wheel}_cmd_Nm"]
        sub = wheel[0].upper()
        ax_tau.plot(t, applied, color=color, linewidth=1.1, label=rf"$\tau_{sub}$ applied")
        mask = _differs_mask(applied, commanded)
        if mask.any():
            ax_tau.plot(t, np.ma.masked_array(commanded, mask=~mask), color=color,
                        linestyle="--", linewidth=1.0,
                        label=rf"$\tau_{sub}$ commanded (where clipped)")
    ax_tau.set_ylabel(r"wheel torque [N m]")
    ax_tau.set_xlabel("t [s]")
    ax_tau.legend(loc="upper right", fontsize=9, framealpha=0.85)
    for ax in (ax_v, ax_w, ax_tau):
        ax.grid(True, alpha=0.4)
    entries = [(r"robot $v$, $\omega$", robot_style),
               (r"commanded $v_c$, $\omega_c$ (eq. 19)", cmd_style)]
    if slip_idx.shape[0]:
        entries.append(_SLIP_ENTRY)
    _figure_legend(fig, entries)
    _suptitle(fig, heading, "Velocities and wheel torques")


def _lyapunov(fig, s, slip_idx, heading) -> None:
    from matplotlib.ticker import NullLocator

    fig.set_size_inches(8.0, 4.5)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.13, top=0.83)
    t = s["t_s"]
    ax = fig.add_subplot()
    _slip_lines(ax, t, slip_idx)
    ax.plot(t, np.maximum(s["lyapunov"], LYAPUNOV_FLOOR), color=_ROBOT_COLOR, linewidth=1.2)
    ax.set_yscale("log")
    ax.yaxis.set_minor_locator(NullLocator())  # minor ticks over many decades: slow and noisy
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"V [m$^2$]")
    ax.grid(True, which="major", alpha=0.4)
    entries = [(r"$V = \frac{1}{2}(e_x^2 + e_y^2) + k_\theta (1 - \cos e_\theta)$",
                {"color": _ROBOT_COLOR, "linewidth": 1.2})]
    if slip_idx.shape[0]:
        entries.append(_SLIP_ENTRY)
    _figure_legend(fig, entries)
    _suptitle(fig, heading, f"Lyapunov function, eq. (17) (drawn as max(V, {LYAPUNOV_FLOOR:g}))")


DISTRIBUTION_METRICS = (
    ("steady.rmse_position_m", "steady position RMSE [m]"),
    ("steady.max_position_error_m", "steady max position error [m]"),
    ("whole.max_abs_wheel_torque_Nm", "max |wheel torque| [N m]"),
    ("max_recovery_time_s", "slowest slip recovery [s]"),
)


def save_distribution_figures(runs, out_dir: pathlib.Path, title: str = "") -> list[pathlib.Path]:
    """Histograms of the main metrics over a Monte Carlo study's runs (`distributions.png`).

    runs: a pandas DataFrame with one row per run (runs.csv); diverged runs are left out of
    the histograms and counted in the title. Metrics with no finite value show "no data".
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    ok = runs[~runs["diverged"].astype(bool)]
    n_div = len(runs) - len(ok)
    fig = Figure(figsize=(10, 7), dpi=DPI)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 2)
    fig.subplots_adjust(left=0.08, right=0.97, bottom=0.08, top=0.88, hspace=0.35, wspace=0.25)
    for ax, (column, label) in zip(axes.ravel(), DISTRIBUTION_METRICS, strict=True):
        every = ok[column].astype(float).to_numpy() if column in ok else np.zeros(0)
        censored = np.zeros(every.size, dtype=bool)
        if column == "max_recovery_time_s" and "unrecovered_slips" in ok:
            censored = ok["unrecovered_slips"].to_numpy() > 0
        kept = np.isfinite(every) | censored  # runs without slips have no recovery time
        every, censored = every[kept], censored[kept]
        values = every[~censored]
        if values.size:
            ax.hist(values, bins=min(50, max(5, values.size // 20)), color=_ROBOT_COLOR,
                    alpha=0.85)
            for q, style in ((50, "-"), (95, "--")):
                level = censored_percentile(every, censored, q)
                if level is None:
                    ax.plot([], [], color="k", linestyle=style, label=f"p{q}: not recovered")
                else:
                    ax.axvline(level, color="k", linestyle=style, linewidth=1, label=f"p{q}")
            if censored.any():
                ax.text(0.98, 0.95,
                        f"{counted(int(censored.sum()), 'run')} not recovered (not shown)",
                        ha="right", va="top", fontsize=8, transform=ax.transAxes,
                        bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8})
            ax.legend(fontsize=8, loc="center right")
        else:
            ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.grid(True, alpha=0.3)
    heading = f"{title}: " if title else ""
    fig.suptitle(f"{heading}{counted(len(ok), 'run')} plotted, {n_div} diverged"
                 .replace("$", r"\$"))
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "distributions.png"
    fig.savefig(path, **PNG)
    return [path]


def save_comparison_figures(results: dict, out_dir: pathlib.Path, title: str = ""
                            ) -> list[pathlib.Path]:
    """Overlaid figures of one run per controller (`results`: name -> RunResult).

    comparison_trajectory.png: the reference and every controller's path (equal aspect);
    comparison_errors.png: position error |p_r - p| [m] (log scale) and e_theta [rad] in time.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    checked = {name: _checked_signals(r) for name, r in results.items()}
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    heading = f"{title}\n".replace("$", r"\$") if title else ""

    fig = Figure(figsize=(8, 7), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    first = next(iter(checked.values()))
    ax.plot(first["x_ref_m"], first["y_ref_m"], label="reference", **_REF_STYLE)
    for name, sig in checked.items():
        ax.plot(sig["x_m"], sig["y_m"], linewidth=1.0, label=name)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"{heading}Trajectories, one run per controller", loc="left")
    paths = [out_dir / "comparison_trajectory.png"]
    fig.savefig(paths[0], **PNG)

    fig = Figure(figsize=(9, 7), dpi=DPI)
    FigureCanvasAgg(fig)
    ax_pos, ax_th = fig.subplots(2, 1, sharex=True)
    fig.subplots_adjust(**_MARGINS)
    for name, r in results.items():
        err = np.maximum(np.asarray(r.position_error_m, float), LYAPUNOV_FLOOR)
        ax_pos.semilogy(r.t_s, err, linewidth=0.9, label=name)
        ax_th.plot(r.t_s, checked[name]["e_theta_rad"], linewidth=0.9, label=name)
    ax_pos.set_ylabel("position error [m]")
    ax_th.set_ylabel(r"$e_\theta$ [rad]")
    ax_th.set_xlabel("t [s]")
    for a in (ax_pos, ax_th):
        a.grid(True, alpha=0.3)
    ax_pos.legend(fontsize=8, ncol=3, loc="upper right")
    ax_pos.set_title(f"{heading}Tracking errors, one run per controller", loc="left")
    paths.append(out_dir / "comparison_errors.png")
    fig.savefig(paths[1], **PNG)
    return paths
