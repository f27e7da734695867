"""``distributions.png``: histograms of the main metrics over a Monte Carlo study's runs, the
median (p50, solid) and p95 (dashed) marked in each and their values written above it; one
legend for all panels, above them, so none sits on the bars.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from syntrack.censoring import censored_percentile
from syntrack.counts import counted
from syntrack.plotting.style import PNG, ROBOT_COLOR, new_figure, plain

DISTRIBUTION_METRICS = (
    ("steady.rmse_position_m", "steady position RMSE [m]"),
    ("steady.max_position_error_m", "steady max position error [m]"),
    ("whole.max_abs_wheel_torque_Nm", "max |wheel torque| [N m]"),
    ("max_recovery_time_s", "slowest slip recovery [s]"),
)
PERCENTILES = ((50, "-"), (95, "--"))


def save_distribution_figures(runs, out_dir: pathlib.Path, title: str = "") -> list[pathlib.Path]:
    """Histograms of the main metrics over a Monte Carlo study's runs (`distributions.png`).

    runs: a pandas DataFrame with one row per run (runs.csv); diverged runs are left out of
    the histograms; the title is `title` (the scenario's name) followed by the count of runs
    and of diverged runs. Metrics with no finite value show "no data".
    """
    fig = distribution_figure(runs, title)
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "distributions.png"
    fig.savefig(path, **PNG)
    return [path]


def distribution_figure(runs, title: str = ""):
    """The Figure of distributions.png (see save_distribution_figures)."""
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator, ScalarFormatter

    ok = runs[~runs["diverged"].astype(bool)]
    n_div = len(runs) - len(ok)
    fig = new_figure(10, 7.4)
    axes = fig.subplots(2, 2)
    fig.subplots_adjust(left=0.08, right=0.97, bottom=0.08, top=0.84, hspace=0.42, wspace=0.25)
    for ax, (column, label) in zip(axes.ravel(), DISTRIBUTION_METRICS, strict=True):
        every = ok[column].astype(float).to_numpy() if column in ok else np.zeros(0)
        censored = np.zeros(every.size, dtype=bool)
        if column == "max_recovery_time_s" and "unrecovered_slips" in ok:
            censored = ok["unrecovered_slips"].to_numpy() > 0
        kept = np.isfinite(every) | censored  # runs without slips have no recovery time
        every, censored = every[kept], censored[kept]
        values = every[~censored]
        if values.size:
            ax.hist(values, bins=min(50, max(5, values.size // 20)), color=ROBOT_COLOR,
                    alpha=0.85)
            width = float(values.max() - values.min())
            decimals = max(0, 2 - math.floor(math.log10(width))) if width > 0 else 4
            levels = []
            for q, style in PERCENTILES:
                level = censored_percentile(every, censored, q)
                if level is None:
                    levels.append(f"p{q} not recovered")
                else:
                    ax.axvline(level, color="k", linestyle=style, linewidth=1.2)
                    levels.append(f"p{q} {level:.{decimals}f}")
            ax.set_title("   ".join(levels), fontsize=8.5, loc="right", pad=3)
            if censored.any():
                ax.set_title(f"{counted(int(censored.sum()), 'run')} not recovered "
                             "(not shown)", fontsize=8.5, loc="left", pad=3)
            ax.margins(y=0.08)
        else:
            ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.xaxis.set_major_formatter(ScalarFormatter(useOffset=False))  # no "+1.62e2" aside
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.grid(True, alpha=0.3)
    handles = [Line2D([], [], color="k", linestyle=style, linewidth=1.2)
               for _, style in PERCENTILES]
    fig.legend(handles, [f"p{q}" + (" (median)" if q == 50 else "") for q, _ in PERCENTILES],
               loc="lower right", bbox_to_anchor=(0.97, 0.885), ncols=2, frameon=False,
               fontsize=9)
    plotted = "all plotted" if n_div == 0 else f"{counted(len(ok), 'run')} plotted"
    diverged = "none diverged" if n_div == 0 else f"{n_div} diverged (left out)"
    what = f"{counted(len(runs), 'run')}, {diverged}, {plotted}"
    head = plain(title)
    fig.suptitle(f"{head}: {what}" if head else what, fontsize=11, x=0.02, y=0.975,
                 horizontalalignment="left")
    return fig
