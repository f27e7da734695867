"""The recovery from one slip alone, bounded: the minimum-ISE and the minimum-time recovery
from a lateral jump of the scenario's slip length, on a straight line at the scenario's mean
reference speed, under the robot's limits, against each controller's recovery from the same
jump.

Causal by construction: the robot is on the reference, at its speed, when the jump happens,
and the problem starts there (nothing before the jump to anticipate it with). No torque noise
(the recovery itself is bounded, not the noise's share). The controllers run the same line
and jump in the simulator: on the line from LEAD_S (settled: no noise, no error), the jump at
LEAD_S, their ISE over the horizon after it and their recovery time (the first sample whose
position error is below `metrics.recovery_threshold_m`, as the simulator counts it).

Minimum ISE: problem.TrackingProblem over the horizon, every sample counted. Minimum time:
the fewest periods n after which the error can be below the threshold, by bisection on n, each
n a problem whose only counted sample is the last (feasible where its optimum is below the
threshold), warm-started from the minimum-ISE trajectory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from syntrack.errors import UserError
from syntrack.models import INTEGRATORS
from syntrack.optimal.problem import TrackingProblem, solve
from syntrack.optimal.replay import replay
from syntrack.robot import P_MAX_WHEEL_TORQUE
from syntrack.scenario import Scenario, Setup, validate

LEAD_S = 1.0  # [s] on the line before the jump, in the controllers' runs
DEFAULT_HORIZON_S = 4.0  # [s]: where 93-99 % of a slip's steady error falls (issue 29)


def mean_reference_speed(scenario: Scenario, label: str) -> float:
    """The mean |v_ref| [m/s] over the scenario's steady window."""
    setup = Setup.of(scenario, label)
    t = np.arange(setup.n_steps + 1) * scenario.dt_s
    speeds = setup.reference.evaluate(t[t >= scenario.metrics.steady_from_s]).v_m_s
    return float(np.mean(np.abs(speeds)))


def check_recovery(scenario: Scenario, label: str) -> float:
    """The mean reference speed [m/s]; UserError when the wheels cannot hold it (the line
    at that speed is then not a state the robot can be in)."""
    speed = mean_reference_speed(scenario, label)
    setup = Setup.of(scenario, label)
    wheel_speed = speed / setup.plant.robot.wheel_radius_m
    if wheel_speed >= setup.actuator.max_wheel_speed_rad_s:
        raise UserError(f"bound --recovery: the line at the mean reference speed "
                        f"({speed:.3g} m/s) needs {wheel_speed:.3g} rad/s at the wheels, not "
                        f"below actuator.max_wheel_speed_rad_s "
                        f"({setup.actuator.max_wheel_speed_rad_s:g})")
    return speed


def jump_length_m(scenario: Scenario) -> float:
    s = scenario.disturbance.slip
    return math.hypot(s.dx_m, s.dy_m)


def line_scenario(scenario: Scenario, label: str, speed_m_s: float, jump_m: float,
                  horizon_s: float) -> Scenario:
    """The scenario (its controller, robot, limits) on a line at speed_m_s along x, started
    on it, one lateral jump of jump_m at LEAD_S, no torque noise, horizon_s after the jump."""
    raw = scenario.model_dump()
    raw["trajectory"] = {"kind": "line", "speed_m_s": speed_m_s}
    raw["initial"] = {"x_m": 0.0, "y_m": 0.0, "theta_rad": 0.0, "v_m_s": speed_m_s,
                      "omega_rad_s": 0.0}
    raw["disturbance"]["torque_noise"]["enabled"] = False
    raw["disturbance"]["slip"] = {"enabled": True, "first_s": LEAD_S, "period_s": 1e6,
                                  "dx_m": 0.0, "dy_m": jump_m}
    raw["duration_s"] = LEAD_S + horizon_s
    raw["metrics"]["steady_from_s"] = LEAD_S
    return validate(raw, label)


@dataclass(frozen=True)
class Recovery:
    """One row of the table: who, its ISE over the horizon [m^2 s] and its recovery time [s]
    (None: not recovered within the horizon)."""

    label: str
    ise_m2_s: float
    recovery_s: float | None


def _line_problem(run, kind_setup, n: int, regularisation: float) -> TrackingProblem:
    """The problem from the jump on: n periods, every sample counted, no noise."""
    s = kind_setup.scenario
    k0 = _jump_step(kind_setup)
    reference = np.column_stack([run.x_ref_m[k0:k0 + n + 1], run.y_ref_m[k0:k0 + n + 1]])
    start = np.array([reference[0, 0], reference[0, 1] + s.disturbance.slip.dy_m, 0.0,
                      s.trajectory.speed_m_s, 0.0])
    pp = kind_setup.plant.pack()
    return TrackingProblem(
        dt_s=s.dt_s, robot_row=pp, initial_state=start, reference_xy_m=reference,
        noise=np.zeros((n, 2)), jumps_m=np.zeros((n + 1, 2)), steady_step=0,
        max_wheel_torque_Nm=float(pp[P_MAX_WHEEL_TORQUE]),
        max_wheel_speed_rad_s=kind_setup.actuator.max_wheel_speed_rad_s,
        regularisation=regularisation)


def _jump_step(setup) -> int:
    """The sample of the jump in a line_scenario's run, as the simulator schedules it."""
    return int(setup.slips.steps(setup.scenario.dt_s, setup.n_steps)[0])


def _truncated(problem: TrackingProblem, n: int) -> TrackingProblem:
    """The first n periods, only the last sample counted."""
    p = problem
    return TrackingProblem(p.dt_s, p.robot_row, p.initial_state, p.reference_xy_m[:n + 1],
                           p.noise[:n], p.jumps_m[:n + 1], n, p.max_wheel_torque_Nm,
                           p.max_wheel_speed_rad_s, p.regularisation)


def minimum_periods(casadi, problem: TrackingProblem, threshold_m: float,
                    warm_states: np.ndarray, warm_torques: np.ndarray, reachable_n: int,
                    integrator: int, tolerance: float, max_iterations: int) -> int:
    """The fewest periods n <= reachable_n (known to reach it) after which the position error
    can be below threshold_m, by bisection: n is reachable when the optimum of the problem's
    first n periods with only its last sample counted (_truncated), replayed through the
    simulator's plant, is below the threshold. Warm starts: the first n of warm_states
    (reachable_n + 1, 5) and warm_torques (reachable_n, 2)."""
    theta_ref = np.zeros(reachable_n + 1)

    def reachable(periods: int) -> bool:
        part = _truncated(problem, periods)
        solution = solve(casadi, part, warm_states[:periods + 1], warm_torques[:periods],
                         tolerance, max_iterations)
        _, errors, _, _ = replay(part, solution.torques, integrator, theta_ref[:periods + 1])
        return solution.success and errors[-1] < threshold_m

    low, high = 0, reachable_n  # not reachable at `low` (a jump beyond it); reachable at `high`
    while high - low > 1:
        middle = (low + high) // 2
        low, high = (low, middle) if reachable(middle) else (middle, high)
    return high


def recovery_table(casadi, scenario: Scenario, label: str, controllers: dict[str, Scenario],
                   horizon_s: float, regularisation: float, tolerance: float,
                   max_iterations: int) -> dict:
    """The minimum-ISE and minimum-time recoveries and each controller's from one lateral
    jump of the scenario's slip length at its mean reference speed; a JSON-ready dict.
    controllers: label -> the scenario with that torque controller (e.g.
    compare.scenario_for's)."""
    speed, jump = check_recovery(scenario, label), jump_length_m(scenario)
    rows, runs = [], []
    for name, with_controller in controllers.items():
        setup = Setup.of(line_scenario(with_controller, label, speed, jump, horizon_s), label)
        result = setup.simulate()
        runs.append((setup, result))
        m = result.metrics
        rows.append(Recovery(name, float(m.steady["ise_position_m2_s"]),
                             m.recovery_times_s[0] if m.recovery_times_s else None))
    setup, run = min(runs, key=lambda r: r[1].metrics.steady["ise_position_m2_s"])
    n = round(horizon_s / setup.scenario.dt_s)
    integrator = INTEGRATORS[setup.scenario.integrator]
    problem = _line_problem(run, setup, n, regularisation)
    theta_ref = np.zeros(n + 1)
    warm = np.column_stack([run.x_m, run.y_m, run.theta_rad, run.v_m_s, run.omega_rad_s])
    k0 = _jump_step(setup)
    warm_states = warm[k0:k0 + n + 1]
    warm_torques = np.column_stack([run.tau_right_Nm, run.tau_left_Nm])[k0:k0 + n]
    ise = solve(casadi, problem, warm_states, warm_torques, tolerance, max_iterations)
    states, e_pos, steady, _ = replay(problem, ise.torques, integrator, theta_ref)
    threshold = setup.scenario.metrics.recovery_threshold_m
    below = np.flatnonzero(e_pos < threshold)
    ise_recovery_n = int(below[0]) if below.size else None

    high = None if ise_recovery_n is None else minimum_periods(
        casadi, problem, threshold, states, ise.torques, ise_recovery_n, integrator, tolerance,
        max_iterations)
    dt = setup.scenario.dt_s
    return {
        "speed_m_s": speed, "jump_m": jump, "horizon_s": horizon_s,
        "recovery_threshold_m": threshold, "lead_s": LEAD_S,
        "minimum_ise": {"ise_m2_s": float(steady["ise_position_m2_s"]),
                        "recovery_s": None if ise_recovery_n is None else ise_recovery_n * dt,
                        "status": ise.status, "success": ise.success},
        "minimum_time_s": None if high is None else high * dt,
        "controllers": [{"label": r.label, "ise_m2_s": r.ise_m2_s, "recovery_s": r.recovery_s,
                         "ise_ratio": r.ise_m2_s / float(steady["ise_position_m2_s"])}
                        for r in rows],
    }


def recovery_failure(table: dict) -> str | None:
    """Why a recovery_table is not a valid bound (one line), or None: the minimum-ISE solve
    did not converge, or a controller's ISE or recovery time is below the optimum's."""
    best, fastest = table["minimum_ise"], table["minimum_time_s"]
    if not best["success"]:
        return f"the minimum-ISE recovery did not converge ({best['status']})"
    for c in table["controllers"]:
        if c["ise_m2_s"] < best["ise_m2_s"]:
            return (f"the recovery solve failed: {c['label']} recovers with an ISE of "
                    f"{c['ise_m2_s']:.6g} m^2 s, below the optimum's {best['ise_m2_s']:.6g}")
        if fastest is not None and c["recovery_s"] is not None and c["recovery_s"] < fastest:
            return (f"the minimum-time search failed: {c['label']} recovers in "
                    f"{c['recovery_s']:g} s, faster than the {fastest:g} s found")
    return None
