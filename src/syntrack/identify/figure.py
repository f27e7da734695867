"""fit.png: measured v and omega on the held-out data against the open-loop predictions of
the prior and the identified model (2 s windows, each started from the measured state), over
the first PLOT_S seconds of the first held-out log that has windows."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from syntrack.identify.prediction import simulate_windows, window_starts
from syntrack.plotting.style import CMD_COLOR, PNG, ROBOT_COLOR, new_figure

HORIZON_S = 2.0
PLOT_S = 20.0
MODELS = (("prior", CMD_COLOR, "prior"), ("identified", ROBOT_COLOR, "identified"))


def save_fit_figure(result, path: Path) -> Path:
    """Write fit.png (the module docstring) for an Identification; returns `path`."""
    fig = new_figure(9.0, 6.0)
    axes = fig.subplots(2, 1, sharex=True)
    for series, ok in zip(result.held_series, result.held_oks, strict=True):
        steps = max(1, int(round(HORIZON_S / series.dt_s)))
        starts = window_starts(series, ok, steps, steps)
        starts = starts[series.t_s[starts] - series.t_s[0] < PLOT_S]
        if starts.size:
            break
    else:
        series, starts = result.held_series[0], np.zeros(0, dtype=int)
    shown = series.t_s - series.t_s[0] < PLOT_S + HORIZON_S
    t = series.t_s - series.t_s[0]
    for ax, measured, unit, index in ((axes[0], series.v_m_s, "v [m/s]", 0),
                                      (axes[1], series.omega_rad_s, "omega [rad/s]", 1)):
        ax.plot(t[shown], measured[shown], color="black", linewidth=1.0, label="measured")
        for model, color, label in MODELS:
            predicted = simulate_windows(result.coefficients[model], series, starts, steps,
                                         result.frictions[model])[index]
            for i, k in enumerate(starts):
                ax.plot(t[k:k + steps + 1], predicted[i], color=color, linewidth=1.0,
                        label=f"{label} (open loop, {HORIZON_S:g} s)" if i == 0 else None)
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize="small")
    axes[1].set_xlabel(f"t [s] ({series.source})")
    fig.suptitle("Held-out data against open-loop predictions")
    fig.savefig(path, **PNG)
    return path
