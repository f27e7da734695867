"""``convergence.png`` of a tune: the score per CMA-ES generation against the initial gains'.

Three panels sharing the generation axis, and a narrow one beside the first:

- score: the best and the median (feasible) candidate of each generation, the best so far, and
  the initial gains' score on the final choice's runs (dashed); beside it, on the same y-scale,
  the held-out result, initial against tuned gains;
- the tail: the same curves over the second half of the generations, its own x- and y-range
  fitted to the best, so that the last improvements are resolved;
- the CMA-ES step size sigma (log scale).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from syntrack.plotting.style import CMD_COLOR, PNG, ROBOT_COLOR, new_figure, plain

INITIAL_COLOR = "0.35"
TUNED_COLOR = "tab:green"


@dataclass(frozen=True)
class ConvergenceData:
    """What convergence.png draws. history: history.csv's rows (dicts with generation, best,
    median, sigma); scores in the objective's unit, NaN where none was feasible."""

    history: list[dict]
    objective_label: str  # e.g. "p95 steady.rmse_position_m"
    title: str
    initial_score: float  # the initial gains on the final choice's runs
    held_out_runs: int
    held_out_initial: float
    held_out_tuned: float
    tuned_label: str = "tuned"


def _decimal(value: float, _pos=None) -> str:
    """A log axis' tick at 1, 2 or 5 times a power of ten as a decimal (0.2); others unlabelled,
    so that minor ticks do not crowd."""
    if not value > 0:
        return ""
    mantissa = value / 10.0 ** math.floor(math.log10(value) + 1e-9)
    return f"{value:.2g}" if min(abs(mantissa - m) for m in (1, 2, 5)) < 1e-6 else ""


def _finite(values) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    return a[np.isfinite(a)]


def _limits(values, pad: float = 0.08) -> tuple[float, float] | None:
    v = _finite(values)
    if v.size == 0:
        return None
    lo, hi = float(v.min()), float(v.max())
    span = hi - lo if hi > lo else max(abs(hi), 1e-12) * 0.05
    return lo - pad * span, hi + pad * span


def _curves(ax, g, best, median, so_far, initial) -> None:
    ax.plot(g, median, ".-", color=CMD_COLOR, linewidth=1.0, label="median of the generation")
    ax.plot(g, best, "o-", color=ROBOT_COLOR, markersize=4, linewidth=1.0,
            label="best of the generation")
    ax.step(g, so_far, where="post", color="black", linewidth=1.6, label="best so far")
    if math.isfinite(initial):
        ax.axhline(initial, color=INITIAL_COLOR, linestyle="--", linewidth=1.2,
                   label=f"initial gains (final-choice runs): {initial:.4g}")
    ax.grid(True, alpha=0.3)


def save_convergence_figure(data: ConvergenceData, path: Path) -> Path:
    """Write convergence.png (see the module docstring) to `path`; returns it."""
    convergence_figure(data).savefig(path, **PNG)
    return path


def convergence_figure(data: ConvergenceData):
    """The Figure of convergence.png."""
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    hist = data.history
    g = np.array([r["generation"] for r in hist], dtype=float)
    best = np.array([r["best"] for r in hist], dtype=float)
    median = np.array([r["median"] for r in hist], dtype=float)
    so_far = np.fmin.accumulate(best) if best.size else best
    fig = new_figure(9.0, 8.6)
    ax = fig.add_axes([0.1, 0.6, 0.7, 0.3])
    ax_held = fig.add_axes([0.84, 0.6, 0.13, 0.3], sharey=ax)
    ax_tail = fig.add_axes([0.1, 0.31, 0.7, 0.22])
    ax_sigma = fig.add_axes([0.1, 0.07, 0.7, 0.17], sharex=ax)

    _curves(ax, g, best, median, so_far, data.initial_score)
    held = (data.held_out_initial, data.held_out_tuned)
    whole = _limits([*best, *median, data.initial_score, *held])
    if whole is not None:
        ax.set_ylim(*whole)
    ax.set_ylabel(plain(data.objective_label))
    ax.set_title("score per generation", loc="left", fontsize=9)
    ax.legend(fontsize=8, loc="upper right", framealpha=0.85)
    ax.tick_params(labelbottom=False)

    for x, value, color in ((0, held[0], INITIAL_COLOR), (1, held[1], TUNED_COLOR)):
        if math.isfinite(value):
            ax_held.plot([x], [value], "s" if x == 0 else "*", color=color,
                         markersize=9 if x == 0 else 13)
            ax_held.annotate(f"{value:.4g}", (x, value), xytext=(0, 7),
                             textcoords="offset points", ha="center", fontsize=8)
        else:
            ax_held.text(x, 0.5, "–", transform=ax_held.get_xaxis_transform(), ha="center")
    ax_held.set_xlim(-0.6, 1.6)
    ax_held.set_xticks([0, 1], ["initial", plain(data.tuned_label)], fontsize=8)
    ax_held.tick_params(labelleft=False)
    ax_held.grid(True, axis="y", alpha=0.3)
    ax_held.set_title(f"held out\n({data.held_out_runs} runs)", fontsize=9)

    half = len(hist) // 2
    tail = slice(half, None)
    _curves(ax_tail, g[tail], best[tail], median[tail], so_far[tail], math.nan)
    tail_limits = _limits([*best[tail], *so_far[tail]])
    if tail_limits is not None:
        ax_tail.set_ylim(*tail_limits)  # the median may leave it: the best is what converges
    ax_tail.set_ylabel("the same, zoomed")
    ax_tail.set_title(f"tail: generations {int(g[half]) if len(g) else 0} on, y-range fitted "
                      "to the best", loc="left", fontsize=9)
    if half < len(g):
        ax_tail.set_xlim(g[half] - 0.5, g[-1] + 0.5)
    ax_tail.xaxis.set_major_locator(MaxNLocator(integer=True))

    ax_sigma.semilogy(g, [r["sigma"] for r in hist], ".-", color=ROBOT_COLOR)
    decimal = FuncFormatter(_decimal)  # 0.2, not 2 x 10^-1 in mathtext
    ax_sigma.yaxis.set_major_formatter(decimal)
    ax_sigma.yaxis.set_minor_formatter(decimal)
    ax_sigma.set_ylabel("step size σ")
    ax_sigma.set_xlabel("generation")
    ax_sigma.grid(True, alpha=0.3)
    ax_sigma.xaxis.set_major_locator(MaxNLocator(integer=True))
    if len(g):
        ax.set_xlim(g[0] - 0.5, g[-1] + 0.5)
    fig.suptitle(plain(data.title), fontsize=11, x=0.02, y=0.975, horizontalalignment="left")
    return fig
