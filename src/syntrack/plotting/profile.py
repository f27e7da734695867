"""``profile.png``: a path reference's time parameterisation against its limits.

Three panels: the path in the plane with its waypoints (left); the speed v_r(t) over the first
lap and one steady lap (an open path: all of it) with the straight-line speed bound
(max_speed_m_s, R w_max) as a dotted line; and each bounded quantity of `PathLimits.usage`
as a fraction of its bound (1 = the limit), so that one axis shows which limit binds where.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from syntrack.plotting.style import (
    LIMIT_COLOR,
    PNG,
    REF_STYLE,
    ROBOT_COLOR,
    new_figure,
    plain,
    series_style,
    suptitle,
)

PROFILE_NAME = "profile.png"
SAMPLE_STEP_S = 0.01


def save_profile_figure(reference, out_dir: pathlib.Path, title: str = "") -> pathlib.Path:
    """Write PROFILE_NAME for a `paths.PathReference` into out_dir (created if missing)."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fig = new_figure(11.0, 5.6)
    profile_figure(fig, reference, title)
    path = out_dir / PROFILE_NAME
    fig.savefig(path, **PNG)
    fig.clear()
    return path


def profile_figure(fig, reference, title: str = "") -> None:
    plan = reference.plan
    law, limits = plan.law, plan.limits
    t = np.arange(0.0, law.end_s + SAMPLE_STEP_S, SAMPLE_STEP_S)
    ref = reference.evaluate(t)
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.1, top=0.86, wspace=0.22, hspace=0.3)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.35))
    plane = fig.add_subplot(grid[:, 0])
    plane.plot(ref.x_m, ref.y_m, label="path (first and one steady lap)", **REF_STYLE)
    points = np.asarray(reference.waypoints_m)
    plane.plot(points[:, 0], points[:, 1], "o", color=ROBOT_COLOR, markersize=3,
               label=f"waypoints ({len(points)})")
    plane.plot(ref.x_m[0], ref.y_m[0], "s", color="black", fillstyle="none", markersize=8,
               label="start")
    plane.set_aspect("equal", adjustable="datalim")
    plane.set_xlabel("x [m]")
    plane.set_ylabel("y [m]")
    plane.grid(True, alpha=0.4)
    plane.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize=8, frameon=False,
                 ncols=2)

    speed = fig.add_subplot(grid[0, 1])
    speed.plot(t, ref.v_m_s, color=ROBOT_COLOR, label="v_r")
    if math.isfinite(limits.speed_bound_m_s):
        speed.axhline(limits.speed_bound_m_s, color=LIMIT_COLOR, linestyle=":",
                      label=f"speed bound {limits.speed_bound_m_s:.3g} m/s")
    speed.set_ylabel("v_r [m/s]")
    speed.grid(True, alpha=0.4)
    speed.legend(loc="lower right", fontsize=8, frameon=False)
    speed.tick_params(labelbottom=False)

    usage = fig.add_subplot(grid[1, 1], sharex=speed)
    for k, (name, (value, bound, _)) in enumerate(
            limits.usage(ref.v_m_s, ref.omega_rad_s, ref.dv_m_s2, ref.domega_rad_s2).items()):
        usage.plot(t, value / bound, linewidth=1.0, label=f"{name} ({bound:.3g})",
                   **series_style(k))
    usage.axhline(1.0, color=LIMIT_COLOR, linestyle=":")
    usage.set_ylim(0.0, 1.1)
    usage.set_xlabel("t [s]")
    usage.set_ylabel("fraction of the bound")
    usage.grid(True, alpha=0.4)
    usage.legend(loc="lower right", fontsize=7, frameon=False, ncols=2)
    lap = f"lap {law.lap_s:.2f} s" if law.period_s else f"arrival {law.end_s:.2f} s"
    torque = limits.robot.max_wheel_torque_Nm
    suptitle(fig, plain(title),
             f"Path profile: {reference.corners} corners, {lap}, feedforward torque within "
             f"{limits.feedforward_torque_fraction:.0%} of {torque:g} N m")


def save_scenario_profile(scenario, out_dir: pathlib.Path) -> list[pathlib.Path]:
    """[PROFILE_NAME] for a scenario whose [trajectory] is a path, [] for any other: what
    `run` adds to its figures (the plan is cached: built again, it is not planned again)."""
    if scenario.trajectory.kind != "path":
        return []
    from syntrack.scenario import Setup

    return [save_profile_figure(Setup.of(scenario).reference, out_dir, scenario.name)]
