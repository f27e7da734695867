"""Figures of a run's motion against time.

- ``velocities_torques.png``: v against v_c [m/s]; omega against omega_c [rad/s]; the wheels'
  angular speeds [rad/s], omega_R = (v + b omega) / R and omega_L = (v - b omega) / R from the
  robot's wheel radius R and half track b, with the wheel-speed limit where the scenario has
  one; the wheel torques [N m], applied solid, commanded dashed where it differs from the
  applied (saturation), with the torque limit where there is one. Each panel's y-scale is
  fitted to the run after its start-up (`scale.startup_end_s`, `scale.run_limits`); what the
  start puts off scale is marked at the edge with its value, and the start-up span shaded.
- ``pose.png``: x, y [m] and theta [rad] of the robot (solid) against the reference's (dashed);
  both headings wrapped to (-pi, pi], broken where they wrap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from syntrack.plotting.scale import (
    STARTUP_COLOR,
    mark_off_scale,
    run_limits,
    shade_startup,
    startup_end_s,
)
from syntrack.plotting.style import (
    CMD_COLOR,
    LEFT_COLOR,
    LIMIT_COLOR,
    MARGINS,
    REF_STYLE,
    RIGHT_COLOR,
    ROBOT_COLOR,
    SLIP_ENTRY,
    figure_legend,
    slip_lines,
    suptitle,
)


@dataclass(frozen=True)
class Wheels:
    """What the wheel-speed panel needs of the robot: wheel radius R [m], half track b [m]
    (wheel to axle midpoint), and the wheel-speed and wheel-torque limits (inf: none)."""

    wheel_radius_m: float
    half_track_m: float
    max_wheel_speed_rad_s: float = math.inf
    max_wheel_torque_Nm: float = math.inf


def wheels_of(scenario) -> Wheels:
    """The plant's `Wheels` of a `syntrack.scenario.Scenario` (the wheel-speed limit: the
    actuator's, or the motor's free speed if lower)."""
    from syntrack.scenario.parts import actuator_of

    r = scenario.robot
    return Wheels(r.wheel_radius_m, r.half_track_m,
                  actuator_of(scenario.actuator).max_wheel_speed_rad_s, r.max_wheel_torque_Nm)


def wheel_speeds_rad_s(v_m_s: np.ndarray, omega_rad_s: np.ndarray, wheels: Wheels
                       ) -> tuple[np.ndarray, np.ndarray]:
    """(omega_R, omega_L) [rad/s], each of v's shape: the wheels' angular speeds of a
    differential drive moving at v [m/s] and turning at omega [rad/s]."""
    b, r = wheels.half_track_m, wheels.wheel_radius_m
    return (v_m_s + b * omega_rad_s) / r, (v_m_s - b * omega_rad_s) / r


def differs_mask(applied: np.ndarray, commanded: np.ndarray) -> np.ndarray:
    """True where commanded != applied, widened by one sample so dashed pieces join the solid."""
    differ = np.abs(commanded - applied) > 1e-9 * (1.0 + np.abs(applied))
    if differ.any():
        widened = differ.copy()
        widened[1:] |= differ[:-1]
        widened[:-1] |= differ[1:]
        return widened
    return differ


def _fit(ax, t, named, unit, startup_s, limit=math.inf) -> bool:
    """Fit ax's y-limits to the run (`run_limits`), widened to show +-limit when it is finite
    and near; mark what lies off scale. True if anything does."""
    low, high, clipped = run_limits(t, [values for _, values, _ in named], startup_s)
    if math.isfinite(limit):
        for side in (-limit, limit):
            ax.axhline(side, color=LIMIT_COLOR, linestyle=":", linewidth=1.2, zorder=2)
        if -limit > low - 0.5 * (high - low):
            low = min(low, -1.05 * limit)
        if limit < high + 0.5 * (high - low):
            high = max(high, 1.05 * limit)
    ax.set_ylim(low, high)
    if clipped:
        mark_off_scale(ax, t, named, low, high, unit)
    return clipped


def _legend_above(ax) -> None:
    """ax's legend in one row in the gap above it, right-aligned: off the data."""
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=4, fontsize=8,
              frameon=False, borderaxespad=0.1, handlelength=1.8)


def velocities_torques(fig, s, slip_idx, heading, wheels: Wheels | None) -> None:
    """velocities_torques.png into `fig` (s: checked signals; wheels: None leaves the
    wheel-speed panel out)."""
    rows = 4 if wheels is not None else 3
    fig.set_size_inches(8.0, 2.35 * rows + 1.4)
    fig.subplots_adjust(**{**MARGINS, "left": 0.11, "top": 1 - 0.95 / (2.35 * rows + 1.4),
                           "bottom": 0.55 / (2.35 * rows + 1.4)})
    t = s["t_s"]
    axes = list(fig.subplots(rows, 1, sharex=True))
    ax_v, ax_w, ax_tau = axes[0], axes[1], axes[-1]
    cmd_style = {"color": CMD_COLOR, "linestyle": "--", "linewidth": 1.1}
    robot_style = {"color": ROBOT_COLOR, "linewidth": 1.2}
    startup_s = startup_end_s(t, s["e_x_m"], s["e_y_m"])
    clipped = False
    for ax, name, cmd, ylabel, syms, unit in (
        (ax_v, "v_m_s", "v_cmd_m_s", "v [m/s]", ("v", "v_c"), "m/s"),
        (ax_w, "omega_rad_s", "omega_cmd_rad_s", r"$\omega$ [rad/s]",
         ("ω", "ω_c"), "rad/s"),
    ):
        slip_lines(ax, t, slip_idx)
        ax.plot(t, s[cmd], **cmd_style)
        ax.plot(t, s[name], **robot_style)
        ax.set_ylabel(ylabel)
        clipped |= _fit(ax, t, [(syms[0], s[name], ROBOT_COLOR), (syms[1], s[cmd], CMD_COLOR)],
                        unit, startup_s)
    if wheels is not None:
        ax_ws = axes[2]
        slip_lines(ax_ws, t, slip_idx)
        right, left = wheel_speeds_rad_s(s["v_m_s"], s["omega_rad_s"], wheels)
        ax_ws.plot(t, right, color=RIGHT_COLOR, linewidth=1.1, label="right wheel ω_R")
        ax_ws.plot(t, left, color=LEFT_COLOR, linewidth=1.1, label="left wheel ω_L")
        ax_ws.set_ylabel("wheel speed [rad/s]")
        limit = wheels.max_wheel_speed_rad_s
        clipped |= _fit(ax_ws, t, [("ω_R", right, RIGHT_COLOR), ("ω_L", left, LEFT_COLOR)],
                        "rad/s", startup_s, limit)
        if math.isfinite(limit):
            ax_ws.plot([], [], color=LIMIT_COLOR, linestyle=":", label=f"limit ±{limit:.3g} rad/s")
        else:
            ax_ws.plot([], [], linestyle="none", label="(no wheel-speed limit)")
        _legend_above(ax_ws)
    slip_lines(ax_tau, t, slip_idx)
    named, clipped_cmd = [], False
    for wheel, color in (("right", RIGHT_COLOR), ("left", LEFT_COLOR)):
        applied = s[f"tau_{wheel}_Nm"]
        commanded = s[f"tau_{wheel}_cmd_Nm"]
        sub = wheel[0].upper()
        ax_tau.plot(t, applied, color=color, linewidth=1.1, label=rf"$\tau_{sub}$ applied")
        named.append((f"τ_{sub}", applied, color))
        mask = differs_mask(applied, commanded)
        if mask.any():
            clipped_cmd = True
            ax_tau.plot(t, np.ma.masked_array(commanded, mask=~mask), color=color,
                        linestyle="--", linewidth=1.0)
    if clipped_cmd:
        ax_tau.plot([], [], color="0.3", linestyle="--", linewidth=1.0,
                    label="commanded, where it was cut")
    limit = math.inf if wheels is None else wheels.max_wheel_torque_Nm
    clipped |= _fit(ax_tau, t, named, "N m", startup_s, limit)
    ax_tau.set_ylabel(r"wheel torque [N m]")
    ax_tau.set_xlabel("t [s]")
    if math.isfinite(limit):
        ax_tau.plot([], [], color=LIMIT_COLOR, linestyle=":", label=f"limit ±{limit:.3g} N m")
    _legend_above(ax_tau)
    for ax in axes:
        ax.grid(True, alpha=0.4)
        if clipped:
            shade_startup(ax, startup_s)
    entries = [(r"robot $v$, $\omega$", robot_style),
               (r"commanded $v_c$, $\omega_c$ (eq. 19)", cmd_style)]
    if slip_idx.shape[0]:
        entries.append(SLIP_ENTRY)
    if clipped:
        entries.append((f"start-up (t < {startup_s:.3g} s): off scale at ▲▼",
                        {"color": STARTUP_COLOR, "linewidth": 7}))
    figure_legend(fig, entries)
    suptitle(fig, heading, "Velocities, wheel speeds and wheel torques" if wheels is not None
             else "Velocities and wheel torques")


def _wrapped(theta_rad: np.ndarray) -> np.ndarray:
    """theta [rad] wrapped to (-pi, pi], NaN at the sample after each wrap, so that a line
    drawn through it breaks there instead of crossing the panel."""
    wrapped = np.pi - np.mod(np.pi - theta_rad, 2 * np.pi)
    out = wrapped.copy()
    jumps = np.flatnonzero(np.abs(np.diff(wrapped)) > np.pi)
    out[jumps + 1] = np.nan  # one sample lost at each wrap: invisible at plotting scale
    return out


def pose(fig, s, slip_idx, heading) -> None:
    """pose.png into `fig` (s: checked signals)."""
    fig.set_size_inches(8.0, 7.4)
    fig.subplots_adjust(**{**MARGINS, "left": 0.11})
    t = s["t_s"]
    axes = fig.subplots(3, 1, sharex=True)
    robot_style = {"color": ROBOT_COLOR, "linewidth": 1.3}
    for ax, (robot, ref, ylabel) in zip(axes, (
            (s["x_m"], s["x_ref_m"], "x [m]"),
            (s["y_m"], s["y_ref_m"], "y [m]"),
            (_wrapped(s["theta_rad"]), _wrapped(s["theta_ref_rad"]),
             "heading θ [rad]")), strict=True):
        slip_lines(ax, t, slip_idx)
        ax.plot(t, robot, zorder=2, **robot_style)
        ax.plot(t, ref, zorder=3, **REF_STYLE)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.4)
    axes[2].set_ylim(-3.3, 3.3)
    axes[2].set_yticks([-math.pi, -math.pi / 2, 0, math.pi / 2, math.pi],
                       ["−π", "−π/2", "0", "π/2", "π"])  # plain text: mathtext is slow
    axes[-1].set_xlabel("t [s]")
    entries = [("robot", robot_style), ("reference", REF_STYLE)]
    if slip_idx.shape[0]:
        entries.append(SLIP_ENTRY)
    figure_legend(fig, entries)
    suptitle(fig, heading, "Pose against the reference (θ wrapped to (−π, π])")
