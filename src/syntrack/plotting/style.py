"""What every figure shares: resolution, PNG settings, colours, line styles, titles, legends.

Only matplotlib's object-oriented API is used (`new_figure`: a `Figure` on an Agg canvas): no
pyplot, no global state, no backend switch. Fixed margins rather than tight or constrained
layout: much faster, and the figures are the same bits every time.
"""

from __future__ import annotations

import math

DPI = 110
# zlib level 1 instead of Pillow's default 6: paper-eight's figures written 13-30 % faster
# (side by side, loaded machine), files 13 % larger
PNG = {"dpi": DPI, "pil_kwargs": {"compress_level": 1}}
LYAPUNOV_FLOOR = 1e-12  # V (and an error) drawn as max(V, floor): exact zeros stay on a log axis
MARGINS = {"left": 0.1, "right": 0.97, "bottom": 0.08, "top": 0.9, "hspace": 0.15}

REF_STYLE = {"color": "0.35", "linestyle": "--", "linewidth": 1.2}
ROBOT_COLOR = "tab:blue"
CMD_COLOR = "tab:orange"
SLIP_COLOR = "tab:red"
RIGHT_COLOR = "tab:green"
LEFT_COLOR = "tab:purple"
LIMIT_COLOR = "tab:red"
SLIP_ENTRY = ("slip", {"color": SLIP_COLOR, "alpha": 0.5, "linewidth": 1.5})

# One colour and one line style per series of an overlay (comparison of controllers): the
# colours are Paul Tol's "bright" and "muted" qualitative sets (told apart also by most colour
# blind readers), the dashes cycle on a different period so no two of the first 12 share both.
SERIES_COLORS = ("#4477AA", "#EE6677", "#228833", "#CCBB44", "#66CCEE", "#AA3377", "#000000",
                 "#EE7733", "#0077BB", "#009988")
SERIES_DASHES = ("-", "--", "-.", ":")


def series_style(k: int) -> dict:
    """Colour and line style of the k-th series of an overlay (k >= 0)."""
    return {"color": SERIES_COLORS[k % len(SERIES_COLORS)],
            "linestyle": SERIES_DASHES[k % len(SERIES_DASHES)]}


def new_figure(width_in: float, height_in: float):
    """A Figure of that size [inches] at DPI on its own Agg canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def plain(text: str) -> str:
    """A name as text, never mathtext ($ escaped)."""
    return text.replace("$", r"\$")


def suptitle(fig, heading: str, what: str) -> None:
    """Left-aligned two-line title: the heading (scenario name, DIVERGED...) over `what`."""
    fig.suptitle(f"{heading}\n{what}" if heading else what, fontsize=11, x=0.02,
                 horizontalalignment="left")


def figure_legend(fig, entries) -> None:
    """One row of legend entries (label, line style) just above the top axes, right-aligned,
    so it never covers data."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], **kw) for _, kw in entries]
    fig.legend(handles, [label for label, _ in entries], loc="lower right",
               bbox_to_anchor=(fig.subplotpars.right, fig.subplotpars.top), ncols=len(entries),
               fontsize=9, frameon=False, borderaxespad=0.2, handlelength=1.8)


def slip_lines(ax, t_s, slip_idx) -> None:
    """Faint full-height vertical lines at the slips, as one collection (cheap to draw)."""
    if slip_idx.shape[0]:
        from matplotlib.collections import LineCollection

        segments = [((t, 0.0), (t, 1.0)) for t in t_s[slip_idx]]
        ax.add_collection(
            LineCollection(segments, colors=SLIP_COLOR, alpha=0.3, linewidths=1.0,
                           transform=ax.get_xaxis_transform(), zorder=1),
            autolim=False,
        )


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def power_of_ten(value: float, _pos=None) -> str:
    """A log axis' tick label as plain text, 10 with a superscript exponent (10⁻⁵): the
    mathtext default costs some 10 ms a label to lay out."""
    if not value > 0:
        return ""
    exponent = round(math.log10(value))
    if abs(value / 10.0**exponent - 1.0) > 1e-9:
        return f"{value:.3g}"
    return "10" + str(exponent).translate(_SUPERSCRIPT)


def plain_log_ticks(axis) -> None:
    """Major ticks of a log-scale `axis` (ax.yaxis) labelled by `power_of_ten`, no minor ticks
    (over many decades: slow and noisy)."""
    from matplotlib.ticker import FuncFormatter, NullLocator

    axis.set_major_formatter(FuncFormatter(power_of_ten))
    axis.set_minor_locator(NullLocator())
