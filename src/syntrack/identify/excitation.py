"""An excitation scenario (`syntrack identify --excitation SCENARIO --out DIR`): the scenario's
robot, controller, limits and disturbances with a reference that makes a log identifiable, for
the user to run on their robot (or `syntrack run` in simulation).

What identification needs. Eq. 9 is linear in four combinations, fitted on the regressors
v' and omega^2 (the v channel: tau_v = R M_v v' - R m_c d omega^2) and omega' and v omega (the
omega channel: tau_omega = (R / l)(M_omega omega' + m_c d v omega)). So a log must hold:

- v' and omega' of both signs and well above the noise: accelerations and decelerations,
  turns tightened and opened, in both directions;
- omega^2 and v omega far from zero and NOT proportional to v' and omega' (a reference whose
  accelerations follow its speeds, a circle at a constant speed, or a path driven at one speed,
  cannot tell M_v from m_c d);
- torques over a good part of the robot's range (the fit's leverage, and friction seen over
  speeds of both signs of acceleration), but never at a limit: a saturated wheel does not apply
  the torque logged, and a wheel at its speed limit breaks eq. 9.

The reference. A figure-eight, a Lissajous curve 1:2 of half-widths A and A / 2 (x = A sin p,
y = (A / 2) sin 2p: the speed along it never vanishes, omega takes both signs for equal
times, the robot stays in a 2A x A box), driven at a speed that varies along it at two
frequencies incommensurate with the path's and each other's:

    p(t) = s (t - T + T e^(-t/T)) + s b1 (1 - cos(r1 s t)) / r1 + s b2 (1 - cos(r2 s t)) / r2

so p' = s (1 - e^(-t/T) + b1 sin(r1 s t) + b2 sin(r2 s t)) > 0: the robot starts at rest (a
T = RAMP_S ramp), then the tangential acceleration (from the speed's modulation) is
independent of the curvature (from the path): v' and omega^2, omega' and v omega are
uncorrelated over the run (|corr| < 0.05 on the paper's robot), and the quasi-periodic phase
never repeats, so every combination of speed, turn rate and acceleration is visited.

Its size. The time scale s is the largest (bisection) for which the feed-forward
of the model the controller believes (inverse dynamics, eq. 9 with no disturbance) keeps, over
the whole run: each wheel's torque within TORQUE_SHARE of min(max_wheel_torque_Nm, the motor's
stall torque), each wheel's speed within SPEED_SHARE of max_wheel_speed_rad_s, the lateral
acceleration v omega within the shaping's max_lateral_accel_m_s2 or LATERAL_ACCEL_M_S2 (the
tyres), and, with [shaping] on, every shaping bound times SHAPING_SHARE (so the shaping leaves
the reference as it is). The rest of each limit is left to feedback and noise. A robot with
no torque limit gets the lateral bound alone. The half-width A is the smallest of EXTENTS_M
whose peak torque is within 5 % of the largest: a bound on the turn rate (shaping's) caps s,
and then only a wider eight reaches more torque.

Measured on paper-eight's robot at 10 N m with the paper's torque noise: no step saturated in
120 s, peak torque 5.9 N m (tests/test_excitation.py checks it); with its slips on as well,
3 % of the steps saturate, all within 1.2 s after a slip (the recoveries from its 0.7 m
jumps).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from syntrack.errors import UserError
from syntrack.robot import RobotParams
from syntrack.scenario import Scenario, load, validate
from syntrack.scenario.parts import actuator_of, believed_robot
from syntrack.trajectories import ExpressionReference

EXTENTS_M = (2.0, 2.5, 3.0)  # the choices of A: the eight spans 2A x A (4 m x 2 m ...)
RAMP_S = 2.0  # T: from rest to the path's speed
DURATION_S = 120.0  # two 60 s logs' worth (about 15 loops of the eight)
STEADY_FROM_S = 10.0
# the speed's modulation: amplitudes (b1 + b2 < 1 keeps p' > 0) and frequencies relative to
# the path's s (1 / golden ratio and 2 - golden ratio: incommensurate with 1 and each other)
MODULATION = {"b1": 0.3, "b2": 0.2, "r1": (math.sqrt(5.0) - 1.0) / 2.0,
              "r2": (3.0 - math.sqrt(5.0)) / 2.0}
TORQUE_SHARE = 0.6  # of the torque limit, for the feed-forward's peak
SPEED_SHARE = 0.8  # of the wheel-speed limit
SHAPING_SHARE = 0.9  # of each shaping bound
LATERAL_ACCEL_M_S2 = 4.0  # about 0.4 g, where the shaping sets none (as mujoco-eight's)
FILE_NAME = "excitation.toml"
_PHASE = ("(s*(t - T + T*exp(-t/T)) + s*b1*(1 - cos(r1*s*t))/r1 "
          "+ s*b2*(1 - cos(r2*s*t))/r2)")
X_FORMULA = f"A*sin({_PHASE})"
Y_FORMULA = f"0.5*A*sin(2*{_PHASE})"


def reference(time_scale_rad_s: float, extent_m: float) -> ExpressionReference:
    """The excitation reference of time scale s [rad/s] and half-width A [m]."""
    constants = {"A": extent_m, "s": time_scale_rad_s, "T": RAMP_S, **MODULATION}
    return ExpressionReference(x=X_FORMULA, y=Y_FORMULA, constants=constants)


def bounds_of(scenario: Scenario) -> tuple[dict[str, float], RobotParams]:
    """{what: its bound} the reference's feed-forward must keep, and the believed robot."""
    robot = believed_robot(scenario.robot, scenario.controller)
    act = actuator_of(scenario.actuator)
    torque = min(robot.max_wheel_torque_Nm, act.stall_torque_Nm)
    bounds = {"wheel torque [N m]": TORQUE_SHARE * torque,
              "wheel speed [rad/s]": SPEED_SHARE * act.max_wheel_speed_rad_s,
              "lateral acceleration [m/s^2]": LATERAL_ACCEL_M_S2}
    shaping = scenario.shaping
    if shaping.enabled:
        bounds.update({
            "speed [m/s]": SHAPING_SHARE * shaping.max_speed_m_s,
            "turn rate [rad/s]": SHAPING_SHARE * shaping.max_turn_rate_rad_s,
            "acceleration [m/s^2]": SHAPING_SHARE * shaping.max_accel_m_s2,
            "angular acceleration [rad/s^2]": SHAPING_SHARE * shaping.max_angular_accel_rad_s2,
        })
        if math.isfinite(shaping.max_lateral_accel_m_s2):
            bounds["lateral acceleration [m/s^2]"] = (SHAPING_SHARE
                                                      * shaping.max_lateral_accel_m_s2)
    return bounds, robot


def peaks(ref: ExpressionReference, robot: RobotParams, t_s: np.ndarray) -> dict[str, float]:
    """The reference's peak of each quantity `bounds_of` names, over times t_s (n,) [s]: the
    feed-forward wheel torques [N m] of eq. 9 on `robot` (RobotParams), wheel speeds [rad/s],
    v omega, v, omega, v', omega'."""
    r = ref.evaluate(t_s)
    radius, half_track = robot.wheel_radius_m, robot.half_track_m
    mcd = robot.chassis_mass_kg * robot.com_offset_m
    tau_v = radius * (robot.linear_inertia_kg * r.dv_m_s2 - mcd * r.omega_rad_s ** 2)
    tau_omega = radius / half_track * (robot.angular_inertia_kgm2 * r.domega_rad_s2
                                       + mcd * r.v_m_s * r.omega_rad_s)
    turn = half_track * np.abs(r.omega_rad_s)
    return {"wheel torque [N m]": float(np.max(np.abs(tau_v) + np.abs(tau_omega)) / 2.0),
            "wheel speed [rad/s]": float(np.max(np.abs(r.v_m_s) + turn) / radius),
            "lateral acceleration [m/s^2]": float(np.max(np.abs(r.v_m_s * r.omega_rad_s))),
            "speed [m/s]": float(np.max(np.abs(r.v_m_s))),
            "turn rate [rad/s]": float(np.max(np.abs(r.omega_rad_s))),
            "acceleration [m/s^2]": float(np.max(np.abs(r.dv_m_s2))),
            "angular acceleration [rad/s^2]": float(np.max(np.abs(r.domega_rad_s2)))}


def time_scale(scenario: Scenario, extent_m: float, t_s: np.ndarray,
               iterations: int = 40) -> float:
    """The largest s [rad/s] (to 2^-iterations of its bracket) whose reference of half-width
    extent_m [m] keeps every bound of `bounds_of` over t_s."""
    bounds, robot = bounds_of(scenario)

    def keeps(s: float) -> bool:
        p = peaks(reference(s, extent_m), robot, t_s)
        return all(p[k] <= b for k, b in bounds.items())

    low, high = 1e-3, 1.0
    if not keeps(low):
        raise UserError("identify --excitation: even the slowest excitation breaks the robot's "
                        "limits (" + ", ".join(f"{k} {b:g}" for k, b in bounds.items()) + ")")
    while keeps(high):
        low, high = high, 2.0 * high
        if high > 1e3:
            raise UserError("identify --excitation: nothing bounds the excitation (no finite "
                            "limit on the torque, speed or lateral acceleration)")
    for _ in range(iterations):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if keeps(middle) else (low, middle)
    return low


def sized(scenario: Scenario, t_s: np.ndarray) -> tuple[float, float]:
    """(A [m], s [rad/s]): of EXTENTS_M, the smallest whose peak wheel torque, at its largest
    s, is within 5 % of the best (a bound on the turn rate favours a larger eight)."""
    _, robot = bounds_of(scenario)
    options = []
    for extent_m in EXTENTS_M:
        s = time_scale(scenario, extent_m, t_s)
        options.append((peaks(reference(s, extent_m), robot, t_s)["wheel torque [N m]"],
                        extent_m, s))
    best = max(torque for torque, _, _ in options)
    return next((a, s) for torque, a, s in options if torque >= 0.95 * best)


def excitation_scenario(scenario: Scenario, label: str) -> Scenario:
    """The scenario with the excitation reference, sized to its robot's limits, starting at
    rest on it, run for DURATION_S."""
    if scenario.plant == "kinematic":  # (a dynamic plant's controller applies torques)
        raise UserError("identify --excitation: the kinematic plant applies no torques; give a "
                        "scenario with plant = \"dynamic\" or \"mujoco\"")
    dt_s = scenario.dt_s
    t_s = np.arange(round(DURATION_S / dt_s) + 1) * dt_s
    extent_m, s = sized(scenario, t_s)
    raw = scenario.model_dump()
    raw["name"] = f"{scenario.name[:53]}-excitation"
    raw["description"] = (f"Excitation for identification on {scenario.name}'s robot: a "
                          f"figure-eight {2 * extent_m:g} m x {extent_m:g} m at a modulated "
                          f"speed (syntrack.identify.excitation)")
    raw["duration_s"] = DURATION_S
    raw["trajectory"] = reference(s, extent_m).to_dict()
    raw["initial"] = {"x_m": 0.0, "y_m": 0.0, "theta_rad": math.atan2(1.0, 1.0),
                      "v_m_s": 0.0, "omega_rad_s": 0.0}  # at rest, along the eight's diagonal
    raw["metrics"]["steady_from_s"] = STEADY_FROM_S
    return validate(raw, label)


def write_excitation_scenario(scenario_path: Path | str, out_dir: Path,
                              overrides: list[str] | None = None) -> Path:
    """Write DIR/excitation.toml, the excitation scenario of `scenario_path` (a TOML file or a
    built-in name, with --set `overrides`); its path. Runs with `syntrack run FILE`."""
    scenario, label = load(str(scenario_path), overrides)
    excited = excitation_scenario(scenario, label)
    bounds, robot = bounds_of(scenario)
    dt_s = excited.dt_s
    constants = excited.trajectory.constants
    reached = peaks(reference(constants["s"], constants["A"]), robot,
                    np.arange(round(DURATION_S / dt_s) + 1) * dt_s)
    lines = [f"# {excited.description}.",
             "# Feed-forward peaks of the model the controller believes, against their bounds:"]
    lines += [f"#   {k}: {reached[k]:.4g} of {b:.4g}" for k, b in bounds.items()]
    lines += ["# Run it on the robot, record odom, joint_states and the effort commands, then "
              "`syntrack identify`.", ""]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / FILE_NAME
    path.write_text("\n".join(lines) + excited.to_toml(), encoding="utf-8")
    return path
